"""AutoTrack: the automatic regularisers against direct numpy transcriptions of the spec's formulas,
the update-skip rule on a constructed occlusion, the tracker on synthetic clips, its configuration,
and its first frames against the authors' published MATLAB boxes (shared data)."""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import adtrack
from adtrack.cf.autotrack_admm import (
    AutoTrackADMM,
    delta_g_norm,
    init_reg_window,
    response_variation,
    scale_rows,
    spectral_norm,
    train_autotrack,
    update_ref_mu,
    variation_window,
)
from adtrack.cf.fourier import half_to_full, rfft2
from adtrack.cf.scale_filter import ScaleFilter, ScaleFilterConfig
from adtrack.errors import ConfigError
from adtrack.synthetic import make_sequence
from adtrack.trackers.autotrack import AutoTrackConfig

# -- spatial regulariser ------------------------------------------------------------------------


def _matlab_regwindow(use_sz, reg_sz):
    """init_regwindow.m line by line, 1-based indices turned 0-based at the end."""
    w = np.ones(use_sz) * 1e5
    rng = [np.array([0, r - 1]) - math.floor(r / 2) for r in reg_sz]
    center = [math.floor((n + 1) / 2) + (n + 1) % 2 for n in use_sz]
    range_h = np.arange(center[0] + rng[0][0], center[0] + rng[0][1] + 1) - 1
    range_w = np.arange(center[1] + rng[1][0], center[1] + rng[1][1] + 1) - 1
    w[np.ix_(range_h, range_w)] = 1e-3
    return w, range_h, range_w


@pytest.mark.parametrize("use_sz, reg_sz", [((50, 50), (12, 9)), ((37, 37), (7, 10)), ((38, 38), (1, 1)),
                                            ((49, 49), (10, 11)), ((40, 40), (40, 3))])
def test_reg_window_is_init_regwindow(use_sz, reg_sz) -> None:
    w, rows, cols = init_reg_window(use_sz, reg_sz)
    ref, range_h, range_w = _matlab_regwindow(use_sz, reg_sz)
    np.testing.assert_array_equal(w, ref)
    assert list(range(*rows.indices(use_sz[0]))) == list(range_h)
    assert list(range(*cols.indices(use_sz[1]))) == list(range_w)


def test_reg_window_clips_a_box_larger_than_the_grid() -> None:
    w, rows, cols = init_reg_window((38, 38), (60, 0))
    assert (rows.start, rows.stop) == (0, 38)
    assert cols.start == cols.stop  # r = 0: MATLAB's empty range
    assert (w == 1e5).all()


# -- response variation, eta, ref_mu ------------------------------------------------------------


def _responses(seed: int, n: int = 40) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    r = rng.normal(0.0, 0.01, (n, n)).astype(np.float32)
    r_pre = rng.normal(0.0, 0.01, (n, n)).astype(np.float32)
    r[0, 0] = r_pre[0, 0] = np.float32(0.3)
    return r, r_pre


@pytest.mark.parametrize("disp, disp_pre", [((0.4, -2.11), (1.7, 0.0)), ((-3.5, 5.2), (-0.2, -0.9)),
                                            ((0.0, 0.0), (0.0, 0.0))])
def test_response_variation_is_the_spec_formula(disp, disp_pre) -> None:
    r, r_pre = _responses(1)
    got = response_variation(r, disp, r_pre, disp_pre)
    rs = np.roll(r, (-math.floor(disp[0]), -math.floor(disp[1])), axis=(0, 1))
    rps = np.roll(r_pre, (-math.floor(disp_pre[0]), -math.floor(disp_pre[1])), axis=(0, 1))
    expected = np.abs(np.abs(rs - rps) / rps)
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, expected)
    assert math.floor(-2.11) == -3  # the shift of the first case rounds down


