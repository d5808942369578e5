"""AllDay (ours, issue #16): configuration, each switch's designed effect, and accuracy floors."""

from __future__ import annotations

import numpy as np
import pytest

import adtrack
from adtrack.errors import ConfigError
from adtrack.evaluation.metrics import evaluate_sequence
from adtrack.synthetic import make_sequence
from adtrack.trackers.allday import AllDay, AllDayConfig, denoise_frame


def _run(name: str, seq, n: int | None = None, **overrides) -> tuple[np.ndarray, AllDay]:
    t = adtrack.create(name, **overrides)
    n = len(seq) if n is None else n
    boxes = np.empty((n, 4))
    boxes[0] = seq.init_box
    t.init(seq.frame(0), seq.init_box)
    for i in range(1, n):
        boxes[i] = tuple(t.update(seq.frame(i)))
    return boxes, t


# --------------------------------------------------------------------------- configuration


def test_registered_with_ablation_presets() -> None:
    names = adtrack.available()
    for name in ("allday", "allday_no_denoise", "allday_no_guard", "allday_skip", "allday_none",
                 "allday_night_nocn", "allday_denoise2", "allday_altm"):
        assert name in names
    assert isinstance(adtrack.create("allday"), AllDay)
    c = adtrack.registry.make_config("allday_no_guard")
    assert not c.scale_guard and c.denoise
    assert not adtrack.registry.make_config("allday_no_denoise").denoise
    assert adtrack.registry.make_config("allday_skip").update_skip


@pytest.mark.parametrize("field, value", [
    ("denoise_passes", 0), ("denoise_passes", 2.5), ("guard_confidence", 1.0), ("guard_confidence", -0.1),
    ("guard_flatness", 1.0), ("guard_rate", 0.0), ("skip_phi", 0.0), ("denoise_min_noise", -0.1),
    ("night_features", ()), ("night_features", ("gray", "sift")), ("night_features", ("gray", "gray")),
    ("enhancer", "msr"), ("altm_radius", 0), ("altm_radius", 2.5), ("altm_eps", 0.0),
    ("cell_size", 0),  # ADTrack's own checks still run
])
def test_config_validation(field: str, value: object) -> None:
    with pytest.raises(ConfigError):
        AllDayConfig(**{field: value})


def test_all_switches_off_is_adtrack_bit_for_bit() -> None:
    for night in (False, True):
        seq = make_sequence(night=night, seed=5, n_frames=25)
        ref, _ = _run("adtrack", seq)
        got, _ = _run("allday_none", seq)
        assert np.array_equal(ref, got)


# --------------------------------------------------------------------------- the switches


def test_denoise_reduces_noise_variance_and_keeps_flat_regions() -> None:
    rng = np.random.default_rng(0)
    flat = np.full((64, 64, 3), 40, np.uint8)
    noisy = np.clip(40 + rng.normal(0, 8, flat.shape), 0, 255).astype(np.uint8)
    out = denoise_frame(noisy)
    assert out.dtype == np.uint8 and out.shape == noisy.shape
    inner = (slice(2, -2), slice(2, -2))
    v_in, v_out = noisy[inner].astype(float).var(), out[inner].astype(float).var()
    assert v_out < 0.3 * v_in  # 3x3 binomial: white-noise variance x (6/16)^2 = 0.14
    assert abs(out[inner].mean() - noisy[inner].mean()) < 0.5
    assert np.array_equal(denoise_frame(flat), flat)  # a constant image is a fixed point
    assert denoise_frame(noisy, 2)[inner].var() < v_out


def _binomial_reference(img: np.ndarray, passes: int) -> np.ndarray:
    # the filter's definition in numpy: edge padding, [1 2 1] down and across, (sum + 8) >> 4
    out = img
    for _ in range(passes):
        p = np.pad(out.astype(np.int32), ((1, 1), (1, 1), (0, 0)), mode="edge")
        v = p[:-2] + 2 * p[1:-1] + p[2:]
        out = ((v[:, :-2] + 2 * v[:, 1:-1] + v[:, 2:] + 8) >> 4).astype(np.uint8)
    return out


