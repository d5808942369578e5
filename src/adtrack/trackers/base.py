"""The interface every tracker shares: ``init(frame, box)`` then ``update(frame) -> box``."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from ..boxes import Box, clip_box_to_frame
from ..errors import BadFrameError
from ..frames import as_rgb_uint8


class Tracker(ABC):
    """Base class: converts frames and boxes, checks frame size, delegates to ``_init``/``_update``.

    Subclasses receive HxWx3 uint8 RGB frames and a validated 0-based :class:`Box`, and return a
    box-like (x, y, w, h) from ``_update``. The base class guarantees the result is finite with
    positive size.
    """

    name: ClassVar[str] = "tracker"

    def __init__(self, config: Any = None) -> None:
        self.config = config
        self._frame_shape: tuple[int, int] | None = None
        self._last_box: Box | None = None

    def init(self, frame: np.ndarray, box: Sequence[float]) -> None:
        """Start tracking the target in ``box`` (x, y, w, h; 0-based) on ``frame``."""
        rgb = as_rgb_uint8(frame)
        clipped = clip_box_to_frame(box, rgb.shape)
        from .. import compile_cache  # here: `python -m adtrack.compile_cache` must import it first

        compile_cache.ensure_compiled(self.name)  # on a new machine: its kernels, on every core
        self._frame_shape = rgb.shape[:2]
        self._init(rgb, clipped)
        self._last_box = clipped

    def update(self, frame: np.ndarray) -> Box:
        """Locate the target in the next frame and return its box (x, y, w, h; 0-based)."""
        if self._frame_shape is None:
            raise RuntimeError(f"{self.name}: update() called before init()")
        rgb = as_rgb_uint8(frame)
        if rgb.shape[:2] != self._frame_shape:
            raise BadFrameError(
                f"frame size changed from {self._frame_shape[1]}x{self._frame_shape[0]} "
                f"to {rgb.shape[1]}x{rgb.shape[0]} mid-sequence"
            )
        raw = self._update(rgb)
        box = _sanitise(raw, self._last_box)
        self._last_box = box
        return box

    @abstractmethod
    def _init(self, frame: np.ndarray, box: Box) -> None: ...

    @abstractmethod
    def _update(self, frame: np.ndarray) -> Sequence[float]: ...


def _sanitise(raw: Sequence[float], previous: Box | None) -> Box:
    """Never hand out NaN, inf or a non-positive size: fall back to the previous box."""
    if type(raw) is tuple and len(raw) == 4 and all(type(v) is float for v in raw):  # the usual case
        if all(map(math.isfinite, raw)) and raw[2] > 0 and raw[3] > 0:
            return Box(*raw)
        assert previous is not None
        return previous
    values = np.asarray(raw, dtype=np.float64).reshape(-1)
    if values.size == 4 and np.all(np.isfinite(values)) and values[2] > 0 and values[3] > 0:
        return Box(*(float(v) for v in values))
    assert previous is not None
    return previous