def test_response_variation_guards_a_zero_divisor() -> None:
    r, r_pre = _responses(2)
    r_pre[3, 4] = 0.0
    r_pre[5, 6] = 0.0
    r[5, 6] = 0.0
    got = response_variation(r, (0.0, 0.0), r_pre, (0.0, 0.0))
    assert np.isfinite(got).all()
    assert got[3, 4] == np.finfo(np.float32).max and got[5, 6] == 0.0


@pytest.mark.parametrize("kind", ["real", "complex", "rank1", "spiky"])
def test_spectral_norm_is_matlab_norm2(kind: str) -> None:
    rng = np.random.default_rng(7)
    a = rng.random((38, 38))
    if kind == "complex":
        a = a + 1j * rng.random((38, 38))
    elif kind == "rank1":
        a = np.outer(rng.random(38), rng.random(38))
    elif kind == "spiky":  # what Pi looks like: a few huge cells where the previous response ~ 0
        a = a * 0.1
        a[3, 7], a[20, 2], a[20, 30] = 4e5, 3.9e5, 1e4
    assert spectral_norm(a) == pytest.approx(np.linalg.norm(a, 2), rel=1e-9)


def test_ref_mu_and_skip_rule_follow_update_refmu() -> None:
    r, r_pre = _responses(3)
    pi = response_variation(r, (0.0, 0.0), r_pre, (0.0, 0.0))
    small = (pi / max(np.linalg.norm(pi, 2), 1e-30) * 1000.0).astype(np.float32)  # ||Pi|| = 1000: eta 0.1
    big = (small * 4).astype(np.float32)  # eta 0.4 >= phi
    for p, occluded in ((small, False), (big, True)):
        eta = np.linalg.norm(p.astype(np.float64), 2) / 1e4
        got = update_ref_mu(p, zeta=13.0, nu=0.2)
        assert got.eta == pytest.approx(eta, rel=1e-6)
        assert got.occluded is occluded
        expected = 50.0 if occluded else 13.0 / (1.0 + math.log(0.2 * eta + 1.0))
        assert float(got.ref_mu) == pytest.approx(expected, rel=1e-6)
    # the raw-norm form of spec section 5.2: skipped iff ||Pi||_2 >= 3000
    assert not update_ref_mu((small * 2.99).astype(np.float32)).occluded
    assert update_ref_mu((small * 3.01).astype(np.float32)).occluded


def test_variation_window_replaces_the_box_only() -> None:
    r, r_pre = _responses(4, n=38)
    pi = response_variation(r, (1.3, -0.5), r_pre, (0.2, 2.0))
    w, rows, cols = init_reg_window((38, 38), (9, 6))
    before = w.copy()
    variation_window(w, pi, rows, cols, delta=0.2)
    shifted = np.roll(pi, (19, 19), axis=(0, 1))  # circshift(Pi, floor(size/2))
    expected = before.copy()
    expected[rows, cols] = 0.2 * np.log(shifted[rows, cols].astype(np.float64) + 1.0)
    np.testing.assert_allclose(w, expected, rtol=1e-6)
    outside = np.ones_like(w, dtype=bool)
    outside[rows, cols] = False
    assert (w[outside] == 1e5).all() and not np.array_equal(w, before)


# -- ADMM -----------------------------------------------------------------------------------------


