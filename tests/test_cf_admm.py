"""BACF ADMM pieces: the G step solves its linear system, the H step keeps only the support,
half and full spectra agree, coupling enters the H step."""

from __future__ import annotations

import numpy as np
import pytest

from adtrack.cf import (
    ADMMSettings,
    fft2,
    g_step,
    gaussian_label_2d,
    h_step,
    ifft2,
    irfft2,
    l_step,
    next_mu,
    rfft2,
    support_slices,
    train_bacf,
)


def _features(h: int = 12, w: int = 14, c: int = 3, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).standard_normal((h, w, c))


def test_g_step_solves_the_regularised_system() -> None:
    rng = np.random.default_rng(1)
    xf = fft2(_features())
    yf = fft2(gaussian_label_2d((12, 14), 1.5))
    h_f = rng.standard_normal(xf.shape) + 1j * rng.standard_normal(xf.shape)
    l_f = rng.standard_normal(xf.shape) + 1j * rng.standard_normal(xf.shape)
    mu, T = 3.0, 168.0
    g = g_step(xf, yf, h_f, l_f, mu, T)
    for i, j in [(0, 0), (3, 5), (11, 13)]:
        x = xf[i, j][:, None]
        a = x @ x.conj().T + T * mu * np.eye(3)
        b = yf[i, j] * x[:, 0] + T * mu * h_f[i, j] - T * l_f[i, j]
        np.testing.assert_allclose(g[i, j], np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)


def test_support_slices_centre_and_clip() -> None:
    rs, cs = support_slices((40, 40), (10, 7))  # 1-based 20 + (1:10) - 5 = 16..25 -> 15..24
    assert (rs.start, rs.stop, cs.start, cs.stop) == (15, 25, 17, 24)
    rs, _ = support_slices((10, 10), (30, 3))
    assert (rs.start, rs.stop) == (0, 10)


def test_h_step_crops_to_support_and_scales() -> None:
    rng = np.random.default_rng(2)
    q = fft2(rng.standard_normal((12, 14, 2)))
    mu, T, lam = 2.0, 168.0, 0.01
    h_f = h_step(q / mu, np.zeros_like(q), mu, T, lam, (12, 14), (4, 5), half=False)
    h = ifft2(h_f)
    rs, cs = support_slices((12, 14), (4, 5))
    mask = np.zeros((12, 14), bool)
    mask[rs, cs] = True
    assert np.abs(h[~mask]).max() < 1e-12
    expected = T / (mu * T + lam) * ifft2(q)
    np.testing.assert_allclose(h[mask], expected[mask], rtol=1e-10)


def test_h_step_coupling_term() -> None:
    rng = np.random.default_rng(5)
    g = fft2(rng.standard_normal((10, 10, 1)))
    other = fft2(rng.standard_normal((10, 10, 1)))
    T, mu, eta = 100.0, 1.0, 180.0
    coupled = ifft2(h_step(g, np.zeros_like(g), mu, T, 0.01, (10, 10), (10, 10), False, eta, other))
    expected = T / (mu * T + eta + 0.01) * ifft2(mu * g + (eta / T) * other)
    np.testing.assert_allclose(coupled, expected, atol=1e-12)


