"""Bad-input battery (issue 8): boxes, frames, degenerate images, annotation files, missing and corrupt
frames and videos, through the library, the loaders, the runner and the command line."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np
import pytest

import adtrack
from adtrack.boxes import Box
from adtrack.cli.main import main
from adtrack.datasets import load_dataset
from adtrack.datasets.annotations import parse_boxes, read_boxes
from adtrack.datasets.sequence import read_frame
from adtrack.enhancement import enhance_uint8, sse
from adtrack.errors import AnnotationError, BadBoxError, BadFrameError, DatasetError
from adtrack.evaluation.runner import Job, run_job
from adtrack.mask import mask_to_cells, target_aware_mask
from adtrack.video import quiet_video_backend

H, W = 48, 64
TRACKERS = ("bacf", "adtrack", "opencv_kcf", "opencv_csrt", "opencv_mosse")
# ADTrack in both modes: night switches the enhancer on, and that path takes logs and ratios.
CF_VARIANTS = (
    ("bacf", {}),
    ("adtrack", {"mode": "day"}),
    ("adtrack", {"mode": "night"}),
    ("adtrack_aed", {"mode": "night"}),
    ("adtrack_ae", {"mode": "night"}),
    ("adtrack_a", {"mode": "night"}),
    ("adtrack_b_dark", {}),
)


def textured(h: int = H, w: int = W, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return cv2.GaussianBlur(rng.integers(0, 256, (h, w, 3), dtype=np.uint8), (5, 5), 0)


def assert_good_box(box: Box) -> None:
    values = np.asarray(box, dtype=np.float64)
    assert values.shape == (4,) and np.all(np.isfinite(values)), box
    assert values[2] > 0 and values[3] > 0, box


def float_state(obj: object, depth: int = 2, prefix: str = "") -> dict[str, np.ndarray]:
    """The floats and float/complex arrays a tracker holds, and those of its adtrack helper objects
    (e.g. the scale filter), by attribute path."""
    found: dict[str, np.ndarray] = {}
    for key, value in vars(obj).items():
        items = enumerate(value) if isinstance(value, (list, tuple)) else [(None, value)]
        for i, item in items:
            name = prefix + key + ("" if i is None else f"[{i}]")
            if isinstance(item, float) or (isinstance(item, np.ndarray) and item.dtype.kind in "fc"):
                found[name] = np.asarray(item)
            elif depth > 0 and hasattr(item, "__dict__") and type(item).__module__.startswith("adtrack"):
                found.update(float_state(item, depth - 1, name + "."))
    return found


def assert_finite_state(tracker: object) -> None:
    state = float_state(tracker)
    assert len(state) >= 5, f"found too little tracker state to check: {sorted(state)}"
    bad = [k for k, v in state.items() if not np.all(np.isfinite(v))]
    assert not bad, f"non-finite tracker state: {bad}"


# --- first box ----------------------------------------------------------------------------------


FIRST_BOXES = [
    ((-10.0, -8.0, 30.0, 25.0), (0.0, 0.0, 20.0, 17.0)),  # top-left corner outside
    ((50.0, 40.0, 30.0, 30.0), (50.0, 40.0, 14.0, 8.0)),  # bottom-right corner outside
    ((-100.0, -100.0, 400.0, 300.0), (0.0, 0.0, 64.0, 48.0)),  # bigger than the frame
    ((20.0, 20.0, 2.0, 2.0), (20.0, 20.0, 2.0, 2.0)),  # very small
    ((20.0, 20.0, 0.4, 0.7), (20.0, 20.0, 1.0, 1.0)),  # below one pixel: raised to 1
    ((63.5, 47.5, 5.0, 5.0), (63.0, 47.0, 1.0, 1.0)),  # a sliver inside the corner
]


@pytest.mark.parametrize("name", TRACKERS)
@pytest.mark.parametrize("box, expected", FIRST_BOXES)
def test_first_box_is_clipped_and_tracking_stays_finite(name: str, box, expected) -> None:
    tracker = adtrack.create(name)
    frame = textured()
    tracker.init(frame, box)
    assert tuple(tracker._last_box) == pytest.approx(expected)
    for i in range(3):
        assert_good_box(tracker.update(np.roll(frame, i, axis=1)))


@pytest.mark.parametrize("name", TRACKERS)
@pytest.mark.parametrize(
    "box, fragment",
    [
        ((100.0, 10.0, 10.0, 10.0), "outside"),
        ((-30.0, -30.0, 10.0, 10.0), "outside"),
        ((64.0, 0.0, 5.0, 5.0), "outside"),  # touches the right edge only
        ((10.0, 10.0, 0.0, 5.0), "width or height"),
        ((10.0, 10.0, 5.0, -1.0), "width or height"),
        ((float("nan"), 10.0, 5.0, 5.0), "NaN"),
        ((10.0, 10.0, float("inf"), 5.0), "infinite"),
        ((10.0, 10.0, 5.0), "3 values"),
        (("a", 1, 2, 3), "not four numbers"),
    ],
)
def test_unusable_first_box_is_a_one_line_error(name: str, box, fragment: str) -> None:
    tracker = adtrack.create(name)
    with pytest.raises(BadBoxError, match=fragment) as info:
        tracker.init(textured(), box)
    assert "\n" not in str(info.value)


# --- frames ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", TRACKERS)
def test_frame_size_change_mid_sequence_is_an_error(name: str) -> None:
    tracker = adtrack.create(name)
    tracker.init(textured(), (20, 15, 16, 12))
    tracker.update(textured(seed=1))
    with pytest.raises(BadFrameError, match=r"64x48 to 65x48 mid-sequence"):
        tracker.update(textured(H, W + 1))
    with pytest.raises(BadFrameError, match=r"to 48x64"):
        tracker.update(np.ascontiguousarray(textured().transpose(1, 0, 2)))
    assert_good_box(tracker.update(textured(seed=2)))  # the tracker is still usable afterwards


def _as_gray(rgb: np.ndarray) -> np.ndarray:
    return rgb[:, :, 0].copy()


FRAME_FORMS = {
    # name: (how to make the frame from a gray HxW uint8 image, equivalent HxWx3 uint8)
    "gray2d": lambda g: g,
    "gray_hw1": lambda g: g[:, :, None],
    "uint16_gray": lambda g: g.astype(np.uint16) * 257,
    "uint16_rgb": lambda g: np.repeat(g[:, :, None], 3, axis=2).astype(np.uint16) * 257,
    "uint16_big_endian": lambda g: (g.astype(np.uint16) * 257).astype(">u2"),
    "rgba": lambda g: np.dstack([g, g, g, np.full_like(g, 7)]),
    "rgba_uint16": lambda g: np.dstack([g, g, g, np.zeros_like(g)]).astype(np.uint16) * 257,
    "float01": lambda g: g.astype(np.float64) / 255.0,
    "float32_rgb": lambda g: np.repeat(g[:, :, None], 3, axis=2).astype(np.float32) / np.float32(255.0),
    "fortran_order": lambda g: np.asfortranarray(np.repeat(g[:, :, None], 3, axis=2)),
}


@pytest.mark.parametrize("form", sorted(FRAME_FORMS))
@pytest.mark.parametrize("name", ("bacf", "adtrack", "opencv_kcf"))
def test_other_frame_formats_track_like_their_uint8_rgb_equivalent(name: str, form: str) -> None:
    make = FRAME_FORMS[form]
    grays = [_as_gray(textured(seed=0)), _as_gray(np.roll(textured(seed=0), 2, axis=1))]
    reference = adtrack.create(name)
    other = adtrack.create(name)
    box = (20.0, 14.0, 18.0, 14.0)
    reference.init(np.repeat(grays[0][:, :, None], 3, axis=2), box)
    other.init(make(grays[0]), box)
    for g in grays[1:]:
        expected = reference.update(np.repeat(g[:, :, None], 3, axis=2))
        got = other.update(make(g))
        assert_good_box(got)
        assert tuple(got) == pytest.approx(tuple(expected)), form


@pytest.mark.parametrize(
    "frame, fragment",
    [
        (np.zeros((0, 10, 3), np.uint8), "empty"),
        (np.zeros((10, 0), np.uint8), "empty"),
        (np.zeros((4, 4, 2), np.uint8), "shape"),
        (np.zeros((2, 4, 4, 3), np.uint8), "shape"),
        (np.zeros(12, np.uint8), "shape"),
        (np.full((8, 8, 3), np.nan, np.float32), "NaN"),
        (np.full((8, 8), np.inf), "NaN or inf"),
        (np.zeros((8, 8, 3), np.complex64), "dtype"),
        (np.array([["a"] * 4] * 4), "dtype"),
    ],
)
def test_unconvertible_frames_are_one_line_errors(frame: np.ndarray, fragment: str) -> None:
    tracker = adtrack.create("opencv_kcf")
    with pytest.raises(BadFrameError, match=fragment) as info:
        tracker.init(frame, (0, 0, 2, 2))
    assert "\n" not in str(info.value)
    tracker.init(textured(), (10, 10, 10, 10))
    with pytest.raises(BadFrameError, match=fragment):
        tracker.update(frame)


def test_update_before_init_is_an_error() -> None:
    with pytest.raises(RuntimeError, match="before init"):
        adtrack.create("bacf").update(textured())


# --- degenerate images: black, white, constant ------------------------------------------------


DEGENERATE = {
    "black": np.zeros((H, W, 3), np.uint8),
    "white": np.full((H, W, 3), 255, np.uint8),
    "gray77": np.full((H, W, 3), 77, np.uint8),
    "one_dark_pixel": np.pad(np.full((1, 1, 3), 3, np.uint8), ((20, H - 21), (30, W - 31), (0, 0))),
    "coloured": np.broadcast_to(np.array([200, 10, 90], np.uint8), (H, W, 3)).copy(),
}


@pytest.mark.parametrize("image", sorted(DEGENERATE))
@pytest.mark.parametrize(
    "name, overrides", CF_VARIANTS, ids=[f"{n}-{o.get('mode', 'preset')}" for n, o in CF_VARIANTS]
)
def test_constant_frames_give_no_nan_or_inf_anywhere(name: str, overrides: dict, image: str) -> None:
    frame = DEGENERATE[image]
    tracker = adtrack.create(name, **overrides)
    with np.errstate(divide="raise", invalid="raise", over="raise"):
        tracker.init(frame, (20, 15, 12, 10))
        for _ in range(4):
            assert_good_box(tracker.update(frame))
        # and from a constant frame back to a textured one
        assert_good_box(tracker.update(textured()))
    assert_finite_state(tracker)


@pytest.mark.parametrize("image", sorted(DEGENERATE))
def test_opencv_trackers_on_constant_frames(image: str) -> None:
    for name in ("opencv_kcf", "opencv_csrt", "opencv_mosse"):
        tracker = adtrack.create(name)
        tracker.init(DEGENERATE[image], (20, 15, 12, 10))
        for _ in range(3):
            assert_good_box(tracker.update(DEGENERATE[image]))


PATCHES = {
    **DEGENERATE,
    "one_pixel_black": np.zeros((1, 1, 3), np.uint8),
    "one_pixel_white": np.full((1, 1, 3), 255, np.uint8),
    "row": np.arange(0, 240, 3, dtype=np.uint8)[None, :, None].repeat(3, axis=2),
    "column": np.arange(0, 80, dtype=np.uint8)[:, None, None].repeat(3, axis=2),
    "two_level": np.where(np.arange(64)[None, :, None] < 32, 0, 255)
    .astype(np.uint8)
    .repeat(48, 0)
    .repeat(3, 2),
    "near_black": np.full((16, 16, 3), 1, np.uint8),
}


@pytest.mark.parametrize("patch", sorted(PATCHES))
def test_enhancer_guards_every_log_and_division(patch: str) -> None:
    arr = PATCHES[patch]
    with np.errstate(divide="raise", invalid="raise", over="raise"):
        out, delta = sse(arr, enhance=True)
        day, delta_day = sse(arr, enhance=False)
        enhanced = enhance_uint8(arr)
    lum = arr.astype(np.float32).sum(axis=2)
    assert out.dtype == np.uint8 and out.shape == arr.shape and np.array_equal(out, enhanced)
    assert np.array_equal(day, arr)
    for values in (delta, delta_day):
        assert values.dtype == np.float32 and values.shape == arr.shape[:2] and np.all(np.isfinite(values))
    assert np.array_equal(delta, delta_day)
    assert np.all(delta[lum == 0] == 0)
    if not arr.any():
        assert not out.any()  # nothing to brighten in a black patch
    assert np.all(out.astype(int) >= arr.astype(int) - 1)  # the enhancer never darkens (up to rounding)


@pytest.mark.parametrize(
    "delta",
    [
        np.zeros((40, 40), np.float32),
        np.full((40, 40), 0.3, np.float32),
        np.full((1, 1), 0.1, np.float32),
        np.zeros((1, 40), np.float32),
        np.linspace(0, 1, 1600, dtype=np.float32).reshape(40, 40),
    ],
    ids=["zeros", "constant", "one_pixel", "one_row", "ramp"],
)
@pytest.mark.parametrize("target_hw", [(0.0, 0.0), (1.0, 1.0), (10.0, 12.0), (500.0, 900.0)])
def test_mask_is_finite_and_binary_for_degenerate_inputs(delta: np.ndarray, target_hw) -> None:
    with np.errstate(divide="raise", invalid="raise", over="raise"):
        mask = target_aware_mask(delta, target_hw, ratio=0.75, k=1.0)
        cells = mask_to_cells(mask, (max(delta.shape[0] // 4, 1), max(delta.shape[1] // 4, 1)))
    assert mask.shape == delta.shape and mask.dtype == np.float32
    assert set(np.unique(mask).tolist()) <= {0.0, 1.0}
    assert np.all(np.isfinite(cells)) and cells.min() >= 0.0 and cells.max() <= 1.0


def test_mask_and_enhancer_reject_empty_input() -> None:
    with pytest.raises(BadFrameError):
        target_aware_mask(np.zeros((0, 5), np.float32), (2.0, 2.0))
    with pytest.raises(BadFrameError):
        sse(np.zeros((0, 4, 3), np.uint8))


# --- annotation files ---------------------------------------------------------------------------


def test_messy_annotation_file_parses(tmp_path: Path) -> None:
    path = tmp_path / "groundtruth_rect.txt"
    path.write_bytes(
        b"\xef\xbb\xbf1,2,3,4,\r\n"  # BOM, trailing comma, CRLF
        b"\r\n"
        b"5\t6\t7\t8\t\n"  # tabs and a trailing tab
        b"   \n"
        b"NaN,NaN,NaN,NaN\n"  # target absent
        b"9 , 10 ; 11,  12 ;\n"  # mixed separators
        b"nan\tnan\tnan\tnan\n"
        b"1.5e1,2E0,+3,-4.25\n\n\n"
    )
    boxes = read_boxes(path)
    assert boxes.shape == (6, 4)
    assert boxes[0].tolist() == [1, 2, 3, 4] and boxes[1].tolist() == [5, 6, 7, 8]
    assert np.isnan(boxes[2]).all() and np.isnan(boxes[4]).all()
    assert boxes[3].tolist() == [9, 10, 11, 12] and boxes[5].tolist() == [15, 2, 3, -4.25]


@pytest.mark.parametrize(
    "text, line, fragment",
    [
        ("1,2,3,4\n1,2,x,4\n", 2, "'x' is not a number"),
        ("1,2,3,4\n\n\n1,2,3\n", 4, "3 values"),
        ("1,2,3,4\n1,2,3,4,5\n", 2, "5 values"),
        ("1,2,3,4\n1,,2,3,4,5,6,7,8,9\n", 2, "9 values"),
        ("1,2,3,4\ninf,2,3,4\n", 2, "infinite"),
        ("1,2,3,4\n1,2,3,4\n0x10,2,3,4\n", 3, "'0x10' is not a number"),
        ("1,2,3,4\n1 2 3 4 % comment\n", 2, "'%' is not a number"),
        ("1,2,3,4\n1;2;3;4;\n1.2.3,4,5,6\n", 3, "'1.2.3'"),
    ],
)
def test_malformed_annotation_names_file_and_line(
    tmp_path: Path, text: str, line: int, fragment: str
) -> None:
    path = tmp_path / "gt.txt"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(AnnotationError) as info:
        read_boxes(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}:"), message
    assert fragment in message and "\n" not in message


def test_binary_and_missing_annotation_files(tmp_path: Path) -> None:
    binary = tmp_path / "gt.txt"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe")
    with pytest.raises(AnnotationError, match=str(binary)):
        read_boxes(binary)
    with pytest.raises(AnnotationError, match="does not exist"):
        read_boxes(tmp_path / "absent.txt")
    assert parse_boxes("\n\n  \n").shape == (0, 4)


def write_jpegs(folder: Path, frames: list[np.ndarray]) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i, frame in enumerate(frames, start=1):
        path = folder / f"{i:04d}.jpg"
        assert cv2.imwrite(str(path), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        paths.append(path)
    return paths


def make_moving_frames(n: int, seed: int = 0, h: int = H, w: int = W) -> tuple[list[np.ndarray], np.ndarray]:
    rng = np.random.default_rng(seed)
    background = textured(h, w, seed)
    texture = rng.integers(0, 256, (12, 12, 3), dtype=np.uint8)
    frames, gt = [], []
    for i in range(n):
        frame = background.copy()
        x, y = 10 + i, 10 + i // 2
        frame[y : y + 12, x : x + 12] = texture
        frames.append(frame)
        gt.append([x, y, 12, 12])
    return frames, np.asarray(gt, dtype=np.float64)


def make_otb(root: Path, names: dict[str, int], gt_text: dict[str, str] | None = None) -> Path:
    """An OTB-style dataset: ``names`` maps a sequence to its frame count; ground truth 1-based."""
    for k, (name, n) in enumerate(names.items()):
        frames, gt = make_moving_frames(n, seed=k)
        write_jpegs(root / name / "img", frames)
        text = (gt_text or {}).get(name)
        if text is None:
            text = "".join(f"{x + 1:g},{y + 1:g},{bw:g},{bh:g}\n" for x, y, bw, bh in gt)
        (root / name / "groundtruth_rect.txt").write_text(text)
    return root


def test_fewer_rows_than_frames_drops_the_tail_and_more_rows_is_an_error(tmp_path: Path) -> None:
    root = make_otb(tmp_path / "Set", {"short": 8}, {"short": "11,11,12,12\n\n12,11,12,12\t\n"})
    seq = load_dataset(root)["short"]
    assert len(seq) == 2 and seq.metadata["frames_dropped"] == 6
    assert seq.ground_truth.tolist() == [[10, 10, 12, 12], [11, 10, 12, 12]]

    long_root = make_otb(tmp_path / "Long", {"long": 3}, {"long": "11,11,12,12\n" * 5})
    with pytest.raises(DatasetError, match=r"groundtruth_rect\.txt: 5 ground-truth rows but only 3 frames"):
        load_dataset(long_root)


def test_annotation_error_in_a_dataset_names_file_and_line(tmp_path: Path) -> None:
    root = make_otb(tmp_path / "Set", {"good": 3, "bad": 3}, {"bad": "11,11,12,12\n12,11,twelve,12\n"})
    with pytest.raises(AnnotationError) as info:
        load_dataset(root)
    assert f"{root / 'bad' / 'groundtruth_rect.txt'}:2:" in str(info.value)


def test_nan_first_box_fails_that_sequence_only(tmp_path: Path) -> None:
    root = make_otb(tmp_path / "Set", {"absent": 4}, {"absent": "NaN,NaN,NaN,NaN\n" + "11,11,12,12\n" * 3})
    result = run_job(Job("opencv_kcf", load_dataset(root)["absent"]))
    assert result.boxes is None and "NaN" in result.error


# --- missing and corrupt frames --------------------------------------------------------------------


def truncate(path: Path, keep: float = 0.5) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


@pytest.mark.parametrize(
    "damage",
    ["truncated", "empty", "garbage", "header_only", "deleted", "directory"],
)
def test_unreadable_frame_error_names_the_frame(tmp_path: Path, damage: str) -> None:
    path = write_jpegs(tmp_path, [textured()])[0]
    if damage == "truncated":
        truncate(path, 0.6)
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "garbage":
        path.write_bytes(os.urandom(4000))
    elif damage == "header_only":
        path.write_bytes(path.read_bytes()[:20])
    elif damage == "deleted":
        path.unlink()
    else:
        path.unlink()
        path.mkdir()
    with pytest.raises(BadFrameError) as info:
        read_frame(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def run_cli(capfd: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    capfd.readouterr()
    code = main(list(args))
    out, err = capfd.readouterr()
    return code, out, err


def test_eval_with_a_corrupt_and_a_missing_frame_logs_them_and_completes_the_rest(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    root = make_otb(tmp_path / "Set", {"corrupt": 6, "good": 6, "missing": 6})
    truncate(root / "corrupt" / "img" / "0004.jpg", 0.5)
    results = tmp_path / "results"
    # A frame that disappears after the dataset was listed (e.g. a network drive) is a missing frame.
    dataset = load_dataset(root)
    (root / "missing" / "img" / "0003.jpg").unlink()
    from adtrack.evaluation import run_benchmark

    summary = run_benchmark(list(dataset), ["opencv_kcf"], results, dataset.name, progress=False)
    failed = {seq: message for _, seq, message in summary.failed}
    assert summary.completed == [("opencv_kcf", "good")]
    assert failed["corrupt"].startswith("frame 4: ") and "0004.jpg" in failed["corrupt"]
    assert "cannot be decoded" in failed["corrupt"]
    assert failed["missing"].startswith("frame 3: ") and "0003.jpg" in failed["missing"]
    assert "does not exist" in failed["missing"]
    assert (results / "Set" / "opencv_kcf" / "good.txt").is_file()
    assert not (results / "Set" / "opencv_kcf" / "corrupt.txt").exists()

    (root / "missing" / "img" / "0003.jpg").write_bytes(b"")  # now listed, but empty
    code, out, err = run_cli(
        capfd, "eval", str(root), "--trackers", "opencv_kcf", "--results", str(results), "--no-progress"
    )
    assert code == 1
    assert "1 already done" in out and "2 failed" in out
    lines = [line for line in err.splitlines() if line.startswith("adtrack: failed:")]
    assert len(lines) == 2
    assert any("on corrupt" in line and "0004.jpg" in line for line in lines)
    assert any("on missing" in line and "0003.jpg" in line for line in lines)
    assert "Traceback" not in err


def test_track_folder_with_truncated_jpeg_errors_or_skips(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    frames, _ = make_moving_frames(6)
    paths = write_jpegs(tmp_path / "frames", frames)
    truncate(paths[2], 0.3)
    out_csv = tmp_path / "a.csv"
    code, _, err = run_cli(
        capfd,
        "track",
        str(tmp_path / "frames"),
        "--box",
        "10,10,12,12",
        "--tracker",
        "opencv_kcf",
        "--out",
        str(out_csv),
    )
    assert (
        code == 2 and "0003.jpg" in err and "--skip-bad-frames" in err and len(err.strip().splitlines()) == 1
    )
    code, out, err = run_cli(
        capfd,
        "track",
        str(tmp_path / "frames"),
        "--box",
        "10,10,12,12",
        "--tracker",
        "opencv_kcf",
        "--out",
        str(tmp_path / "b.csv"),
        "--skip-bad-frames",
    )
    assert code == 0, err
    assert "warning" in err and "0003.jpg" in err and "1 undecodable frames skipped" in out
    rows = np.loadtxt(tmp_path / "b.csv", delimiter=",", skiprows=1, ndmin=2)
    assert rows[:, 0].astype(int).tolist() == [0, 1, 3, 4, 5]
    assert np.all(np.isfinite(rows)) and np.all(rows[:, 3:] > 0)


def test_track_truncated_video_keeps_what_it_read(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    quiet_video_backend()  # as the CLI does, before this process first uses FFmpeg (for the writer)
    frames, _ = make_moving_frames(30)
    video = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (W, H))
    assert writer.isOpened()
    for frame in frames:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()
    truncate(video, 0.5)
    out_csv = tmp_path / "boxes.csv"
    code, out, err = run_cli(
        capfd, "track", str(video), "--box", "10,10,12,12", "--tracker", "opencv_kcf", "--out", str(out_csv)
    )
    assert "Traceback" not in err
    if code == 0:  # the readable part is tracked; the early end is reported, not hidden
        rows = np.loadtxt(out_csv, delimiter=",", skiprows=1, ndmin=2)
        assert 1 <= len(rows) < 30 and np.all(np.isfinite(rows))
        assert "ended after" in err
    else:
        assert code == 2 and str(video) in err and len(err.strip().splitlines()) == 1


def test_corrupt_and_empty_video_files_are_one_line_errors(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    for name, data in (("empty.mp4", b""), ("noise.avi", os.urandom(5000))):
        path = tmp_path / name
        path.write_bytes(data)
        code, _, err = run_cli(capfd, "track", str(path), "--box", "1,1,5,5", "--tracker", "opencv_kcf")
        assert code == 2 and name in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("name", ("opencv_csrt", "opencv_mosse", "opencv_kcf"))
@pytest.mark.parametrize(
    "box",
    [
        (20, 20, 1, 1),
        (0, 0, 64, 1),
        (0, 0, 1, 48),
        (0, 0, 64, 2),
        (0, 10, 64, 3),
        (30, 0, 2, 48),
        (62, 46, 2, 2),
        (62, 0, 2, 2),
        (0, 46, 2, 2),
        (63, 47, 1, 1),
    ],
)
def test_opencv_trackers_accept_thin_and_one_pixel_boxes(name: str, box) -> None:
    """OpenCV asserts on such rectangles; the wrapper grows them (centred) and never lets cv2.error out."""
    tracker = adtrack.create(name)
    frame = textured()
    tracker.init(frame, box)
    for i in range(3):
        assert_good_box(tracker.update(np.roll(frame, 2 * i, axis=0)))
    assert_good_box(tracker.update(np.zeros_like(frame)))


def test_opencv_rectangle_growth_is_centred_and_inside_the_frame() -> None:
    from adtrack.trackers.opencv import OpenCVTracker

    rect = OpenCVTracker._rect
    assert rect(Box(20.3, 15.0, 12.4, 10.0), (48, 64)) == (20, 15, 12, 10)  # nothing to grow
    assert rect(Box(20.0, 20.0, 1.0, 1.0), (48, 64), min_side=2) == (20, 20, 2, 2)  # 19.5 rounds up
    assert rect(Box(20.0, 20.0, 1.0, 1.0), (48, 64), min_side=3) == (19, 19, 3, 3)
    assert rect(Box(0.0, 47.0, 64.0, 1.0), (48, 64), max_aspect=16) == (0, 44, 64, 4)  # kept inside
    assert rect(Box(63.0, 0.0, 1.0, 1.0), (1, 64), min_side=2) == (62, 0, 2, 1)  # a 1-row frame


def test_eval_skip_bad_frames_keeps_rows_aligned_and_warns(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    root = make_otb(tmp_path / "Set", {"damaged": 6, "bad_first": 4, "resized": 5})
    truncate(root / "damaged" / "img" / "0004.jpg", 0.5)
    truncate(root / "bad_first" / "img" / "0001.jpg", 0.5)
    small = cv2.imread(str(root / "resized" / "img" / "0003.jpg"))[:-2]
    assert cv2.imwrite(str(root / "resized" / "img" / "0003.jpg"), small)
    results = tmp_path / "results"
    args = ("eval", str(root), "--trackers", "opencv_kcf", "--results", str(results), "--no-progress")
    code, out, err = run_cli(capfd, *args, "--skip-bad-frames")
    assert code == 1 and "1 runs completed" in out and "2 failed" in out
    warnings = [line for line in err.splitlines() if "warning" in line]
    assert (
        len(warnings) == 1
        and "damaged" in warnings[0]
        and "0004.jpg" in warnings[0]
        and "skipped" in warnings[0]
    )
    rows = np.loadtxt(results / "Set" / "opencv_kcf" / "damaged.txt", delimiter=",")
    assert rows.shape == (6, 4) and np.array_equal(
        rows[3], rows[2]
    )  # the skipped frame repeats its predecessor
    times = np.loadtxt(results / "Set" / "opencv_kcf" / "damaged_time.txt")
    assert times.shape == (6,) and times[3] == 0.0
    failures = {line.split(" on ")[1].split(":")[0]: line for line in err.splitlines() if "failed:" in line}
    assert (
        "frame 1:" in failures["bad_first"] and "0001.jpg" in failures["bad_first"]
    )  # nothing to start from
    assert "frame 3: frame size changed from 64x48 to 64x46" in failures["resized"]
    code, out, err = run_cli(capfd, *args)  # without the flag a bad frame fails its sequence, naming it
    assert code == 1 and "1 already done" in out


def test_track_frame_size_change_names_the_frame(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    frames, _ = make_moving_frames(5)
    frames[3] = frames[3][:-4]
    write_jpegs(tmp_path / "frames", frames)
    code, _, err = run_cli(
        capfd,
        "track",
        str(tmp_path / "frames"),
        "--box",
        "10,10,12,12",
        "--tracker",
        "bacf",
        "--out",
        str(tmp_path / "b.csv"),
    )
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "frame 3 of folder" in err and "changed from 64x48 to 64x44" in err
    rows = np.loadtxt(tmp_path / "b.csv", delimiter=",", skiprows=1, ndmin=2)
    assert rows[:, 0].astype(int).tolist() == [0, 1, 2]  # what was tracked is kept


@pytest.mark.parametrize("name", TRACKERS)
@pytest.mark.parametrize("shape", [(1, 1), (2, 2), (1, 50), (50, 1), (3, 3), (4, 200)])
def test_tiny_frames_track_or_refuse_in_one_line(name: str, shape: tuple[int, int]) -> None:
    """Frames a few pixels across: the correlation filters track; OpenCV may refuse with a BadBoxError."""
    h, w = shape
    frame = np.random.default_rng(1).integers(0, 256, (h, w, 3), dtype=np.uint8)
    tracker = adtrack.create(name)
    try:
        tracker.init(frame, (0, 0, w, h))
    except BadBoxError as exc:
        assert name.startswith("opencv_") and "cannot start" in str(exc) and "\n" not in str(exc)
        return
    for _ in range(2):
        assert_good_box(tracker.update(frame))


def test_missing_frame_in_a_numbered_run_is_warned_about(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    from adtrack.datasets import DatasetWarning, missing_frame_numbers

    root = make_otb(tmp_path / "Set", {"gappy": 8, "whole": 4}, {"gappy": "11,11,12,12\n" * 6})
    (root / "gappy" / "img" / "0003.jpg").unlink()
    (root / "gappy" / "img" / "0005.jpg").unlink()
    with pytest.warns(
        DatasetWarning, match=r"sequence gappy: frame files numbered 3, 5 are missing"
    ) as record:
        dataset = load_dataset(root)
    assert len(record) == 1
    assert dataset["gappy"].metadata["missing_frame_numbers"] == [3, 5]
    assert "missing_frame_numbers" not in dataset["whole"].metadata
    code, _, err = run_cli(
        capfd,
        "eval",
        str(root),
        "--trackers",
        "opencv_mosse",
        "--results",
        str(tmp_path / "r"),
        "--no-progress",
    )
    assert code == 0
    assert "adtrack: warning: sequence gappy: frame files numbered 3, 5 are missing" in err

    names = [Path(f"img{i:05d}.png") for i in (7, 8, 9, 12)]
    assert missing_frame_numbers(names) == [10, 11]
    assert missing_frame_numbers([Path("a.jpg"), Path("b.jpg")]) == []  # not numbered: nothing to judge
    assert missing_frame_numbers([Path("2.jpg"), Path("1.jpg")]) == []
    assert missing_frame_numbers([Path("1.jpg"), Path("1000000000.jpg")], limit=3) == [2, 3, 4]