def _admm_reference(xf, yf, g_pre, w, mu0, ref_mu, iterations=4, lam=1.0, eps=1.0, mu_norm="element"):
    """AutoTrack_optimized.m:238-279 transcribed in complex128 (mu line of the published results, or
    with ``mu_norm="spectral"`` HEAD's)."""
    h_dim, w_dim, d_dim = xf.shape
    T = h_dim * w_dim
    g = np.zeros_like(xf)
    h = np.zeros_like(xf)
    lf = np.zeros_like(xf)
    gamma, mu = 1.0, mu0
    s_xx = np.sum(np.conj(xf) * xf, axis=2)
    sgx = xf * np.sum(np.conj(xf) * g_pre, axis=2)[:, :, None]
    for it in range(iterations):
        b = s_xx + T * (gamma + mu)
        shx = np.sum(np.conj(xf) * h, axis=2)[:, :, None]
        slx = np.sum(np.conj(xf) * lf, axis=2)[:, :, None]
        gm = gamma + mu
        g = ((1 / (T * gm)) * yf[:, :, None] * xf - (1 / gm) * lf + (gamma / gm) * h) + (mu / gm) * g_pre - (
            (1 / (T * gm)) * xf * (s_xx * yf)[:, :, None] + (mu / gm) * sgx - (1 / gm) * xf * slx
            + (gamma / gm) * xf * shx) / b[:, :, None]
        lhd = T / (lam * w**2 + gamma * T)
        h = np.fft.fft2(lhd[:, :, None] * np.fft.ifft2(gamma * (g + lf), axes=(0, 1)), axes=(0, 1))
        if ref_mu is not None and it < iterations - 1:
            if mu_norm == "element":
                nrm = abs((g - g_pre).ravel(order="F")[d_dim - 1])  # linear index D, column-major
            else:
                nrm = np.linalg.norm(g[:, :, -1] - g_pre[:, :, -1], 2)
            mu = ref_mu - nrm**2 / (2 * eps)
        lf = lf + gamma * (g - h)
        gamma = min(10 * gamma, 1e4)
    return g


def _toy_label_and_window(rng: np.random.Generator, frame: int) -> tuple[np.ndarray, np.ndarray]:
    """A 12x10 Gaussian label's spectrum and the regularisation window of a 4x3 target; frame 3
    also draws the target's weights (an adapted window)."""
    y = np.exp(-0.5 * (np.minimum(np.arange(12), 12 - np.arange(12))[:, None] ** 2
                       + np.minimum(np.arange(10), 10 - np.arange(10))[None, :] ** 2) / 1.5**2)
    yf = np.fft.fft2(y).astype(np.complex64)
    w, rows, cols = init_reg_window((12, 10), (4, 3))
    if frame == 3:
        w[rows, cols] = rng.random((4, 3)) * 0.5
    return yf, w


@pytest.mark.parametrize("frame, mu_norm", [(1, "element"), (2, "element"), (3, "element"), (3, "spectral")])
def test_admm_is_the_reference_loop(frame: int, mu_norm: str) -> None:
    rng = np.random.default_rng(frame)
    shape = (12, 10, 5)
    x = rng.normal(size=shape).astype(np.float32)
    xf = np.fft.fft2(x, axes=(0, 1)).astype(np.complex64)
    xf[6] *= np.complex64(np.exp(0.3j))  # the Fourier shift's non-Hermitian Nyquist row
    yf, w = _toy_label_and_window(rng, frame)
    noise = rng.normal(scale=0.02, size=shape) + 1j * rng.normal(scale=0.02, size=shape)
    g_pre = (np.zeros(shape) if frame == 1 else noise).astype(np.complex64)
    mu0 = 0.0 if frame == 1 else 13.0
    ref_mu = np.float32(11.5) if frame == 3 else None
    got = train_autotrack(xf, yf, g_pre, w, mu0, ref_mu, AutoTrackADMM(mu_norm=mu_norm))
    expected = _admm_reference(xf.astype(np.complex128), yf.astype(np.complex128),
                               g_pre.astype(np.complex128), w, mu0, None if ref_mu is None else float(ref_mu),
                               eps=1.0, mu_norm=mu_norm)
    scale = np.abs(expected).max()
    assert scale > 0
    np.testing.assert_allclose(got, expected, atol=2e-5 * scale, rtol=0)
    if frame > 1:  # the temporal term matters: without it the filter differs
        other = train_autotrack(xf, yf, g_pre, w, 0.0, None, AutoTrackADMM())
        assert np.abs(other - expected).max() > 1e-3 * scale


