"""BACF tracker: registry, configuration, the reference sizing rules, tracking a synthetic target."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import adtrack
from adtrack.errors import ConfigError
from adtrack.trackers.bacf import BACF, BACFConfig


def _scene(h: int = 200, w: int = 260, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    small = rng.integers(0, 256, size=(h // 10, w // 10, 3), dtype=np.uint8)
    return cv2.GaussianBlur(cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR), (5, 5), 0)


def _target(size: int = 30, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = rng.integers(0, 256, size=(size // 3, size // 3, 3), dtype=np.uint8)
    return cv2.resize(t, (size, size), interpolation=cv2.INTER_NEAREST)


def _frames(n: int = 12, step: tuple[int, int] = (2, 3)) -> tuple[list[np.ndarray], list[tuple[int, int]]]:
    bg, tgt = _scene(), _target()
    frames, corners = [], []
    for i in range(n):
        y, x = 70 + step[0] * i, 90 + step[1] * i
        f = bg.copy()
        f[y : y + 30, x : x + 30] = tgt
        frames.append(f)
        corners.append((x, y))
    return frames, corners


def test_registered_with_reference_defaults() -> None:
    assert "bacf" in adtrack.available()
    cfg = adtrack.make_config("bacf")
    assert isinstance(cfg, BACFConfig)
    assert (cfg.cell_size, cfg.learning_rate, cfg.newton_iterations) == (4, 0.013, 50)
    assert (cfg.number_of_scales, cfg.scale_step) == (5, 1.01)
    assert (cfg.admm_iterations, cfg.admm_lambda, cfg.filter_max_area) == (2, 0.01, 2500)
    assert cfg.output_sigma_factor == pytest.approx(1 / 16)
    t = adtrack.create("bacf", learning_rate=0.02)
    assert isinstance(t, BACF) and t.config.learning_rate == 0.02


@pytest.mark.parametrize("bad", [{"cell_size": 0}, {"number_of_scales": 0}, {"learning_rate": 2.0},
                                 {"admm_iterations": 0}])
def test_bad_config_raises(bad: dict) -> None:
    with pytest.raises(ConfigError):
        adtrack.create("bacf", **bad)


def test_sizing_rules_small_and_large_targets() -> None:
    frame = _scene(400, 500)
    small = adtrack.create("bacf")
    small.init(frame, (100, 100, 20, 24))  # search area 5x target = 150 cells at cell 4: cell shrinks
    assert small.cell == 3
    assert small.sz[0] == small.sz[1] and small.sz[0] % small.cell == 0
    big = adtrack.create("bacf")
    big.init(frame, (100, 100, 80, 120))
    assert big.cell == 4 and big.use_sz == (50, 50)
    assert big.scale == pytest.approx(np.sqrt(80 * 120 / 16 * 25 / 2500))
    # reference first rect: pos - floor(ts/2) with pos = floor([y x] + floor([h w]/2)) in 1-based pixels
    x, y, w, h = big.current_box()
    assert (w, h) == (80.0, 120.0) and (x, y) == (100.0, 100.0)


def test_tracks_translating_target() -> None:
    frames, corners = _frames(14)
    t = adtrack.create("bacf")
    t.init(frames[0], (*corners[0], 30, 30))
    for f, (x, y) in zip(frames[1:], corners[1:], strict=True):
        box = t.update(f)
        assert abs(box.x - x) <= 2.5 and abs(box.y - y) <= 2.5
        assert 25 <= box.w <= 35 and 25 <= box.h <= 35


def test_gray_frames_and_border_target() -> None:
    frames, corners = _frames(5, step=(-6, -8))
    gray = [np.repeat(cv2.cvtColor(f, cv2.COLOR_RGB2GRAY)[:, :, None], 3, axis=2) for f in frames]
    t = adtrack.create("bacf")
    t.init(gray[0], (*corners[0], 30, 30))
    assert t._gray
    for f in gray[1:]:
        b = t.update(f)
        assert np.all(np.isfinite(b)) and b.w > 0
    edge = adtrack.create("bacf")
    edge.init(frames[0], (0, 0, 15, 12))  # search window mostly outside the frame: replicate padding
    assert np.all(np.isfinite(edge.update(frames[1])))


def test_deterministic() -> None:
    frames, corners = _frames(6)
    runs = []
    for _ in range(2):
        t = adtrack.create("bacf")
        t.init(frames[0], (*corners[0], 30, 30))
        runs.append([tuple(t.update(f)) for f in frames[1:]])
    assert runs[0] == runs[1]


def test_fused_model_update_has_numpys_bits() -> None:
    """The one-pass model update equals ``(1 - lr) * model + lr * xf`` on complex64, signed zeros too."""
    from adtrack.trackers.bacf_fast import _blend_in_place

    rng = np.random.default_rng(4)
    model = (rng.standard_normal((9, 5, 7)) + 1j * rng.standard_normal((9, 5, 7))).astype(np.complex64)
    xf = (rng.standard_normal((9, 5, 7)) + 1j * rng.standard_normal((9, 5, 7))).astype(np.complex64)
    model[0] = 0
    model[1].real = -0.0
    xf[2] = -0.0
    lr = 0.013
    want = (1.0 - lr) * model + lr * xf
    got = model.copy()
    _blend_in_place(got, xf, np.float32(1.0 - lr), np.float32(lr))
    assert want.dtype == np.complex64
    assert np.array_equal(got.view(np.uint32), want.view(np.uint32))
