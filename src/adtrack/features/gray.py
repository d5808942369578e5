"""Gray-level feature: ``rgb2gray(single(im)/255) - 0.5`` averaged over cell x cell blocks.

The cell averaging reproduces ECO/ADTrack ``average_feature_region``: a single-precision integral
image (``cumsum`` down the rows, then along the columns, zero-padded top/left), block sums as
``((I[a,b] - I[a,b-c]) - I[a-c,b]) + I[a-c,b-c]``, divided by cell^2. Output is floor(H/cell) x
floor(W/cell).
"""

from __future__ import annotations

import numpy as np

from ..errors import BadFrameError
from ..jit import njit
from .fhog import as_planar_float32

__all__ = ["RGB2GRAY_WEIGHTS", "cell_average", "emit_cell_row", "gray_feature", "gray_planar"]

# MATLAB rgb2gray: first row of inv([1 0.956 0.621; 1 -0.272 -0.647; 1 -1.106 1.703]) = 0.298936021293775,
# 0.587043074451121, 0.114020904255103 (documented rounded as 0.2989 / 0.5870 / 0.1140). Written out as the
# doubles LAPACK returns for it: computing inv() at import would tie the last bit to the CPU's LAPACK kernel.
RGB2GRAY_WEIGHTS: np.ndarray = np.array(
    [float.fromhex("0x1.321c48cc36665p-2"), float.fromhex("0x1.2c90e8ec38c29p-1"),
     float.fromhex("0x1.d307956d6051fp-4")]
)
_F32_255 = np.float32(255.0)
_F32_HALF = np.float32(0.5)


@njit
def emit_cell_row(out, k, ch, colsum, prev, cur, cell, wb):
    """Integral row ``(k+1)*cell`` from the running column sums, then the block sums of cell row k."""
    acc = np.float32(0.0)
    for x in range(wb * cell):
        acc += colsum[x]
        cur[x + 1] = acc
    area = np.float32(cell * cell)
    for j in range(wb):
        b = (j + 1) * cell
        a = j * cell
        out[k, j, ch] = (((cur[b] - cur[a]) - prev[b]) + prev[a]) / area
    for x in range(wb * cell + 1):
        prev[x] = cur[x]


@njit
def _cell_average_kernel(vals, cell):
    """(C, H, W) float32 -> (H//cell, W//cell, C) cell means via a float32 integral image."""
    d, h, w = vals.shape
    hb = h // cell
    wb = w // cell
    w0 = wb * cell
    out = np.empty((hb, wb, d), dtype=np.float32)
    colsum = np.empty(w0, dtype=np.float32)
    prev = np.empty(w0 + 1, dtype=np.float32)  # integral row (k*cell); row 0 is the zero padding
    cur = np.zeros(w0 + 1, dtype=np.float32)
    for ch in range(d):
        colsum[:] = 0.0
        prev[:] = 0.0
        for k in range(hb):
            for y in range(k * cell, (k + 1) * cell):
                row = vals[ch, y]
                for x in range(w0):
                    colsum[x] += row[x]
            emit_cell_row(out, k, ch, colsum, prev, cur, cell, wb)
    return out


@njit
def _gray_kernel(planar, weights):
    """(C, H, W) float32 in 0..255 -> (1, H, W) float32 ``rgb2gray(x/255) - 0.5`` (or ``x/255 - 0.5``)."""
    d, h, w = planar.shape
    out = np.empty((1, h, w), dtype=np.float32)
    w0 = weights[0]
    w1 = weights[1]
    w2 = weights[2]
    for y in range(h):
        dst = out[0, y]
        if d == 3:
            for x in range(w):
                r = np.float64(planar[0, y, x] / _F32_255)
                g = np.float64(planar[1, y, x] / _F32_255)
                b = np.float64(planar[2, y, x] / _F32_255)
                dst[x] = np.float32(w0 * r + w1 * g + w2 * b) - _F32_HALF
        else:
            for x in range(w):
                dst[x] = planar[0, y, x] / _F32_255 - _F32_HALF
    return out


def cell_average(values: np.ndarray, cell_size: int) -> np.ndarray:
    """Cell means of a (C, H, W) float32 array as ``average_feature_region``: (H//c, W//c, C) float32."""
    vals = np.ascontiguousarray(values, dtype=np.float32)
    if vals.ndim != 3:
        raise BadFrameError(f"cell_average expects (C, H, W) values, got shape {vals.shape}")
    if cell_size == 1:
        return np.ascontiguousarray(np.moveaxis(vals, 0, 2))
    return _cell_average_kernel(vals, int(cell_size))


def gray_planar(planar: np.ndarray, cell_size: int = 4) -> np.ndarray:
    """:func:`gray_feature` on a validated (C, H, W) float32 image with C in {1, 3} (no checks)."""
    return cell_average(_gray_kernel(planar, RGB2GRAY_WEIGHTS), cell_size)


def gray_feature(patch_rgb_uint8: np.ndarray, cell_size: int = 4) -> np.ndarray:
    """Gray feature of an HxWx3 RGB (or HxW gray) patch, uint8 or float in 0..255.

    Returns ``(H // cell_size, W // cell_size, 1)`` float32 with values in [-0.5, 0.5].
    """
    if int(cell_size) != cell_size or cell_size < 1:
        raise BadFrameError(f"gray cell_size must be a positive integer, got {cell_size!r}")
    planar = as_planar_float32(patch_rgb_uint8)
    if planar.shape[0] not in (1, 3):
        raise BadFrameError(f"gray feature needs 1 or 3 channels, got {planar.shape[0]}")
    return gray_planar(planar, int(cell_size))
