"""The low-light enhancer of ADTrack (spec section 4): the fast first stage of Ahn et al. 2013 ("SSE").

For a patch with luminance Lw (0..1), log-average Lwaver = exp(mean(log(0.001 + Lw))) and maximum
Lwmax, the global adaptation factor is Lg = log(Lw/Lwaver + 1) / log(Lwmax/Lwaver + 1) and each colour
channel is multiplied by Lg/Lw (0 where Lw == 0). The illumination change ``delta`` = L(enhanced) - L(input)
= Lg - Lw drives the target-aware mask (:mod:`adtrack.mask`). Statistics are the patch's own.

:func:`altm` adds Ahn et al.'s second, local stage (AllDay's ``enhancer="altm"``, beyond the paper).
"""

from __future__ import annotations

import math

import numpy as np

from . import portable_math
from .errors import BadFrameError
from .illumination import DEFAULT_DELTA, LUMA_WEIGHTS
from .jit import njit
from .portable_math import log1p_scalar, log_scalar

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
def _luminance(img, weights, out):  # pragma: no cover - compiled
    # (r w0 + g w1) + b w2 in float32, the order of numpy's three passes, in one pass
    flat = img.reshape(-1)
    lum = out.reshape(-1)
    w0, w1, w2 = weights[0], weights[1], weights[2]
    for p in range(lum.size):
        r, g, b = np.float32(flat[3 * p]), np.float32(flat[3 * p + 1]), np.float32(flat[3 * p + 2])
        lum[p] = r * w0 + g * w1 + b * w2


@njit
def _apply_gain(img, lum, lg, out):  # pragma: no cover - compiled
    # per pixel gain = lg / lum (0 where lum == 0), then per channel gain * channel + 0.5 truncated and
    # saturated: MATLAB's im2uint8 of gain * (channel / 255), the x 255 cancelled; on flat rows, float32
    lv = lum.reshape(-1)
    gv = lg.reshape(-1)
    src = img.reshape(-1)
    dst = out.reshape(-1)
    zero = np.float32(0.0)
    half = np.float32(0.5)
    top = np.float32(255.0)
    for p in range(lv.size):
        v = lv[p]
        gain = gv[p] / v if v > zero else zero
        for c in range(3):
            x = gain * np.float32(src[3 * p + c]) + half
            dst[3 * p + c] = np.uint8(255) if x >= top else np.uint8(x)


@njit
def _log_shifted(lum, delta, out):  # pragma: no cover - compiled
    # log(float64(L) + delta) per pixel, into a flat float64 buffer
    flat = lum.reshape(-1)
    for p in range(flat.size):
        out[p] = log_scalar(np.float64(flat[p]) + delta)


@njit
def _adapted(lum, inv_aver, inv_denom, r0, r1, c0, c1, out):  # pragma: no cover - compiled
    # Lg = log1p(float64(L) / Lwaver) / log(Lwmax / Lwaver + 1), rounded once to float32, in the
    # rows r0:r1 and columns c0:c1 (the rest of ``out`` is left as it is)
    for r in range(r0, r1):
        for c in range(c0, c1):
            out[r, c] = np.float32(log1p_scalar(np.float64(lum[r, c]) * inv_aver) * inv_denom)