# the element at MATLAB's index D: in the mirrored half, in the mirrored half (odd W), in the stored half
@pytest.mark.parametrize("shape", [(4, 10, 30), (4, 9, 30), (12, 10, 5)])
@pytest.mark.parametrize("mu_norm", ["element", "spectral"])
def test_mu_norm_of_half_spectra_is_the_full_ones(shape: tuple[int, int, int], mu_norm: str) -> None:
    rng = np.random.default_rng(sum(shape))
    width = shape[1]
    g_h, gp_h = (rfft2(rng.normal(size=shape).astype(np.float32)).astype(np.complex64) for _ in range(2))
    g, gp = half_to_full(g_h, width), half_to_full(gp_h, width)  # exactly Hermitian full spectra
    full = delta_g_norm(g, gp, mu_norm, width)
    assert full > 0
    assert delta_g_norm(g_h, gp_h, mu_norm, width).tobytes() == full.tobytes()  # the same bits
    if mu_norm == "element":  # MATLAB's linear index D (column-major), read on the full spectra
        d = (g - gp).ravel(order="F")[shape[2] - 1]
        assert full == np.float32(abs(complex(d)))


@pytest.mark.parametrize("frame", [1, 2, 3])
def test_half_spectrum_admm_agrees_with_the_full_one(frame: int) -> None:
    """On a Hermitian problem (real sample, label, previous filter) the full ADMM's h is real up to
    rounding, so the half ADMM (a real h) gives the same filter to float32 rounding."""
    rng = np.random.default_rng(10 + frame)
    shape = (12, 10, 5)
    xf = np.fft.fft2(rng.normal(size=shape), axes=(0, 1)).astype(np.complex64)
    yf, w = _toy_label_and_window(rng, frame)
    g_pre = np.fft.fft2(rng.normal(scale=0.02, size=shape) * (frame > 1), axes=(0, 1)).astype(np.complex64)
    mu0 = 0.0 if frame == 1 else 13.0
    ref_mu = np.float32(11.5) if frame == 3 else None
    full = train_autotrack(xf, yf, g_pre, w, mu0, ref_mu, AutoTrackADMM()).copy()
    half = train_autotrack(np.ascontiguousarray(xf[:, :6]), np.ascontiguousarray(yf[:, :6]),
                           np.ascontiguousarray(g_pre[:, :6]), w, mu0, ref_mu,
                           AutoTrackADMM(spectrum="half"))
    assert half.shape == (12, 6, 5)
    scale = np.abs(full).max()
    np.testing.assert_allclose(half, full[:, :6], atol=2e-5 * scale, rtol=0)
    with pytest.raises(ValueError, match="half spectrum .* has 6 columns"):
        train_autotrack(xf, yf, g_pre, w, mu0, ref_mu, AutoTrackADMM(spectrum="half"))


def test_lhd_kernel_has_numpys_bits() -> None:
    from adtrack.cf.autotrack_admm import _lhd_kernel

    rng = np.random.default_rng(4)
    w, rows, cols = init_reg_window((30, 40), (9, 13))
    w[rows, cols] = rng.random((9, 13)) * 0.5
    for lam, gamma in ((1.0, 1.0), (0.5, 10.0), (3.7, 1e4)):
        expected = (1200 / (lam * (w * w) + gamma * 1200)).astype(np.float32)  # the reference's order
        out = np.empty_like(expected)
        _lhd_kernel(w, lam, gamma * 1200, 1200.0, out)
        assert out.tobytes() == expected.tobytes()


@pytest.mark.parametrize("dtype", [np.float32, np.complex64])
def test_scale_rows_is_numpys_product(dtype: type) -> None:
    rng = np.random.default_rng(5)
    x = rng.normal(size=(6, 5, 7)).astype(np.float32)
    if dtype is np.complex64:
        x = (x + 1j * rng.normal(size=x.shape)).astype(np.complex64)
    weights = rng.random((6, 5)).astype(np.float32)
    expected = x * weights[:, :, None]
    scale_rows(x, weights)
    assert x.tobytes() == expected.tobytes()
    with pytest.raises(ValueError, match="float32 weights of shape"):
        scale_rows(x, weights.astype(np.float64))
    with pytest.raises(ValueError, match="C-contiguous"):
        scale_rows(x[:, ::2], weights[:, ::2])


