"""BACF's per-frame steps as plain numpy: the executable specification of :mod:`.bacf_fast`.

One patch at a time (:func:`~adtrack.cf.sampling.extract_patch`, fHOG, window, ``rfft2``), the
detection spectrum by ``einsum``, ``resp_newton`` on the full spectra, the model blend out of place
and the plain ADMM steps of :mod:`adtrack.cf.admm`. :class:`PlainSteps` holds no arrays: the state
is the tracker's (:class:`~adtrack.trackers.bacf.BACF`), read through a back-reference.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..cf import admm
from ..cf.fourier import half_to_full, rfft2
from ..cf.newton import Peak, resp_newton
from ..cf.sampling import extract_patch
from ..features import fhog
from ..rounding import matlab_round

if TYPE_CHECKING:
    from .bacf import BACF


class PlainSteps:
    """``BACF(fast=False)``'s steps: the same maths as :class:`~.bacf_fast.FastSteps`."""

    __slots__ = ("_t",)

    def __init__(self, tracker: BACF) -> None:
        self._t = tracker

    def _windowed_features(self, patch: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        t, c = self._t, self._t.config
        feat = fhog(patch, cell_size=t.cell, n_orients=c.hog_orients, clip=c.hog_clip)
        h, w = t.use_sz
        if feat.shape[0] != h or feat.shape[1] != w:  # fHOG floors; sz is a multiple of the cell
            feat = feat[:h, :w]
        return np.multiply(feat, t.window, out=out)

    def train_sample(self, image: np.ndarray) -> np.ndarray:
        """The training sample's half spectrum at ``pos`` and ``scale``: (H, W//2+1, C) complex64."""
        t = self._t
        crop_sz = matlab_round(t.sz * t.scale).astype(int)
        patch = extract_patch(image, t.pos, crop_sz, t.sz.astype(int), backend=t.config.resize)
        return rfft2(self._windowed_features(patch)).astype(np.complex64, copy=False)

    def response_f(self, image: np.ndarray) -> np.ndarray:
        """``einsum('ijk,sijk->ijs', conj(g_f), xtf)``: the detection spectrum of every scale."""
        t = self._t
        h, w = t.use_sz
        out_sz = t.sz.astype(int)
        stack = np.empty((len(t.scale_factors), h, w, t.g_f.shape[2]), dtype=np.float32)
        for s, factor in enumerate(t.scale_factors):
            crop_sz = matlab_round(t.sz * t.scale * factor).astype(int)
            patch = extract_patch(image, t.pos, crop_sz, out_sz, backend=t.config.resize)
            self._windowed_features(patch, out=stack[s])
        xtf = rfft2(stack, axes=(1, 2))  # (S, H, W//2+1, C)
        return np.einsum("ijk,sijk->ijs", np.conj(t.g_f), xtf)

    def peak(self, response: np.ndarray, responsef: np.ndarray) -> Peak:
        """``resp_newton`` on the full spectra (the half ones expanded by Hermitian symmetry)."""
        t, c = self._t, self._t.config
        return resp_newton(response, half_to_full(responsef, t.use_sz[1]), c.newton_iterations, t.ky, t.kx,
                           tol=c.newton_tol)

    def blend(self, model: np.ndarray, xf: np.ndarray, lr: float) -> np.ndarray:
        """``(1 - lr) model + lr xf``, a new array."""
        return (1.0 - lr) * model + lr * xf

    def train(self, model_xf: np.ndarray) -> np.ndarray:
        """``g_f`` trained from zero by the plain ADMM steps."""
        t = self._t
        return admm.train_bacf(model_xf, t.yf, t.use_sz, t.small_filter_sz, t.admm, fast=False)
