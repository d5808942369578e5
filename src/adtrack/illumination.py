"""Illumination adaptation (ADTrack Sec. III-A): the day/night decision on a sequence's first frame.

``luminance`` is the world luminance L = 0.299R + 0.587G + 0.114B on 0..1 values, the log-average
luminance is exp(mean(log(delta + L))) and a frame is night when that value is below ``tau``. The
authors' code decides once, on the whole first frame; the benchmark toolkit reuses these functions.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from . import portable_math
from .errors import BadFrameError

Mode = Literal["day", "night"]

LUMA_WEIGHTS = (0.299, 0.587, 0.114)
DEFAULT_DELTA = 0.001
DEFAULT_TAU = 0.148

# smallest argument ever passed to log, so a non-positive delta on an all-black frame stays finite
_LOG_FLOOR = 1e-12


def _as_unit_rgb(rgb: np.ndarray) -> np.ndarray:
    """``rgb`` as an HxWx3 array of 0..1 values (uint8/uint16 scaled; floats taken as 0..1)."""
    arr = np.asarray(rgb)
    if arr.ndim == 2:
        arr = arr[:, :, None]
    if arr.ndim != 3 or arr.shape[2] not in (1, 3, 4) or arr.shape[0] < 1 or arr.shape[1] < 1:
        raise BadFrameError(f"image has shape {arr.shape}; expected HxW or HxWx3")
    if arr.shape[2] == 1:
        arr = np.repeat(arr, 3, axis=2)
    elif arr.shape[2] == 4:
        arr = arr[:, :, :3]
    if arr.dtype == np.uint8:
        return arr
    if arr.dtype == np.uint16:
        return arr.astype(np.float64) / 65535.0
    if arr.dtype == np.bool_:
        return arr.astype(np.float64)
    if np.issubdtype(arr.dtype, np.floating):
        if not np.all(np.isfinite(arr)):
            raise BadFrameError("image contains NaN or inf values")
        return arr
    raise BadFrameError(f"image has unsupported dtype {arr.dtype}")


def luminance(rgb: np.ndarray, dtype: type = np.float64) -> np.ndarray:
    """World luminance 0.299R + 0.587G + 0.114B of ``rgb`` on 0..1 values (HxW array of ``dtype``).

    uint8 input is divided by 255 (MATLAB ``im2double``); float input is taken as already 0..1.
    Grayscale (HxW or HxWx1) input is replicated to three channels, so L equals the gray value.
    """
    arr = _as_unit_rgb(rgb)
    scale = 1.0 / 255.0 if arr.dtype == np.uint8 else 1.0
    wr, wg, wb = (np.asarray(w * scale, dtype=dtype) for w in LUMA_WEIGHTS)
    out = arr[:, :, 0].astype(dtype) * wr
    out += arr[:, :, 1].astype(dtype) * wg
    out += arr[:, :, 2].astype(dtype) * wb
    return out


def log_average_of(lum: np.ndarray, delta: float = DEFAULT_DELTA) -> float:
    """exp(mean(log(delta + lum))) of a luminance map; finite for all-black maps and any delta >= 0."""
    values = np.asarray(lum)
    if values.size == 0:
        raise BadFrameError("cannot take the log-average luminance of an empty image")
    # the portable log and the C library's exp: numpy's float64 log and exp are SVML on AVX-512 CPUs
    # and round differently there, which would move the decision at the threshold with the machine
    logs = portable_math.log(np.maximum(values.astype(np.float64) + delta, _LOG_FLOOR))
    return math.exp(float(np.mean(logs, dtype=np.float64)))


def log_average_luminance(rgb: np.ndarray, delta: float = DEFAULT_DELTA) -> float:
    """Log-average luminance exp(mean(log(delta + L))) of ``rgb`` (paper Eq. 2, delta = 0.001)."""
    if not np.isfinite(delta) or delta < 0:
        raise ValueError(f"delta must be a finite value >= 0, got {delta}")
    return log_average_of(luminance(rgb), delta)


def is_night(rgb: np.ndarray, tau: float = DEFAULT_TAU, delta: float = DEFAULT_DELTA) -> bool:
    """True when the log-average luminance of ``rgb`` is below ``tau`` (paper Eq. 3, tau = 0.148)."""
    return log_average_luminance(rgb, delta) < tau


def decide_mode(rgb: np.ndarray, tau: float = DEFAULT_TAU, delta: float = DEFAULT_DELTA) -> Mode:
    """``"night"`` or ``"day"`` for a first frame, by :func:`is_night`."""
    return "night" if is_night(rgb, tau, delta) else "day"
