"""OpenCV's CSRT, KCF and MOSSE trackers behind the adtrack Tracker interface (baselines)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import cv2
import numpy as np

from ..boxes import Box
from ..errors import BadBoxError, ConfigError
from ..registry import register
from .base import Tracker

Algorithm = Literal["csrt", "kcf", "mosse"]


def _factories() -> dict[str, Callable[[], Any]]:
    return {
        "csrt": cv2.TrackerCSRT_create,
        "kcf": cv2.TrackerKCF_create,
        "mosse": cv2.legacy.TrackerMOSSE_create,
    }


@dataclass(frozen=True)
class OpenCVTrackerConfig:
    """``algorithm`` picks the OpenCV tracker; ``threads`` (if set) is passed to cv2.setNumThreads,
    which is process-wide in OpenCV.

    OpenCV asserts on some degenerate rectangles (CSRT and MOSSE on a 1-pixel side, CSRT on a
    2-pixel side at the frame's right or bottom edge and on boxes more elongated than about 36:1), so
    the rectangle handed to OpenCV is grown, centred and inside the frame, to at least ``min_side``
    pixels and at most ``max_aspect`` : 1; if OpenCV still refuses it, once more to ``retry_side``.
    """

    algorithm: Algorithm = "csrt"  # which cv2 tracker (cv2.TrackerCSRT, ...; OpenCV's own defaults)
    threads: int | None = None  # cv2.setNumThreads, process-wide; None = OpenCV's choice (ours)
    min_side: int = 3  # smallest rectangle side handed to OpenCV, pixels (ours, see above)
    max_aspect: float = 16.0  # largest aspect ratio handed to OpenCV, long : short side (ours)
    retry_side: int = 8  # rectangle side of the one retry when OpenCV refuses, pixels (ours)


class OpenCVTracker(Tracker):
    """Wraps a cv2 tracker: RGB frames become BGR, boxes are rounded to OpenCV's integer rectangles,
    and a failed update keeps the last box."""

    name = "opencv"

    def __init__(self, config: OpenCVTrackerConfig | None = None) -> None:
        config = config or OpenCVTrackerConfig()
        factories = _factories()
        if config.algorithm not in factories:
            raise ConfigError(f"unknown OpenCV algorithm {config.algorithm!r}; expected one of "
                              f"{', '.join(factories)}")
        if config.threads is not None and config.threads < 0:
            raise ConfigError(f"threads must be >= 0, got {config.threads}")
        if config.min_side < 1 or config.retry_side < 1 or not config.max_aspect >= 1.0:
            raise ConfigError(f"min_side and retry_side must be >= 1 and max_aspect >= 1, got "
                              f"{config.min_side}, {config.retry_side}, {config.max_aspect}")
        super().__init__(config)
        self._factory = factories[config.algorithm]
        self._impl: Any = None
        self._box: Box | None = None

    @staticmethod
    def _rect(box: Box, shape: tuple[int, ...], min_side: int = 1,
              max_aspect: float = float("inf")) -> tuple[int, int, int, int]:
        height, width = shape[:2]
        w = max(float(box.w), min_side, box.h / max_aspect)
        h = max(float(box.h), min_side, box.w / max_aspect)
        # a grown side stays centred on the box
        x = box.x if w == box.w else box.x + (box.w - w) / 2
        y = box.y if h == box.h else box.y + (box.h - h) / 2
        w = int(np.clip(np.floor(w + 0.5), 1, width))
        h = int(np.clip(np.floor(h + 0.5), 1, height))
        x = int(np.clip(np.floor(x + 0.5), 0, width - w))
        y = int(np.clip(np.floor(y + 0.5), 0, height - h))
        return x, y, w, h

    def _init(self, frame: np.ndarray, box: Box) -> None:
        c = self.config
        if c.threads is not None:
            cv2.setNumThreads(c.threads)
        self._impl = self._factory()
        bgr = cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)
        rect = self._rect(box, frame.shape, c.min_side, c.max_aspect)
        try:
            self._impl.init(bgr, rect)
        except cv2.error as exc:
            retry = self._rect(box, frame.shape, max(c.min_side, c.retry_side), c.max_aspect)
            try:
                self._impl = self._factory()
                self._impl.init(bgr, retry)
            except cv2.error:
                raise BadBoxError(f"OpenCV {c.algorithm} cannot start on the {rect[2]}x{rect[3]} box at "
                                  f"({rect[0]}, {rect[1]}): {_cv_message(exc)}") from None
        self._box = box

    def _update(self, frame: np.ndarray) -> Box:
        assert self._box is not None
        try:
            ok, rect = self._impl.update(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        except cv2.error:  # an internal assertion on a degenerate state: treat as a lost target
            ok, rect = False, None
        if ok and rect[2] > 0 and rect[3] > 0:
            self._box = Box(*(float(v) for v in rect))
        return self._box


def _cv_message(exc: cv2.error) -> str:
    text = " ".join(str(exc).split())
    return text.split("error: ", 1)[-1] if "error: " in text else text


register("opencv_csrt", OpenCVTracker, OpenCVTrackerConfig, "OpenCV CSRT (CSR-DCF)", algorithm="csrt")
register("opencv_kcf", OpenCVTracker, OpenCVTrackerConfig, "OpenCV KCF", algorithm="kcf")
register("opencv_mosse", OpenCVTracker, OpenCVTrackerConfig, "OpenCV MOSSE (legacy)", algorithm="mosse")
