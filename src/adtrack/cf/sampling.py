"""Image patch extraction faithful to the reference ``get_pixels.m`` + ``mexResize(..., 'auto')``.

Coordinate convention: every centre handed to these functions is in **MATLAB 1-based pixel
coordinates** ``(row, col)``: the top-left pixel is (1, 1). The correlation-filter trackers keep
their internal state in that convention so that their boxes match the published MATLAB results;
they convert to the API's 0-based boxes only at the edges.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numba
import numpy as np


def crop_indices(center: float, size: int, limit: int) -> np.ndarray:
    """0-based indices of a ``size``-long window centred (MATLAB style) on 1-based ``center``.

    MATLAB: ``floor(center) + (1:size) - floor(size/2)``, clamped to ``[1, limit]``; here shifted to
    0-based and clamped to ``[0, limit - 1]`` (replicate padding).
    """
    start = math.floor(center) - size // 2  # 1-based first index minus one
    idx = np.arange(start, start + size, dtype=np.intp)
    return np.clip(idx, 0, limit - 1, out=idx)


def crop(image: np.ndarray, center_yx: Sequence[float], size_hw: Sequence[int]) -> np.ndarray:
    """The ``size_hw`` window of ``image`` around 1-based ``center_yx`` with replicate padding.

    Sizes below 1 become 2, as in ``get_pixels.m``. Returns a view when the window lies inside the
    image, a copy otherwise.
    """
    h, w = int(size_hw[0]), int(size_hw[1])
    h = 2 if h < 1 else h
    w = 2 if w < 1 else w
    rows, cols = image.shape[0], image.shape[1]
    top = math.floor(center_yx[0]) - h // 2
    left = math.floor(center_yx[1]) - w // 2
    if top >= 0 and left >= 0 and top + h <= rows and left + w <= cols:
        return image[top : top + h, left : left + w]
    ys = crop_indices(center_yx[0], h, rows)
    xs = crop_indices(center_yx[1], w, cols)
    return image.take(ys, axis=0).take(xs, axis=1)


def mex_resize(patch: np.ndarray, out_size_hw: Sequence[int], fast: bool = False) -> np.ndarray:
    """``mexResize(patch, [h w], 'auto')``: OpenCV resize, INTER_LINEAR when zooming else INTER_AREA.

    The reference mex tests ``newSize.width > oldSize.height`` (utils/mexResize.cpp), i.e. the new
    width against the old height; that exact condition is kept (it only matters for non-square
    patches). ``fast`` runs the generic area decimation of uint8 patches with
    :func:`resize_area_uint8` (bit-identical to OpenCV, faster).
    """
    out_h, out_w = int(out_size_hw[0]), int(out_size_hw[1])
    if patch.shape[0] == out_h and patch.shape[1] == out_w:
        return patch
    interpolation = cv2.INTER_LINEAR if out_w > patch.shape[0] else cv2.INTER_AREA
    if fast and interpolation == cv2.INTER_AREA and patch.ndim == 3 and patch.dtype == np.uint8:
        out = resize_area_uint8(patch, (out_h, out_w))
        if out is not None:
            return out
    src = patch if patch.flags.c_contiguous else np.ascontiguousarray(patch)
    out = cv2.resize(src, (out_w, out_h), interpolation=interpolation)
    if out.ndim == 2 and patch.ndim == 3:  # OpenCV drops a singleton channel axis
        out = out[:, :, None]
    return out


def extract_patch(
    image: np.ndarray,
    center_yx: Sequence[float],
    crop_size_hw: Sequence[int],
    out_size_hw: Sequence[int] | None,
    fast: bool = False,
) -> np.ndarray:
    """``get_pixels(im, pos, sz, resize_target)``: crop around 1-based ``center_yx``, then resize.

    ``crop_size_hw`` is the integer crop size in image pixels (callers pass MATLAB's
    ``round(sz * scale)``); ``out_size_hw`` is the resampled size, or None for no resize. The
    result has the dtype of ``image`` (uint8 frames give uint8 patches, as in MATLAB). ``fast`` is
    passed to :func:`mex_resize`.
    """
    patch = crop(image, center_yx, crop_size_hw)
    if out_size_hw is None:
        return np.ascontiguousarray(patch)
    out = mex_resize(patch, out_size_hw, fast)
    return out if out is not patch else np.ascontiguousarray(patch)


def matlab_round(x: float | np.ndarray) -> float | np.ndarray:
    """MATLAB ``round``: halves away from zero (numpy rounds halves to even)."""
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


@numba.njit(cache=True)
def _area_table(ssize, dsize, cn, scale):  # pragma: no cover - numba
    """OpenCV's ``computeResizeAreaTab``: (destination, source, float32 weight) triples, in its order."""
    di = np.empty(2 * ssize + 2, dtype=np.int64)
    si = np.empty(2 * ssize + 2, dtype=np.int64)
    alpha = np.empty(2 * ssize + 2, dtype=np.float32)
    k = 0
    for dx in range(dsize):
        fsx1 = dx * scale
        fsx2 = fsx1 + scale
        cell_width = min(scale, ssize - fsx1)
        sx1 = int(math.ceil(fsx1))
        sx2 = int(math.floor(fsx2))
        sx2 = min(sx2, ssize - 1)
        sx1 = min(sx1, sx2)
        if sx1 - fsx1 > 1e-3:
            di[k] = dx * cn
            si[k] = (sx1 - 1) * cn
            alpha[k] = np.float32((sx1 - fsx1) / cell_width)
            k += 1
        for sx in range(sx1, sx2):
            di[k] = dx * cn
            si[k] = sx * cn
            alpha[k] = np.float32(1.0 / cell_width)
            k += 1
        if fsx2 - sx2 > 1e-3:
            di[k] = dx * cn
            si[k] = sx2 * cn
            alpha[k] = np.float32(min(min(fsx2 - sx2, 1.0), cell_width) / cell_width)
            k += 1
    return di[:k], si[:k], alpha[:k]


