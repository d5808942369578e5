"""ADTrack's per-frame steps as plain numpy: the executable specification of :mod:`.adtrack_fast`.

The search patch one pixel at a time through :func:`~adtrack.cf.sampling.extract_patch`, the masked
sample by a full ``rfft2`` of the masked features, the fused response by ``einsum``, the Fourier
shift and the model interpolation out of place, and the plain ADMM steps of :mod:`adtrack.cf.admm`
(:func:`~adtrack.cf.dual_admm.train_dual` with ``fast_path=False``). :class:`PlainSteps` holds no
arrays: the state is the tracker's (:class:`~adtrack.trackers.adtrack.ADTrack`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..cf.dual_admm import train_dual
from ..cf.fourier import rfft2, shift_sample
from ..cf.sampling import extract_patch
from ..mask import mask_to_cells, target_aware_mask
from ..rounding import matlab_round

if TYPE_CHECKING:
    from .adtrack import ADTrack


class PlainSteps:
    """``ADTrack(fast=False)``'s steps: the same maths as :class:`~.adtrack_fast.FastSteps`."""

    __slots__ = ("_t",)

    def __init__(self, tracker: ADTrack) -> None:
        self._t = tracker

    def sample(self, frame: np.ndarray, center: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Features' half spectra (context and masked) of the search patch around ``center``."""
        t = self._t
        c = t.config
        crop_sz = matlab_round(t._sz * t._csf)
        patch = extract_patch(frame, tuple(center), crop_sz, t._sz.astype(int), backend=c.resize)
        if t._use_target or t._enhance:
            patch, delta = t._enhance_patch(patch)
        x = t._features(patch)
        xw = x * t._window
        xf = rfft2(xw).astype(np.complex64, copy=False)
        if not t._use_target:
            return xf, None
        tsz = matlab_round(t._target_sz / t._csf)
        mask = target_aware_mask(delta, (float(tsz[0]), float(tsz[1])), t.params.ratio, c.mask_k)
        cells = mask_to_cells(mask, x.shape[:2])
        return xf, rfft2(xw * cells[:, :, None]).astype(np.complex64, copy=False)

    def response(self, xtf: np.ndarray, xtf_m: np.ndarray | None) -> np.ndarray:
        """``sum_c conj(g) x [+ psi sum_c conj(g_m) x_m]``: the fused detection spectrum."""
        t = self._t
        rf = np.einsum("ijk,ijk->ij", np.conj(t._g_f), xtf)
        if t._psi != 0.0 and xtf_m is not None and t._g_f_m is not None:
            rf += t._psi * np.einsum("ijk,ijk->ij", np.conj(t._g_f_m), xtf_m)
        return rf

    def blend(self, xtf: np.ndarray, xtf_m: np.ndarray | None, shift: np.ndarray,
              lr: float) -> tuple[np.ndarray, np.ndarray | None]:
        """The models interpolated towards the detection samples shifted by ``shift`` (radians per
        frequency): ``(1 - lr) model + lr shift_sample(x)``, new arrays."""
        t = self._t
        xf = shift_sample(xtf, (shift[0], shift[1]), t._ky, t._kx_half)
        model_xf = (1 - lr) * t._model_xf + lr * xf
        model_xf_m = t._model_xf_m
        if xtf_m is not None:
            xf_m = shift_sample(xtf_m, (shift[0], shift[1]), t._ky, t._kx_half)
            model_xf_m = (1 - lr) * t._model_xf_m + lr * xf_m
        return model_xf, model_xf_m

    def train(self) -> tuple[np.ndarray, np.ndarray | None]:
        """Both filters trained from zero by the plain ADMM steps: ``(g_f, g_f_m)``."""
        t = self._t
        return train_dual(t._model_xf, t._model_xf_m if t._use_target else None, t._yf, t._use_sz,
                          t._support, t._admm, half=True, fast_path=False)
