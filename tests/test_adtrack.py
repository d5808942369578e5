"""ADTrack: configuration/ablations, the dual-filter ADMM schedules, and tracking accuracy floors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import adtrack
from adtrack.cf import admm, dual_admm
from adtrack.cf.dual_admm import DualADMMSettings, train_dual
from adtrack.cf.fourier import rfft2
from adtrack.cf.labels import gaussian_label_2d
from adtrack.datasets.sequence import read_frame
from adtrack.errors import ConfigError
from adtrack.evaluation.metrics import evaluate_sequence
from adtrack.trackers.adtrack import ADTrack, ADTrackConfig

SIZE = (40, 40)
SUPPORT = (8, 11)


def _spectra(seed: int = 0, channels: int = 6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=SIZE + (channels,)).astype(np.float32)
    mask = np.zeros(SIZE + (1,), np.float32)
    mask[14:26, 12:28] = 1
    xf = rfft2(x).astype(np.complex64)
    xf_m = rfft2(x * mask).astype(np.complex64)
    yf = rfft2(gaussian_label_2d(SIZE, 0.5)).astype(np.complex64)
    return xf, xf_m, yf


# --------------------------------------------------------------------------- configuration


def test_defaults_are_the_reference_code() -> None:
    c = ADTrackConfig()
    assert (c.mode, c.schedule) == ("auto", "reference")
    assert not (c.fix_lm_penalty or c.scale_reextract_update)
    assert (c.enhance, c.dual_constraint, c.weighted_response, c.mask_k) == (True, True, True, 1.0)
    assert (c.day.eta, c.day.psi, c.day.learning_rate, c.day.scale_learning_rate) == (280, 0.02, 0.032, 0.016)
    assert (c.night.eta, c.night.psi, c.night.learning_rate, c.night.scale_learning_rate) == (
        180, 0.01, 0.024, 0.023)
    assert (c.day.output_sigma_factor, c.day.ratio, c.day.scale_sigma_factor) == (0.058, 0.76, 0.50)
    assert (c.night.output_sigma_factor, c.night.ratio, c.night.scale_sigma_factor) == (0.051, 0.75, 0.51)
    assert (c.template_size, c.cell_size, c.admm_iterations, c.admm_iterations_target) == (160, 4, 3, 3)
    assert c.admm_lambda == c.admm_lambda_target == 0.01


def test_ablation_variants_are_configuration() -> None:
    expect = {
        "adtrack": ("auto", True, True, True),
        "adtrack_aed": ("auto", True, True, False),
        "adtrack_ae": ("auto", True, False, False),
        "adtrack_a": ("auto", False, False, False),
        "adtrack_b_day": ("day", False, False, False),
        "adtrack_b_dark": ("night", False, False, False),
    }
    for name, values in expect.items():
        c = adtrack.make_config(name)
        assert isinstance(c, ADTrackConfig)
        assert (c.mode, c.enhance, c.dual_constraint, c.weighted_response) == values, name
    nested = adtrack.make_config("adtrack", night={"eta": 200.0}, schedule="paper")
    assert nested.night.eta == 200.0 and nested.night.psi == 0.01 and nested.schedule == "paper"
    with pytest.raises(ConfigError):
        adtrack.make_config("adtrack", mode="dusk")
    with pytest.raises(ConfigError):
        adtrack.make_config("adtrack", schedule="other")


# --------------------------------------------------------------------------- training


@pytest.mark.parametrize("schedule", ["reference", "paper"])
def test_eta_zero_context_filter_equals_bacf_single_filter(schedule: str) -> None:
    xf, xf_m, yf = _spectra()
    bacf = admm.train_bacf(xf, yf, SIZE, SUPPORT, admm.ADMMSettings(iterations=3, lam=0.01))
    settings = DualADMMSettings(eta=0.0, schedule=schedule)
    g_alone, g_m_none = train_dual(xf, None, yf, SIZE, SUPPORT, settings)
    g_ctx, g_m = train_dual(xf, xf_m, yf, SIZE, SUPPORT, settings)
    assert g_m_none is None and g_m is not None
    np.testing.assert_allclose(g_alone, bacf, rtol=1e-5, atol=1e-6 * np.abs(bacf).max())
    np.testing.assert_allclose(g_ctx, bacf, rtol=1e-5, atol=1e-6 * np.abs(bacf).max())
    # with its own penalty in the multiplier update the target-focused filter is BACF on masked features
    bacf_m = admm.train_bacf(xf_m, yf, SIZE, SUPPORT, admm.ADMMSettings(iterations=3, lam=0.01))
    fixed = DualADMMSettings(eta=0.0, schedule=schedule, fix_lm_penalty=True)
    _, g_m_fixed = train_dual(xf, xf_m, yf, SIZE, SUPPORT, fixed)
    np.testing.assert_allclose(g_m_fixed, bacf_m, rtol=1e-4, atol=1e-5 * np.abs(bacf_m).max())
    assert np.abs(g_m - bacf_m).max() > 1e-3 * np.abs(bacf_m).max()  # the reference l_m uses mu
    coupled, _ = train_dual(xf, xf_m, yf, SIZE, SUPPORT, DualADMMSettings(eta=280.0, schedule=schedule))
    assert np.abs(coupled - bacf).max() > 1e-3 * np.abs(bacf).max()


def test_h_step_order_is_rounding_only() -> None:
    # the columns-first H step (the fast path's default for tall supports) against the rows-first
    # one: other rounding of the same filters, so the same values to float32 precision
    xf, xf_m, yf = _spectra(4, channels=42)
    tall = (13, 4)
    outs = {order: train_dual(xf, xf_m, yf, SIZE, tall, DualADMMSettings(h_step_order=order))
            for order in ("rows", "columns", "auto")}
    for a, b in zip(outs["columns"], outs["rows"], strict=True):
        assert a.tobytes() != b.tobytes()
        np.testing.assert_allclose(a, b, rtol=0, atol=2e-5 * np.abs(b).max())
    assert all(a.tobytes() == b.tobytes() for a, b in zip(outs["auto"], outs["columns"], strict=True))
    with pytest.raises(ConfigError):
        adtrack.make_config("adtrack", h_step_order="diagonal")


def test_context_alone_with_eta_is_rejected() -> None:
    xf, _, yf = _spectra()
    with pytest.raises(ValueError):
        train_dual(xf, None, yf, SIZE, SUPPORT, DualADMMSettings(eta=1.0))


def _record_schedule(monkeypatch: pytest.MonkeyPatch, settings: DualADMMSettings) -> list[tuple]:
    """(step, filter, mu) of every G step and (step, mu) of every multiplier update."""
    calls: list[tuple] = []
    real_g, real_l = dual_admm.g_step, dual_admm.l_step
    xf, xf_m, yf = _spectra(1)

    def g_spy(x, y, h_f, l_f, mu, T, s_xx=None):  # noqa: ANN001
        calls.append(("g", "ctx" if x is xf else "tgt", mu))
        return real_g(x, y, h_f, l_f, mu, T, s_xx)

    def l_spy(l_f, g_f, h_f, mu):  # noqa: ANN001
        calls.append(("l", mu))
        return real_l(l_f, g_f, h_f, mu)

    monkeypatch.setattr(dual_admm, "g_step", g_spy)
    monkeypatch.setattr(dual_admm, "l_step", l_spy)
    train_dual(xf, xf_m, yf, SIZE, SUPPORT, settings, fast_path=False)
    return calls


@pytest.mark.parametrize("schedule", ["reference", "paper"])
def test_fused_fast_path_equals_shared_steps(schedule: str) -> None:
    # the compiled schedule (cf.dual_admm._dual_schedule_kernel) against the shared steps one by one:
    # a wrong coupling, penalty or skipped step would move the filters far beyond float32 rounding
    xf, xf_m, yf = _spectra(3, channels=42)
    cases = [dict(eta=0.0), dict(eta=180.0), dict(eta=180.0, fix_lm_penalty=True),
             dict(eta=180.0, iterations=1, iterations_target=4),
             dict(eta=180.0, iterations=4, iterations_target=1),
             dict(eta=180.0, iterations_target=0), dict(eta=180.0, iterations=0)]
    for case in cases:
        settings = DualADMMSettings(schedule=schedule, **case)
        fast = train_dual(xf, xf_m, yf, SIZE, SUPPORT, settings)
        slow = train_dual(xf, xf_m, yf, SIZE, SUPPORT, settings, fast_path=False)
        for a, b in zip(fast, slow, strict=True):
            np.testing.assert_allclose(a, b, rtol=1e-4, atol=2e-5 * max(np.abs(b).max(), 1e-30)), case
    alone = DualADMMSettings(eta=0.0, schedule=schedule)
    fast_g, none = train_dual(xf, None, yf, SIZE, SUPPORT, alone)
    slow_g, _ = train_dual(xf, None, yf, SIZE, SUPPORT, alone, fast_path=False)
    assert none is None
    np.testing.assert_allclose(fast_g, slow_g, rtol=1e-4, atol=2e-5 * np.abs(slow_g).max())


def test_reference_schedule_and_lm_penalty_bug(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = _record_schedule(monkeypatch, DualADMMSettings(eta=180.0))
    gs = [(c[1], c[2]) for c in calls if c[0] == "g"]
    assert gs == [("ctx", 1.0), ("tgt", 1.0), ("tgt", 10.0), ("tgt", 100.0), ("ctx", 10.0), ("ctx", 100.0)]
    ls = [c[1] for c in calls if c[0] == "l"]
    assert ls == [1.0, 10.0, 10.0, 10.0, 10.0, 100.0]  # the three l_m updates use the context mu (10)
    fixed = _record_schedule(monkeypatch, DualADMMSettings(eta=180.0, fix_lm_penalty=True))
    assert [c[1] for c in fixed if c[0] == "l"] == [1.0, 1.0, 10.0, 100.0, 10.0, 100.0]


def test_paper_schedule_alternates(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = _record_schedule(monkeypatch, DualADMMSettings(eta=180.0, schedule="paper", fix_lm_penalty=True))
    gs = [(c[1], c[2]) for c in calls if c[0] == "g"]
    assert gs == [("ctx", 1.0), ("tgt", 1.0), ("ctx", 10.0), ("tgt", 10.0), ("ctx", 100.0), ("tgt", 100.0)]


def test_tracker_without_dual_modules_trains_bacf_filter() -> None:
    seq_frames, box = _synthetic(night=False, n=3)
    t = adtrack.create("adtrack_ae")
    t.init(seq_frames[0], box)
    assert t._g_f_m is None  # target filter skipped: it could not influence anything
    expect = admm.train_bacf(t._model_xf, t._yf, t._use_sz, t._support, admm.ADMMSettings(iterations=3))
    np.testing.assert_allclose(t._g_f, expect, rtol=1e-5, atol=1e-6 * np.abs(expect).max())


# --------------------------------------------------------------------------- tracking


def _synthetic(night: bool, n: int) -> tuple[list[np.ndarray], np.ndarray]:
    from adtrack.synthetic import make_sequence

    seq = make_sequence(night=night, seed=3, n_frames=n)
    return [seq.frame(i) for i in range(n)], seq.ground_truth[0]


def _run(
    name: str, frames: list[np.ndarray], box: np.ndarray, **overrides: object
) -> tuple[ADTrack, np.ndarray]:
    t = adtrack.create(name, **overrides)
    t.init(frames[0], box)
    boxes = [np.asarray(box, float)] + [np.asarray(t.update(f)) for f in frames[1:]]
    return t, np.array(boxes)


def test_static_frame_keeps_the_box() -> None:
    frames, box = _synthetic(night=False, n=1)
    t, boxes = _run("adtrack", frames * 4, box)
    assert t.mode == "day"
    # MATLAB's integer centre (floor) and size: within a pixel of the initial box
    np.testing.assert_allclose(boxes[-1], box, atol=1.01)


def test_night_mode_decided_and_synthetic_night_tracked() -> None:
    from adtrack.synthetic import make_sequence

    seq = make_sequence(night=True, seed=3, n_frames=30)
    frames = [seq.frame(i) for i in range(len(seq))]
    t, boxes = _run("adtrack", frames, seq.ground_truth[0])
    assert t.mode == "night" and t._enhance
    assert np.all(np.isfinite(boxes))
    score = evaluate_sequence(boxes, seq.ground_truth)
    assert score.auc > 0.5 and score.dp > 0.8
    t_day, _ = _run("adtrack", frames[:2], seq.ground_truth[0], mode="day")
    assert t_day.mode == "day" and not t_day._enhance


def _shared_run(shared_sequences: Path, rel: str, n: int, name: str = "adtrack") -> tuple[float, float]:
    folder = shared_sequences / rel
    files = sorted((folder / "img").glob("*.jpg"))[:n]
    gt = np.loadtxt(folder / "groundtruth_rect.txt", delimiter=",")[: len(files)]
    gt[:, :2] -= 1.0
    frames = [read_frame(f) for f in files]
    _, boxes = _run(name, frames, gt[0])
    s = evaluate_sequence(boxes, gt)
    return s.dp, s.auc


@pytest.mark.slow
def test_accuracy_floor_wakeboard7(shared_sequences: Path) -> None:
    dp, auc = _shared_run(shared_sequences, "UAV123_10fps/wakeboard7", 67)
    assert dp >= 0.85 and auc >= 0.45  # measured: DP 1.000, AUC 0.593


@pytest.mark.slow
def test_accuracy_floor_s0601_prefix(shared_sequences: Path) -> None:
    dp, auc = _shared_run(shared_sequences, "UAVDT/S0601", 30)  # the car is lost later (so is BACF)
    assert dp >= 0.85 and auc >= 0.6  # measured: DP 1.000, AUC 0.79


@pytest.mark.slow
def test_real_night_sequence_runs_in_night_mode(shared_sequences: Path) -> None:
    folder = shared_sequences / "UAVDark135_noGT" / "person11"
    frames = [read_frame(f) for f in sorted((folder / "img").glob("*.jpg"))[:6]]
    t = adtrack.create("adtrack")
    t.init(frames[0], (900.0, 500.0, 40.0, 80.0))
    boxes = np.array([t.update(f) for f in frames[1:]])
    assert t.mode == "night"
    assert np.all(np.isfinite(boxes)) and np.all(boxes[:, 2:] > 0)


@pytest.mark.parametrize(
    "box",
    [(0.0, 0.0, 2.0, 2.0), (5.0, 100.0, 300.0, 6.0), (600.0, 440.0, 40.0, 40.0), (10.0, 10.0, 8.0, 200.0)],
)
def test_degenerate_boxes_and_black_frames_stay_finite(box: tuple[float, float, float, float]) -> None:
    rng = np.random.default_rng(5)
    frames = [rng.integers(0, 255, (480, 640, 3), dtype=np.uint8) for _ in range(3)]
    frames.append(np.zeros((480, 640, 3), np.uint8))
    for name in ("adtrack", "adtrack_b_dark"):
        t, boxes = _run(name, frames, np.asarray(box))
        assert np.all(np.isfinite(boxes)) and np.all(boxes[:, 2:] > 0), name
    t, _ = _run("adtrack", [np.zeros((120, 160), np.uint8)] * 3, np.asarray((60.0, 40.0, 20.0, 20.0)))
    assert t.mode == "night"  # an all-black gray frame: replicated to RGB, log-average 0.001


def test_benchmark_script_smoke(
    shared: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import importlib.util
    import sys

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "accuracy.py"
    spec = importlib.util.spec_from_file_location("accuracy_bench", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "accuracy_bench", module)  # dataclasses look their module up
    spec.loader.exec_module(module)
    assert module.main(["--trackers", "adtrack,adtrack_ae", "--sequences", "wakeboard7",
                        "--max-frames", "4", "--conditions", "day,night"]) == 0
    out = capsys.readouterr().out
    assert "== night ==" in out and "adtrack_ae" in out and "MEAN (1 seqs)" in out
