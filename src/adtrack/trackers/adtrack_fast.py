"""ADTrack's per-frame steps fused; :mod:`.adtrack_plain` is their specification.

The search patch resampled by the compiled OpenCV 2.4.2 port, the masked sample by partial DFTs
of the target box (:meth:`FastSteps.masked_rfft2`), the fused response (:func:`_response_kernel`),
the Fourier shift and model interpolation in place in one pass (:func:`_shift_blend_kernel`) and
the fused dual ADMM (:func:`~adtrack.cf.dual_admm.train_dual`'s fast path, scratch spectra kept
between frames). :class:`FastSteps` allocates its constant matrices and scratch on the tracker (with
its other arrays, so :func:`adtrack.reproducibility.state_digest` sees every array in one place) and
keeps only back-references.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..cf.dual_admm import train_dual
from ..cf.fourier import rfft2
from ..cf.matmul import cmatmul, matmul_batched
from ..cf.sampling import extract_patch
from ..jit import njit
from ..mask import mask_region, target_aware_cells
from ..rounding import matlab_round
from .adtrack_plain import PlainSteps

if TYPE_CHECKING:
    from .adtrack import ADTrack


class FastSteps:
    """``ADTrack(fast=True)``'s steps (the default): :class:`~.adtrack_plain.PlainSteps`'s maths, the
    same boxes (pinned on the synthetic clips by ``tests/test_fast_path.py``). Spectra the fused
    kernels cannot take (not complex64 C-contiguous of one shape) go to the plain steps."""

    __slots__ = ("_t", "_plain")

    def __init__(self, tracker: ADTrack) -> None:
        self._t = t = tracker
        self._plain = PlainSteps(tracker)
        # DFT matrices of the masked sample's partial transform (masked_rfft2)
        H, W = t._use_sz
        fx = np.exp(-2j * np.pi * np.outer(np.arange(W // 2 + 1), np.arange(W)) / W)
        t._dft_x_ri = np.concatenate([fx.real, fx.imag]).astype(np.float32)  # (2 (W//2+1), W)
        t._dft_y = np.exp(-2j * np.pi * np.outer(np.arange(H), np.arange(H)) / H).astype(np.complex64)
        t._admm_workspace = {}  # the fast ADMM's scratch spectra, allocated once per sequence

    def sample(self, frame: np.ndarray, center: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Features' half spectra (context and masked) of the search patch around ``center``."""
        t = self._t
        c = t.config
        crop_sz = matlab_round(t._sz * t._csf)
        patch = extract_patch(frame, tuple(center), crop_sz, t._sz.astype(int), fast=True, backend=c.resize)
        tsz = matlab_round(t._target_sz / t._csf)
        target_hw = (float(tsz[0]), float(tsz[1]))
        if t._use_target or t._enhance:
            # by day only the mask reads delta: compute it where the mask does
            region = mask_region(patch.shape[:2], target_hw, t.params.ratio) if t._use_target else None
            patch, delta = t._enhance_patch(patch, region)
        x = t._features(patch)  # float32, ours to overwrite
        if x.flags.c_contiguous and x.dtype == np.float32 and t._window.shape[:2] == x.shape[:2]:
            xw = _window_in_place(x, t._window)  # numpy's x * window[:, :, None], without its broadcast
        else:
            xw = np.multiply(x, t._window, out=x)
        xf = rfft2(xw).astype(np.complex64, copy=False)
        if not t._use_target:
            return xf, None
        cells = target_aware_cells(delta, target_hw, t.params.ratio, c.mask_k, x.shape[:2])
        return xf, self.masked_rfft2(xw, cells)

    def masked_rfft2(self, xw: np.ndarray, cells: np.ndarray) -> np.ndarray:
        """``rfft2(xw * cells[:, :, None])`` as complex64, by partial DFTs when the mask is small.

        The cell mask is zero outside the target box, so the transform of the box alone (two matrix
        products) replaces the full FFT unless the box spans more than half of the rows.
        """
        t = self._t
        H, W, C = xw.shape
        r0, r1, c0, c1 = _nonzero_bounds(cells)
        if r0 < 0:
            return np.zeros((H, W // 2 + 1, C), dtype=np.complex64)
        if 2 * (r1 - r0) > H:  # the row transform dominates: the FFT is cheaper
            return rfft2(xw * cells[:, :, None]).astype(np.complex64, copy=False)
        wh = W // 2 + 1
        block = xw[r0:r1, c0:c1] * cells[r0:r1, c0:c1, None]  # (nr, ns, C)
        v = matmul_batched(t._dft_x_ri[:, c0:c1], block)  # per row: [Re; Im] of the DFT along W
        vc = np.empty((r1 - r0, wh, C), dtype=np.complex64)
        vc.real = v[:, :wh]
        vc.imag = v[:, wh:]
        return cmatmul(t._dft_y[:, r0:r1], vc.reshape(r1 - r0, wh * C)).reshape(H, wh, C)

    def response(self, xtf: np.ndarray, xtf_m: np.ndarray | None) -> np.ndarray:
        """``sum_c conj(g) x [+ psi sum_c conj(g_m) x_m]`` by :func:`_response_kernel`."""
        t = self._t
        weighted = t._psi != 0.0 and xtf_m is not None and t._g_f_m is not None
        if not (_fusable(xtf, t._g_f) and (not weighted or _fusable(xtf_m, t._g_f_m))):
            return self._plain.response(xtf, xtf_m)
        rf = np.empty(xtf.shape[:2], dtype=np.complex64)
        if weighted:
            _response_kernel(t._g_f, xtf, t._g_f_m, xtf_m, np.float32(t._psi), True, rf)
        else:
            _response_kernel(t._g_f, xtf, t._g_f, xtf, np.float32(0.0), False, rf)
        return rf

    def blend(self, xtf: np.ndarray, xtf_m: np.ndarray | None, shift: np.ndarray,
              lr: float) -> tuple[np.ndarray, np.ndarray | None]:
        """The models interpolated towards the shifted detection samples, in place: the phase of
        ``shift_sample`` in complex64, applied and blended in one pass (:func:`_shift_blend_kernel`)."""
        t = self._t
        if not (_fusable(xtf, t._model_xf) and (xtf_m is None or _fusable(xtf_m, t._model_xf_m))):
            return self._plain.blend(xtf, xtf_m, shift, lr)
        ey = np.exp(1j * shift[0] * t._ky).astype(np.complex64)
        ex = np.exp(1j * shift[1] * t._kx_half).astype(np.complex64)
        a, b = np.float32(1 - lr), np.float32(lr)
        if xtf_m is None:
            _shift_blend_kernel(t._model_xf, xtf, t._model_xf, xtf, ey, ex, a, b, False)
        else:
            _shift_blend_kernel(t._model_xf, xtf, t._model_xf_m, xtf_m, ey, ex, a, b, True)
        return t._model_xf, t._model_xf_m

    def train(self) -> tuple[np.ndarray, np.ndarray | None]:
        """Both filters trained from zero by the fused dual ADMM: ``(g_f, g_f_m)``."""
        t = self._t
        return train_dual(t._model_xf, t._model_xf_m if t._use_target else None, t._yf, t._use_sz,
                          t._support, t._admm, half=True, fast_path=True, workspace=t._admm_workspace)


def _fusable(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    """Both complex64 C-contiguous (H, W', C) arrays of one shape: what the fused kernels take."""
    return (a is not None and b is not None and a.dtype == np.complex64 and b.dtype == np.complex64
            and a.ndim == 3 and a.shape == b.shape and a.flags.c_contiguous and b.flags.c_contiguous)


@njit
def _response_kernel(g, x, g_m, x_m, psi, weighted, out):  # pragma: no cover - numba
    # out = sum_c conj(g) x [+ psi sum_c conj(g_m) x_m], channels summed in ascending order (no
    # fastmath: reassociating or fusing the sums would make the bits depend on the CPU)
    n_rows, n_cols, n_ch = x.shape
    for i in range(n_rows):
        for j in range(n_cols):
            acc = np.complex64(0.0)
            for c in range(n_ch):
                acc += g[i, j, c].conjugate() * x[i, j, c]
            if weighted:
                acc_m = np.complex64(0.0)
                for c in range(n_ch):
                    acc_m += g_m[i, j, c].conjugate() * x_m[i, j, c]
                acc += psi * acc_m
            out[i, j] = acc


@njit
def _shift_blend_kernel(model, x, model_m, x_m, ey, ex, a, b, masked):  # pragma: no cover - numba
    # model = a model + b (x .* ey[i] ex[j]) in place (shift_sample + interpolation), same for _m
    n_rows, n_cols, n_ch = x.shape
    for i in range(n_rows):
        for j in range(n_cols):
            p = ey[i] * ex[j]
            for c in range(n_ch):
                model[i, j, c] = a * model[i, j, c] + b * (x[i, j, c] * p)
            if masked:
                for c in range(n_ch):
                    model_m[i, j, c] = a * model_m[i, j, c] + b * (x_m[i, j, c] * p)


@njit
def _window_in_place(x, window):  # pragma: no cover - numba
    # x[i, j, c] *= window[i, j, 0]: the float32 products of numpy's np.multiply(x, window, out=x)
    n_h, n_w, n_c = x.shape
    for i in range(n_h):
        for j in range(n_w):
            v = window[i, j, 0]
            for c in range(n_c):
                x[i, j, c] *= v
    return x


@njit
def _nonzero_bounds(cells):  # pragma: no cover - numba
    # the rows r0:r1 and columns c0:c1 that hold every non-zero of the 2-D cells (-1s if none)
    r0, r1, c0, c1 = -1, -1, -1, -1
    for i in range(cells.shape[0]):
        for j in range(cells.shape[1]):
            if cells[i, j] != 0:
                if r0 < 0:
                    r0 = i
                r1 = i + 1
                c0 = j if c0 < 0 or j < c0 else c0
                c1 = j + 1 if j + 1 > c1 else c1
    return r0, r1, c0, c1
