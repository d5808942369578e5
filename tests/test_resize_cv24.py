"""The OpenCV 2.4.2 resize port against a plain numpy transcription of the 2.4.2 formulas."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from adtrack.cf.resize_cv24 import resize_cv24, resize_cv24_crop, resize_cv24_many
from adtrack.cf.sampling import extract_patch, mex_resize

F32 = np.float32


def _ref_area(src: np.ndarray, dh: int, dw: int) -> np.ndarray:
    """resizeArea_<uchar, float>: weights holding the cell area, one pass over the source rows."""
    sh, sw, cn = src.shape
    sx_, sy_ = 1.0 / (dw / sw), 1.0 / (dh / sh)
    scale = 1.0 / (sx_ * sy_)
    table = []
    for dx in range(dw):
        f1, f2 = dx * sx_, dx * sx_ + sx_
        a, b = min(math.ceil(f1), sw - 1), min(math.floor(f2), sw - 1)
        if a > f1:
            table.append((dx, a - 1, F32((a - f1) * scale)))
        table += [(dx, s, F32(scale)) for s in range(a, b)]
        if f2 - b > 1e-3:
            table.append((dx, b, F32((f2 - b) * scale)))
    out = np.zeros((dh, dw, cn), np.uint8)
    buf = np.zeros((dw, cn), F32)
    acc = np.zeros((dw, cn), F32)
    fy = F32(sh) / F32(dh)
    cur = 0
    for sy in range(sh):
        for dx, s, w in table:
            buf[dx] = buf[dx] + src[sy, s].astype(F32) * w
        edge = F32(cur + 1) * fy
        if edge <= sy + 1 or sy == sh - 1:
            beta = max(F32(sy + 1) - edge, F32(0))
            if cur < dh:
                if abs(beta) < 1e-3:
                    out[cur] = np.clip(np.rint(acc + buf), 0, 255)
                    acc[:] = 0
                else:
                    out[cur] = np.clip(np.rint(acc + buf * (F32(1) - beta)), 0, 255)
                    acc = buf * beta
            cur += 1
        else:
            acc = acc + buf
        buf = np.zeros((dw, cn), F32)
    return out


def _ref_linear_axis(s_len: int, d_len: int, clamp: bool, area_mode: bool = False
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    inv = d_len / s_len
    scale = 1.0 / inv
    ofs, w0, w1, limit = [], [], [], d_len
    for d in range(d_len):
        if area_mode:  # INTER_AREA with an enlarged axis: bilinear with area-style coefficients
            s = math.floor(d * scale)
            f = F32((d + 1) - (s + 1) * inv)
            f = F32(0) if f <= 0 else F32(f - F32(math.floor(f)))
        else:
            f = F32((d + 0.5) * scale - 0.5)
            s = math.floor(f)
            f = F32(f - F32(s))
        if clamp:
            if s < 0:
                f, s = F32(0), 0
            if s + 1 >= s_len:
                limit = min(limit, d)
                if s >= s_len - 1:
                    f, s = F32(0), s_len - 1
        ofs.append(s)
        w0.append(int(np.rint((F32(1) - f) * F32(2048))))
        w1.append(int(np.rint(f * F32(2048))))
    return np.array(ofs), np.array(w0), np.array(w1), limit


def _ref_linear(src: np.ndarray, dh: int, dw: int, area_mode: bool = False) -> np.ndarray:
    """resizeGeneric_ uint8 bilinear: exact integer rows, then the SSE2 ``mulhi`` approximation on
    16- and 4-wide blocks and the exact scalar rounding on the rest of each row."""
    sh, sw, cn = src.shape
    xo, a0, a1, xmax = _ref_linear_axis(sw, dw, True, area_mode)
    yo, b0, b1, _ = _ref_linear_axis(sh, dh, False, area_mode)
    s = src.astype(np.int64)
    right = np.minimum(xo + 1, sw - 1)
    h = s[:, xo] * a0[None, :, None] + s[:, right] * a1[None, :, None]
    h[:, xmax:] = s[:, xo[xmax:]] * 2048
    h = h.reshape(sh, -1)
    width = dw * cn
    vec = (width // 16) * 16
    while vec <= width - 4:
        vec += 4
    out = np.empty((dh, width), np.int64)
    for dy in range(dh):
        h0, h1 = h[min(max(yo[dy], 0), sh - 1)], h[min(max(yo[dy] + 1, 0), sh - 1)]
        simd = ((((h0 >> 4) * b0[dy]) >> 16) + (((h1 >> 4) * b1[dy]) >> 16) + 2) >> 2
        exact = (h0 * b0[dy] + h1 * b1[dy] + (1 << 21)) >> 22
        out[dy] = np.where(np.arange(width) < vec, simd, exact)
    return np.clip(out, 0, 255).astype(np.uint8).reshape(dh, dw, cn)


def _image(rng: np.random.Generator, h: int, w: int, cn: int = 3) -> np.ndarray:
    return cv2.GaussianBlur(rng.integers(0, 256, (h, w, cn), dtype=np.uint8), (5, 5), 1.2).reshape(h, w, cn)


@pytest.mark.parametrize("seed", range(6))
def test_area_decimation_matches_the_242_formulas(seed: int) -> None:
    rng = np.random.default_rng(seed)
    sh, sw = (int(v) for v in rng.integers(20, 90, 2))
    dh, dw = int(sh / rng.uniform(1.05, 2.6)), int(sw / rng.uniform(1.05, 2.6))
    img = _image(rng, sh, sw, 3 if seed % 2 else 1)
    np.testing.assert_array_equal(resize_cv24(img, (dh, dw), area=True), _ref_area(img, dh, dw))


@pytest.mark.parametrize("seed", range(6))
def test_bilinear_zoom_matches_the_242_formulas(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    sh, sw = (int(v) for v in rng.integers(10, 90, 2))
    dh, dw = int(sh * rng.uniform(1.0, 1.6)) + 1, int(sw * rng.uniform(1.0, 1.6)) + 1
    img = _image(rng, sh, sw, 3 if seed % 2 else 1)
    np.testing.assert_array_equal(resize_cv24(img, (dh, dw), area=False), _ref_linear(img, dh, dw))


@pytest.mark.parametrize("shape_in, shape_out",
                         [((60, 20), (30, 41)), ((23, 70), (50, 35)), ((45, 17), (45, 30))])
def test_area_with_an_enlarged_axis_uses_area_style_bilinear(shape_in: tuple, shape_out: tuple) -> None:
    img = _image(np.random.default_rng(sum(shape_in)), *shape_in)
    np.testing.assert_array_equal(resize_cv24(img, shape_out, area=True), _ref_linear(img, *shape_out, True))


def test_integer_area_rounds_half_to_even_unlike_current_opencv() -> None:
    # 2x2 blocks summing to 10 and 6: 2.4.2 gives round(2.5) = 2 and round(1.5) = 2;
    # OpenCV >= 3 computes (sum + 2) >> 2 = 3 and 2.
    img = np.array([[1, 3, 1, 1], [3, 3, 1, 3]], np.uint8)[:, :, None].repeat(3, axis=2)
    ours = resize_cv24(img, (1, 2), area=True)
    assert ours[0, :, 0].tolist() == [2, 2]
    assert cv2.resize(img, (2, 1), interpolation=cv2.INTER_AREA)[0, :, 0].tolist() == [3, 2]


def test_constant_images_stay_constant_and_layouts_are_kept() -> None:
    flat = np.full((37, 53, 3), 201, np.uint8)
    for size, area in (((20, 31), True), ((50, 70), False), ((37, 26), True), ((74, 106), False)):
        assert (resize_cv24(flat, size, area) == 201).all()
    gray = np.arange(30 * 40, dtype=np.uint8).reshape(30, 40)
    assert resize_cv24(gray, (17, 23), area=True).shape == (17, 23)
    with pytest.raises(ValueError, match="uint8"):
        resize_cv24(gray.astype(np.float32), (10, 10), area=True)
    with pytest.raises(ValueError, match="cannot resize"):
        resize_cv24(gray, (0, 10), area=True)


def test_crop_views_batches_and_mex_resize_agree() -> None:
    rng = np.random.default_rng(7)
    frame = _image(rng, 120, 160)
    view = frame[13:13 + 61, 20:20 + 47]
    np.testing.assert_array_equal(resize_cv24(view, (40, 33), True), resize_cv24(view.copy(), (40, 33), True))
    # mexResize 'auto': new width 70 > old height 61 zooms (bilinear), otherwise area
    np.testing.assert_array_equal(mex_resize(view, (70, 70), backend="opencv24"), _ref_linear(view, 70, 70))
    np.testing.assert_array_equal(mex_resize(view, (30, 25), backend="opencv24"), _ref_area(view, 30, 25))
    sizes = np.array([[61, 47], [40, 40], [20, 30]])
    tops, lefts = np.array([13, 0, 50]), np.array([20, 5, 100])
    area = np.array([True, False, False])
    out = np.zeros((3, 36, 36, 3), np.uint8)
    resize_cv24_many(frame, tops, lefts, sizes, area, np.array([True, True, False]), out)
    np.testing.assert_array_equal(out[0], resize_cv24(view, (36, 36), True))
    np.testing.assert_array_equal(out[1], resize_cv24(frame[0:40, 5:45], (36, 36), False))
    assert not out[2].any()


def _clamped_crop(frame: np.ndarray, top: int, left: int, h: int, w: int) -> np.ndarray:
    ys = np.clip(np.arange(top, top + h), 0, frame.shape[0] - 1)
    xs = np.clip(np.arange(left, left + w), 0, frame.shape[1] - 1)
    return frame[ys][:, xs]


@pytest.mark.parametrize("cn", [3, 1])
def test_many_replicates_crops_past_the_border(cn: int) -> None:
    rng = np.random.default_rng(11 + cn)
    frame = _image(rng, 50, 70, 3)
    base = frame if cn == 3 else frame[:, :, :1]  # a channel slice: read in place, pixel stride 3
    # (top, left, h, w): across each border, a corner, past the frame entirely, and inside
    crops = [(-9, 10, 41, 37), (20, -15, 43, 40), (30, 50, 39, 41), (-20, -30, 44, 47), (60, 80, 40, 42),
             (-50, 20, 30, 30), (5, 5, 36, 36), (-4, 40, 72, 72), (10, -6, 20, 18), (40, 60, 33, 35)]
    tops, lefts = np.array([c[0] for c in crops]), np.array([c[1] for c in crops])
    sizes = np.array([c[2:] for c in crops])
    dh = dw = 36
    area = dw <= sizes[:, 0]
    out = np.zeros((len(crops), dh, dw, cn), np.uint8)
    resize_cv24_many(base, tops, lefts, sizes, area, np.ones(len(crops), bool), out)
    for i, (top, left, h, w) in enumerate(crops):
        patch = np.ascontiguousarray(_clamped_crop(base, top, left, h, w))
        if (h, w) == (dh, dw):
            expected = patch
        elif area[i] and h >= dh and w >= dw and (h % dh or w % dw):
            expected = _ref_area(patch, dh, dw)
        elif area[i] and h >= dh and w >= dw:  # integer factors: block means, half to even
            ky, kx = h // dh, w // dw
            sums = patch.reshape(dh, ky, dw, kx, cn).sum(axis=(1, 3), dtype=np.int64).astype(F32)
            expected = np.clip(np.rint(sums * (F32(1) / F32(ky * kx))), 0, 255).astype(np.uint8)
        else:
            expected = _ref_linear(patch, dh, dw, area_mode=bool(area[i]))
        np.testing.assert_array_equal(out[i], expected, err_msg=str(crops[i]))
        np.testing.assert_array_equal(out[i], resize_cv24(patch, (dh, dw), bool(area[i])))


@pytest.mark.parametrize(("shape_in", "shape_out"),
                         [((61, 83), (20, 24)), ((90, 70), (25, 19)), ((40, 40), (40, 37)),
                          ((300, 290), (37, 41)), ((190, 270), (27, 20)), ((131, 47), (12, 11))])
def test_area_long_runs_and_unit_axis(shape_in: tuple, shape_out: tuple) -> None:
    # factors above 3 (runs of 5 to 14 source pixels per output pixel) and an axis kept at scale 1
    rng = np.random.default_rng(sum(shape_out))
    for cn in (3, 1):
        img = _image(rng, *shape_in, cn)
        np.testing.assert_array_equal(resize_cv24(img, shape_out, area=True), _ref_area(img, *shape_out))


def test_many_rejects_bad_output_and_sizes() -> None:
    frame = np.zeros((20, 20, 3), np.uint8)
    one = np.array([0])
    with pytest.raises(ValueError, match="out"):
        resize_cv24_many(frame, one, one, np.array([[10, 10]]), np.array([True]), np.array([True]),
                         np.zeros((1, 5, 5, 1), np.uint8))
    with pytest.raises(ValueError, match="sizes"):
        resize_cv24_many(frame, one, one, np.array([[0, 10]]), np.array([True]), np.array([True]),
                         np.zeros((1, 5, 5, 3), np.uint8))


def test_single_crop_and_fast_extract_patch_match_crop_then_resize() -> None:
    rng = np.random.default_rng(5)
    frame = _image(rng, 60, 80)
    for center, size, out_hw in (((3.5, 70.2), (31, 29), (24, 24)), ((30, 40), (20, 20), (26, 26)),
                                 ((59, 2), (17, 23), (17, 23)), ((-10, 100), (12, 12), (6, 6)),
                                 ((30, 40), (0, 9), (4, 4))):
        expected = extract_patch(frame, center, size, out_hw, backend="opencv24")  # crop, then resize
        fast = extract_patch(frame, center, size, out_hw, fast=True, backend="opencv24")
        np.testing.assert_array_equal(fast, expected, err_msg=str((center, size)))
        h, w = (v if v >= 1 else 2 for v in size)  # get_pixels
        top, left = math.floor(center[0]) - h // 2, math.floor(center[1]) - w // 2
        single = resize_cv24_crop(frame, top, left, (h, w), out_hw, out_hw[1] <= h)
        np.testing.assert_array_equal(single, expected)


@pytest.mark.parametrize("cn", [2, 4])
def test_two_and_four_channels_take_the_general_paths(cn: int) -> None:
    rng = np.random.default_rng(cn)
    img = rng.integers(0, 256, (47, 53, cn), dtype=np.uint8)
    np.testing.assert_array_equal(resize_cv24(img, (30, 35), area=True), _ref_area(img, 30, 35))
    np.testing.assert_array_equal(resize_cv24(img, (60, 70), area=False), _ref_linear(img, 60, 70))


@pytest.mark.parametrize("cn", [1, 3])
def test_area_row_blocks_tiles_and_in_place_reads(cn: int) -> None:
    # The kernel reduces 16 source rows per vector lane set, 16 output elements per tile, and reads crops
    # inside the frame in place (64 columns per step, past the crop's end): sizes around those
    # multiples, crops ending at the frame's last row and column, or at its first, and a frame whose
    # rows have no spare bytes after the crop.
    rng = np.random.default_rng(40 + cn)
    frame = _image(rng, 70, 90, 3)
    base = frame if cn == 3 else np.ascontiguousarray(frame[:, :, :1])
    for (h, w), (dh, dw) in (((17, 65), (8, 21)), ((16, 64), (15, 17)), ((33, 48), (16, 16)),
                             ((70, 90), (23, 29)), ((31, 80), (5, 33)), ((48, 21), (47, 20))):
        for top, left in ((70 - h, 90 - w), (0, 0), (rng.integers(0, 71 - h), rng.integers(0, 91 - w))):
            patch = np.ascontiguousarray(base[top:top + h, left:left + w])
            got = resize_cv24_crop(base, int(top), int(left), (h, w), (dh, dw), True)
            np.testing.assert_array_equal(got, _ref_area(patch, dh, dw), err_msg=str((h, w, top, left)))


@pytest.mark.parametrize("cn", [1, 3])
def test_area_crops_far_past_the_frame_reuse_padding_rows_exactly(cn: int) -> None:
    # A lost target's crop can be many times the frame: blocks of 16 padding rows above and below it
    # reuse one row's sums. The result must be the 2.4.2 formulas on the materialised padded crop.
    rng = np.random.default_rng(70 + cn)
    frame = _image(rng, 40, 60, 3)
    base = frame if cn == 3 else frame[:, :, :1]
    for top, left, h, w, dh, dw in ((-150, -20, 340, 110, 37, 29), (-33, 5, 120, 50, 23, 19),
                                    (25, -70, 200, 190, 41, 44), (-300, -300, 650, 661, 30, 31)):
        patch = np.ascontiguousarray(_clamped_crop(base, top, left, h, w))
        got = resize_cv24_crop(np.ascontiguousarray(base), top, left, (h, w), (dh, dw), True)
        np.testing.assert_array_equal(got, _ref_area(patch, dh, dw), err_msg=str((top, left, h, w)))
        out = np.zeros((1, dh, dw, cn), np.uint8)
        resize_cv24_many(base, np.array([top]), np.array([left]), np.array([[h, w]]), np.array([True]),
                         np.ones(1, bool), out)
        np.testing.assert_array_equal(out[0], got)


def test_area_crop_much_wider_than_the_frame_is_exact_on_both_sides() -> None:
    # Output pixels wholly in the replicated columns take their sums from value tables; pixels
    # straddling the frame's edges and those inside are summed: all must be the 2.4.2 formulas.
    rng = np.random.default_rng(90)
    frame = _image(rng, 30, 40, 3)
    crops = ((-5, -200, 40, 450, 13, 41), (2, -37, 20, 90, 7, 29), (-3, 25, 35, 160, 9, 17),
             (0, -1, 30, 42, 10, 14))
    for top, left, h, w, dh, dw in crops:
        patch = np.ascontiguousarray(_clamped_crop(frame, top, left, h, w))
        got = resize_cv24_crop(frame, top, left, (h, w), (dh, dw), True)
        np.testing.assert_array_equal(got, _ref_area(patch, dh, dw), err_msg=str((top, left, h, w)))
