"""FFT helpers: half/full spectra, frequency grids, Fourier shift."""

from __future__ import annotations

import numpy as np

from adtrack.cf import fft2, frequency_grids, half_to_full, ifft2, irfft2, resize_dft2, rfft2, shift_sample


def test_half_full_roundtrip() -> None:
    rng = np.random.default_rng(1)
    for h, w in [(8, 10), (7, 9), (40, 40)]:
        x = rng.standard_normal((h, w, 3))
        full = fft2(x)
        np.testing.assert_allclose(half_to_full(rfft2(x), w), full, atol=1e-10)
        np.testing.assert_allclose(irfft2(rfft2(x), (h, w)), x, atol=1e-12)
        np.testing.assert_allclose(ifft2(full).real, x, atol=1e-12)


def test_frequency_grids() -> None:
    ky, kx = frequency_grids((6, 7))
    np.testing.assert_array_equal(ky, [0, 1, 2, 3, -2, -1])
    np.testing.assert_array_equal(kx, [0, 1, 2, 3, -3, -2, -1])
    _, kxh = frequency_grids((6, 8), half=True)
    np.testing.assert_array_equal(kxh, [0, 1, 2, 3, 4])


def test_shift_sample_integer_shift_is_a_roll() -> None:
    rng = np.random.default_rng(2)
    x = rng.standard_normal((12, 10, 2))
    ky, kx = frequency_grids((12, 10))
    t = (3, -2)
    shifted = shift_sample(fft2(x), (2 * np.pi * t[0] / 12, 2 * np.pi * t[1] / 10), ky, kx)
    np.testing.assert_allclose(ifft2(shifted).real, np.roll(x, (-t[0], -t[1]), axis=(0, 1)), atol=1e-10)
    kyh, kxh = frequency_grids((12, 10), half=True)
    sh = shift_sample(rfft2(x), (2 * np.pi * t[0] / 12, 2 * np.pi * t[1] / 10), kyh, kxh)
    np.testing.assert_allclose(irfft2(sh, (12, 10)), np.roll(x, (-t[0], -t[1]), axis=(0, 1)), atol=1e-10)


def test_resize_dft2_interpolates() -> None:
    n = 16
    t = np.arange(n)
    sig = np.cos(2 * np.pi * 2 * t / n)[:, None] * np.ones((1, n))
    up = ifft2(resize_dft2(fft2(sig), (32, 32))).real
    np.testing.assert_allclose(up[::2, ::2], sig, atol=1e-10)
    assert resize_dft2(fft2(sig), (n, n)).shape == (n, n)