def test_denoise_is_the_binomial_filter_bit_for_bit() -> None:
    rng = np.random.default_rng(4)
    for shape in [(1, 1, 3), (1, 7, 3), (6, 1, 3), (2, 2, 1), (33, 47, 3), (64, 80, 4), (201, 217, 3)]:
        img = rng.integers(0, 256, shape, dtype=np.uint8)
        for passes in (1, 2, 3):
            got = denoise_frame(img, passes)
            assert np.array_equal(got, _binomial_reference(img, passes)), (shape, passes)
    view = rng.integers(0, 256, (40, 50, 3), dtype=np.uint8)[5:30, 7:41]  # a crop: not contiguous
    assert np.array_equal(denoise_frame(view), _binomial_reference(view, 1))


def test_denoise_changes_only_night_tracking() -> None:
    night = make_sequence(night=True, seed=1, n_frames=20)
    a, t = _run("allday", night, scale_guard=False)
    b, _ = _run("allday", night, scale_guard=False, denoise=False)
    assert t.mode == "night" and not np.array_equal(a, b)
    day = make_sequence(night=False, seed=1, n_frames=20)
    a, t = _run("allday", day, scale_guard=False)
    b, _ = _run("allday", day, scale_guard=False, denoise=False)
    assert t.mode == "day" and np.array_equal(a, b)


def test_two_stage_enhancer_changes_only_night_tracking() -> None:
    # the models (the features of the enhanced patches), not only the boxes, which may agree
    night = make_sequence(night=True, seed=1, n_frames=12)
    _, t = _run("allday", night, denoise=False)
    _, u = _run("allday_altm", night, denoise=False)
    assert t.mode == "night" and not np.array_equal(t._model_xf, u._model_xf)
    day = make_sequence(night=False, seed=1, n_frames=12)
    a, t = _run("allday", day)
    b, u = _run("allday_altm", day)
    assert t.mode == "day" and np.array_equal(a, b) and np.array_equal(t._model_xf, u._model_xf)


def _flat_scale_tracker(guard: bool) -> tuple[AllDay, np.ndarray]:
    """A tracker on a textureless frame whose scale response is constant: every argmax is scale 0,
    the largest (``np.argmax`` of a flat vector), so an unguarded filter grows the box every frame."""
    t = adtrack.create("allday", scale_guard=guard, update_skip=False, denoise=False)
    frame = np.zeros((240, 320, 3), np.uint8)
    frame[100:140, 140:180] = 200  # something to initialise on
    t.init(frame, (140, 100, 40, 40))
    t._scale.response = lambda xs: np.ones(t.config.num_scales)  # a flat scale response
    return t, np.full((240, 320, 3), 90, np.uint8)


def test_scale_guard_stops_a_flat_response_growing_the_box() -> None:
    t, blank = _flat_scale_tracker(guard=False)
    for _ in range(8):
        box = t.update(blank)
    assert box.w > 1.5 * 40  # 1.03^16 per frame: the box runs away
    t, blank = _flat_scale_tracker(guard=True)
    for _ in range(8):
        box = t.update(blank)
    assert (box.w, box.h) == (40, 40)
    assert t.last_scale_frozen and t.frozen_scales >= 1


class _Collapsed:
    """The tracker's steps with the response scaled down 20 times."""

    def __init__(self, steps: object) -> None:
        self._steps = steps

    def __getattr__(self, name: str) -> object:
        return getattr(self._steps, name)

    def response(self, xtf: np.ndarray, xtf_m: np.ndarray | None) -> np.ndarray:
        return np.complex64(0.05) * self._steps.response(xtf, xtf_m)


