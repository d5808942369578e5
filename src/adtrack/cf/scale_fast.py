"""The scale filter's steps fused and batched; :mod:`.scale_plain` is their specification.

All scale crops resized into one uint8 stack and described by one fHOG call (crops of the frame
itself when nothing preprocesses it), the scale spectrum by one fixed-order matrix product
(:func:`~adtrack.cf.matmul.matmul` with the filter's ``_dft_ri``, the half spectrum of the real
samples), the response numerator and the model update by fused kernels on that half spectrum.
:class:`FastScaleSteps` keeps only a back-reference; its buffers are the filter's.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..features.fhog import _approx_code, _bins_table, _fhog_stack_kernel, fhog_num_channels, fhog_stack
from ..jit import njit
from .lanes import blend_conj, blend_mirrored, cmul_add
from .matmul import matmul
from .resize_cv24 import _flat_source, _resize_many, resize_cv24_crop
from .sampling import _resize_area_many, area_scales, crop, mex_resize
from .scale_plain import PlainScaleSteps, constant_indices

if TYPE_CHECKING:
    from .scale_filter import ScaleFilter

_NO_WINDOW = np.empty((0, 0), np.float32)  # fhog_stack's kernel: no window


class FastScaleSteps(PlainScaleSteps):
    """``ScaleFilterConfig(fast=True)``'s steps (the default). Custom ``features`` (or not 31 fHOG
    channels) leave the sample one crop at a time, as :class:`PlainScaleSteps` takes it, but each
    crop resized by the compiled paths."""

    __slots__ = ("_batched",)

    def __init__(self, scale_filter: ScaleFilter, batched: bool) -> None:
        super().__init__(scale_filter)
        f = scale_filter
        self._batched = batched
        n = f.config.num_scales
        mh, mw = (int(v) for v in f.scale_model_sz)
        f._stack = np.empty((n, mh, mw, 3), dtype=np.uint8) if batched else None

    def describe(self, patch: np.ndarray) -> np.ndarray:
        f = self._f
        resized = mex_resize(patch, f.scale_model_sz, True, f.config.resize)
        return np.asarray(f.features(resized), dtype=np.float32).reshape(-1)

    def _batched_sample(self, base: np.ndarray, factors: np.ndarray,
                        centre: tuple[int, int] | None = None) -> np.ndarray:
        """All scale columns at once: every crop resized into one uint8 stack, one fHOG call.

        ``centre`` is the crops' centre in ``base`` (default: base's own, ``floor(size/2)``). With the
        OpenCV 2.4.2 port every crop is resampled in one compiled call that clamps rows and columns
        past ``base`` (replicate padding), so ``base`` may be the whole frame; with cv2 the generic
        area decimations run in one compiled call and the other scales use mex_resize.
        """
        f = self._f
        stack = f._stack
        assert stack is not None
        if stack.shape[3] != base.shape[2]:
            stack = np.empty(stack.shape[:3] + (base.shape[2],), np.uint8)
        mh, mw = stack.shape[1], stack.shape[2]
        n = len(factors)
        cy, cx = centre if centre is not None else (base.shape[0] // 2, base.shape[1] // 2)
        # the kernels are called without their wrappers' checks (every argument is built here), and
        # one by one: a kernel calling them would compile their code again, seconds of a cold start
        sizes = np.empty((n, 2), np.int64)
        tops, lefts, area = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.bool_)
        _crop_geometry(f.base_target_sz, np.ascontiguousarray(factors, np.float64), cy, cx, mw, sizes, tops,
                       lefts, area)
        if f.config.resize == "opencv24":
            flat, rs, ps = _flat_source(base)
            _resize_many(flat, rs, ps, base.shape[0], base.shape[1], base.shape[2], tops, lefts, sizes, area,
                         np.ones(n, np.bool_), stack)
        else:
            inside = (tops >= 0) & (lefts >= 0) & (tops + sizes[:, 0] <= base.shape[0]) & \
                (lefts + sizes[:, 1] <= base.shape[1])
            same = (sizes[:, 0] == mh) & (sizes[:, 1] == mw)
            scales = np.empty((n, 2))
            todo = np.zeros(n, dtype=np.bool_)
            for s in range(n):
                if inside[s] and not same[s] and area[s]:
                    sy, sx, generic = area_scales(tuple(sizes[s]), (mh, mw))
                    scales[s] = sy, sx
                    todo[s] = generic
                if not todo[s]:
                    resized = mex_resize(crop(base, (cy, cx), sizes[s]), (mh, mw), True, f.config.resize)
                    stack[s] = resized.reshape(stack.shape[1:])
            if todo.any():
                _resize_area_many(base, tops, lefts, sizes, scales, todo, stack)
        cell = int(f.config.cell_size)
        if 1 <= cell <= min(mh, mw):
            feat = np.empty((n, mh // cell, mw // cell, fhog_num_channels(9)), np.float32)
            _fhog_stack_kernel(stack, _bins_table(9), cell, 9, np.float32(0.2), _approx_code(None), feat,
                               _NO_WINDOW, False)
        else:  # no whole cell: fhog_stack's zeros
            feat = fhog_stack(stack, cell)
        fv = feat.reshape(n, -1)
        # the transpose and the window in one pass, into a C-contiguous (D, n) sample
        xs = np.empty((fv.shape[1], n), np.float32)
        _transpose_window(fv, f.window, xs)
        return xs

    def sample(self, image: np.ndarray, pos: tuple[float, float], factors: np.ndarray) -> np.ndarray:
        f = self._f
        max_sz = np.floor(f.base_target_sz * factors.max()).astype(int)
        if self._batched and f.preprocess is None and f.config.resize == "opencv24" and \
                image.dtype == np.uint8 and image.ndim == 3:
            # crops of the frame itself: the same pixels as crops of the clamped base crop, no copy
            h, w = (2 if v < 1 else int(v) for v in max_sz)
            if h < 2 or w < 2 or constant_indices(image, pos, max_sz):
                return f.zero_sample()
            top, left = math.floor(pos[0]) - h // 2, math.floor(pos[1]) - w // 2
            return self._batched_sample(image, factors, (top + h // 2, left + w // 2))
        base = crop(image, pos, max_sz)
        if base.shape[0] < 2 or base.shape[1] < 2 or constant_indices(image, pos, max_sz):
            return f.zero_sample()
        if f.preprocess is not None:
            base = f.preprocess(np.ascontiguousarray(base))
        if self._batched and base.dtype == np.uint8 and base.ndim == 3:
            return self._batched_sample(base, factors)
        return self.columns(base, factors)

    def raw_scale_column(self, image: np.ndarray, pos: tuple[float, float], factor: float) -> np.ndarray:
        f = self._f
        if f.config.resize == "opencv24" and image.dtype == np.uint8 and image.ndim == 3 and \
                image.shape[2] <= 4:
            # resampled from the frame with clamped rows and columns: the pixels of crop() without the
            # copy (a lost target's scale, and so this crop, can grow far past the frame)
            patch_sz = np.maximum(np.floor(f.base_target_sz * factor), 2).astype(int)
            h, w = int(patch_sz[0]), int(patch_sz[1])
            mh, mw = (int(v) for v in f.scale_model_sz)
            if (h, w) != (mh, mw):
                top, left = math.floor(pos[0]) - h // 2, math.floor(pos[1]) - w // 2
                resized = resize_cv24_crop(image, top, left, (h, w), (mh, mw), area=mw <= h)
                return np.asarray(f.features(resized), dtype=np.float32).reshape(-1)
        return super().raw_scale_column(image, pos, factor)

    def shift_columns(self, xs: np.ndarray, shift: int) -> np.ndarray:
        out = np.empty_like(xs)
        _shift_columns_kernel(np.ascontiguousarray(xs), self._f.window, shift, out)
        return out

    def half_spectrum(self, xs: np.ndarray) -> np.ndarray:
        """The (D, n//2 + 1) complex64 half spectrum of the real (D, n) float32 sample along the scales
        (a fixed-order product: :mod:`.matmul`)."""
        return matmul(np.ascontiguousarray(xs), self._f._dft_ri).view(np.complex64)

    def spectrum(self, xs: np.ndarray) -> np.ndarray:
        """``fft(xs, [], 2)`` by one matrix product: the half spectrum and its conjugates."""
        half = self.half_spectrum(xs)
        n, nh = xs.shape[1], half.shape[1]
        xsf = np.empty((xs.shape[0], n), dtype=np.complex64)
        xsf[:, :nh] = half
        np.conjugate(half[:, n - nh:0:-1], out=xsf[:, nh:])  # X[n-k] = conj(X[k]) for real samples
        return xsf

    def response_num(self, xs: np.ndarray) -> np.ndarray:
        # sf_num and xsf are both conjugate-symmetric along the scales, so num is too: half of it
        half = self.half_spectrum(xs)
        n, nh = xs.shape[1], half.shape[1]
        num = np.empty(n, dtype=np.complex64)
        _scale_num_kernel(self._f.sf_num, half, num)
        num[nh:] = np.conj(num[n - nh:0:-1])
        return num

    def update(self, xs: np.ndarray) -> None:
        f = self._f
        if f.sf_num is None or f.sf_den is None:  # the first sample trains: the plain formulas
            super().update(xs)
            return
        lr = f.config.learning_rate
        half = self.half_spectrum(xs)
        _scale_blend_kernel(f.sf_num, f.sf_den, half, f.ysf, np.float32(1 - lr), np.float32(lr))


@njit
def _shift_columns_kernel(xs, win, shift, out):  # pragma: no cover - numba
    # PlainScaleSteps.shift_columns row by row: the same float32 operations (win + 1e-5 rounded to
    # float32, as numpy takes a Python float next to float32), without the column gathers
    n_d, n = xs.shape
    eps = np.float32(1e-5)
    zero = np.float32(0.0)
    for d in range(n_d):
        for j in range(n):
            src = j + shift
            out[d, j] = xs[d, src] / (win[src] + eps) * win[j] if 0 <= src < n else zero


@njit
def _scale_num_kernel(sf_num, xsf, out):  # pragma: no cover - numba
    # out[s] = sum_d sf_num[d, s] xsf[d, s] for the xsf.shape[1] first columns, summed in d order:
    # groups of 8 columns as vectors (cf.lanes.cmul_add, numba's complex64 product and sum per lane),
    # the rest as here
    n_d, n_s = xsf.shape
    n_full = sf_num.shape[1]
    for s in range(n_s):
        out[s] = 0
    ov = out.view(np.float32)
    sv = sf_num.reshape(-1).view(np.float32)
    xv = xsf.reshape(-1).view(np.float32)
    g = n_s - n_s % 8
    for d in range(n_d):
        for s in range(0, g, 8):
            cmul_add(ov, sv, xv, 2 * s, 2 * (d * n_full + s), 2 * (d * n_s + s))
        for s in range(g, n_s):
            out[s] += sf_num[d, s] * xsf[d, s]


@njit
def _scale_blend_kernel(sf_num, sf_den, half, ysf, a, b):  # pragma: no cover - numba
    # sf_num = a sf_num + b ysf conj(xsf); sf_den = a sf_den + b sum_d |xsf|^2, in place, from the
    # half spectrum of the real sample: xsf[:, s] = half[:, s], or conj(half[:, n - s]) past the half.
    # Groups of 8 scales as vectors (cf.lanes.blend_conj / blend_mirrored: the same complex64
    # operations per lane), the rest as here
    n_d, n_s = sf_num.shape
    n_half = half.shape[1]
    den = np.zeros(n_s, dtype=np.float32)
    sv = sf_num.reshape(-1).view(np.float32)
    hv = half.reshape(-1).view(np.float32)
    yv = ysf.view(np.float32)
    g1 = n_half - n_half % 8  # scales [0, g1): groups read from the half spectrum
    g2 = n_half + (n_s - n_half) // 8 * 8  # scales [n_half, g2): groups of mirrored frequencies
    for d in range(n_d):
        so = 2 * d * n_s
        ho = 2 * d * n_half
        for s in range(0, g1, 8):
            blend_conj(sv, hv, yv, den, so + 2 * s, ho + 2 * s, 2 * s, s, a, b)
        for s in range(g1, n_half):
            v = half[d, s]
            sf_num[d, s] = a * sf_num[d, s] + b * (ysf[s] * v.conjugate())
            den[s] += v.real * v.real + v.imag * v.imag
        for s in range(n_half, g2, 8):
            blend_mirrored(sv, hv, yv, den, so + 2 * s, ho + 2 * (n_s - s - 7), 2 * s, s, a, b)
        for s in range(g2, n_s):
            v = half[d, n_s - s].conjugate()
            sf_num[d, s] = a * sf_num[d, s] + b * (ysf[s] * v.conjugate())
            den[s] += v.real * v.real + v.imag * v.imag
    for s in range(n_s):
        sf_den[s] = a * sf_den[s] + b * den[s]


@njit
def _crop_geometry(base_sz, factors, cy, cx, mw, sizes, tops, lefts, area):  # pragma: no cover - numba
    # the scale crops' geometry: every crop size floor(base * factor) (2 if < 1, get_pixels), its
    # top-left corner for the centre (cy, cx), and INTER_AREA when the model width <= the crop height
    # (mexResize 'auto')
    for s in range(factors.shape[0]):
        for k in range(2):
            v = np.int64(np.floor(base_sz[k] * factors[s]))
            sizes[s, k] = 2 if v < 1 else v
        tops[s] = cy - sizes[s, 0] // 2
        lefts[s] = cx - sizes[s, 1] // 2
        area[s] = mw <= sizes[s, 0]


@njit
def _transpose_window(fv, window, xs):  # pragma: no cover - numba
    # xs[d, s] = fv[s, d] * window[s] in float32: numpy's multiply(feat.T, window[None, :])
    for d in range(fv.shape[1]):
        for s in range(fv.shape[0]):
            xs[d, s] = fv[s, d] * window[s]
