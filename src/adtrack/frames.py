"""Conversion of user frames to the HxWx3 uint8 RGB arrays every tracker works on."""

from __future__ import annotations

import numpy as np

from .errors import BadFrameError


def as_rgb_uint8(frame: np.ndarray) -> np.ndarray:
    """Return ``frame`` as a contiguous HxWx3 uint8 RGB array.

    Accepted: HxW grayscale (replicated to three channels), HxWx1, HxWx3 RGB, HxWx4 RGBA (alpha
    dropped); uint8, uint16 (scaled by 255/65535), bool, and float in [0, 1]. Anything else raises
    :class:`BadFrameError` with a one-line reason.
    """
    arr = np.asarray(frame)
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[:, :, 0]
    if arr.ndim == 2:
        arr = np.repeat(arr[:, :, None], 3, axis=2)
    elif arr.ndim == 3 and arr.shape[2] == 4:
        arr = arr[:, :, :3]
    elif not (arr.ndim == 3 and arr.shape[2] == 3):
        raise BadFrameError(f"frame has shape {arr.shape}; expected HxW, HxWx3 or HxWx4")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise BadFrameError(f"frame is empty (shape {arr.shape})")
    if arr.dtype == np.uint8:
        return np.ascontiguousarray(arr)
    if arr.dtype.kind == "u" and arr.dtype.itemsize == 2:  # any byte order: '>u2' != np.uint16
        return np.ascontiguousarray(((arr.astype(np.float32) * (255.0 / 65535.0)) + 0.5).astype(np.uint8))
    if arr.dtype == np.bool_:
        return np.ascontiguousarray(arr.astype(np.uint8) * 255)
    if np.issubdtype(arr.dtype, np.floating):
        if not np.all(np.isfinite(arr)):
            raise BadFrameError("frame contains NaN or inf values")
        return np.ascontiguousarray((np.clip(arr, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8))
    if np.issubdtype(arr.dtype, np.integer):
        return np.ascontiguousarray(np.clip(arr, 0, 255).astype(np.uint8))
    raise BadFrameError(f"frame has unsupported dtype {arr.dtype}")