def _global_adaptation(arr: np.ndarray, log_delta: float, region: tuple[slice, slice] | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Lw and Lg (float32 HxW) of a checked uint8 patch; with ``region``, Lg there only (0 elsewhere)."""
    # elementwise products and sums (BLAS would pick a CPU-dependent kernel); the logs in float64,
    # rounded once to float32, by the portable kernels (numpy's float64 log and log1p are SVML on
    # AVX-512 and the C library's elsewhere, which round differently; its float32 ones differ more)
    h, w = arr.shape[:2]
    lum = np.empty((h, w), np.float32)
    _luminance(arr, _LUMA, lum)
    lw_max = float(lum.max())
    logs = np.empty(h * w, np.float64)
    _log_shifted(lum, float(log_delta), logs)
    lw_aver = math.exp(float(logs.mean()))
    denom = math.log(lw_max / lw_aver + 1.0)
    if denom <= 0.0:  # all-black patch: nothing to adapt
        return lum, np.zeros_like(lum)
    if region is None:
        lg = np.empty_like(lum)
        rows, cols = range(h), range(w)
    else:
        lg = np.zeros_like(lum)  # elementwise: the values in the region are those of the whole map
        rows, cols = range(h)[region[0]], range(w)[region[1]]
        if rows.step != 1 or cols.step != 1:
            raise ValueError(f"region must be contiguous slices, got {region}")
    if len(rows) and len(cols):
        _adapted(lum, 1.0 / lw_aver, 1.0 / denom, rows.start, rows.stop, cols.start, cols.stop, lg)
    return lum, lg


def sse(
    patch: np.ndarray, enhance: bool = True, log_delta: float = DEFAULT_DELTA,
    region: tuple[slice, slice] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Enhance a uint8 RGB patch; return (patch_out uint8 HxWx3, delta float32 HxW).

    ``patch_out`` is the enhanced patch converted as MATLAB ``im2uint8`` does (x255, round, saturate)
    when ``enhance`` is true, else the input itself (ADTrack's day mode). ``delta`` = Lg - Lw is the
    illumination change, 0 where the input luminance is 0, computed in both modes. Never NaN/inf.
    ``region`` (rows, cols), day mode only: delta is computed there alone, 0 elsewhere (the mask reads
    no other pixel); its values there are the same bits.
    """
    arr = _check_patch(patch)
    if region is not None and not enhance:
        lum, lg = _global_adaptation(arr, log_delta, region)
        delta = np.zeros_like(lum)
        delta[region] = lg[region] - lum[region]
        return arr, delta
    lum, lg = _global_adaptation(arr, log_delta)
    delta = lg - lum  # Lg(0) = 0, so delta is 0 where the luminance is 0
    if not enhance:
        return arr, delta
    out = np.empty_like(arr)
    _apply_gain(arr, lum, lg, out)
    return out, delta


def _box_mean(img: np.ndarray, radius: int) -> np.ndarray:
    """Mean over the (2r+1)^2 window clipped to the image (He et al.'s normalised box filter), float64
    from sequential cumulative sums (a fixed order of additions, so the same bits on every CPU)."""
    h, w = img.shape
    c = np.zeros((h + 1, w + 1))
    np.cumsum(np.cumsum(img, axis=0, dtype=np.float64), axis=1, out=c[1:, 1:])
    r0 = np.clip(np.arange(h) - radius, 0, h)
    r1 = np.clip(np.arange(h) + radius + 1, 0, h)
    c0 = np.clip(np.arange(w) - radius, 0, w)
    c1 = np.clip(np.arange(w) + radius + 1, 0, w)
    sums = c[r1][:, c1] - c[r0][:, c1] - c[r1][:, c0] + c[r0][:, c0]
    return sums / np.outer(r1 - r0, c1 - c0)


def altm(patch: np.ndarray, radius: int = 10, eps: float = 0.01, contrast: float = 36.0,
         offset: float = 10.0, log_delta: float = DEFAULT_DELTA) -> tuple[np.ndarray, np.ndarray]:
    """Both stages of Ahn et al. 2013: :func:`sse`'s global adaptation Lg, then the local one,
    ``Lout = alpha log(Lg / Hg + beta)`` with Hg the self-guided filter of Lg (``radius``, ``eps``),
    ``alpha = 1 + contrast Lg / max Lg``, ``beta = offset x`` the log-average of Lg, Lout stretched to
    [0, 1]; each colour channel is multiplied by Lout / Lw. Returns ``(patch_out, delta)`` with
    :func:`sse`'s delta (the global stage's illumination change, so the target-aware mask is ADTrack's).
    """
    arr = _check_patch(patch)
    lum, lg32 = _global_adaptation(arr, log_delta)
    delta = lg32 - lum
    lg = lg32.astype(np.float64)
    lg_max = float(lg.max())
    if lg_max <= 0.0:
        return arr, delta
    mean_i = _box_mean(lg, radius)
    var_i = _box_mean(lg * lg, radius) - mean_i * mean_i
    a = var_i / (var_i + eps)
    b = mean_i - a * mean_i
    hg = _box_mean(a, radius) * lg + _box_mean(b, radius)
    beta = offset * math.exp(float(portable_math.log(lg + log_delta).mean()))
    alpha = 1.0 + contrast * lg / lg_max
    ratio = np.divide(lg, hg, out=np.zeros_like(lg), where=hg > 0)
    lout = alpha * portable_math.log(ratio + beta)
    lo, hi = float(lout.min()), float(lout.max())
    lout = ((lout - lo) / (hi - lo) if hi > lo else np.zeros_like(lout)).astype(np.float32)
    out = np.empty_like(arr)
    _apply_gain(arr, lum, lout, out)
    return out, delta


def enhance_uint8(patch: np.ndarray) -> np.ndarray:
    """The enhanced patch only (uint8 HxWx3): the scale filter's preprocessing hook in night mode."""
    return sse(patch, enhance=True)[0]
