"""Fuzzing (hypothesis) of the annotation parser, the frame conversion and the image decoder.

Run with ``--hypothesis-show-statistics`` to see how many cases each test ran, and with
``ADTRACK_FUZZ_SCALE=N`` for N times as many.
"""

from __future__ import annotations

import functools
import math
import os
import re
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from adtrack.datasets.annotations import parse_boxes, read_boxes
from adtrack.datasets.sequence import read_frame
from adtrack.errors import AnnotationError, BadFrameError
from adtrack.frames import as_rgb_uint8

# ADTRACK_FUZZ_SCALE=20 multiplies every example count, for a longer fuzzing campaign than CI's.
SCALE = max(1, int(os.environ.get("ADTRACK_FUZZ_SCALE", "1")))


def fuzz(examples: int) -> settings:
    return settings(
        max_examples=examples * SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow]
    )


SOURCE = "fuzz/groundtruth_rect.txt"
_LINE_BREAK = re.compile(r"\r\n|\r|\n")


def editor_lines(text: str) -> list[str]:
    """Lines as an editor numbers them: only CR, LF and CRLF end a line."""
    return _LINE_BREAK.split(text)


def check_parse(text: str) -> np.ndarray | None:
    """The parser's contract: an (N, 4) float64 array without inf, or a one-line AnnotationError that
    names the source and a real line number. Anything else (another exception) fails the test."""
    try:
        boxes = parse_boxes(text, source=SOURCE)
    except AnnotationError as exc:
        message = str(exc)
        match = re.match(rf"{re.escape(SOURCE)}:(\d+): \S", message)
        assert match, message
        assert 1 <= int(match.group(1)) <= len(editor_lines(text)), (message, text)
        assert "\n" not in message and "\r" not in message
        event("AnnotationError")
        return None
    assert isinstance(boxes, np.ndarray) and boxes.dtype == np.float64
    assert boxes.ndim == 2 and boxes.shape[1] == 4
    assert not np.isinf(boxes).any()
    event("parsed")
    return boxes


# --- the annotation parser -----------------------------------------------------------------------

ANNOTATION_ALPHABET = st.sampled_from(
    list("0123456789") * 4
    + list(".,;-+eE \t\n\r")
    + [
        "nan",
        "NaN",
        "inf",
        "-inf",
        "1e999",
        "m",
        "M",
        "x",
        "\ufeff",
        "\x0c",
        "\x0b",
        "\x85",
        "\u2028",
        "\u00a0",
        "\x00",
        ",,",
        "\r\n",
        "1,2,3,4\n",
        "0,0,-1,5\n",
        "m0,0,3,2,1,2,3\n",
    ]
)


@fuzz(1500)
@given(st.lists(ANNOTATION_ALPHABET, max_size=60).map("".join))
def test_parser_never_fails_other_than_with_a_line_numbered_error(text: str) -> None:
    check_parse(text)


@fuzz(300)
@given(st.text(max_size=200))
def test_parser_on_arbitrary_unicode(text: str) -> None:
    check_parse(text)


finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
rows = st.lists(st.one_of(st.tuples(finite, finite, finite, finite), st.just((math.nan,) * 4)), max_size=12)
separator = st.sampled_from([",", "\t", " ", ";", ", ", " ,\t", "  "])
line_end = st.sampled_from(["\n", "\r\n", "\r"])
trailing = st.sampled_from(["", ",", "\t", " ", ";", ",\t "])
nan_spelling = st.sampled_from(["NaN", "nan", "NAN", "-nan"])


@fuzz(400)
@given(
    rows, separator, line_end, trailing, nan_spelling, st.lists(st.integers(0, 12), max_size=4), st.booleans()
)
def test_messy_but_valid_files_parse_exactly(data, sep, end, trail, nan, blanks, bom) -> None:
    lines = [sep.join(nan if math.isnan(v) else repr(v) for v in row) + trail for row in data]
    for position in sorted(blanks, reverse=True):  # blank and whitespace-only lines anywhere
        lines.insert(min(position, len(lines)), " \t" if position % 2 else "")
    text = ("\ufeff" if bom else "") + end.join(lines) + (end if data else "")
    parsed = check_parse(text)
    assert parsed is not None
    expected = np.asarray(data, dtype=np.float64).reshape(-1, 4)
    np.testing.assert_array_equal(parsed, expected)


