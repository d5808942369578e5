"""FFT helpers: half/full spectra, frequency grids, Fourier shift."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import numpy as np
import pytest

from adtrack.cf import (
    fft2,
    fourier,
    frequency_grids,
    half_to_full,
    ifft2,
    irfft2,
    resize_dft2,
    rfft2,
    shift_sample,
)
from adtrack.errors import ConfigError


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


@contextlib.contextmanager
def _with_backend(name: str) -> Iterator[None]:
    previous = fourier.set_backend(name)
    try:
        yield
    finally:
        fourier.set_backend(previous)


def test_backends_agree_with_numpy_in_float32_and_float64() -> None:
    """ducc0 and scipy.fft give numpy's transforms (same normalisation, shapes and dtypes)."""
    rng = np.random.default_rng(7)
    for backend in fourier.FFT_BACKENDS:
        with _with_backend(backend):
            for dtype, tol in ((np.float32, 2e-4), (np.float64, 1e-9)):
                x = rng.standard_normal((46, 23, 5)).astype(dtype)  # odd and non-smooth sizes
                c = (x + 1j * rng.standard_normal(x.shape)).astype(np.result_type(dtype, np.complex64))
                ref = np.fft.rfft2(x, axes=(0, 1))
                got = fourier.rfft2(x)
                assert got.dtype == np.result_type(dtype, np.complex64) and got.shape == ref.shape
                np.testing.assert_allclose(got, ref, atol=tol * 50)
                np.testing.assert_allclose(fourier.irfft2(ref, (46, 23)), x, atol=tol)
                np.testing.assert_allclose(fourier.fft2(c), np.fft.fft2(c, axes=(0, 1)), atol=tol * 50)
                np.testing.assert_allclose(fourier.ifft2(c), np.fft.ifft2(c, axes=(0, 1)), atol=tol)
                np.testing.assert_allclose(fourier.rfft(x, axis=1), np.fft.rfft(x, axis=1), atol=tol * 20)
                np.testing.assert_allclose(fourier.irfft(np.fft.rfft(x, axis=0), 46, axis=0), x, atol=tol)
                np.testing.assert_allclose(fourier.fft(c, axis=2), np.fft.fft(c, axis=2), atol=tol * 10)
                np.testing.assert_allclose(fourier.ifft(c, axis=0), np.fft.ifft(c, axis=0), atol=tol)
                stack = rng.standard_normal((3, 10, 12, 4)).astype(dtype)
                ref = np.fft.rfft2(stack, axes=(1, 2))
                np.testing.assert_allclose(fourier.rfft2(stack, axes=(1, 2)), ref, atol=tol * 50)
            ints = np.arange(12).reshape(3, 4)  # integer input is transformed as float64
            np.testing.assert_allclose(fourier.rfft2(ints), np.fft.rfft2(ints), atol=1e-9)


def test_set_backend_rejects_unknown_names() -> None:
    with pytest.raises(ConfigError, match="FFT backend"):
        fourier.set_backend("fftw3")
    assert fourier.get_backend() in fourier.FFT_BACKENDS