@numba.njit(cache=True)
def _area_slots(di, si, alpha, dsize):  # pragma: no cover - numba
    """The area table as (slot, destination) arrays: slot m holds the m-th source of each output.

    Short runs are padded with weight 0 on their first source: ``t + 0 * v`` is exactly ``t`` for
    the non-negative sums here, so the padded sums equal OpenCV's, term for term in its order.
    """
    count = np.zeros(dsize, dtype=np.int64)
    for k in range(di.size):
        count[di[k]] += 1
    runs = max(count.max(), 1)
    src = np.empty((runs, dsize), dtype=np.int64)
    wgt = np.zeros((runs, dsize), dtype=np.float32)
    fill = np.zeros(dsize, dtype=np.int64)
    for k in range(di.size):
        d = di[k]
        if fill[d] == 0:
            src[:, d] = si[k]
        src[fill[d], d] = si[k]
        wgt[fill[d], d] = alpha[k]
        fill[d] += 1
    return src, wgt


@numba.njit(cache=True)
def _resize_area_kernel(src, dst, scale_x, scale_y):  # pragma: no cover - numba
    """OpenCV ``ResizeArea_Invoker`` for uint8: the same float32 sums in the same order, cvRound, saturate.

    ``src`` (H, W, C) may be a strided view. OpenCV redoes the horizontal pass of a source row for
    every output row it feeds and accumulates it entry by entry; here each source row is reduced
    once, slot by slot across all outputs (independent sums, same terms in the same order).
    """
    sh, sw, cn = src.shape
    dh, dwp = dst.shape[0], dst.shape[1]
    dw = dwp * cn
    xdi, xsi, xal = _area_table(sw, dwp, 1, scale_x)  # pixel indices; OpenCV's are times cn
    xsrc, xwgt = _area_slots(xdi, xsi, xal, dwp)
    ydi, ysi, yal = _area_table(sh, dh, 1, scale_y)
    hrows = np.zeros((sh, dwp, cn), dtype=np.float32)
    for sy in range(sh):
        row = src[sy]
        buf = hrows[sy]
        for m in range(xsrc.shape[0]):
            ps = xsrc[m]
            ws = xwgt[m]
            if cn == 3:
                for d in range(dwp):
                    p = ps[d]
                    a = ws[d]
                    buf[d, 0] = buf[d, 0] + np.float32(row[p, 0]) * a
                    buf[d, 1] = buf[d, 1] + np.float32(row[p, 1]) * a
                    buf[d, 2] = buf[d, 2] + np.float32(row[p, 2]) * a
            else:
                for d in range(dwp):
                    for c in range(cn):
                        buf[d, c] = buf[d, c] + np.float32(row[ps[d], c]) * ws[d]
    flat = hrows.reshape(sh, dw)
    acc = np.zeros(dw, dtype=np.float32)
    prev_dy = ydi[0]
    for j in range(ydi.size):
        beta = yal[j]
        dy = ydi[j]
        buf = flat[ysi[j]]
        if dy != prev_dy:
            _emit_area_row(dst[prev_dy], acc, cn)
            for x in range(dw):
                acc[x] = beta * buf[x]
            prev_dy = dy
        else:
            for x in range(dw):
                acc[x] = acc[x] + beta * buf[x]
    _emit_area_row(dst[prev_dy], acc, cn)


