"""SSE enhancer (spec section 4) on constructed patches with known values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adtrack.enhancement import enhance_uint8, sse
from adtrack.errors import BadFrameError


def test_constant_gray_patch_maps_to_white() -> None:
    patch = np.full((8, 6, 3), 40, np.uint8)
    out, delta = sse(patch)
    assert out.dtype == np.uint8 and out.shape == patch.shape
    assert np.all(out == 255)  # Lg == 1 everywhere, so each channel becomes c * (1 / (c/255))
    np.testing.assert_allclose(delta, 1.0 - 40 / 255, rtol=1e-6)


def test_two_level_patch_matches_closed_form() -> None:
    patch = np.zeros((4, 4, 3), np.uint8)
    patch[:2] = 10
    patch[2:] = 100
    a, b = 10 / 255, 100 / 255
    aver = math.exp(0.5 * (math.log(0.001 + a) + math.log(0.001 + b)))
    lg = lambda v: math.log(v / aver + 1) / math.log(b / aver + 1)  # noqa: E731
    out, delta = sse(patch)
    np.testing.assert_allclose(delta[0, 0], lg(a) - a, rtol=1e-5)
    np.testing.assert_allclose(delta[3, 3], lg(b) - b, rtol=1e-5)
    assert out[0, 0, 0] == int(math.floor(10 * lg(a) / a + 0.5))
    assert out[3, 3, 0] == int(math.floor(100 * lg(b) / b + 0.5))
    assert out[0, 0, 0] > 10  # dark pixels are brightened


def test_colour_ratios_kept() -> None:
    patch = np.zeros((2, 2, 3), np.uint8)
    patch[..., 0], patch[..., 1], patch[..., 2] = 20, 10, 5
    patch[1, 1] = (60, 30, 15)
    out, _ = sse(patch)
    ratio = out[0, 0].astype(float) / out[0, 0, 2]
    np.testing.assert_allclose(ratio, [4, 2, 1], rtol=0.05)


def test_day_mode_returns_input_but_still_delta() -> None:
    rng = np.random.default_rng(0)
    patch = rng.integers(0, 60, (16, 16, 3), dtype=np.uint8)
    out, delta = sse(patch, enhance=False)
    assert out is patch or np.array_equal(out, patch)
    enhanced, delta2 = sse(patch)
    np.testing.assert_array_equal(delta, delta2)
    np.testing.assert_array_equal(enhance_uint8(patch), enhanced)
    assert enhanced.mean() > patch.mean()


def test_day_mode_delta_in_a_region_has_the_bits_of_the_whole_map() -> None:
    rng = np.random.default_rng(3)
    patch = rng.integers(0, 256, (40, 36, 3), dtype=np.uint8)
    region = (slice(9, 27), slice(4, 30))
    out, delta = sse(patch, enhance=False, region=region)
    _, whole = sse(patch, enhance=False)
    assert out is patch or np.array_equal(out, patch)
    assert delta[region].tobytes() == whole[region].tobytes()
    outside = delta.copy()
    outside[region] = 0
    assert not outside.any()
    enhanced, night_delta = sse(patch, region=region)  # night: the whole map, as without a region
    assert night_delta.tobytes() == whole.tobytes() and np.array_equal(enhanced, sse(patch)[0])


@pytest.mark.parametrize("value", [0, 255])
def test_black_and_saturated_patches_are_finite(value: int) -> None:
    patch = np.full((5, 5, 3), value, np.uint8)
    out, delta = sse(patch)
    assert np.all(np.isfinite(delta))
    assert np.all(out == value)
    np.testing.assert_allclose(delta, 0.0, atol=1e-6)


def test_black_pixels_get_zero_delta() -> None:
    patch = np.zeros((3, 3, 3), np.uint8)
    patch[1, 1] = 50
    out, delta = sse(patch)
    assert delta[0, 0] == 0 and out[0, 0].sum() == 0
    assert out[1, 1, 0] == 255


def test_rejects_non_uint8() -> None:
    with pytest.raises(BadFrameError):
        sse(np.zeros((4, 4, 3), np.float32))


def test_box_mean_is_the_clipped_window_mean() -> None:
    from adtrack.enhancement import _box_mean

    img = np.random.default_rng(3).random((9, 7))
    got = _box_mean(img, 2)
    for i, j in ((0, 0), (4, 3), (8, 6), (2, 5)):
        win = img[max(i - 2, 0):i + 3, max(j - 2, 0):j + 3]
        assert got[i, j] == pytest.approx(win.mean(), rel=1e-12)


def test_two_stage_enhancer_lifts_local_contrast_in_the_dark_part() -> None:
    from adtrack.enhancement import altm

    rng = np.random.default_rng(0)
    patch = np.empty((64, 64, 3), np.uint8)
    patch[:, :32] = (4 + 3 * (rng.random((64, 32)) > 0.5))[:, :, None]  # faint texture in the dark
    patch[:, 32:] = 180
    out1, delta1 = sse(patch)
    out2, delta2 = altm(patch, radius=6)
    assert np.array_equal(delta1, delta2)  # the mask keeps the global stage's illumination change
    assert out2.dtype == np.uint8 and out2.shape == patch.shape

    def contrast(img: np.ndarray) -> float:
        dark = img[:, 4:28].astype(float)
        return dark.std() / dark.mean()

    assert contrast(out2) > 1.2 * contrast(out1)
    assert out2[:, :32].mean() > patch[:, :32].mean()  # and the dark part is still brightened
