"""get_pixels / mexResize port: MATLAB indices, replicate padding, interpolation choice."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from adtrack.cf import crop, crop_indices, extract_patch, matlab_round, mex_resize


def _image(h: int = 20, w: int = 30) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.integers(0, 256, size=(h, w, 3), dtype=np.uint8)


def test_crop_indices_follow_matlab_formula() -> None:
    # MATLAB: floor(10.7) + (1:4) - floor(4/2) = 9,10,11,12 (1-based) -> 8..11 0-based
    np.testing.assert_array_equal(crop_indices(10.7, 4, 100), [8, 9, 10, 11])
    # odd size: floor(5) + (1:3) - 1 = 5,6,7 -> 4,5,6
    np.testing.assert_array_equal(crop_indices(5.0, 3, 100), [4, 5, 6])


def test_crop_inside_matches_slice_and_border_replicates() -> None:
    im = _image()
    patch = crop(im, (10.2, 15.9), (4, 6))  # rows 8..11 (1-based 9..12) -> 0-based 8..11
    np.testing.assert_array_equal(patch, im[8:12, 12:18])
    edge = crop(im, (1, 1), (5, 5))  # 1-based rows 0..4 -> clamped to 1,1,2,3,4
    np.testing.assert_array_equal(edge[:, 0], im[[0, 0, 1, 2, 3], 0])
    np.testing.assert_array_equal(edge[0, :], im[0, [0, 0, 1, 2, 3]])
    far = crop(im, (100, 100), (3, 3))
    assert np.all(far == im[-1, -1])


def test_tiny_size_becomes_two() -> None:
    assert crop(_image(), (5, 5), (0, -3)).shape[:2] == (2, 2)


def test_mex_resize_interpolation_rule() -> None:
    im = _image(40, 40)
    up = mex_resize(im[:20, :20], (30, 30))  # new width 30 > old height 20: linear
    np.testing.assert_array_equal(up, cv2.resize(np.ascontiguousarray(im[:20, :20]), (30, 30),
                                                 interpolation=cv2.INTER_LINEAR))
    down = mex_resize(im, (10, 10))
    np.testing.assert_array_equal(down, cv2.resize(im, (10, 10), interpolation=cv2.INTER_AREA))
    # the reference compares the new width with the old height: 10x40 -> 12x8 is "shrinking" (8 <= 10)
    # and 10x40 -> 12x11 "zooming" (11 > 10), whatever the other dimensions do
    wide = np.ascontiguousarray(im[:10, :40])
    np.testing.assert_array_equal(mex_resize(wide, (12, 8)),
                                  cv2.resize(wide, (8, 12), interpolation=cv2.INTER_AREA))
    np.testing.assert_array_equal(mex_resize(wide, (12, 11)),
                                  cv2.resize(wide, (11, 12), interpolation=cv2.INTER_LINEAR))


def test_extract_patch_shape_dtype_and_single_channel() -> None:
    im = _image(50, 60)
    p = extract_patch(im, (25, 30), (33, 33), (20, 20))
    assert p.shape == (20, 20, 3) and p.dtype == np.uint8 and p.flags.c_contiguous
    g = extract_patch(im[:, :, :1], (25, 30), (8, 8), (16, 16))
    assert g.shape == (16, 16, 1)
    same = extract_patch(im, (25, 30), (10, 12), (10, 12))
    np.testing.assert_array_equal(same, im[20:30, 24:36])


@pytest.mark.parametrize(("x", "expected"), [(0.5, 1.0), (1.5, 2.0), (2.5, 3.0), (-0.5, -1.0), (2.4, 2.0)])
def test_matlab_round_halves_away_from_zero(x: float, expected: float) -> None:
    assert matlab_round(x) == expected