@numba.njit(cache=True)
def _emit_area_row(out, acc, cn):  # pragma: no cover - numba
    for x in range(out.shape[0]):
        for c in range(cn):
            v = np.rint(acc[x * cn + c])  # cvRound: half to even
            out[x, c] = np.uint8(min(max(v, 0.0), 255.0))


@numba.njit(cache=True)
def _resize_area_many(base, tops, lefts, sizes, scales, todo, out):  # pragma: no cover - numba
    """:func:`_resize_area_kernel` of the crops ``base[top:top+h, left:left+w]`` marked in ``todo``."""
    for i in range(out.shape[0]):
        if todo[i]:
            t, l = tops[i], lefts[i]
            src = base[t : t + sizes[i, 0], l : l + sizes[i, 1]]
            _resize_area_kernel(src, out[i], scales[i, 1], scales[i, 0])


_DBL_EPS = 2.220446049250313e-16


def area_scales(src_hw: Sequence[int], dst_hw: Sequence[int]) -> tuple[float, float, bool]:
    """OpenCV's ``scale = 1/(dst/src)`` per axis (y, x) and whether its generic area decimation runs
    (both axes shrink and the factors are not both integers, else OpenCV takes another path)."""
    sy = 1.0 / (int(dst_hw[0]) / int(src_hw[0]))
    sx = 1.0 / (int(dst_hw[1]) / int(src_hw[1]))
    integer = abs(sx - round(sx)) < _DBL_EPS and abs(sy - round(sy)) < _DBL_EPS
    return sy, sx, sx >= 1.0 and sy >= 1.0 and not integer


def resize_area_uint8(
    src: np.ndarray, out_size_hw: Sequence[int], out: np.ndarray | None = None
) -> np.ndarray | None:
    """``cv2.resize(src, (w, h), interpolation=INTER_AREA)`` for a uint8 HxWxC downscale.

    Bit-identical port of OpenCV's generic area decimation (both axes shrinking, non-integer
    factor); returns None where OpenCV takes another path (integer factors, an enlarged axis), so
    that the caller falls back to ``cv2.resize``.
    """
    if src.ndim != 3 or src.dtype != np.uint8:
        return None
    dh, dw = int(out_size_hw[0]), int(out_size_hw[1])
    sy, sx, generic = area_scales(src.shape, (dh, dw))
    if not generic:
        return None
    if out is None:
        out = np.empty((dh, dw, src.shape[2]), dtype=np.uint8)
    _resize_area_kernel(src, out, sx, sy)
    return out
