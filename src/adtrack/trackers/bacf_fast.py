"""BACF's per-frame steps fused and batched; :mod:`.bacf_plain` is their specification.

All scales at once (one compiled crop-and-resize call, one batched fHOG with the window inside),
the detection spectrum by :func:`_response_f`, ``resp_newton`` on the half spectra, the model blend
in place (:func:`_blend_in_place`) and the fused ADMM of :func:`adtrack.cf.admm.train_bacf`, with
buffers reused every frame. :class:`FastSteps` allocates those buffers on the tracker (with its
other arrays, so :func:`adtrack.reproducibility.state_digest` sees every array in one place) and
keeps only a back-reference.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..cf import admm
from ..cf.fourier import rfft2
from ..cf.newton import Peak, resp_newton
from ..cf.resize_cv24 import resize_cv24_many
from ..cf.sampling import extract_patch
from ..features.fhog import fhog_num_channels, fhog_stack
from ..jit import njit
from ..rounding import matlab_round_int

if TYPE_CHECKING:
    from .bacf import BACF


class FastSteps:
    """``BACF(fast=True)``'s steps (the default): :class:`~.bacf_plain.PlainSteps`'s maths, the same
    boxes (pinned on the synthetic clips by ``tests/test_fast_path.py``)."""

    __slots__ = ("_t",)

    def __init__(self, tracker: BACF, frame: np.ndarray) -> None:
        self._t = t = tracker
        c = t.config
        n = len(t.scale_factors)
        side = tuple(int(v) for v in t.sz)
        depth = 1 if t._gray else frame.shape[2]
        t._patches = np.empty((n,) + side + (depth,), dtype=np.uint8)
        feat_hw = (side[0] // t.cell, side[1] // t.cell)
        n_ch = fhog_num_channels(c.hog_orients)
        # fHOG in its own (C, W, H) memory order when it needs no crop: the FFTs read the strided
        # (H, W, C) view as they read a contiguous array (the same bits), and fHOG skips a transpose
        t._feat_cxy = feat_hw == t.use_sz
        t._feat = (np.empty((n, n_ch, feat_hw[1], feat_hw[0]), dtype=np.float32) if t._feat_cxy
                   else np.empty((n,) + feat_hw + (n_ch,), dtype=np.float32))
        t._sizes = np.empty((n, 2), dtype=np.int64)
        t._todo = np.ones(n, dtype=np.bool_)
        t._window2d = np.ascontiguousarray(t.window[:, :, 0])
        t._admm_ws = None  # g, q, h, l of the ADMM, allocated by the first train()

    def _features(self, image: np.ndarray, scales: tuple[float, ...] | np.ndarray) -> np.ndarray:
        """Windowed fHOG of the patches at ``scales`` (absolute), batched: (len(scales), H, W, C)."""
        t = self._t
        c = t.config
        n = len(scales)
        patches = t._patches[:n]
        sz0, sz1 = float(t.sz[0]), float(t.sz[1])
        sizes = t._sizes[:n]
        for s, scale in enumerate(scales):  # matlab_round(sz * scale), per element in Python floats
            sizes[s, 0] = matlab_round_int(sz0 * float(scale))
            sizes[s, 1] = matlab_round_int(sz1 * float(scale))
        sizes[sizes < 1] = 2  # get_pixels
        if c.resize == "opencv24":  # all crops (borders replicated, unresized ones copied): one compiled call
            tops = math.floor(t.pos[0]) - sizes[:, 0] // 2
            lefts = math.floor(t.pos[1]) - sizes[:, 1] // 2
            area = patches.shape[2] <= sizes[:, 0]  # mexResize 'auto': new width <= old height
            resize_cv24_many(image, tops, lefts, sizes, area, t._todo[:n], patches)
        else:
            out_sz = t.sz.astype(int)
            for s in range(n):
                patches[s] = extract_patch(image, t.pos, sizes[s], out_sz, fast=True, backend=c.resize)
        h, w = t.use_sz
        if t._feat_cxy:  # the window product inside the compiled call
            return fhog_stack(patches, t.cell, c.hog_orients, c.hog_clip, out=t._feat[:n],
                              window=t._window2d, layout="cxy")
        feat = fhog_stack(patches, t.cell, c.hog_orients, c.hog_clip, out=t._feat[:n])
        feat = feat[:, :h, :w]
        feat *= t.window
        return feat

    def train_sample(self, image: np.ndarray) -> np.ndarray:
        """The training sample's half spectrum at ``pos`` and ``scale``: (H, W//2+1, C) complex64."""
        t = self._t
        return rfft2(self._features(image, (t.scale,))[0]).astype(np.complex64, copy=False)

    def response_f(self, image: np.ndarray) -> np.ndarray:
        """The detection spectrum of every scale, (H, W//2+1, S) complex64, by :func:`_response_f`."""
        t = self._t
        xtf = rfft2(self._features(image, t.scale * t.scale_factors), axes=(1, 2))  # (S, H, W//2+1, C)
        return _response_f(t.g_f, xtf)

    def peak(self, response: np.ndarray, responsef: np.ndarray) -> Peak:
        """``resp_newton`` on the half spectra."""
        t, c = self._t, self._t.config
        return resp_newton(response, responsef, c.newton_iterations, t.ky, t.kx, tol=c.newton_tol, half=True)

    def blend(self, model: np.ndarray, xf: np.ndarray, lr: float) -> np.ndarray:
        """``(1 - lr) model + lr xf`` in ``model``, in one pass: the same two products and sum."""
        _blend_in_place(model, xf, np.float32(1.0 - lr), np.float32(lr))
        return model

    def train(self, model_xf: np.ndarray) -> np.ndarray:
        """``g_f`` trained from zero by the fused ADMM, in the same buffers every frame (g_f, the
        first, is only read by the next detection)."""
        t = self._t
        if t._admm_ws is None:
            t._admm_ws = tuple(np.empty_like(model_xf) for _ in range(4))
        return admm.train_bacf(model_xf, t.yf, t.use_sz, t.small_filter_sz, t.admm, fast=True,
                               workspace=t._admm_ws)


@njit
def _response_f(g_f, xtf):  # pragma: no cover - numba
    """``einsum('ijk,sijk->ijs', conj(g_f), xtf)``: the detection spectrum of every scale (complex64)."""
    n_s, h, w, n_c = xtf.shape
    out = np.empty((h, w, n_s), dtype=np.complex64)
    for i in range(h):
        for j in range(w):
            for s in range(n_s):
                acc = np.complex64(0)
                for k in range(n_c):
                    acc += g_f[i, j, k].conjugate() * xtf[s, i, j, k]
                out[i, j, s] = acc
    return out


@njit
def _blend_in_place(model, xf, keep, lr):  # pragma: no cover - numba
    """``model = keep * model + lr * xf`` on complex64 spectra with numpy's arithmetic for a complex64
    array times a real scalar (the scalar taken as the complex (s, 0): four products, two sums)."""
    m = model.reshape(-1)
    x = xf.reshape(-1)
    z = np.float32(0.0)
    for k in range(m.size):
        a = m[k]
        b = x[k]
        ar = a.real * keep - a.imag * z
        ai = a.real * z + a.imag * keep
        br = b.real * lr - b.imag * z
        bi = b.real * z + b.imag * lr
        m[k] = complex(ar + br, ai + bi)
