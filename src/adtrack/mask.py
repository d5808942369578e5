"""ADTrack's target-aware mask (spec section 5), from the enhancer's illumination change ``delta``.

Statistics (mean, N-1 standard deviation) come from a centre region of ``ratio`` times the target size;
pixels whose delta lies strictly inside mean +- k*std are kept, then the result is ANDed with the
target-size box P in the middle of the patch. The authors' code uses k = 1 (the paper says 3).
"""

from __future__ import annotations

import cv2
import numpy as np

from .cf.reductions import region_mean_std
from .errors import BadFrameError
from .jit import njit
from .rounding import matlab_round_int


def _span(lo: float, hi: float, n: int) -> slice:
    """0-based slice for the MATLAB 1-based inclusive range round(lo):round(hi), clipped to 1..n."""
    a = min(max(matlab_round_int(lo), 1), n)
    b = min(max(matlab_round_int(hi), 1), n)
    return slice(a - 1, max(b, a))


def centre_region(
    shape: tuple[int, int], target_hw: tuple[float, float], ratio: float
) -> tuple[slice, slice]:
    """Rows and columns of the centre region whose delta statistics define the band."""
    h, w = shape
    th, tw = target_hw
    return (
        _span(0.5 * h - 0.5 * ratio * th, 0.5 * h + 0.5 * ratio * th, h),
        _span(0.5 * w - 0.5 * ratio * tw, 0.5 * w + 0.5 * ratio * tw, w),
    )


def target_box(shape: tuple[int, int], target_hw: tuple[float, float]) -> tuple[slice, slice]:
    """Rows and columns of the cropping box P (the target-size area in the middle of the patch)."""
    h, w = shape
    th, tw = target_hw
    return _span((h - th) / 2, (h + th) / 2, h), _span((w - tw) / 2, (w + tw) / 2, w)


def _band(
    delta: np.ndarray, target_hw: tuple[float, float], ratio: float, k: float
) -> tuple[np.ndarray, float, float]:
    """The float32 delta map and the open band (lo, hi) of its centre-region statistics."""
    d = np.asarray(delta, dtype=np.float32)
    if d.ndim != 2 or d.size == 0:
        raise BadFrameError(f"mask needs a non-empty HxW delta map, got shape {d.shape}")
    rows, cols = centre_region(d.shape, target_hw, ratio)
    # numpy's float64 mean and N-1 std of the region, bit for bit, in one compiled pass
    me, sig = region_mean_std(d, rows.start, rows.stop, cols.start, cols.stop)
    return d, me - k * sig, me + k * sig


def mask_region(
    shape: tuple[int, int], target_hw: tuple[float, float], ratio: float
) -> tuple[slice, slice]:
    """The rows and columns of delta the mask reads: the centre region and the box, bounded together."""
    (r0, c0), (r1, c1) = centre_region(shape, target_hw, ratio), target_box(shape, target_hw)
    return (slice(min(r0.start, r1.start), max(r0.stop, r1.stop)),
            slice(min(c0.start, c1.start), max(c0.stop, c1.stop)))


def target_aware_mask(
    delta: np.ndarray, target_hw: tuple[float, float], ratio: float = 0.75, k: float = 1.0
) -> np.ndarray:
    """Pixel-level binary mask (float32 HxW, values 0/1) of the target in a patch.

    ``target_hw`` is the target (height, width) in patch pixels (the code passes
    round(target_sz / scale_factor)); ``ratio`` sizes the centre region; ``k`` is the band half-width
    in standard deviations.
    """
    d, lo, hi = _band(delta, target_hw, ratio, k)
    mask = np.zeros(d.shape, dtype=np.float32)
    brow, bcol = target_box(d.shape, target_hw)
    inside = d[brow, bcol]
    mask[brow, bcol] = (inside > lo) & (inside < hi)
    return mask


def mask_to_cells(mask: np.ndarray, cells_hw: tuple[int, int]) -> np.ndarray:
    """Average a pixel mask onto the feature-cell grid (cv2 INTER_AREA, i.e. block means at 4x down)."""
    ch, cw = int(cells_hw[0]), int(cells_hw[1])
    m = np.asarray(mask, dtype=np.float32)
    if m.shape == (ch, cw):
        return m.copy()
    return cv2.resize(m, (cw, ch), interpolation=cv2.INTER_AREA)


@njit
def _cell_counts(d, r0, r1, c0, c1, lo, hi, cell, out):  # pragma: no cover - numba
    # out[i, j] = (number of pixels of cell (i, j) inside box [r0, r1) x [c0, c1) with lo < d < hi)
    # / cell^2; counts are small integers, so the mean is exact, as INTER_AREA's block mean
    out[:] = 0.0
    inv_area = np.float32(1.0) / np.float32(cell * cell)
    for y in range(r0, r1):
        i = y // cell
        for x in range(c0, c1):
            v = d[y, x]
            if v > lo and v < hi:
                out[i, x // cell] += inv_area


def target_aware_cells(
    delta: np.ndarray, target_hw: tuple[float, float], ratio: float, k: float, cells_hw: tuple[int, int]
) -> np.ndarray:
    """``mask_to_cells(target_aware_mask(delta, target_hw, ratio, k), cells_hw)`` in one pass.

    When the patch is an exact multiple of the cell grid the block means are counted directly from
    the band test (the same float32 comparisons, exact means); otherwise the two steps run as such.
    """
    ch, cw = int(cells_hw[0]), int(cells_hw[1])
    d, lo, hi = _band(delta, target_hw, ratio, k)
    h, w = d.shape
    cell = h // ch if ch > 0 else 0
    if cell < 2 or h != cell * ch or w != cell * cw:
        return mask_to_cells(target_aware_mask(delta, target_hw, ratio, k), cells_hw)
    brow, bcol = target_box(d.shape, target_hw)
    out = np.empty((ch, cw), dtype=np.float32)
    # numpy compares the float32 map with the Python-float bounds in float32 (NEP 50): so do we
    _cell_counts(np.ascontiguousarray(d), brow.start, brow.stop, bcol.start, bcol.stop, np.float32(lo),
                 np.float32(hi), cell, out)
    return out
