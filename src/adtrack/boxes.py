"""Bounding boxes: (x, y, w, h), 0-based, top-left corner, floats."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from .errors import BadBoxError


class Box(NamedTuple):
    """An axis-aligned box in 0-based pixel coordinates (top-left corner, width, height)."""

    x: float
    y: float
    w: float
    h: float

    @property
    def center(self) -> tuple[float, float]:
        return (self.x + self.w / 2.0, self.y + self.h / 2.0)


def as_box(box: Sequence[float]) -> Box:
    """Convert a 4-sequence to a :class:`Box`, rejecting non-finite values and w or h <= 0."""
    try:
        values = [float(v) for v in box]
    except (TypeError, ValueError) as exc:
        raise BadBoxError(f"box {box!r} is not four numbers x,y,w,h") from exc
    if len(values) != 4:
        raise BadBoxError(f"box {box!r} has {len(values)} values; expected x,y,w,h")
    if not all(math.isfinite(v) for v in values):
        raise BadBoxError(f"box {tuple(values)} has a NaN or infinite value")
    if values[2] <= 0 or values[3] <= 0:
        raise BadBoxError(f"box {tuple(values)} has width or height <= 0")
    return Box(*values)


def clip_box_to_frame(box: Sequence[float], frame_shape: tuple[int, ...], min_size: float = 1.0) -> Box:
    """Validate ``box`` and clip it to a frame of ``frame_shape`` (H, W, ...).

    Raises :class:`BadBoxError` when no part of the box lies inside the frame. Sizes below
    ``min_size`` are raised to it.
    """
    b = as_box(box)
    height, width = int(frame_shape[0]), int(frame_shape[1])
    x0, y0 = max(b.x, 0.0), max(b.y, 0.0)
    x1, y1 = min(b.x + b.w, float(width)), min(b.y + b.h, float(height))
    if x1 <= x0 or y1 <= y0:
        raise BadBoxError(f"box {tuple(b)} lies outside the {width}x{height} frame")
    w, h = max(x1 - x0, min_size), max(y1 - y0, min_size)
    return Box(min(x0, width - w), min(y0, height - h), w, h)
