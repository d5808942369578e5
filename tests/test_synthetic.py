"""Embedded synthetic sequences and the low-light renderer."""

from __future__ import annotations

import time

import cv2
import numpy as np
import pytest

from adtrack.datasets import Sequence
from adtrack.errors import BadFrameError
from adtrack.synthetic import (
    BACKGROUNDS,
    NIGHT_LUMINANCE_THRESHOLD,
    LowLightConfig,
    log_average_luminance,
    low_light,
    make_sequence,
)


@pytest.fixture(scope="module")
def day() -> Sequence:
    return make_sequence(seed=7)


@pytest.fixture(scope="module")
def night() -> Sequence:
    return make_sequence(night=True, seed=7)


def test_shapes_dtypes_and_ground_truth_inside(day: Sequence, night: Sequence) -> None:
    for seq in (day, night):
        assert len(seq) == 60 and seq.frames_in_memory is not None
        assert seq.ground_truth.shape == (60, 4) and seq.ground_truth.dtype == np.float64
        for frame in seq.frames():
            assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
        x, y, w, h = seq.ground_truth.T
        assert (w >= 4).all() and (h >= 4).all()
        assert (x >= 0).all() and (y >= 0).all() and (x + w <= 640).all() and (y + h <= 480).all()
    np.testing.assert_array_equal(day.ground_truth, night.ground_truth)
    assert day.dataset == "synthetic" and day.name != night.name


def test_target_moves_smoothly_and_changes_scale(day: Sequence) -> None:
    gt = day.ground_truth
    centres = gt[:, :2] + gt[:, 2:] / 2
    steps = np.linalg.norm(np.diff(centres, axis=0), axis=1)
    assert steps.max() < 12 and steps.sum() > 60  # moves, never jumps
    area = gt[:, 2] * gt[:, 3]
    assert area.max() / area.min() > 1.15


def test_ground_truth_marks_the_pasted_target(day: Sequence) -> None:
    # The target differs from the scene it covers: the frame inside the box is not the background.
    other = make_sequence(seed=8)
    x, y, w, h = day.ground_truth[10].astype(int)
    patch = day.frame(10)[y : y + h, x : x + w].astype(np.float32)
    # Identical pixels at the same place of a clip with another path mean the box hides nothing.
    assert np.abs(patch - other.frame(10)[y : y + h, x : x + w]).mean() > 10


def test_deterministic_by_seed() -> None:
    a, b = make_sequence(night=True, seed=3, n_frames=5), make_sequence(night=True, seed=3, n_frames=5)
    c = make_sequence(night=True, seed=4, n_frames=5)
    np.testing.assert_array_equal(a.ground_truth, b.ground_truth)
    assert all(np.array_equal(f, g) for f, g in zip(a.frames(), b.frames(), strict=True))
    assert not np.array_equal(a.ground_truth, c.ground_truth)
    assert not np.array_equal(a.frame(0), c.frame(0))


@pytest.mark.parametrize("background", BACKGROUNDS)
def test_luminance_day_above_night_well_below(background: str) -> None:
    day = make_sequence(seed=1, n_frames=3, size=(240, 320), background=background)
    night = make_sequence(night=True, seed=1, n_frames=3, size=(240, 320), background=background)
    for i in range(3):
        assert log_average_luminance(day.frame(i)) > NIGHT_LUMINANCE_THRESHOLD
        assert 0.02 < log_average_luminance(night.frame(i)) < 0.11


def test_night_target_remains_trackable(night: Sequence) -> None:
    # Normalised cross-correlation of the target in one night frame finds it in the next one.
    for i in (5, 30, 50):
        x, y, w, h = night.ground_truth[i].astype(int)
        template = night.frame(i)[y : y + h, x : x + w]
        score = cv2.matchTemplate(night.frame(i + 1), template, cv2.TM_CCOEFF_NORMED)
        _, best, _, (bx, by) = cv2.minMaxLoc(score)
        nx, ny = night.ground_truth[i + 1, :2]
        assert abs(bx - nx) <= 3 and abs(by - ny) <= 3 and best > 0.3


def test_low_light_model() -> None:
    frame = np.full((64, 80, 3), 180, np.uint8)
    a, b = low_light(frame, seed=5), low_light(frame, seed=5)
    assert a.dtype == np.uint8 and a.shape == frame.shape
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, low_light(frame, seed=6))
    means = a.reshape(-1, 3).mean(axis=0)
    assert means[0] > means[1] > means[2]  # warm cast
    assert a.std() > 1.0  # noisy
    assert low_light(frame, seed=5, exposure=0.2).mean() > a.mean()
    dark = low_light(np.zeros_like(frame), seed=1, config=LowLightConfig(read_noise=0.0))
    assert dark.max() == 0
    brighter_noise = low_light(frame, seed=5, full_well=200.0)
    assert brighter_noise.std() > a.std()


def test_low_light_rejects_bad_frames() -> None:
    with pytest.raises(BadFrameError, match="uint8"):
        low_light(np.zeros((4, 4, 3), np.float32))
    with pytest.raises(BadFrameError):
        low_light(np.zeros((4, 4), np.uint8))
    with pytest.raises(BadFrameError):
        log_average_luminance(np.zeros((4, 4), np.uint8))


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="background"):
        make_sequence(background="moon")
    with pytest.raises(BadFrameError, match="too small"):
        make_sequence(size=(32, 32))
    with pytest.raises(ValueError, match="n_frames"):
        make_sequence(n_frames=0)


def test_log_average_luminance_formula() -> None:
    frame = np.zeros((2, 2, 3), np.uint8)
    frame[0, 0] = (255, 0, 0)
    frame[1, 1] = (0, 0, 255)
    lum = np.array([0.299, 0.0, 0.0, 0.114])
    assert log_average_luminance(frame) == pytest.approx(np.exp(np.log(0.001 + lum).mean()), rel=1e-5)


def test_fast_enough() -> None:
    make_sequence(night=True, n_frames=1)  # compile / warm caches
    start = time.perf_counter()
    make_sequence(night=True, seed=2)
    assert time.perf_counter() - start < 5.0  # ~0.5 s on an idle core; loose for a shared machine
