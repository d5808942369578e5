"""The OpenCV baselines behind the adtrack Tracker interface."""

from __future__ import annotations

import numpy as np
import pytest

import adtrack
from adtrack.errors import ConfigError
from adtrack.evaluation import metrics


def moving_square(n: int = 12, size: int = 96, step: int = 2, seed: int = 0) -> tuple[list, np.ndarray]:
    rng = np.random.default_rng(seed)
    background = rng.integers(0, 60, size=(size, size, 3), dtype=np.uint8)
    frames, gt = [], []
    for i in range(n):
        f = background.copy()
        x, y = 20 + step * i, 30 + i
        f[y : y + 20, x : x + 20] = [230, 40, 40]
        f[y + 5 : y + 10, x + 5 : x + 15] = [20, 200, 20]  # texture so the filter has structure
        frames.append(f)
        gt.append([x, y, 20, 20])
    return frames, np.asarray(gt, dtype=np.float64)


# OpenCV 5.1's legacy MOSSE reports failure on almost every update (its PSR test), so the wrapper
# holds the last box; it is checked for that contract below, not for accuracy.
@pytest.mark.parametrize("name", ["opencv_csrt", "opencv_kcf"])
def test_tracks_a_moving_square(name: str) -> None:
    frames, gt = moving_square()
    t = adtrack.create(name)
    t.init(frames[0], gt[0])
    boxes = [gt[0]] + [np.asarray(t.update(f)) for f in frames[1:]]
    assert metrics.distance_precision(np.asarray(boxes), gt) >= 0.9


def test_failed_update_keeps_last_box() -> None:
    frames, gt = moving_square()
    t = adtrack.create("opencv_kcf")
    t.init(frames[0], gt[0])
    last = t.update(frames[1])
    flat = np.zeros_like(frames[0])  # nothing to correlate with: KCF reports failure or drifts in-frame
    box = t.update(flat)
    assert np.all(np.isfinite(box)) and box.w > 0 and box.h > 0
    mosse = adtrack.create("opencv_mosse")
    mosse.init(frames[0], gt[0])
    lost = mosse.update(np.full_like(frames[0], 255))
    assert lost == mosse._last_box and tuple(lost) == pytest.approx(tuple(gt[0]))  # MOSSE fails: kept
    assert last is not None


def test_config_and_registry() -> None:
    assert {"opencv_csrt", "opencv_kcf", "opencv_mosse"} <= set(adtrack.available())
    assert adtrack.make_config("opencv_kcf").algorithm == "kcf"
    assert adtrack.make_config("opencv_csrt", threads=1).threads == 1
    with pytest.raises(ConfigError):
        adtrack.create("opencv_csrt", algorithm="tld")
    with pytest.raises(ConfigError):
        adtrack.create("opencv_csrt", nonsense=3)
