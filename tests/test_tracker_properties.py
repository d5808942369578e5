"""Property-based tests (hypothesis) of every built-in tracker over random frames and boxes, and the
target leaving the frame: ``init`` either accepts the box (clipped) or raises BadBoxError, and
``update`` never returns NaN, inf or a non-positive size."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import adtrack
from adtrack.errors import BadBoxError

TRACKERS = ("bacf", "adtrack", "adtrack_a", "opencv_kcf", "opencv_csrt", "opencv_mosse")
# Examples per tracker: enough to hit constant, dark, tiny and oversized cases, small enough for 2 cores.
EXAMPLES = {
    "bacf": 40,
    "adtrack": 40,
    "adtrack_a": 20,
    "opencv_kcf": 80,
    "opencv_csrt": 25,
    "opencv_mosse": 80,
}
CONTENTS = ("noise", "blurred", "constant", "black", "white", "gradient", "dark_noise", "stripes")
FORMS = ("rgb", "gray", "uint16", "rgba", "float")
BOX_KINDS = ("inside", "partly_outside", "outside", "tiny", "huge")


def make_content(kind: str, h: int, w: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if kind == "noise":
        return rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    if kind == "blurred":
        return cv2.GaussianBlur(rng.integers(0, 256, (h, w, 3), dtype=np.uint8), (7, 7), 0)
    if kind == "constant":
        return np.full((h, w, 3), seed % 256, np.uint8)
    if kind == "black":
        return np.zeros((h, w, 3), np.uint8)
    if kind == "white":
        return np.full((h, w, 3), 255, np.uint8)
    if kind == "gradient":
        ramp = np.linspace(0, 255, w, dtype=np.float32)[None, :, None]
        return np.broadcast_to(ramp, (h, w, 3)).astype(np.uint8)
    if kind == "dark_noise":  # a night frame: ADTrack switches to night mode and enhances it
        return rng.integers(0, 12, (h, w, 3), dtype=np.uint8)
    if kind == "stripes":
        return (
            np.where((np.arange(w) // 3) % 2 == 0, 230, 20)
            .astype(np.uint8)[None, :, None]
            .repeat(h, 0)
            .repeat(3, 2)
        )
    raise AssertionError(kind)


def in_form(rgb: np.ndarray, form: str) -> np.ndarray:
    if form == "rgb":
        return rgb
    if form == "gray":
        return rgb[:, :, 1].copy()
    if form == "uint16":
        return rgb.astype(np.uint16) * 257
    if form == "rgba":
        return np.dstack([rgb, np.full(rgb.shape[:2], 128, np.uint8)])
    if form == "float":
        return rgb.astype(np.float32) / np.float32(255.0)
    raise AssertionError(form)


@st.composite
def scenarios(draw: st.DrawFn) -> dict:
    h = draw(st.integers(16, 120))
    w = draw(st.integers(16, 160))
    kind = draw(st.sampled_from(BOX_KINDS))
    unit = st.floats(0.0, 1.0)
    if kind == "inside":
        bw, bh = draw(st.floats(0.05, 0.6)) * w, draw(st.floats(0.05, 0.6)) * h
        x, y = draw(unit) * (w - bw), draw(unit) * (h - bh)
    elif kind == "partly_outside":
        bw, bh = draw(st.floats(0.1, 1.2)) * w, draw(st.floats(0.1, 1.2)) * h
        x, y = draw(st.floats(-0.9, 0.9)) * w, draw(st.floats(-0.9, 0.9)) * h
    elif kind == "outside":
        bw, bh = draw(st.floats(0.01, 2.0)) * w, draw(st.floats(0.01, 2.0)) * h
        side = draw(st.sampled_from(("left", "right", "above", "below")))
        x, y = draw(st.floats(-1.5, 1.5)) * w, draw(st.floats(-1.5, 1.5)) * h
        x = -bw - draw(unit) * w if side == "left" else w + draw(unit) * w if side == "right" else x
        y = -bh - draw(unit) * h if side == "above" else h + draw(unit) * h if side == "below" else y
    elif kind == "tiny":
        bw, bh = draw(st.floats(0.01, 3.0)), draw(st.floats(0.01, 3.0))
        x, y = draw(unit) * (w - 1), draw(unit) * (h - 1)
    else:  # "huge": bigger than the frame
        bw, bh = draw(st.floats(1.0, 4.0)) * w, draw(st.floats(1.0, 4.0)) * h
        x, y = -draw(unit) * (bw - w) - draw(st.floats(-0.5, 0.5)) * w, -draw(unit) * (bh - h)
    box = (x, y, bw, bh)
    motions = draw(
        st.lists(
            st.tuples(st.integers(-12, 12), st.integers(-12, 12), st.sampled_from(("same", "new", "const"))),
            min_size=1,
            max_size=4,
        )
    )
    return {
        "h": h,
        "w": w,
        "content": draw(st.sampled_from(CONTENTS)),
        "form": draw(st.sampled_from(FORMS)),
        "seed": draw(st.integers(0, 2**16)),
        "box": box,
        "box_kind": kind,
        "motions": motions,
    }


def overlaps(box: tuple[float, float, float, float], h: int, w: int) -> bool:
    x, y, bw, bh = box
    return max(x, 0.0) < min(x + bw, float(w)) and max(y, 0.0) < min(y + bh, float(h))


def non_finite_state(obj: object, depth: int = 2, prefix: str = "") -> list[str]:
    """Names of the float arrays and floats a tracker (and its adtrack helper objects) holds that are
    NaN or inf."""
    bad = []
    for key, value in vars(obj).items():
        is_float = isinstance(value, float) or (isinstance(value, np.ndarray) and value.dtype.kind in "fc")
        if is_float and not np.all(np.isfinite(value)):
            bad.append(prefix + key)
        elif depth > 0 and hasattr(value, "__dict__") and type(value).__module__.startswith("adtrack"):
            bad.extend(non_finite_state(value, depth - 1, f"{prefix}{key}."))
    return bad


def check_scenario(name: str, s: dict) -> None:
    h, w = s["h"], s["w"]
    base = make_content(s["content"], h, w, s["seed"])
    tracker = adtrack.create(name)
    if not overlaps(s["box"], h, w):
        with pytest.raises(BadBoxError, match="outside"):
            tracker.init(in_form(base, s["form"]), s["box"])
        event("box outside the frame: BadBoxError")
        return
    tracker.init(in_form(base, s["form"]), s["box"])
    event(f"tracked: {s['box_kind']} box")
    frame = base
    for k, (dx, dy, kind) in enumerate(s["motions"]):
        if kind == "new":
            frame = make_content(s["content"], h, w, s["seed"] + k + 1)
        elif kind == "const":
            frame = np.full_like(base, (s["seed"] + 40 * k) % 256)
        frame = np.roll(frame, (dy, dx), axis=(0, 1))
        box = tracker.update(in_form(frame, s["form"]))
        values = np.asarray(box, dtype=np.float64)
        assert values.shape == (4,) and np.all(np.isfinite(values)), (name, box)
        assert values[2] > 0 and values[3] > 0, (name, box)
        assert all(type(v) is float for v in box)
    assert not non_finite_state(tracker), non_finite_state(tracker)


def _property_test(name: str):
    @settings(
        max_examples=EXAMPLES[name],
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )
    @given(s=scenarios())
    def run(s: dict) -> None:
        check_scenario(name, s)

    run.__name__ = f"test_random_frames_and_boxes_{name}"
    return run


# One hypothesis test per tracker (module-level, so the hypothesis plugin reports each one's statistics).
for _name in TRACKERS:
    globals()[f"test_random_frames_and_boxes_{_name}"] = _property_test(_name)


def leaving_sequence(
    n: int = 40, h: int = 72, w: int = 96
) -> tuple[list[np.ndarray], tuple[int, int, int, int]]:
    """A textured 16x16 target that drifts right out of the frame, is gone for a while, then comes back."""
    rng = np.random.default_rng(3)
    background = cv2.GaussianBlur(rng.integers(0, 120, (h, w, 3), dtype=np.uint8), (9, 9), 0)
    texture = rng.integers(120, 256, (16, 16, 3), dtype=np.uint8)
    frames = []
    for i in range(n):
        frame = background.copy()
        x = 60 + 4 * i if i < n // 2 else w - 4 * (i - n // 2)  # out at i ~ 9, back in at i ~ 24
        x0, x1 = max(x, 0), min(x + 16, w)
        if x1 > x0:
            frame[28:44, x0:x1] = texture[:, x0 - x : x1 - x]
        frames.append(frame)
    return frames, (60, 28, 16, 16)


@pytest.mark.parametrize("name", TRACKERS)
def test_target_leaving_the_frame(name: str) -> None:
    frames, box = leaving_sequence()
    tracker = adtrack.create(name)
    tracker.init(frames[0], box)
    out = np.array([tracker.update(f) for f in frames[1:]], dtype=np.float64)
    assert np.all(np.isfinite(out)) and np.all(out[:, 2:] > 0)
    # The box may leave the frame with the target but never runs away unboundedly.
    centres = out[:, :2] + out[:, 2:] / 2
    assert np.all(np.abs(centres) < 10 * max(frames[0].shape)), centres


@pytest.mark.parametrize("name", ("bacf", "adtrack"))
def test_target_leaving_across_a_corner_at_speed(name: str) -> None:
    """A target jumping 10 px per frame towards the bottom-right corner, then an empty scene."""
    rng = np.random.default_rng(5)
    h, w = 64, 80
    background = np.full((h, w, 3), 40, np.uint8)
    texture = rng.integers(0, 256, (10, 10, 3), dtype=np.uint8)
    tracker = adtrack.create(name)
    for i in range(12):
        frame = background.copy()
        x, y = 50 + 10 * i, 40 + 8 * i
        if x < w and y < h:
            frame[y : min(y + 10, h), x : min(x + 10, w)] = texture[: min(10, h - y), : min(10, w - x)]
        if i == 0:
            tracker.init(frame, (x, y, 10, 10))
            continue
        box = np.asarray(tracker.update(frame))
        assert np.all(np.isfinite(box)) and box[2] > 0 and box[3] > 0


@pytest.mark.parametrize("name", ("adtrack", "bacf", "opencv_kcf"))
def test_real_night_frames_with_arbitrary_boxes(shared_sequences, name: str) -> None:
    """UAVDark135 night frames (1920x1080, no ground truth): a box in the dark, one on the border, one
    mostly outside; ADTrack must pick night mode and every output must be usable."""
    from adtrack.datasets import read_frame

    folder = shared_sequences / "UAVDark135_noGT" / "person11" / "img"
    frames = [read_frame(folder / f"{i:04d}.jpg") for i in range(1, 7)]
    for box in ((900, 500, 60, 120), (0, 1000, 150, 80), (1880, -40, 200, 100)):
        tracker = adtrack.create(name)
        tracker.init(frames[0], box)
        if name == "adtrack":
            assert tracker.mode == "night"
        for frame in frames[1:]:
            values = np.asarray(tracker.update(frame), dtype=np.float64)
            assert np.all(np.isfinite(values)) and values[2] > 0 and values[3] > 0
        assert not non_finite_state(tracker), non_finite_state(tracker)
