"""OpenCV's CSRT, KCF and MOSSE trackers behind the adtrack Tracker interface (baselines)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import cv2
import numpy as np

from ..boxes import Box
from ..errors import ConfigError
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
    which is process-wide in OpenCV."""

    algorithm: Algorithm = "csrt"
    threads: int | None = None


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
        super().__init__(config)
        self._factory = factories[config.algorithm]
        self._impl: Any = None
        self._box: Box | None = None

    @staticmethod
    def _rect(box: Box, shape: tuple[int, ...]) -> tuple[int, int, int, int]:
        height, width = shape[:2]
        x = int(np.clip(np.floor(box.x + 0.5), 0, width - 1))
        y = int(np.clip(np.floor(box.y + 0.5), 0, height - 1))
        w = int(np.clip(np.floor(box.w + 0.5), 1, width - x))
        h = int(np.clip(np.floor(box.h + 0.5), 1, height - y))
        return x, y, w, h

    def _init(self, frame: np.ndarray, box: Box) -> None:
        if self.config.threads is not None:
            cv2.setNumThreads(self.config.threads)
        self._impl = self._factory()
        bgr = cv2.cvtColor(frame, cv2.COLOR_RGB2BGR)
        self._impl.init(bgr, self._rect(box, frame.shape))
        self._box = box

    def _update(self, frame: np.ndarray) -> Box:
        assert self._box is not None
        ok, rect = self._impl.update(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        if ok and rect[2] > 0 and rect[3] > 0:
            self._box = Box(*(float(v) for v in rect))
        return self._box


register("opencv_csrt", OpenCVTracker, OpenCVTrackerConfig, "OpenCV CSRT (CSR-DCF)", algorithm="csrt")
register("opencv_kcf", OpenCVTracker, OpenCVTrackerConfig, "OpenCV KCF", algorithm="kcf")
register("opencv_mosse", OpenCVTracker, OpenCVTrackerConfig, "OpenCV MOSSE (legacy)", algorithm="mosse")