@fuzz(300)
@given(
    st.lists(st.tuples(finite, finite, finite, finite), min_size=1, max_size=8),
    st.data(),
    st.sampled_from(["x", "1.2.3", "--1", "1e", "0x1F", "#", "N/A", "NaN?", "1,2", "١"]),
)
def test_a_bad_token_is_reported_at_its_line(data, draw, bad) -> None:
    lines = [",".join(repr(v) for v in row) for row in data]
    row = draw.draw(st.integers(0, len(lines) - 1))
    column = draw.draw(st.integers(0, 3))
    values = lines[row].split(",")
    values[column] = bad
    lines[row] = ",".join(values)
    text = "\n".join(lines) + "\n"
    if bad == "1,2":  # five values on that line
        expected = f"{SOURCE}:{row + 1}: 5 values"
    elif bad == "١":  # Arabic-Indic digit one: Python's float() accepts it, so the row parses
        assert check_parse(text) is not None
        return
    else:
        expected = f"{SOURCE}:{row + 1}: {bad!r} is not a number"
    with pytest.raises(AnnotationError) as info:
        parse_boxes(text, source=SOURCE)
    assert str(info.value).startswith(expected), str(info.value)


@fuzz(200)
@given(
    st.integers(0, 40),
    st.integers(0, 40),
    st.integers(0, 12),
    st.integers(0, 12),
    st.lists(st.integers(0, 30), max_size=10),
)
def test_vot_mask_lines_match_the_decoded_mask(ox, oy, width, height, runs) -> None:
    text = "m" + ",".join(str(v) for v in (ox, oy, width, height, *runs)) + "\n"
    parsed = check_parse(text)
    if sum(runs) > width * height:
        assert parsed is None
        return
    flat = np.zeros(width * height, dtype=bool)
    position, value = 0, False
    for run in runs:
        flat[position : position + run] = value
        position += run
        value = not value
    mask = flat.reshape(height, width) if width and height else np.zeros((0, 0), bool)
    assert parsed is not None and parsed.shape == (1, 4)
    if not mask.any():
        assert np.isnan(parsed).all()
        return
    ys, xs = np.nonzero(mask)
    expected = [ox + xs.min(), oy + ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1]
    np.testing.assert_array_equal(parsed[0], expected)


@fuzz(200)
@given(st.lists(st.integers(-(2**70), 2**70) | st.integers(0, 50), min_size=0, max_size=8))
def test_vot_mask_lines_with_any_integers(values) -> None:
    check_parse("m" + ",".join(map(str, values)) + "\n")


@fuzz(30)
@given(st.integers(10**5, 10**7), st.integers(10**5, 10**7), st.integers(1, 10**9))
def test_huge_vot_mask_runs_do_not_blow_up(width, height, run) -> None:
    """A mask line with a run of up to 1e9 pixels is decoded arithmetically, not by listing pixels."""
    run = min(run, width * height - 1)
    parsed = check_parse(f"m0,0,{width},{height},1,{run}\n")
    assert parsed is not None
    rows_spanned = run > width - 1
    expected_w = width if rows_spanned else run
    expected_h = (1 + run - 1) // width + 1 if rows_spanned else 1
    np.testing.assert_array_equal(parsed[0], [0 if rows_spanned else 1, 0, expected_w, expected_h])


