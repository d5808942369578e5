"""ADTrack's fused fast-path kernels against the numpy expressions they replace (float32 rounding only)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import adtrack
from adtrack.cf import admm
from adtrack.cf.fourier import rfft2, shift_sample
from adtrack.cf.scale_filter import ScaleFilter, ScaleFilterConfig
from adtrack.trackers import adtrack as adtrack_module
from adtrack.trackers import adtrack_fast

SHAPE = (20, 11, 7)  # half spectra of a 20x20 grid, 7 channels


def _spectrum(rng: np.random.Generator, *shape: int) -> np.ndarray:
    return (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)).astype(np.complex64)


def _close(got: np.ndarray, expected: np.ndarray, rel: float = 2e-6) -> None:
    np.testing.assert_allclose(got, expected, rtol=0, atol=rel * np.abs(expected).max())


@pytest.mark.parametrize("zero_hl", [False, True])
@pytest.mark.parametrize("c_other", [0.0, 0.3])
def test_g_and_q_step_fm_equals_g_and_q_step(zero_hl: bool, c_other: float) -> None:
    rng = np.random.default_rng(0)
    xf, h_f, l_f, h_other = (_spectrum(rng, *SHAPE) for _ in range(4))
    if zero_hl:
        h_f[:] = 0
        l_f[:] = 0
    yf = _spectrum(rng, *SHAPE[:2])
    s_xx = admm.sum_xx(xf).astype(np.float32)
    outs = []
    for step in (admm.g_and_q_step, admm.g_and_q_step_fm):
        g, q = np.empty_like(xf), np.empty_like(xf)
        step(xf, yf, h_f, l_f, s_xx, 10.0, 400.0, c_other, h_other, g, q, zero_hl)
        outs.append((g, q))
    (g0, q0), (g1, q1) = outs
    _close(g1, g0)
    _close(q1, q0)
    g_plain = admm.g_step(xf, yf, h_f, l_f, 10.0, 400.0, s_xx)
    _close(g1, g_plain, 1e-5)


@pytest.mark.parametrize("l_zero", [False, True])
def test_g_and_q_step_fm_folds_in_the_pending_multiplier_update(l_zero: bool) -> None:
    rng = np.random.default_rng(7)
    xf, h_f, l_f, h_other, g_prev = (_spectrum(rng, *SHAPE) for _ in range(5))
    yf = _spectrum(rng, *SHAPE[:2])
    s_xx = admm.sum_xx(xf).astype(np.float32)
    l_ref = np.zeros_like(l_f) if l_zero else l_f.copy()
    admm.l_update(l_ref, g_prev, h_f, 10.0)
    g0, q0 = np.empty_like(xf), np.empty_like(xf)
    admm.g_and_q_step(xf, yf, h_f, l_ref, s_xx, 100.0, 400.0, 0.3, h_other, g0, q0)
    g1, q1, l1 = g_prev.copy(), np.empty_like(xf), l_f.copy()
    admm.g_and_q_step_fm(xf, yf, h_f, l1, s_xx, 100.0, 400.0, 0.3, h_other, g1, q1, False, 10.0, l_zero)
    _close(l1, l_ref)
    _close(g1, g0)
    _close(q1, q0)
    with pytest.raises(ValueError):
        admm.g_and_q_step_fm(xf, yf, h_f, l1, s_xx, 1.0, 400.0, 0.0, None, g1, q1, True, 10.0)


def test_sum_xx_c64_equals_sum_xx() -> None:
    xf = _spectrum(np.random.default_rng(1), *SHAPE)
    got = admm.sum_xx_c64(xf)
    assert got.dtype == np.float32 and got.shape == SHAPE[:2]
    _close(got, admm.sum_xx(xf))
    out = np.empty(SHAPE[:2], np.float32)
    assert admm.sum_xx_c64(xf, out=out) is out


@pytest.mark.parametrize("weighted", [False, True])
def test_response_kernel_equals_einsum(weighted: bool) -> None:
    rng = np.random.default_rng(2)
    g, x, g_m, x_m = (_spectrum(rng, *SHAPE) for _ in range(4))
    psi = np.float32(0.02 if weighted else 0.0)
    out = np.empty(SHAPE[:2], np.complex64)
    adtrack_fast._response_kernel(g, x, g_m, x_m, psi, weighted, out)
    expected = np.einsum("ijk,ijk->ij", np.conj(g), x)
    if weighted:
        expected = expected + psi * np.einsum("ijk,ijk->ij", np.conj(g_m), x_m)
    _close(out, expected)


def test_shift_blend_kernel_equals_shift_sample_and_interpolation() -> None:
    rng = np.random.default_rng(3)
    model, x, model_m, x_m = (_spectrum(rng, *SHAPE) for _ in range(4))
    ky = np.fft.fftfreq(20, 1 / 20)
    kx = np.arange(11, dtype=np.float64)
    shift, lr = (0.31, -0.17), 0.024
    expected = (1 - lr) * model + lr * shift_sample(x, shift, ky, kx)
    expected_m = (1 - lr) * model_m + lr * shift_sample(x_m, shift, ky, kx)
    ey = np.exp(1j * shift[0] * ky).astype(np.complex64)
    ex = np.exp(1j * shift[1] * kx).astype(np.complex64)
    a, b = np.float32(1 - lr), np.float32(lr)
    adtrack_fast._shift_blend_kernel(model, x, model_m, x_m, ey, ex, a, b, True)
    _close(model, expected)
    _close(model_m, expected_m)


def _tracker() -> adtrack_module.ADTrack:
    rng = np.random.default_rng(4)
    frame = cv2.GaussianBlur(rng.integers(0, 256, (200, 240, 3), dtype=np.uint8), (5, 5), 0)
    tracker = adtrack.create("adtrack", mode="day")
    tracker.init(frame, (100.0, 80.0, 20.0, 36.0))
    return tracker


# a target-sized box (partial DFTs), a box of most rows (FFT), one cell, an empty mask
@pytest.mark.parametrize("box", [(15, 22, 17, 24), (2, 38, 0, 40), (19, 20, 19, 20), (5, 5, 5, 5)])
def test_masked_rfft2_equals_rfft2(box: tuple[int, int, int, int]) -> None:
    tracker = _tracker()
    H, W = tracker._use_sz
    rng = np.random.default_rng(5)
    xw = rng.standard_normal((H, W, 9)).astype(np.float32)
    r0, r1, c0, c1 = box
    cells = np.zeros((H, W), np.float32)
    cells[r0:r1, c0:c1] = rng.uniform(0.1, 1.0, (r1 - r0, c1 - c0))
    got = tracker._steps.masked_rfft2(xw, cells)
    expected = rfft2(xw * cells[:, :, None])
    assert got.dtype == np.complex64 and got.shape == expected.shape
    if r1 == r0:  # empty mask
        assert not got.any()
    else:
        _close(got, expected)


def test_scale_filter_fast_equals_plain_spectrum_path() -> None:
    rng = np.random.default_rng(6)
    image = cv2.GaussianBlur(rng.integers(0, 256, (160, 200, 3), dtype=np.uint8), (5, 5), 0)
    args = ((30.0, 22.0), (30.0, 22.0), (120.0, 120.0), image.shape[:2])
    fast = ScaleFilter(ScaleFilterConfig(fast=True, update_sample="shift"), *args)
    plain = ScaleFilter(ScaleFilterConfig(fast=False, update_sample="shift"), *args)
    for pos, scale in [((80.0, 100.0), 1.0), ((78.0, 103.0), 1.05), ((83.0, 97.0), 0.97)]:
        for f in (fast, plain):
            f.update(image, pos, scale)
        assert fast.sf_num is not None and plain.sf_num is not None
        _close(fast.sf_num, plain.sf_num, 1e-5)
        _close(fast.sf_den, plain.sf_den, 1e-5)
        xs = plain.sample(image, pos, scale)
        _close(fast.response(xs), plain.response(xs), 1e-5)
        assert fast.detect(image, pos, scale) == plain.detect(image, pos, scale)


def test_target_aware_cells_equals_mask_then_cells() -> None:
    from adtrack.mask import mask_to_cells, target_aware_cells, target_aware_mask

    rng = np.random.default_rng(8)
    checked = 0
    for trial in range(120):
        h = int(rng.choice([40, 84, 160]))
        w = h if trial % 2 else int(rng.choice([40, 84, 160]))
        delta = (rng.standard_normal((h, w)) * 0.1).astype(np.float32)
        if trial % 3 == 0:  # coarse values: many pixels exactly on the band edges
            delta = (np.round(delta * 20) / 20).astype(np.float32)
        target = (float(rng.uniform(3, h)), float(rng.uniform(3, w)))
        ratio, k = float(rng.uniform(0.5, 1.0)), float(rng.choice([0.3, 1.0, 3.0]))
        for cell in (2, 4):
            cells_hw = (h // cell, w // cell)
            expected = mask_to_cells(target_aware_mask(delta, target, ratio, k), cells_hw)
            got = target_aware_cells(delta, target, ratio, k, cells_hw)
            np.testing.assert_array_equal(got, expected)
            checked += int(expected.any())
    assert checked > 100
    odd = (rng.standard_normal((50, 46)) * 0.1).astype(np.float32)  # not a multiple of the grid: fallback
    np.testing.assert_array_equal(target_aware_cells(odd, (20.0, 20.0), 0.75, 1.0, (12, 11)),
                                  mask_to_cells(target_aware_mask(odd, (20.0, 20.0), 0.75, 1.0), (12, 11)))
