"""ADTrack's target-aware mask (spec section 5), from the enhancer's illumination change ``delta``.

Statistics (mean, N-1 standard deviation) come from a centre region of ``ratio`` times the target size;
pixels whose delta lies strictly inside mean +- k*std are kept, then the result is ANDed with the
target-size box P in the middle of the patch. The authors' code uses k = 1 (the paper says 3).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from .errors import BadFrameError


def matlab_round(x: float) -> int:
    """MATLAB ``round`` for scalars: halves away from zero."""
    return int(math.floor(x + 0.5)) if x >= 0 else -int(math.floor(-x + 0.5))


def _span(lo: float, hi: float, n: int) -> slice:
    """0-based slice for the MATLAB 1-based inclusive range round(lo):round(hi), clipped to 1..n."""
    a = min(max(matlab_round(lo), 1), n)
    b = min(max(matlab_round(hi), 1), n)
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


def target_aware_mask(
    delta: np.ndarray, target_hw: tuple[float, float], ratio: float = 0.75, k: float = 1.0
) -> np.ndarray:
    """Pixel-level binary mask (float32 HxW, values 0/1) of the target in a patch.

    ``target_hw`` is the target (height, width) in patch pixels (the code passes
    round(target_sz / scale_factor)); ``ratio`` sizes the centre region; ``k`` is the band half-width
    in standard deviations.
    """
    d = np.asarray(delta, dtype=np.float32)
    if d.ndim != 2 or d.size == 0:
        raise BadFrameError(f"mask needs a non-empty HxW delta map, got shape {d.shape}")
    rows, cols = centre_region(d.shape, target_hw, ratio)
    centre = d[rows, cols].astype(np.float64)
    me = float(centre.mean())
    sig = float(centre.std(ddof=1)) if centre.size > 1 else 0.0
    lo, hi = me - k * sig, me + k * sig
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
