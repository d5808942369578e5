"""Illumination decider (spec section 3) on constructed images and on the shared first frames."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from adtrack.datasets.sequence import read_frame
from adtrack.errors import BadFrameError
from adtrack.illumination import decide_mode, is_night, log_average_luminance, luminance


def test_luminance_weights_on_primaries() -> None:
    img = np.zeros((1, 4, 3), np.uint8)
    img[0, 0] = (255, 0, 0)
    img[0, 1] = (0, 255, 0)
    img[0, 2] = (0, 0, 255)
    img[0, 3] = (255, 255, 255)
    np.testing.assert_allclose(luminance(img)[0], [0.299, 0.587, 0.114, 1.0], atol=1e-12)


def test_float_input_taken_as_unit_range_and_gray_replicated() -> None:
    np.testing.assert_allclose(luminance(np.full((2, 2, 3), 0.25)), 0.25)
    np.testing.assert_allclose(luminance(np.full((3, 3), 51, np.uint8)), 0.2)


def test_log_average_known_values() -> None:
    assert log_average_luminance(np.full((5, 7, 3), 0.5)) == pytest.approx(0.501)
    half = np.zeros((2, 10, 3), np.uint8)
    half[1] = 255
    assert log_average_luminance(half) == pytest.approx(math.sqrt(0.001 * 1.001))
    assert log_average_luminance(half, delta=0.01) == pytest.approx(math.sqrt(0.01 * 1.01))


def test_all_black_frame_is_finite_and_night() -> None:
    black = np.zeros((9, 9, 3), np.uint8)
    assert log_average_luminance(black) == pytest.approx(0.001)
    assert math.isfinite(log_average_luminance(black, delta=0.0))
    assert is_night(black)
    assert decide_mode(black) == "night"


def test_threshold_is_strict() -> None:
    level = 0.148 - 0.001  # log-average is exactly 0.148 for a constant image of this luminance
    img = np.full((4, 4, 3), level)
    assert decide_mode(img) == "day"
    assert decide_mode(np.full((4, 4, 3), level - 1e-6)) == "night"
    assert decide_mode(img, tau=0.2) == "night"


def test_bad_input_raises() -> None:
    with pytest.raises(BadFrameError):
        luminance(np.zeros((4, 4, 5)))
    with pytest.raises(BadFrameError):
        log_average_luminance(np.full((2, 2, 3), np.nan))


def _first_frame(seq_dir: Path) -> np.ndarray:
    return read_frame(sorted((seq_dir / "img").glob("*.jpg"))[0])


def test_shared_day_sequences_are_day_and_person11_is_night(shared_sequences: Path) -> None:
    day = [p for p in sorted(shared_sequences.glob("*/*")) if (p / "groundtruth_rect.txt").is_file()]
    assert day, "no annotated shared sequences found"
    for seq in day:
        assert decide_mode(_first_frame(seq)) == "day", seq.name
    assert decide_mode(_first_frame(shared_sequences / "UAVDark135_noGT" / "person11")) == "night"
