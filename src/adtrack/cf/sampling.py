"""Image patch extraction faithful to the reference ``get_pixels.m`` + ``mexResize(..., 'auto')``.

Coordinate convention: every centre handed to these functions is in **MATLAB 1-based pixel
coordinates** ``(row, col)``: the top-left pixel is (1, 1). The correlation-filter trackers keep
their internal state in that convention so that their boxes match the published MATLAB results;
they convert to the API's 0-based boxes only at the edges.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal, get_args

import cv2
import numpy as np

from ..jit import njit
from .resize_cv24 import resize_cv24, resize_cv24_crop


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


# "opencv24": OpenCV 2.4.2's arithmetic, as the reference mexResize; "opencv": the installed cv2.resize
ResizeBackend = Literal["opencv24", "opencv"]
RESIZE_BACKENDS: tuple[str, ...] = get_args(ResizeBackend)


def mex_resize(
    patch: np.ndarray, out_size_hw: Sequence[int], fast: bool = False, backend: str = "opencv"
) -> np.ndarray:
    """``mexResize(patch, [h w], 'auto')``: OpenCV resize, INTER_LINEAR when zooming else INTER_AREA.

    The reference mex tests ``newSize.width > oldSize.height`` (utils/mexResize.cpp), i.e. the new
    width against the old height; that exact condition is kept (it only matters for non-square
    patches). ``backend="opencv24"`` resizes uint8 patches with the port of OpenCV 2.4.2, the
    version the reference mex is linked against (:mod:`adtrack.cf.resize_cv24`); ``"opencv"`` uses
    the installed ``cv2.resize``, where ``fast`` runs the generic area decimation of uint8 patches
    with :func:`resize_area_uint8` (bit-identical to cv2, faster).
    """
    out_h, out_w = int(out_size_hw[0]), int(out_size_hw[1])
    if patch.shape[0] == out_h and patch.shape[1] == out_w:
        return patch
    zoom = out_w > patch.shape[0]
    if backend == "opencv24" and patch.dtype == np.uint8:
        return resize_cv24(patch, (out_h, out_w), area=not zoom)
    interpolation = cv2.INTER_LINEAR if zoom else cv2.INTER_AREA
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
    backend: str = "opencv",
) -> np.ndarray:
    """``get_pixels(im, pos, sz, resize_target)``: crop around 1-based ``center_yx``, then resize.

    ``crop_size_hw`` is the integer crop size in image pixels (callers pass MATLAB's
    ``round(sz * scale)``); ``out_size_hw`` is the resampled size, or None for no resize. The
    result has the dtype of ``image`` (uint8 frames give uint8 patches, as in MATLAB). ``fast`` and
    ``backend`` are passed to :func:`mex_resize`; ``fast`` with ``"opencv24"`` resamples uint8 frames
    in one compiled call that replicates the border itself (:func:`resize_cv24_crop`, the same
    values as cropping first).
    """
    if fast and backend == "opencv24" and out_size_hw is not None and image.dtype == np.uint8 \
            and image.ndim == 3 and image.shape[2] <= 4:
        h, w = int(crop_size_hw[0]), int(crop_size_hw[1])
        h = 2 if h < 1 else h
        w = 2 if w < 1 else w
        top = math.floor(center_yx[0]) - h // 2
        left = math.floor(center_yx[1]) - w // 2
        out_w = int(out_size_hw[1])
        return resize_cv24_crop(image, top, left, (h, w), out_size_hw, area=out_w <= h)
    patch = crop(image, center_yx, crop_size_hw)
    if out_size_hw is None:
        return np.ascontiguousarray(patch)
    out = mex_resize(patch, out_size_hw, fast, backend)
    return out if out is not patch else np.ascontiguousarray(patch)


@njit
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


@njit
def _resize_area_flat(flat, off, rs, sh, sw, cn, dst, scale_x, scale_y):  # pragma: no cover - numba
    """OpenCV ``ResizeArea_Invoker`` for uint8: the same float32 sums in the same order, cvRound, saturate.

    The (sh, sw, cn) source is ``flat[off + y * rs + x * cn + c]`` (a C-contiguous 1-D buffer, so
    that the gathers need no stride arithmetic). OpenCV redoes the horizontal pass of a source row
    for every output row it feeds; here each source row is reduced once, two rows at a time, when
    the vertical table first needs them (it visits source rows in non-decreasing order). ``0 + t``
    is exactly ``t`` for these non-negative terms, so every sum has OpenCV's terms in OpenCV's order.
    """
    dh, dwp = dst.shape[0], dst.shape[1]
    dw = dwp * cn
    xdi, xsi, xal = _area_table(sw, dwp, 1, scale_x)  # pixel indices; OpenCV's are times cn
    xstart = _area_starts(xdi, dwp)
    xsi = xsi * cn
    ydi, ysi, yal = _area_table(sh, dh, 1, scale_y)
    hrows = np.empty((2, dw), dtype=np.float32)  # source rows first, first + 1
    acc = np.empty(dw, dtype=np.float32)
    orow = np.empty(dw, dtype=np.uint8)
    first = -2
    prev_dy = ydi[0]
    for j in range(ydi.size):
        sy = ysi[j]
        if sy != first and sy != first + 1:
            first = sy
            _area_hpass(flat, off + sy * rs, min(sy + 1, sh - 1) * rs + off, cn, dwp, xstart, xsi, xal, hrows)
        hrow = hrows[sy - first]
        beta = yal[j]
        dy = ydi[j]
        if j == 0 or dy != prev_dy:
            if j > 0:
                _emit_area_row(dst[prev_dy], acc, orow, cn)
            for x in range(dw):
                acc[x] = beta * hrow[x]
            prev_dy = dy
        else:
            for x in range(dw):
                acc[x] = acc[x] + beta * hrow[x]
    _emit_area_row(dst[prev_dy], acc, orow, cn)


@njit
def _area_hpass(flat, base0, base1, cn, dwp, xstart, xsi, xal, hrows):  # pragma: no cover - numba
    """Horizontal area sums of the source rows at ``base0`` and ``base1`` into ``hrows[0]``, ``hrows[1]``.

    Two rows share each index / weight load; each sum stays in a register, terms in OpenCV's order.
    """
    h0 = hrows[0]
    h1 = hrows[1]
    if cn == 3:
        for d in range(dwp):
            k0 = xstart[d]
            p = base0 + xsi[k0]
            q = base1 + xsi[k0]
            a = xal[k0]
            s0 = np.float32(flat[p]) * a
            s1 = np.float32(flat[p + 1]) * a
            s2 = np.float32(flat[p + 2]) * a
            u0 = np.float32(flat[q]) * a
            u1 = np.float32(flat[q + 1]) * a
            u2 = np.float32(flat[q + 2]) * a
            for k in range(k0 + 1, xstart[d + 1]):
                p = base0 + xsi[k]
                q = base1 + xsi[k]
                a = xal[k]
                s0 = s0 + np.float32(flat[p]) * a
                s1 = s1 + np.float32(flat[p + 1]) * a
                s2 = s2 + np.float32(flat[p + 2]) * a
                u0 = u0 + np.float32(flat[q]) * a
                u1 = u1 + np.float32(flat[q + 1]) * a
                u2 = u2 + np.float32(flat[q + 2]) * a
            h0[3 * d] = s0
            h0[3 * d + 1] = s1
            h0[3 * d + 2] = s2
            h1[3 * d] = u0
            h1[3 * d + 1] = u1
            h1[3 * d + 2] = u2
    else:
        for d in range(dwp):
            k0 = xstart[d]
            for c in range(cn):
                s = np.float32(flat[base0 + xsi[k0] + c]) * xal[k0]
                u = np.float32(flat[base1 + xsi[k0] + c]) * xal[k0]
                for k in range(k0 + 1, xstart[d + 1]):
                    s = s + np.float32(flat[base0 + xsi[k] + c]) * xal[k]
                    u = u + np.float32(flat[base1 + xsi[k] + c]) * xal[k]
                h0[d * cn + c] = s
                h1[d * cn + c] = u


@njit
def _area_starts(di, dsize):  # pragma: no cover - numba
    """Start of each destination's run in the (destination-sorted) area table, plus the end."""
    start = np.zeros(dsize + 1, dtype=np.int64)
    for k in range(di.size):
        start[di[k] + 1] += 1
    for d in range(dsize):
        start[d + 1] += start[d]
    return start