def test_half_and_full_training_agree() -> None:
    x = _features(16, 18, 4).astype(np.float32)
    y = gaussian_label_2d((16, 18), 1.2)
    full = train_bacf(fft2(x).astype(np.complex64), fft2(y).astype(np.complex64), (16, 18), (5, 6),
                      ADMMSettings(), half=False)
    half = train_bacf(rfft2(x).astype(np.complex64), rfft2(y).astype(np.complex64), (16, 18), (5, 6),
                      ADMMSettings(), half=True)
    np.testing.assert_allclose(half, full[:, : 18 // 2 + 1], rtol=1e-3, atol=1e-5 * np.abs(full).max())
    assert half.dtype == np.complex64


def test_trained_filter_responds_at_label_peak() -> None:
    x = _features(20, 20, 5, seed=7)
    y = gaussian_label_2d((20, 20), 1.5)
    xf = rfft2(x)
    g = train_bacf(xf, rfft2(y), (20, 20), (8, 8), ADMMSettings(iterations=4))
    resp = irfft2(np.sum(np.conj(g) * xf, axis=2), (20, 20))
    assert np.unravel_index(np.argmax(resp), resp.shape) == (0, 0)


def test_l_step_and_penalty() -> None:
    l_new = l_step(np.ones(3), np.full(3, 2.0), np.full(3, 0.5), 10.0)
    np.testing.assert_allclose(l_new, 16.0)
    assert next_mu(1.0) == 10.0 and next_mu(5e3) == 1e4
    assert next_mu(2.0, beta=3.0, mu_max=100.0) == pytest.approx(6.0)


@pytest.mark.parametrize(("size", "support"), [((16, 18), (5, 6)), ((15, 13), (4, 7)), ((10, 10), (12, 3))])
def test_support_crop_equals_h_step(size: tuple[int, int], support: tuple[int, int]) -> None:
    from adtrack.cf import SupportCrop

    rng = np.random.default_rng(11)
    q = rfft2(rng.standard_normal(size + (3,)))
    T, mu, lam = float(size[0] * size[1]), 10.0, 0.01
    expected = h_step(q / mu, np.zeros_like(q), mu, T, lam, size, support, half=True)
    got = SupportCrop(size, support)(q, T / (mu * T + lam))
    np.testing.assert_allclose(got, expected, atol=1e-10 * np.abs(expected).max())


def test_bacf_first_g_step_skips_the_zero_sums_bit_for_bit() -> None:
    """With h = l = 0 the first G step may skip S_lx and S_hx: the same bits, signed zeros included."""
    from adtrack.cf.admm import _g_and_q, sum_xx

    rng = np.random.default_rng(11)
    xf = (rng.standard_normal((12, 7, 5)) + 1j * rng.standard_normal((12, 7, 5))).astype(np.complex64)
    xf[2] = 0
    xf[4, :, 1] = -0.0
    yf = (rng.standard_normal((12, 7)) + 1j * rng.standard_normal((12, 7))).astype(np.complex64)
    zero = np.zeros_like(xf)
    out = [np.empty_like(xf) for _ in range(4)]
    _g_and_q(xf, yf, zero, zero, sum_xx(xf), 1.0, 84.0, out[0], out[1], False)
    _g_and_q(xf, yf, zero, zero, sum_xx(xf), 1.0, 84.0, out[2], out[3], True)
    assert np.array_equal(out[0].view(np.uint32), out[2].view(np.uint32))
    assert np.array_equal(out[1].view(np.uint32), out[3].view(np.uint32))


def test_bacf_first_steps_do_not_read_h_and_l() -> None:
    """train_bacf leaves h and l uncleared: the first G step and L update must not read them."""
    from adtrack.cf.admm import _g_and_q, _l_update, sum_xx

    rng = np.random.default_rng(12)
    xf = (rng.standard_normal((9, 6, 4)) + 1j * rng.standard_normal((9, 6, 4))).astype(np.complex64)
    yf = (rng.standard_normal((9, 6)) + 1j * rng.standard_normal((9, 6))).astype(np.complex64)
    zero, junk = np.zeros_like(xf), np.full_like(xf, np.nan + 1j * np.nan)
    out = [np.empty_like(xf) for _ in range(4)]
    _g_and_q(xf, yf, zero, zero, sum_xx(xf), 1.0, 54.0, out[0], out[1], False)
    _g_and_q(xf, yf, junk, junk, sum_xx(xf), 1.0, 54.0, out[2], out[3], True)
    assert np.array_equal(out[0].view(np.uint32), out[2].view(np.uint32))
    assert np.array_equal(out[1].view(np.uint32), out[3].view(np.uint32))
    h = (rng.standard_normal(xf.shape) + 1j * rng.standard_normal(xf.shape)).astype(np.complex64)
    l_zero, l_junk = zero.copy(), junk.copy()
    _l_update(l_zero, out[0], h, 1.0)
    _l_update(l_junk, out[0], h, 1.0, True)
    assert np.array_equal(l_zero.view(np.uint32), l_junk.view(np.uint32))


@pytest.mark.parametrize("channels", [1, 2, 8, 17, 31, 42])
def test_sum_xx_kernel_has_the_einsum_bits(channels: int) -> None:
    from adtrack.cf.admm import sum_xx, sum_xx_einsum

    rng = np.random.default_rng(channels)
    xf = (rng.standard_normal((13, 8, channels)) + 1j * rng.standard_normal((13, 8, channels)))
    xf = (xf * rng.uniform(1e-3, 1e3, (13, 8, 1))).astype(np.complex64)
    assert np.array_equal(sum_xx(xf).view(np.uint32), sum_xx_einsum(xf).view(np.uint32))


def test_train_bacf_workspace_gives_the_same_filter_and_is_checked() -> None:
    from adtrack.cf.admm import train_bacf

    rng = np.random.default_rng(13)
    xf = rfft2(rng.standard_normal((14, 12, 3))).astype(np.complex64)
    yf = rfft2(gaussian_label_2d((14, 12), 1.5)).astype(np.complex64)
    want = train_bacf(xf, yf, (14, 12), (4, 5))
    workspace = tuple(np.full_like(xf, np.nan) for _ in range(4))  # stale contents must not matter
    got = train_bacf(xf, yf, (14, 12), (4, 5), workspace=workspace)
    assert got is workspace[0]
    assert np.array_equal(got.view(np.uint32), want.view(np.uint32))
    with pytest.raises(ValueError, match="workspace"):
        train_bacf(xf, yf, (14, 12), (4, 5), workspace=workspace[:3])