@fuzz(100)
@given(st.binary(max_size=300))
def test_read_boxes_on_random_bytes(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "gt.txt"
        path.write_bytes(data)
        try:
            boxes = read_boxes(path)
        except AnnotationError as exc:
            assert str(path) in str(exc) and "\n" not in str(exc)
            return
        assert boxes.ndim == 2 and boxes.shape[1] == 4


# --- frame conversion ---------------------------------------------------------------------------

DTYPES = [
    np.uint8,
    np.uint16,
    np.uint32,
    np.uint64,
    np.int8,
    np.int16,
    np.int32,
    np.int64,
    np.float16,
    np.float32,
    np.float64,
    np.bool_,
    np.complex64,
]


@st.composite
def frames(draw: st.DrawFn) -> np.ndarray:
    dtype = np.dtype(draw(st.sampled_from(DTYPES)))
    if dtype.itemsize > 1 and dtype.kind != "b" and draw(st.booleans()):
        dtype = dtype.newbyteorder()  # e.g. big-endian 16-bit frames from FITS or TIFF readers
    ndim = draw(st.sampled_from([0, 1, 2, 3, 3, 3, 4]))
    if ndim == 3:
        shape = (draw(st.integers(0, 7)), draw(st.integers(0, 7)), draw(st.sampled_from([1, 2, 3, 3, 4, 5])))
    else:
        shape = tuple(draw(st.integers(0, 6)) for _ in range(ndim))
    if dtype.kind == "f":
        elements = st.floats(-0.5, 1.5, width=dtype.itemsize * 8) | st.sampled_from(
            [np.nan, np.inf, 0.0, 1.0]
        )
    else:
        elements = None
    arr = draw(hnp.arrays(dtype, shape, elements=elements))
    if ndim >= 2 and draw(st.booleans()):
        arr = np.asfortranarray(arr) if draw(st.booleans()) else arr[::-1, ::2]  # non-contiguous layouts
    return arr


def expected_rgb(arr: np.ndarray) -> np.ndarray:
    """The documented conversion, written independently: channels first, then the value mapping."""
    a = arr[:, :, 0] if arr.ndim == 3 and arr.shape[2] == 1 else arr
    a = np.stack([a] * 3, axis=2) if a.ndim == 2 else a[:, :, :3]
    if a.dtype == np.uint8:
        return a
    if a.dtype.kind == "u" and a.dtype.itemsize == 2:
        return np.floor(a.astype(np.float64) * 255.0 / 65535.0 + 0.5).astype(np.uint8)
    if a.dtype == np.bool_:
        return np.where(a, 255, 0).astype(np.uint8)
    if a.dtype.kind == "f":
        return np.floor(np.clip(a.astype(np.float64), 0, 1) * 255.0 + 0.5).astype(np.uint8)
    return np.clip(a.astype(np.float64), 0, 255).astype(np.uint8)


@fuzz(1500)
@given(frames())
def test_frame_conversion_contract(arr: np.ndarray) -> None:
    before = arr.copy()
    convertible_shape = arr.ndim == 2 or (arr.ndim == 3 and arr.shape[2] in (1, 3, 4))
    non_empty = arr.ndim >= 2 and arr.shape[0] > 0 and arr.shape[1] > 0
    used = arr[:, :, :3] if arr.ndim == 3 else arr  # alpha is dropped, so NaN there does not matter
    finite = arr.dtype.kind != "f" or bool(np.all(np.isfinite(used)))
    ok = convertible_shape and non_empty and finite and arr.dtype.kind in "uifb"
    try:
        out = as_rgb_uint8(arr)
    except BadFrameError as exc:
        assert not ok, f"{arr.dtype} {arr.shape} rejected: {exc}"
        assert "\n" not in str(exc)
        event("BadFrameError")
        return
    assert ok, f"{arr.dtype} {arr.shape} accepted"
    event(f"converted {arr.dtype}")
    assert out.dtype == np.uint8 and out.shape == (arr.shape[0], arr.shape[1], 3)
    assert out.flags.c_contiguous
    # float32 rounding may move a value exactly on a .5 boundary by one level
    diff = np.abs(out.astype(int) - expected_rgb(arr).astype(int))
    assert diff.max(initial=0) <= (
        1 if arr.dtype.kind == "f" or (arr.dtype.kind == "u" and arr.dtype.itemsize == 2) else 0
    )
    np.testing.assert_array_equal(arr, before)  # the caller's frame is never modified


@fuzz(200)
@given(st.data())
def test_uint16_and_uint8_conversions_agree_exactly(data) -> None:
    rgb = data.draw(hnp.arrays(np.uint8, (data.draw(st.integers(1, 6)), data.draw(st.integers(1, 6)), 3)))
    np.testing.assert_array_equal(as_rgb_uint8(rgb.astype(np.uint16) * 257), rgb)
    np.testing.assert_array_equal(as_rgb_uint8(rgb.astype(np.float64) / 255.0), rgb)
    np.testing.assert_array_equal(as_rgb_uint8(np.dstack([rgb, rgb[:, :, :1]])), rgb)
    gray = rgb[:, :, 0]
    np.testing.assert_array_equal(as_rgb_uint8(gray), np.dstack([gray] * 3))


# --- image decoding -----------------------------------------------------------------------------


def _jpeg_bytes() -> bytes:
    rng = np.random.default_rng(0)
    image = cv2.GaussianBlur(rng.integers(0, 256, (24, 32, 3), dtype=np.uint8), (5, 5), 0)
    ok, buffer = cv2.imencode(".jpg", image)
    assert ok
    return buffer.tobytes()


JPEG = _jpeg_bytes()


@fuzz(200)
@given(
    st.one_of(
        st.binary(max_size=400),
        st.integers(0, len(JPEG) - 1).map(lambda n: JPEG[:n]),  # truncated
        st.lists(st.tuples(st.integers(0, len(JPEG) - 1), st.integers(0, 255)), min_size=1, max_size=20).map(
            lambda edits: bytes(_apply(JPEG, edits))  # corrupted bytes
        ),
    )
)
def test_decoding_damaged_images(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "0001.jpg"
        path.write_bytes(data)
        try:
            frame = read_frame(path)
        except BadFrameError as exc:
            assert str(path) in str(exc) and "\n" not in str(exc)
            event("BadFrameError")
            return
        event("decoded")
        assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


def _apply(data: bytes, edits: list[tuple[int, int]]) -> bytearray:
    out = bytearray(data)
    for position, value in edits:
        out[position] = value
    return out


@functools.lru_cache(maxsize=1)
def _avi_bytes() -> bytes:
    """Built on first use, not at import: FFmpeg fixes its log level when first used in a process, and
    the CLI tests expect ``quiet_video_backend`` to have set it first."""
    from adtrack.video import quiet_video_backend

    quiet_video_backend()
    rng = np.random.default_rng(1)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "clip.avi"
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (64, 48))
        assert writer.isOpened()
        for _ in range(12):
            writer.write(cv2.GaussianBlur(rng.integers(0, 256, (48, 64, 3), dtype=np.uint8), (5, 5), 0))
        writer.release()
        return path.read_bytes()


@fuzz(150)
@given(
    st.lists(st.tuples(st.floats(0, 1, exclude_max=True), st.integers(0, 255)), max_size=30),
    st.one_of(st.just(1.0), st.floats(0, 1)),  # untruncated, or cut anywhere
    st.booleans(),
)
def test_reading_damaged_videos(edits, keep, skip_bad_frames) -> None:
    """A corrupted or truncated video yields RGB frames, or stops with a one-line AdtrackError (never a
    BadFrameError when undecodable frames are to be skipped)."""
    from adtrack.errors import AdtrackError
    from adtrack.video import open_source

    avi = _avi_bytes()
    data = bytes(_apply(avi, [(int(at * len(avi)), value) for at, value in edits]))[: int(keep * len(avi))]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "clip.avi"
        path.write_bytes(data)
        skipped: list[int] = []
        try:
            source = open_source(
                path, skip_bad_frames=skip_bad_frames, on_skip=lambda i, m: skipped.append(i)
            )
            with source:
                indices = []
                for index, frame in source:
                    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
                    indices.append(index)
        except AdtrackError as exc:
            assert "\n" not in str(exc)
            assert not (skip_bad_frames and isinstance(exc, BadFrameError)), exc
            event(type(exc).__name__)
            return
        event("read")
        assert indices == sorted(indices) and not set(indices) & set(skipped)
