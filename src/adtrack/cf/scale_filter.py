"""A reusable 1-D DSST scale filter, as ADTrack runs it (``init_scale.m``, ``crop_scale_sample.m``,
``search_scale.m``, ``shift_sample_scale.m``, ``tracker.m:80-89``).

Coordinates: ``pos`` is the target centre in MATLAB 1-based (row, col); sizes are (h, w).

Samples: one crop of the largest scale is taken around ``pos`` (replicate padding), optionally passed
through ``preprocess`` (ADTrack's enhancer), and each of the ``num_scales`` scale crops is cut from
its centre, resized to ``scale_model_sz`` with mexResize 'auto', described by fHOG (cell 4,
channels 1..31), flattened and multiplied by ``hann(num_scales)[s]``.

Update sample: the reference (``shift_sample_scale.m``) does not re-extract it; it shifts the columns
of the detection sample by the recovered scale offset, divides out and re-applies the window
(``/(w + 1e-5)``, so the zero-window edge columns stay 0), re-extracts only the missing edge scales
from the raw frame (no ``preprocess``), and in the negative-shift branch leaves those new columns
unwindowed (AutoTrack's copy windows them: ``window_shifted_in``). ``update_sample="reextract"``
(the default) instead extracts a fresh sample at the new
position and scale, as DSST does; ``update_sample="shift"`` reproduces the reference behaviour.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from ..errors import ConfigError
from . import libm
from .fourier import ifft
from .labels import scale_label_1d
from .sampling import RESIZE_BACKENDS, ResizeBackend
from .scale_fast import FastScaleSteps
from .scale_plain import PlainScaleSteps
from .windows import hann

FeatureFn = Callable[[np.ndarray], np.ndarray]
Preprocess = Callable[[np.ndarray], np.ndarray]


# "reextract": a fresh scale sample at the new position (DSST); "shift": the reference's shift_sample_scale
UpdateSample = Literal["reextract", "shift"]


@dataclass(frozen=True)
class ScaleFilterConfig:
    """DSST scale-filter parameters (ADTrack dark-mode values by default)."""

    num_scales: int = 33  # scale samples (run_ADTrack_v2.m:68)
    scale_step: float = 1.03  # ratio between scale samples (run_ADTrack_v2.m:69)
    scale_sigma_factor: float = 0.51  # label sigma / sqrt(num_scales) (run_ADTrack_v2.m:67, dark)
    learning_rate: float = 0.023  # model interpolation rate per frame (run_ADTrack_v2.m:74, dark)
    scale_lambda: float = 1e-4  # regulariser of the response's denominator (run_ADTrack_v2.m:73)
    scale_model_max_area: float = 512.0  # scale model area cap, pixels^2 (run_ADTrack_v2.m:70)
    scale_model_factor: float = 1.0  # scale model size factor before the cap (run_ADTrack_v2.m:71)
    cell_size: int = 4  # fHOG cell, pixels (hard-coded in the reference: init_scale.m, crop_scale_sample.m)
    hog_channels: int = 31  # fHOG channels kept, 1..31 (crop_scale_sample.m)
    # "reextract" = DSST's fresh sample (departs from ADTrack's code); "shift" = shift_sample_scale.m
    update_sample: UpdateSample = "reextract"
    # "shift" with a negative offset: window the re-extracted columns too (AutoTrack's
    # shift_sample_scale.m:62); False = ADTrack's copy, which leaves them unwindowed
    window_shifted_in: bool = False
    # ours: batched resize + fHOG of all scales, the scale DFT as a matrix product and a fused in-place
    # model update; False = one patch at a time and numpy FFT / einsum (same boxes)
    fast: bool = True
    # mexResize arithmetic: OpenCV 2.4.2 (reference, utils/mexResize.cpp) or, departing, the installed cv2
    resize: ResizeBackend = "opencv24"

    def __post_init__(self) -> None:
        if self.resize not in RESIZE_BACKENDS:
            raise ConfigError(f"scale filter resize must be one of {', '.join(RESIZE_BACKENDS)}, "
                              f"got {self.resize!r}")
        if self.num_scales < 1:
            raise ConfigError(f"num_scales must be >= 1, got {self.num_scales}")
        if not self.scale_step > 1.0:
            raise ConfigError(f"scale_step must be > 1, got {self.scale_step}")
        if self.update_sample not in get_args(UpdateSample):
            raise ConfigError(f"update_sample must be one of {', '.join(get_args(UpdateSample))}, "
                              f"got {self.update_sample!r}")


def _default_features(cell_size: int, channels: int) -> FeatureFn:
    from ..features import fhog

    def describe(patch: np.ndarray) -> np.ndarray:
        return fhog(patch, cell_size=cell_size)[:, :, :channels]

    return describe


class ScaleFilter:
    """DSST scale estimation around a given position.

    Parameters
    ----------
    config: the parameters.
    target_sz: initial target size (h, w) in pixels (``floor(wsize)``); sets ``scale_model_sz``.
    base_target_sz: target size at scale factor 1 (the tracker's ``base_target_sz``).
    search_sz: the tracker's search-window size ``sz`` (h, w), for the minimum scale factor.
    image_hw: frame size, for the maximum scale factor.
    preprocess: optional callable on the max-scale uint8 crop (HxWx3) returning a uint8 image of
        the same size (ADTrack's SSE + im2uint8 in dark mode).
    features: optional patch -> (h, w, c) feature map; defaults to fHOG channels 1..31.
    """

    def __init__(
        self,
        config: ScaleFilterConfig,
        target_sz: tuple[float, float],
        base_target_sz: tuple[float, float],
        search_sz: tuple[float, float],
        image_hw: tuple[int, int],
        preprocess: Preprocess | None = None,
        features: FeatureFn | None = None,
    ) -> None:
        c = config
        self.config = c
        n = c.num_scales
        sigma = math.sqrt(n) * c.scale_sigma_factor
        self.ysf = np.fft.fft(scale_label_1d(n, sigma)).astype(np.complex64)
        win = hann(n + 1)[1:] if n % 2 == 0 else hann(n)
        self.window = win.astype(np.float32)
        exponents = math.ceil(n / 2) - np.arange(1, n + 1, dtype=np.float64)
        self.scale_factors = libm.power(c.scale_step, exponents)
        ts = np.asarray(target_sz, dtype=np.float64)
        factor = c.scale_model_factor
        if factor**2 * np.prod(ts) > c.scale_model_max_area or np.prod(ts) > c.scale_model_max_area:
            factor = math.sqrt(c.scale_model_max_area / np.prod(ts))
        self.scale_model_sz = np.maximum(np.floor(ts * factor), 2).astype(int)
        self.base_target_sz = np.asarray(base_target_sz, dtype=np.float64)
        step = c.scale_step
        sz = np.asarray(search_sz, dtype=np.float64)
        self.min_scale_factor = step ** math.ceil(math.log(np.max(5.0 / sz)) / math.log(step))
        self.max_scale_factor = step ** math.floor(
            math.log(np.min(np.asarray(image_hw, dtype=np.float64) / self.base_target_sz)) / math.log(step)
        )
        self.preprocess = preprocess
        self.features = features or _default_features(c.cell_size, c.hog_channels)
        # fast path: the DFT along the scale axis of the real samples, frequencies 0..n//2 only (the
        # rest are their conjugates), as one float32 matrix product whose (D, 2 (n//2+1)) result is the
        # interleaved complex64 (D, n//2+1) half spectrum
        nh = n // 2 + 1
        dft = np.exp(-2j * np.pi * np.outer(np.arange(n), np.arange(nh)) / n)
        self._dft_ri = np.ascontiguousarray(np.stack([dft.real, dft.imag], axis=2).reshape(n, 2 * nh),
                                            dtype=np.float32)
        self.sf_num: np.ndarray | None = None
        self.sf_den: np.ndarray | None = None
        self._last_sample: np.ndarray | None = None
        self._last_index: int | None = None
        # the one choice of implementation: every step goes through it (batched fHOG: 31 channels)
        self._steps: PlainScaleSteps | FastScaleSteps = (
            FastScaleSteps(self, batched=features is None and c.hog_channels == 31) if c.fast
            else PlainScaleSteps(self))

    # -- samples -------------------------------------------------------------------------------
    def sample(self, image: np.ndarray, pos: tuple[float, float], current_scale: float) -> np.ndarray:
        """``crop_scale_sample``: the (D, num_scales) windowed sample at ``pos`` and ``current_scale``."""
        return self._steps.sample(image, pos, current_scale * self.scale_factors)

    def zero_sample(self) -> np.ndarray:
        """The sample of a crop that collapsed to one row or column: zeros, (D, num_scales) float32."""
        cells = (self.scale_model_sz // self.config.cell_size).prod()
        return np.zeros((int(cells) * self.config.hog_channels, self.config.num_scales), np.float32)

    def shifted_sample(
        self, image: np.ndarray, pos: tuple[float, float], current_scale: float, xs: np.ndarray, index: int
    ) -> np.ndarray:
        """``shift_sample_scale``: reuse detection sample ``xs`` whose best scale was ``index`` (0-based)."""
        n = self.config.num_scales
        win = self.window
        factors = current_scale * self.scale_factors
        shift = index + 1 - math.ceil(n / 2)
        if shift == 0:
            return xs.copy()
        out = self._steps.shift_columns(xs, shift)
        if shift > 0:
            for i in range(n - shift, n):
                out[:, i] = self._steps.raw_scale_column(image, pos, factors[i]) * win[i]
        else:
            for i in range(-shift):
                # ADTrack's reference: no window
                column = self._steps.raw_scale_column(image, pos, factors[i])
                out[:, i] = column * win[i] if self.config.window_shifted_in else column
        return out

    # -- filter ----------------------------------------------------------------------------------
    def response(self, xs: np.ndarray) -> np.ndarray:
        """``real(ifft(sum_d sf_num .* xsf ./ (sf_den + lambda)))`` over the scale axis."""
        if self.sf_num is None or self.sf_den is None:
            raise RuntimeError("scale filter used before its first update")
        num = self._steps.response_num(xs)
        return np.real(ifft(num / (self.sf_den + self.config.scale_lambda)))

    def detect(self, image: np.ndarray, pos: tuple[float, float], current_scale: float) -> tuple[float, int]:
        """``search_scale``: the new, clamped scale factor and the recovered scale index (0-based)."""
        xs = self.sample(image, pos, current_scale)
        resp = self.response(xs)
        index = int(np.argmax(resp))  # first maximum
        new_scale = current_scale * float(self.scale_factors[index])
        new_scale = min(max(new_scale, self.min_scale_factor), self.max_scale_factor)
        self._last_sample, self._last_index = xs, index
        return new_scale, index

    def update(self, image: np.ndarray, pos: tuple[float, float], current_scale: float) -> None:
        """Train (first call) or interpolate the model with the sample at ``pos``/``current_scale``."""
        if self.sf_num is None or self._last_sample is None or self.config.update_sample == "reextract":
            xs = self.sample(image, pos, current_scale)
        else:
            assert self._last_index is not None
            xs = self.shifted_sample(image, pos, current_scale, self._last_sample, self._last_index)
        self._steps.update(xs)
        self._last_sample = None
