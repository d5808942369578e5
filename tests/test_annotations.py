"""Box-file parsing and the atomic 1-based result writer."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adtrack.datasets.annotations import (
    format_boxes,
    parse_boxes,
    polygon_to_bbox,
    read_boxes,
    read_result_file,
    write_boxes,
)
from adtrack.errors import AnnotationError


@pytest.mark.parametrize("sep", [",", "\t", " ", ";", ", ", "  \t"])
def test_separators(sep: str) -> None:
    text = f"1{sep}2{sep}3{sep}4\n5.5{sep}6{sep}7{sep}8\n"
    np.testing.assert_array_equal(parse_boxes(text), [[1, 2, 3, 4], [5.5, 6, 7, 8]])


def test_blank_lines_trailing_delimiters_crlf_and_bom() -> None:
    text = "\ufeff1,2,3,4,\r\n\r\n  \n5,6,7,8;\n9\t10\t11\t12\t\n\n"
    boxes = parse_boxes(text)
    assert boxes.shape == (3, 4) and boxes.dtype == np.float64
    np.testing.assert_array_equal(boxes[2], [9, 10, 11, 12])


def test_nan_rows_are_kept() -> None:
    boxes = parse_boxes("1,2,3,4\nNaN,NaN,NaN,NaN\nnan,nan,nan,nan\n5,6,7,8\n")
    assert boxes.shape == (4, 4)
    assert np.isnan(boxes[1]).all() and np.isnan(boxes[2]).all()
    assert np.isfinite(boxes[[0, 3]]).all()


def test_vot_polygon_becomes_axis_aligned_box() -> None:
    # The first row of VOT2015 ball1: 0-based polygon, bbox (492, 417, 47, 46).
    boxes = parse_boxes("492.000,463.000,539.000,463.000,539.000,417.000,492.000,417.000\n1,2,3,4\n")
    np.testing.assert_allclose(boxes[0], [492, 417, 47, 46])
    np.testing.assert_array_equal(boxes[1], [1, 2, 3, 4])
    rotated = polygon_to_bbox(np.array([10, 0, 20, 10, 10, 20, 0, 10], float))
    np.testing.assert_allclose(rotated, [[0, 0, 20, 20]])


def test_vot_rle_mask() -> None:
    # 4x3 mask at offset (10, 20): rows 1-2, columns 1-2 are foreground.
    # row-major: 0000 / 0110 / 0110 -> runs 5 zeros, 2 ones, 2 zeros, 2 ones, 1 zero
    boxes = parse_boxes("m10,20,4,3,5,2,2,2,1\nm0,0,2,2,4\n")
    np.testing.assert_array_equal(boxes[0], [11, 21, 2, 2])
    assert np.isnan(boxes[1]).all()  # empty mask: target absent


def test_non_number_names_file_and_line(tmp_path) -> None:
    path = tmp_path / "groundtruth_rect.txt"
    path.write_text("1,2,3,4\n\n5,6,x7,8\n")
    with pytest.raises(AnnotationError) as info:
        read_boxes(path)
    message = str(info.value)
    assert str(path) in message and ":3:" in message and "x7" in message
    assert "\n" not in message


@pytest.mark.parametrize(
    ("text", "needle"),
    [("1,2,3\n", "3 values"), ("1,2,3,4,5,6\n", "6 values"), ("1,2,inf,4\n", "infinite"), ("mfoo\n", "mask")],
)
def test_bad_rows(text: str, needle: str) -> None:
    with pytest.raises(AnnotationError, match=needle) as info:
        parse_boxes("0,0,1,1\n" + text, source="gt.txt")
    assert "gt.txt:2:" in str(info.value)


def test_missing_and_binary_files(tmp_path) -> None:
    with pytest.raises(AnnotationError, match="does not exist"):
        read_boxes(tmp_path / "nope.txt")
    binary = tmp_path / "bin.txt"
    binary.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(AnnotationError, match="bin.txt"):
        read_boxes(binary)


def test_empty_file_gives_no_rows(tmp_path) -> None:
    path = tmp_path / "empty.txt"
    path.write_text("\n\n")
    assert read_boxes(path).shape == (0, 4)


def test_writer_is_one_based_and_round_trips(tmp_path) -> None:
    boxes0 = np.array([[0.0, 0.0, 10.0, 20.0], [np.nan] * 4, [12.25, 3.5, 4.125, 5.0]])
    path = write_boxes(tmp_path / "out" / "seq.txt", boxes0)
    lines = path.read_text().splitlines()
    assert lines == ["1,1,10,20", "NaN,NaN,NaN,NaN", "13.25,4.5,4.125,5"]
    np.testing.assert_array_equal(read_result_file(path), boxes0)
    np.testing.assert_array_equal(read_boxes(path)[0], [1, 1, 10, 20])
    raw = write_boxes(tmp_path / "raw.txt", boxes0, zero_based=False)
    np.testing.assert_array_equal(read_boxes(raw), boxes0)


def test_writer_replaces_atomically_and_leaves_no_temp(tmp_path) -> None:
    path = tmp_path / "seq.txt"
    path.write_text("old\n")
    write_boxes(path, np.array([[1.0, 2.0, 3.0, 4.0]]))
    assert path.read_text() == "2,3,3,4\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seq.txt"]
    with pytest.raises(AnnotationError, match="shape"):
        write_boxes(path, np.zeros((3, 5)))
    assert path.read_text() == "2,3,3,4\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seq.txt"]


def test_format_trims_zeros_and_negative_zero() -> None:
    assert format_boxes(np.array([[-0.00001, 1.5, 100.0, 2.00004]])) == "0,1.5,100,2\n"


finite = st.floats(min_value=-5000, max_value=5000, allow_nan=False, width=32)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(finite, finite, finite, finite), min_size=1, max_size=20))
def test_round_trip_property(rows) -> None:
    boxes = np.round(np.asarray(rows, dtype=np.float64), 4)
    back = parse_boxes(format_boxes(boxes))
    np.testing.assert_allclose(back, boxes, atol=1e-9)