@njit
def _resize_area_kernel(src, dst, scale_x, scale_y):  # pragma: no cover - numba
    """:func:`_resize_area_flat` of a (H, W, C) uint8 array (copied first if not C-contiguous)."""
    sh, sw, cn = src.shape
    flat = np.ascontiguousarray(src).reshape(-1)
    _resize_area_flat(flat, 0, sw * cn, sh, sw, cn, dst, scale_x, scale_y)


_ROUND_MAGIC = np.float32(2.0**23)


@njit
def _emit_area_row(out, acc, orow, cn):  # pragma: no cover - numba
    """cvRound (half to even) and saturate one row of sums into ``out`` (W, C); ``orow`` is scratch.

    Clamping before rounding gives the same integers (rounding is monotone and 0, 255 are fixed
    points), and for 0 <= v <= 255 ``(v + 2**23) - 2**23`` is float32 round-half-to-even; the flat
    scratch row lets that loop vectorise.
    """
    magic = _ROUND_MAGIC
    for x in range(acc.shape[0]):
        v = min(max(acc[x], np.float32(0.0)), np.float32(255.0))
        orow[x] = np.uint8(np.int32((v + magic) - magic))
    if cn == 3:
        for x in range(out.shape[0]):
            out[x, 0] = orow[3 * x]
            out[x, 1] = orow[3 * x + 1]
            out[x, 2] = orow[3 * x + 2]
    else:
        for x in range(out.shape[0]):
            for c in range(cn):
                out[x, c] = orow[x * cn + c]


@njit
def _resize_area_many(base, tops, lefts, sizes, scales, todo, out):  # pragma: no cover - numba
    """:func:`_resize_area_kernel` of the crops ``base[top:top+h, left:left+w]`` marked in ``todo``."""
    bh, bw, cn = base.shape
    flat = np.ascontiguousarray(base).reshape(-1)  # one copy at most, shared by all crops
    rs = bw * cn
    for i in range(out.shape[0]):
        if todo[i]:
            off = tops[i] * rs + lefts[i] * cn
            _resize_area_flat(flat, off, rs, sizes[i, 0], sizes[i, 1], cn, out[i], scales[i, 1], scales[i, 0])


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
    sh, sw, cn = src.shape
    if src.strides[2] == 1 and src.strides[1] == cn and src.strides[0] >= sw * cn:
        # a crop of a C-contiguous frame: its rows, as one flat stride-1 view of the frame's memory
        rs = src.strides[0]
        flat = np.lib.stride_tricks.as_strided(src, shape=((sh - 1) * rs + sw * cn,), strides=(1,),
                                               writeable=False)
    else:
        rs = sw * cn
        flat = np.ascontiguousarray(src).reshape(-1)
    _resize_area_flat(flat, 0, rs, sh, sw, cn, out, sx, sy)
    return out