# -- scale filter ---------------------------------------------------------------------------------


def test_shifted_in_scale_columns_windowed_only_when_asked() -> None:
    frame = make_sequence(seed=1, n_frames=1).frame(0)
    out = []
    for flag in (False, True):
        cfg = ScaleFilterConfig(scale_sigma_factor=0.5, update_sample="shift", window_shifted_in=flag)
        sf = ScaleFilter(cfg, (40.0, 50.0), (40.0, 50.0), (200.0, 200.0), frame.shape[:2])
        xs = sf.sample(frame, (240.0, 320.0), 1.0)
        out.append(sf.shifted_sample(frame, (240.0, 320.0), 1.0, xs, 14))  # offset -3: columns 0..2 new
    plain, windowed = out
    np.testing.assert_array_equal(plain[:, 3:], windowed[:, 3:])
    np.testing.assert_array_equal(windowed[:, :3], plain[:, :3] * sf.window[:3])
    assert (windowed[:, 0] == 0).all() and np.abs(plain[:, 0]).max() > 0  # hann(33) ends at 0


# -- the tracker ----------------------------------------------------------------------------------


def test_registered_with_reference_defaults() -> None:
    assert "autotrack" in adtrack.available()
    c = adtrack.make_config("autotrack")
    assert isinstance(c, AutoTrackConfig)
    assert (c.admm_iterations, c.zeta, c.delta, c.nu, c.phi) == (4, 13.0, 0.2, 0.2, 0.3)
    assert (c.epsilon, c.admm_lambda, c.reg_window_max, c.reg_window_min) == (1.0, 1.0, 1e5, 1e-3)
    assert (c.num_scales, c.scale_step, c.scale_learning_rate) == (33, 1.03, 0.025)
    assert (c.output_sigma_factor, c.scale_sigma_factor, c.newton_iterations) == (0.06, 0.5, 5)
    assert (c.min_image_sample_size, c.max_image_sample_size) == (22500.0, 40000.0)
    assert c.mu_norm == "element" and c.resize == "opencv24"
    assert c.spectrum == "half"  # the one departure on by default (the reference: "full")
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.zeta = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("overrides, words", [
    ({"zeta": -1.0}, "zeta must be >= 0"),
    ({"phi": 0.0}, "phi must be > 0"),
    ({"mu_norm": "frobenius"}, "mu_norm must be one of element, spectral"),
    ({"spectrum": "quarter"}, "spectrum must be one of full, half"),
    ({"cell_size": 0}, "cell_size must be a positive integer"),
    ({"min_image_sample_size": 5e4}, "min_image_sample_size <= max_image_sample_size"),
    ({"resize": "pil"}, "resize must be one of"),
    ({"features": ("hog",)}, "features must be a non-empty subset"),
    ({"scale_learning_rate": 2.0}, "scale_learning_rate must be in [0, 1]"),
])
def test_config_errors_are_clear(overrides: dict, words: str) -> None:
    with pytest.raises(ConfigError, match=words.replace("[", r"\[").replace("]", r"\]")) as err:
        adtrack.create("autotrack", **overrides)
    assert str(err.value).startswith("autotrack ")
    with pytest.raises(ConfigError, match="no parameter 'learning_rate'"):
        adtrack.create("autotrack", learning_rate=0.1)


@pytest.fixture(scope="module")
def clip():
    return make_sequence(seed=3, n_frames=40)


def test_runs_on_a_synthetic_clip(clip) -> None:
    tracker = adtrack.create("autotrack")
    tracker.init(clip.frame(0), clip.init_box)
    first = np.array(tracker.current_box())
    boxes = np.array([tracker.update(clip.frame(i)) for i in range(1, 20)])
    assert np.isfinite(boxes).all() and (boxes[:, 2:] > 0).all()
    gt = np.asarray(clip.ground_truth[1:20])
    centre_err = np.hypot(*(boxes[:, :2] + boxes[:, 2:] / 2 - gt[:, :2] - gt[:, 2:] / 2).T)
    assert centre_err.max() < 10.0  # it follows the target (moving ~5 px/frame)
    assert np.ptp(boxes[:, 0]) > 20.0  # and is not frozen
    assert np.abs(first - np.asarray(clip.init_box)).max() <= 0.5  # frame 1: pos - ts/2


