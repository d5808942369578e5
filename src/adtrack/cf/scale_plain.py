"""The scale filter's steps as plain numpy: the executable specification of :mod:`.scale_fast`.

One scale crop at a time (crop, mexResize 'auto', features, window), the scale spectrum by numpy's
FFT, the response numerator by ``einsum`` and the model interpolated out of place.
:class:`PlainScaleSteps` holds no arrays: the state is the filter's
(:class:`~adtrack.cf.scale_filter.ScaleFilter`), read through a back-reference.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .fourier import fft
from .sampling import crop, mex_resize

if TYPE_CHECKING:
    from .scale_filter import ScaleFilter


class PlainScaleSteps:
    """``ScaleFilterConfig(fast=False)``'s steps: the same maths as :class:`~.scale_fast.FastScaleSteps`."""

    __slots__ = ("_f",)

    def __init__(self, scale_filter: ScaleFilter) -> None:
        self._f = scale_filter

    def describe(self, patch: np.ndarray) -> np.ndarray:
        """One scale column before the window: the patch resized to ``scale_model_sz``, its features
        flattened (float32)."""
        f = self._f
        resized = mex_resize(patch, f.scale_model_sz, False, f.config.resize)
        return np.asarray(f.features(resized), dtype=np.float32).reshape(-1)

    def sample(self, image: np.ndarray, pos: tuple[float, float], factors: np.ndarray) -> np.ndarray:
        """``crop_scale_sample``: the (D, num_scales) windowed sample at ``pos``, absolute ``factors``."""
        f = self._f
        max_sz = np.floor(f.base_target_sz * factors.max()).astype(int)
        base = crop(image, pos, max_sz)
        if base.shape[0] < 2 or base.shape[1] < 2 or constant_indices(image, pos, max_sz):
            return f.zero_sample()
        if f.preprocess is not None:
            base = f.preprocess(np.ascontiguousarray(base))
        return self.columns(base, factors)

    def columns(self, base: np.ndarray, factors: np.ndarray) -> np.ndarray:
        """The windowed scale columns cut from the centre of ``base``, one at a time: (D, num_scales)."""
        f = self._f
        centre = (base.shape[0] // 2, base.shape[1] // 2)  # floor(size/2), 1-based centre
        cols = []
        for s, factor in enumerate(factors):
            patch_sz = np.floor(f.base_target_sz * factor).astype(int)
            cols.append(self.describe(crop(base, centre, patch_sz)) * f.window[s])
        return np.stack(cols, axis=1)

    def raw_scale_column(self, image: np.ndarray, pos: tuple[float, float], factor: float) -> np.ndarray:
        """An unwindowed column at ``factor`` from the raw frame (no ``preprocess``), for the edge
        scales ``shift_sample_scale`` re-extracts."""
        f = self._f
        patch_sz = np.maximum(np.floor(f.base_target_sz * factor), 2).astype(int)
        return self.describe(crop(image, pos, patch_sz))

    def shift_columns(self, xs: np.ndarray, shift: int) -> np.ndarray:
        """``shift_sample_scale``'s reused columns: column ``j`` of ``xs`` moved to ``j - shift`` and
        re-windowed, ``xs[:, j] / (win[j] + 1e-5) * win[j - shift]``; the columns it leaves are 0."""
        n = xs.shape[1]
        win = self._f.window
        out = np.zeros_like(xs)
        if shift > 0:
            j = np.arange(n - shift)
            out[:, j] = xs[:, j + shift] / (win[j + shift] + 1e-5) * win[j]
        else:
            j = np.arange(n + shift)
            out[:, j - shift] = xs[:, j] / (win[j] + 1e-5) * win[j - shift]
        return out

    def spectrum(self, xs: np.ndarray) -> np.ndarray:
        """``fft(xs, [], 2)``: (D, num_scales) complex64."""
        return fft(xs, axis=1)

    def response_num(self, xs: np.ndarray) -> np.ndarray:
        """``sum_d sf_num .* fft(xs, [], 2)``: the response's spectrum before ``./ (sf_den + lambda)``."""
        return np.einsum("ds,ds->s", self._f.sf_num, self.spectrum(xs))

    def update(self, xs: np.ndarray) -> None:
        """Train (first call) or interpolate ``sf_num`` and ``sf_den`` with sample ``xs``."""
        f = self._f
        xsf = self.spectrum(xs)
        new_num = f.ysf[None, :] * np.conj(xsf)
        new_den = np.einsum("ds,ds->s", xsf.real, xsf.real) + np.einsum("ds,ds->s", xsf.imag, xsf.imag)
        if f.sf_num is None or f.sf_den is None:
            f.sf_num, f.sf_den = new_num, new_den
        else:
            lr = f.config.learning_rate
            f.sf_num = (1 - lr) * f.sf_num + lr * new_num
            f.sf_den = (1 - lr) * f.sf_den + lr * new_den


def constant_indices(image: np.ndarray, pos: tuple[float, float], size_hw: np.ndarray) -> bool:
    """The reference returns a zero sample when the clamped crop collapses to one row or column."""
    rows, cols = image.shape[0], image.shape[1]
    h, w = int(size_hw[0]), int(size_hw[1])
    top = math.floor(pos[0]) - h // 2
    left = math.floor(pos[1]) - w // 2
    row_span = min(top + h - 1, rows - 1) - max(top, 0)
    col_span = min(left + w - 1, cols - 1) - max(left, 0)
    return row_span <= 0 or col_span <= 0
