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


def mex_resize(patch: np.ndarray, out_size_hw: Sequence[int]) -> np.ndarray:
    """``mexResize(patch, [h w], 'auto')``: OpenCV resize, INTER_LINEAR when zooming else INTER_AREA.

    The reference mex tests ``newSize.width > oldSize.height`` (utils/mexResize.cpp), i.e. the new
    width against the old height; that exact condition is kept (it only matters for non-square
    patches).
    """
    out_h, out_w = int(out_size_hw[0]), int(out_size_hw[1])
    if patch.shape[0] == out_h and patch.shape[1] == out_w:
        return patch
    interpolation = cv2.INTER_LINEAR if out_w > patch.shape[0] else cv2.INTER_AREA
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
) -> np.ndarray:
    """``get_pixels(im, pos, sz, resize_target)``: crop around 1-based ``center_yx``, then resize.

    ``crop_size_hw`` is the integer crop size in image pixels (callers pass MATLAB's
    ``round(sz * scale)``); ``out_size_hw`` is the resampled size, or None for no resize. The
    result has the dtype of ``image`` (uint8 frames give uint8 patches, as in MATLAB).
    """
    patch = crop(image, center_yx, crop_size_hw)
    if out_size_hw is None:
        return np.ascontiguousarray(patch)
    out = mex_resize(patch, out_size_hw)
    return out if out is not patch else np.ascontiguousarray(patch)


def matlab_round(x: float | np.ndarray) -> float | np.ndarray:
    """MATLAB ``round``: halves away from zero (numpy rounds halves to even)."""
    return np.sign(x) * np.floor(np.abs(x) + 0.5)