def test_grey_video_runs_with_32_channels(clip) -> None:
    grey = [np.repeat(clip.frame(i)[:, :, 1:2], 3, axis=2) for i in range(6)]
    tracker = adtrack.create("autotrack")
    tracker.init(grey[0], clip.init_box)
    assert tracker.g_f.shape[2] == 32
    boxes = np.array([tracker.update(f) for f in grey[1:]])
    assert np.isfinite(boxes).all()


def _occluded(clip, i: int) -> np.ndarray:
    """Frame ``i`` with the target and a 5-pixel margin covered by flat grey."""
    frame = clip.frame(i).copy()
    x, y, w, h = clip.ground_truth[i]
    frame[max(int(y) - 5, 0):int(y + h) + 6, max(int(x) - 5, 0):int(x + w) + 6] = 128
    return frame


# Which frames skip is noise-driven (spec section 8 Q1): the rule is checked over eight clips, not on a
# chosen one. Measured (seeds 1-8): full spectra skip 9 of the 32 covered frames and 28 of the 280
# others, half spectra 12 of 32 and 32 of 280.
@pytest.mark.parametrize("spectrum", ["full", "half"])
def test_update_skipped_while_the_target_is_covered(spectrum: str) -> None:
    covered_skips = other_skips = n_covered = n_other = 0
    for seed in range(1, 9):
        clip = make_sequence(seed=seed, n_frames=40)
        tracker = adtrack.create("autotrack", spectrum=spectrum)
        tracker.init(clip.frame(0), clip.init_box)
        for i in range(1, 40):
            covered = 20 <= i < 24  # the target is covered in frames 21-24 (1-based)
            before, g_before = tracker.skipped_updates, tracker.g_f.copy()
            tracker.update(_occluded(clip, i) if covered else clip.frame(i))
            if tracker.last_update_skipped:
                assert tracker.last_eta >= tracker.config.phi
                assert tracker.last_ref_mu == 50.0
                np.testing.assert_array_equal(tracker.g_f, g_before)  # the filter is frozen
            elif tracker.last_eta is not None:
                assert tracker.last_eta < tracker.config.phi
                assert not np.array_equal(tracker.g_f, g_before)
            assert tracker.skipped_updates == before + tracker.last_update_skipped
            covered_skips += covered and tracker.last_update_skipped
            other_skips += (not covered) and tracker.last_update_skipped
            n_covered += covered
            n_other += not covered
    # covering the target makes a skip far likelier than an ordinary frame does
    assert covered_skips / n_covered >= 0.2
    assert covered_skips / n_covered >= 2.0 * other_skips / n_other
    # with an unreachable threshold the same frames train the filter
    clip = make_sequence(seed=3, n_frames=40)
    never = adtrack.create("autotrack", phi=1e9, spectrum=spectrum)
    never.init(clip.frame(0), clip.init_box)
    for i in range(1, 24):
        never.update(clip.frame(i) if i < 20 else _occluded(clip, i))
        assert not never.last_update_skipped
    assert never.skipped_updates == 0


def test_variation_starts_in_frame_three(clip) -> None:
    tracker = adtrack.create("autotrack")
    tracker.init(clip.frame(0), clip.init_box)
    w0 = tracker.w.copy()
    tracker.update(clip.frame(1))
    assert tracker.last_eta is None and np.array_equal(tracker.w, w0)  # frame 2: binary window
    tracker.update(clip.frame(2))
    assert tracker.last_eta is not None and tracker.last_eta > 0
    inside = tracker.w[tracker._rows, tracker._cols]
    assert (inside != 1e-3).any() and (inside < 1e5).all()


