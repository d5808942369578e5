"""Immerkær's noise estimate (adtrack.noise): white noise of known sigma is measured, smooth image
structure and already-smoothed noise are not, and the figure is exact integer arithmetic."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from adtrack.errors import BadFrameError
from adtrack.noise import noise_sigma_and_mean, noise_to_signal


def _ramp(h: int = 120, w: int = 160) -> np.ndarray:
    yy, xx = np.mgrid[0:h, 0:w]
    return (60 + 0.5 * xx + 0.3 * yy).astype(np.float64)


@pytest.mark.parametrize("sigma", [2.0, 5.0, 10.0])
def test_white_noise_sigma_is_recovered(sigma: float) -> None:
    rng = np.random.default_rng(int(sigma))
    img = np.clip(np.rint(_ramp()[:, :, None] + rng.normal(0, sigma, (120, 160, 3))), 0, 255).astype(np.uint8)
    est, mean = noise_sigma_and_mean(img)
    assert est == pytest.approx(sigma, rel=0.1)
    assert mean == pytest.approx(img.mean())


def test_smooth_structure_and_smoothed_noise_barely_register() -> None:
    rng = np.random.default_rng(3)
    ramp = np.rint(_ramp()).astype(np.uint8)
    assert noise_sigma_and_mean(ramp)[0] < 0.5  # a linear ramp: only its rounding
    noisy = np.clip(_ramp() + rng.normal(0, 6.0, (120, 160)), 0, 255).astype(np.float32)
    blurred = np.rint(cv2.GaussianBlur(noisy, (0, 0), 1.5)).astype(np.uint8)  # an ISP's or codec's smoothing
    white = np.rint(noisy).astype(np.uint8)
    assert noise_sigma_and_mean(blurred)[0] < 0.25 * noise_sigma_and_mean(white)[0]


def test_ratio_exact_integer_sums_and_bad_input() -> None:
    img = np.zeros((4, 5, 3), np.uint8)
    img[1, 2, 0] = 8  # one bright element: |response| 4*8 at its centre, 2*8 and 8 around (interior only)
    sigma, mean = noise_sigma_and_mean(img)
    # interior (rows 1..2, cols 1..3) responses of channel 0: (1,1): -16, (1,2): 32, (1,3): -16,
    # (2,1): 8, (2,2): -16, (2,3): 8 -> sum of |.| = 96
    assert sigma == np.sqrt(np.pi / 2) * 96 / (6 * 3 * 2 * 3)
    assert mean == 8 / 60
    assert noise_to_signal(img) == sigma / mean
    assert noise_to_signal(np.zeros((5, 5), np.uint8)) == 0.0
    with pytest.raises(BadFrameError, match="noise estimate"):
        noise_sigma_and_mean(np.zeros((2, 9), np.uint8))
    with pytest.raises(BadFrameError, match="noise estimate"):
        noise_sigma_and_mean(np.zeros((9, 9), np.float32))