def test_scale_guard_freezes_the_scale_when_the_translation_response_collapses() -> None:
    t = adtrack.create("allday", update_skip=False, denoise=False)
    frame = np.zeros((240, 320, 3), np.uint8)
    frame[100:140, 140:180] = 200
    t.init(frame, (140, 100, 40, 40))
    n = t.config.num_scales
    grow = np.zeros(n)
    grow[n // 2 - 2] = 1.0  # a sharp peak two scales up: a confident growth of 1.03^2 per frame
    t._scale.response = lambda xs: grow
    box = t.update(frame)
    assert box.w > 40 and not t.last_scale_frozen  # the target is there: the scale may move
    w = box.w
    t._steps = _Collapsed(t._steps)  # a collapsed response
    for _ in range(3):
        box = t.update(frame)
    assert t.last_confidence < t.config.guard_confidence
    assert t.last_scale_frozen and box.w == w


def test_update_skip_freezes_the_models_when_eta_reaches_phi() -> None:
    """AutoTrack's rule, reused: eta = ||Pi||_2 / 1e4 >= phi freezes both models for the frame. With a
    tiny phi every frame from the third on is skipped; without the switch the models keep learning."""
    seq = make_sequence(night=False, seed=2, n_frames=8)
    t = adtrack.create("allday", scale_guard=False, update_skip=True, skip_phi=1e-12)
    t.init(seq.frame(0), seq.init_box)
    t.update(seq.frame(1))  # frame 2: no previous response yet, never skipped
    assert not t.last_update_skipped
    model, scale_num = t._model_xf.copy(), t._scale.sf_num.copy()
    for i in range(2, 6):
        t.update(seq.frame(i))
        assert t.last_update_skipped
    assert t.skipped_updates == 4
    assert np.array_equal(model, t._model_xf) and np.array_equal(scale_num, t._scale.sf_num)
    u = adtrack.create("allday", scale_guard=False, update_skip=False, skip_phi=1e-12)
    u.init(seq.frame(0), seq.init_box)
    for i in range(1, 6):
        u.update(seq.frame(i))
    assert u.skipped_updates == 0 and not np.array_equal(model, u._model_xf)


def test_night_features_drop_color_names_at_night_only() -> None:
    night = make_sequence(night=True, seed=0, n_frames=3)
    t = adtrack.create("allday", night_features=("gray", "fhog"))
    t.init(night.frame(0), night.init_box)
    assert t._features.names == ("gray", "fhog")
    day = make_sequence(night=False, seed=0, n_frames=3)
    t.init(day.frame(0), day.init_box)
    assert t._features.names == ("gray", "fhog", "cn")


# --------------------------------------------------------------------------- accuracy


@pytest.mark.parametrize("night", [False, True])
def test_accuracy_floor_on_synthetic_clips(night: bool) -> None:
    seq = make_sequence(night=night, seed=4, n_frames=60)
    boxes, t = _run("allday", seq)
    assert t.mode == ("night" if night else "day")
    score = evaluate_sequence(boxes, seq.ground_truth, seq.name)
    assert score.dp >= 0.9 and score.auc >= 0.55


def test_denoise_only_when_the_first_frame_carries_white_noise() -> None:
    import cv2

    from adtrack.noise import noise_to_signal

    night = make_sequence(night=True, seed=1, n_frames=3)
    assert noise_to_signal(night.frame(0)) >= AllDayConfig().denoise_min_noise
    t = adtrack.create("allday")
    t.init(night.frame(0), night.init_box)
    assert t.mode == "night" and t.denoising
    # the same night with its noise already smoothed (as a codec or an ISP would): left alone
    smoothed = cv2.GaussianBlur(night.frame(0), (0, 0), 1.2)
    assert noise_to_signal(smoothed) < AllDayConfig().denoise_min_noise
    t.init(smoothed, night.init_box)
    assert t.mode == "night" and not t.denoising
    t = adtrack.create("allday", denoise_min_noise=0.0)  # the gate off: always at night
    t.init(smoothed, night.init_box)
    assert t.denoising
    day = make_sequence(night=False, seed=1, n_frames=3)
    t.init(day.frame(0), day.init_box)
    assert t.mode == "day" and not t.denoising


def test_frame_guard_keeps_a_runaway_centre_inside_the_frame() -> None:
    # a lost box carried by its motion prediction: the velocity pushes the search far past the frame
    seq = make_sequence(night=False, seed=2, n_frames=6)
    frame = seq.frame(1)
    h, w = frame.shape[:2]
    centres = {}
    for guard in (True, False):
        t = adtrack.create("allday", frame_guard=guard)
        t.init(seq.frame(0), seq.init_box)
        t._velocity = np.array([0.0, -3.0 * w])  # 1-based (row, col): three frame widths to the left
        box = t.update(frame)
        centres[guard] = (box.x + box.w / 2, box.y + box.h / 2)
    x, y = centres[True]
    assert 0.0 <= x <= w and 0.0 <= y <= h
    assert centres[False][0] < -w  # without the guard the centre leaves the frame
    assert adtrack.create("allday_no_frame_guard").config.frame_guard is False
