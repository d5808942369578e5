"""The low-light enhancer of ADTrack (spec section 4): the fast first stage of Ahn et al. 2013 ("SSE").

For a patch with luminance Lw (0..1), log-average Lwaver = exp(mean(log(0.001 + Lw))) and maximum
Lwmax, the global adaptation factor is Lg = log(Lw/Lwaver + 1) / log(Lwmax/Lwaver + 1) and each colour
channel is multiplied by Lg/Lw (0 where Lw == 0). The illumination change ``delta`` = L(enhanced) - L(input)
= Lg - Lw drives the target-aware mask (:mod:`adtrack.mask`). Statistics are the patch's own.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import BadFrameError
from .illumination import DEFAULT_DELTA, LUMA_WEIGHTS
from .jit import njit

_WR, _WG, _WB = (w / 255.0 for w in LUMA_WEIGHTS)


def _check_patch(patch: np.ndarray) -> np.ndarray:
    arr = np.asarray(patch)
    if arr.ndim == 2:
        arr = np.repeat(arr[:, :, None], 3, axis=2)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype != np.uint8 or arr.size == 0:
        raise BadFrameError(f"enhancer needs a non-empty HxWx3 uint8 patch, got {arr.shape} {arr.dtype}")
    return np.ascontiguousarray(arr)


_LUMA = np.array(LUMA_WEIGHTS, np.float32) / np.float32(255.0)


@njit
def _apply_gain(img, lum, lg, out):  # pragma: no cover - compiled
    h, w = img.shape[0], img.shape[1]
    for i in range(h):
        for j in range(w):
            v = lum[i, j]
            gain = lg[i, j] / v if v > 0 else np.float32(0.0)
            for c in range(3):
                # gain * (channel/255) * 255, then MATLAB im2uint8: round half up, saturate
                x = gain * img[i, j, c] + np.float32(0.5)
                out[i, j, c] = 255 if x >= 255.0 else np.uint8(x)


def sse(
    patch: np.ndarray, enhance: bool = True, log_delta: float = DEFAULT_DELTA
) -> tuple[np.ndarray, np.ndarray]:
    """Enhance a uint8 RGB patch; return (patch_out uint8 HxWx3, delta float32 HxW).

    ``patch_out`` is the enhanced patch converted as MATLAB ``im2uint8`` does (x255, round, saturate)
    when ``enhance`` is true, else the input itself (ADTrack's day mode). ``delta`` = Lg - Lw is the
    illumination change, 0 where the input luminance is 0, computed in both modes. Never NaN/inf.
    """
    arr = _check_patch(patch)
    # elementwise products and sums (BLAS would pick a CPU-dependent kernel), logs in float64 rounded
    # once to float32 (numpy's float32 log and log1p take other code paths on AVX-512, AVX2 and ARM)
    lum = arr[:, :, 0] * _LUMA[0]
    lum += arr[:, :, 1] * _LUMA[1]
    lum += arr[:, :, 2] * _LUMA[2]
    lw_max = float(lum.max())
    lum64 = lum.astype(np.float64)
    lw_aver = math.exp(float(np.log(lum64 + log_delta).mean()))
    denom = math.log(lw_max / lw_aver + 1.0)
    if denom > 0.0:
        lg = (np.log1p(lum64 * (1.0 / lw_aver)) * (1.0 / denom)).astype(np.float32)
    else:  # all-black patch: nothing to adapt
        lg = np.zeros_like(lum)
    delta = lg - lum  # Lg(0) = 0, so delta is 0 where the luminance is 0
    if not enhance:
        return arr, delta
    out = np.empty_like(arr)
    _apply_gain(arr, lum, lg, out)
    return out, delta


def enhance_uint8(patch: np.ndarray) -> np.ndarray:
    """The enhanced patch only (uint8 HxWx3): the scale filter's preprocessing hook in night mode."""
    return sse(patch, enhance=True)[0]