def test_half_spectra_track_like_the_full_ones(clip) -> None:
    boxes = {}
    for spectrum in ("full", "half"):
        t = adtrack.create("autotrack", spectrum=spectrum)
        t.init(clip.frame(0), clip.init_box)
        boxes[spectrum] = np.array([t.update(clip.frame(i)) for i in range(1, 30)])
        w = t.use_sz[1]
        assert t.g_f.shape[:2] == (t.use_sz[0], w // 2 + 1 if spectrum == "half" else w)
    a, b = boxes["full"], boxes["half"]
    lo = np.maximum(a[:, :2], b[:, :2])
    hi = np.minimum(a[:, :2] + a[:, 2:], b[:, :2] + b[:, 2:])
    inter = np.prod(np.clip(hi - lo, 0, None), axis=1)
    iou = inter / (np.prod(a[:, 2:], axis=1) + np.prod(b[:, 2:], axis=1) - inter)
    assert iou.min() > 0.8, iou


def test_deterministic(clip) -> None:
    runs = []
    for _ in range(2):
        t = adtrack.create("autotrack")
        t.init(clip.frame(0), clip.init_box)
        runs.append(np.array([t.update(clip.frame(i)) for i in range(1, 8)]))
    np.testing.assert_array_equal(runs[0], runs[1])


# -- published MATLAB boxes (shared data) --------------------------------------------------------

_SPEC = importlib.util.spec_from_file_location(
    "adtrack_bench_fidelity_at", Path(__file__).resolve().parents[1] / "benchmarks" / "fidelity.py")
fidelity = importlib.util.module_from_spec(_SPEC)
sys.modules[_SPEC.name] = fidelity
_SPEC.loader.exec_module(fidelity)  # type: ignore[union-attr]

# (dataset, sequence, leading frames equal to the published boxes to the pixel on full spectra, on
# half spectra). Measured with this port; spec section 11's throw-away port matched 8 / 36 / 18 / 36 /
# 27. Beyond these the response variation's chaos (spec section 8 Q1) makes the runs drift apart
# (benchmarks/fidelity.py).
EXACT = [("UAV123_10fps", "wakeboard7", 17, 8), ("UAV123_10fps", "building5", 40, 40),
         ("UAV123_10fps", "car14", 30, 30), ("UAV123_10fps", "car16_1", 27, 40), ("UAVDT", "S0601", 18, 18)]


@pytest.mark.slow
@pytest.mark.parametrize("spectrum", ["full", "half"])
@pytest.mark.parametrize("dataset, sequence, exact_full, exact_half", EXACT)
def test_first_frames_equal_the_published_boxes(shared: Path, dataset: str, sequence: str, exact_full: int,
                                                exact_half: int, spectrum: str) -> None:
    if not (shared / "data" / "sequences" / dataset / sequence).is_dir():
        pytest.skip(f"shared sequence {dataset}/{sequence} missing")
    exact = exact_full if spectrum == "full" else exact_half
    row = fidelity.evaluate(dataset, sequence, max_frames=exact, with_csrt=False, root=shared,
                            tracker="autotrack", spectrum=spectrum)
    diff = np.abs(row.ours - row.theirs).max(axis=1)
    first = int(np.argmax(diff >= 0.5)) + 1
    assert (diff < 0.5).all(), f"{sequence}: frame {first} differs from MATLAB by {diff.max()} px"


def test_scale_dft_agrees_with_numpy_fft() -> None:
    frame = make_sequence(seed=2, n_frames=1).frame(0)
    cfg = ScaleFilterConfig(scale_sigma_factor=0.5)
    sf = ScaleFilter(cfg, (40.0, 50.0), (40.0, 50.0), (200.0, 200.0), frame.shape[:2])
    xs = sf.sample(frame, (240.0, 320.0), 1.0)
    half = sf._steps.half_spectrum(xs)
    expected = np.fft.fft(xs.astype(np.float64), axis=1)[:, : half.shape[1]]
    np.testing.assert_allclose(half, expected, rtol=0, atol=1e-5 * np.abs(expected).max())
