"""DSST scale filter: construction as init_scale.m, detection of a known zoom, reference shift update."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from adtrack.cf import ScaleFilter, ScaleFilterConfig, hann
from adtrack.cf.scale_plain import PlainScaleSteps
from adtrack.errors import ConfigError


def _texture(h: int = 240, w: int = 320, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    small = rng.integers(0, 256, size=(h // 8, w // 8, 3), dtype=np.uint8)
    img = cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC)
    return cv2.GaussianBlur(img, (3, 3), 0)


def _zoom(img: np.ndarray, centre_yx: tuple[float, float], factor: float) -> np.ndarray:
    cy, cx = centre_yx[0] - 1, centre_yx[1] - 1  # 1-based -> 0-based
    m = np.array([[factor, 0, cx * (1 - factor)], [0, factor, cy * (1 - factor)]], dtype=np.float64)
    return cv2.warpAffine(img, m, (img.shape[1], img.shape[0]), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_REFLECT)


def _filter(**kw) -> ScaleFilter:
    cfg = ScaleFilterConfig(**kw)
    return ScaleFilter(cfg, target_sz=(40, 48), base_target_sz=(40, 48), search_sz=(160, 160),
                       image_hw=(240, 320))


def test_construction_follows_init_scale() -> None:
    f = _filter()
    assert f.scale_factors.shape == (33,)
    assert f.scale_factors[16] == 1.0 and f.scale_factors[0] == pytest.approx(1.03**16)
    np.testing.assert_allclose(f.window, hann(33).astype(np.float32))
    # 40*48 = 1920 > 512: factor sqrt(512/1920)
    np.testing.assert_array_equal(f.scale_model_sz, np.floor(np.array([40, 48]) * np.sqrt(512 / 1920)))
    assert f.min_scale_factor == pytest.approx(1.03 ** np.ceil(np.log(5 / 160) / np.log(1.03)))
    assert f.max_scale_factor == pytest.approx(1.03 ** np.floor(np.log(240 / 40) / np.log(1.03)))
    assert int(np.argmax(np.real(np.fft.ifft(f.ysf)))) == 16


def test_sample_shape_and_window() -> None:
    f = _filter()
    xs = f.sample(_texture(), (120, 160), 1.0)
    cells = (f.scale_model_sz // 4).prod()
    assert xs.shape == (cells * 31, 33) and xs.dtype == np.float32
    assert np.all(xs[:, 0] == 0) and np.all(xs[:, -1] == 0)  # hann(33) is 0 at both ends
    assert np.abs(xs[:, 16]).sum() > 0


@pytest.mark.parametrize("zoom", [1.07, 1 / 1.07])
def test_detects_zoom_direction(zoom: float) -> None:
    img = _texture()
    pos = (120.0, 160.0)
    f = _filter(learning_rate=0.02)
    f.update(img, pos, 1.0)
    new_scale, index = f.detect(_zoom(img, pos, zoom), pos, 1.0)
    assert (new_scale > 1.0) == (zoom > 1.0)
    assert abs(np.log(new_scale) - np.log(zoom)) < 0.05
    assert index == int(np.argmin(np.abs(f.scale_factors - new_scale)))
    f.update(img, pos, new_scale)
    assert f.sf_num is not None and f.sf_num.shape == (f.sample(img, pos, 1.0).shape[0], 33)


def test_preprocess_receives_max_scale_crop() -> None:
    seen = []

    def pre(patch: np.ndarray) -> np.ndarray:
        seen.append(patch.shape)
        return 255 - patch

    f = ScaleFilter(ScaleFilterConfig(), (40, 48), (40, 48), (160, 160), (240, 320), preprocess=pre)
    f.sample(_texture(), (120, 160), 1.0)
    expected = tuple(int(v) for v in np.floor(np.array([40, 48]) * 1.03**16))
    assert seen == [expected + (3,)]


def test_reference_shift_update() -> None:
    img = _texture()
    pos = (120.0, 160.0)
    f = _filter(update_sample="shift")
    xs = f.sample(img, pos, 1.0)
    assert np.array_equal(f.shifted_sample(img, pos, 1.0, xs, 16), xs)
    out = f.shifted_sample(img, pos, 1.0, xs, 18)  # shift +2: columns move left, re-windowed
    w = f.window
    np.testing.assert_allclose(out[:, 10], xs[:, 12] / (w[12] + 1e-5) * w[10], rtol=1e-5)
    assert np.abs(out[:, 31]).sum() > 0  # re-extracted edge columns
    neg = f.shifted_sample(img, pos, 1.0, xs, 14)  # shift -2: new first columns are unwindowed
    assert np.abs(neg[:, 0]).sum() > 0
    np.testing.assert_allclose(neg[:, 20], xs[:, 18] / (w[18] + 1e-5) * w[20], rtol=1e-5)
    f.update(img, pos, 1.0)
    f.detect(img, pos, 1.0)
    f.update(img, pos, 1.0)  # uses the shifted detection sample


@pytest.mark.parametrize("shift", [-16, -3, -1, 1, 2, 16])
def test_shifted_columns_kernel_equals_the_numpy_expression(shift: int) -> None:
    f = _filter(update_sample="shift")
    xs = np.random.default_rng(abs(shift)).standard_normal((62, 33)).astype(np.float32)
    xs[0, :] = -0.0
    fast = f._steps.shift_columns(xs, shift)
    plain = PlainScaleSteps.shift_columns(f._steps, xs, shift)
    assert fast.dtype == plain.dtype == np.float32 and fast.tobytes() == plain.tobytes()


def test_zero_sample_outside_frame_and_config_errors() -> None:
    f = _filter()
    xs = f.sample(_texture(), (-500.0, -500.0), 1.0)
    assert not xs.any()
    with pytest.raises(ConfigError):
        ScaleFilterConfig(update_sample="bogus")
    with pytest.raises(ConfigError):
        ScaleFilterConfig(scale_step=1.0)
    with pytest.raises(RuntimeError):
        f.response(xs)


@pytest.mark.parametrize("pos", [(120.0, 160.0), (8.0, 300.5), (235.0, 3.0), (-10.0, 150.0)])
def test_frame_crops_equal_base_crops_bit_for_bit(pos: tuple[float, float]) -> None:
    """Day mode crops the frame itself in the batched kernel (clamping rows and columns); an identity
    preprocess takes the reference route through the clamped max-scale crop: the same sample."""
    rng = np.random.default_rng(5)
    frame = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    args = (ScaleFilterConfig(), (40, 48), (40, 48), (160, 160), (240, 320))
    direct = ScaleFilter(*args)
    via_base = ScaleFilter(*args, preprocess=lambda patch: patch)
    for scale in (1.0, 1.3, 0.8):
        a, b = direct.sample(frame, pos, scale), via_base.sample(frame, pos, scale)
        assert a.shape == b.shape and np.array_equal(a.view(np.uint32), b.view(np.uint32))


@pytest.mark.parametrize("pos", [(120.0, 160.0), (8.0, 300.5), (-60.0, 150.0), (300.0, -80.0)])
def test_shifted_in_columns_from_the_frame_equal_crop_then_describe(pos: tuple[float, float]) -> None:
    """The columns shift_sample_scale re-extracts are resampled from the frame directly (clamped rows
    and columns); they must equal describing the replicate-padded crop, for crops far past the frame."""
    rng = np.random.default_rng(6)
    frame = rng.integers(0, 256, (240, 320, 3), dtype=np.uint8)
    f = ScaleFilter(ScaleFilterConfig(), (40, 48), (40, 48), (160, 160), (240, 320))
    from adtrack.cf.sampling import crop

    for factor in (0.3, 1.0, 2.7, 9.0):
        size = np.maximum(np.floor(f.base_target_sz * factor), 2).astype(int)
        want = f._steps.describe(crop(frame, pos, size))
        got = f._steps.raw_scale_column(frame, pos, factor)
        assert np.array_equal(got.view(np.uint32), want.view(np.uint32))
