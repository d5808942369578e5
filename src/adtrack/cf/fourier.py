"""FFT helpers over the two spatial axes (scipy.fft, single worker) and Fourier-domain shifts.

Arrays are (H, W) or (H, W, C[, S]); transforms act on axes 0 and 1. The normalisation is numpy's
(and MATLAB's): forward unscaled, inverse divided by H*W. "Half" spectra are the ``rfft2`` layout
(H, W//2 + 1, ...): the trackers keep Hermitian-symmetric spectra as halves to halve the work.
"""

from __future__ import annotations

import numpy as np
import scipy.fft as sfft

from .labels import centered_offsets

_AXES = (0, 1)


def fft2(x: np.ndarray) -> np.ndarray:
    """Full 2-D FFT over axes (0, 1)."""
    return sfft.fft2(x, axes=_AXES, workers=1)


def ifft2(x: np.ndarray) -> np.ndarray:
    """Full 2-D inverse FFT over axes (0, 1) (complex result)."""
    return sfft.ifft2(x, axes=_AXES, workers=1)


def rfft2(x: np.ndarray) -> np.ndarray:
    """Half spectrum of a real array: shape (H, W//2 + 1, ...)."""
    return sfft.rfft2(x, axes=_AXES, workers=1)


def irfft2(x: np.ndarray, size_hw: tuple[int, int]) -> np.ndarray:
    """Real inverse of a half spectrum: MATLAB's ``ifft2(X, 'symmetric')`` for spatial size ``size_hw``."""
    return sfft.irfft2(x, s=(int(size_hw[0]), int(size_hw[1])), axes=_AXES, workers=1)


def half_to_full(xh: np.ndarray, width: int) -> np.ndarray:
    """Rebuild the full Hermitian spectrum (H, width, ...) from its half (H, width//2 + 1, ...)."""
    h = xh.shape[0]
    full = np.empty((h, width) + xh.shape[2:], dtype=xh.dtype)
    nh = xh.shape[1]
    full[:, :nh] = xh
    n_rest = width - nh
    if n_rest > 0:
        # X[k, w] = conj(X[-k mod H, W - w]) for w = nh .. W-1
        rows = (-np.arange(h)) % h
        cols = width - np.arange(nh, width)
        full[:, nh:] = np.conj(xh[rows][:, cols])
    return full


def frequency_grids(size_hw: tuple[int, int], half: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """The trackers' frequency indices ``ky`` (H,) and ``kx`` (W,) or (W//2 + 1,) when ``half``.

    ``k = [0 .. ceil((N-1)/2), -floor((N-1)/2) .. -1]``: for even N the Nyquist bin is +N/2
    (``tracker.m:20-21``, ``BACF_optimized.m``).
    """
    ky = centered_offsets(int(size_hw[0]))
    kx = centered_offsets(int(size_hw[1]))
    if half:
        kx = kx[: int(size_hw[1]) // 2 + 1]
    return ky, kx


def shift_sample(xf: np.ndarray, shift_yx: tuple[float, float], ky: np.ndarray, kx: np.ndarray) -> np.ndarray:
    """``shift_sample.m``: ``xf .* exp(i*shift_y*ky) .* exp(i*shift_x*kx)`` over axes 0 and 1.

    ``shift_yx`` is in radians per unit frequency (the reference passes
    ``2*pi*translation ./ (scale*sz)``). Works on full or half spectra given matching ``kx``.
    """
    ey = np.exp(1j * shift_yx[0] * ky).astype(xf.dtype, copy=False)
    ex = np.exp(1j * shift_yx[1] * kx).astype(xf.dtype, copy=False)
    phase = ey[:, None] * ex[None, :]
    return xf * phase.reshape(phase.shape + (1,) * (xf.ndim - 2))


def resize_dft2(xf: np.ndarray, size_hw: tuple[int, int]) -> np.ndarray:
    """``resizeDFT2.m``: zero-pad (or crop) a full spectrum to ``size_hw``, scaled by the area ratio.

    The trackers here call it with their own size (a no-op) but it is kept for interpolated responses.
    """
    h, w = xf.shape[0], xf.shape[1]
    nh, nw = int(size_hw[0]), int(size_hw[1])
    if (nh, nw) == (h, w):
        return xf
    if nh < h or nw < w:
        raise ValueError(f"resize_dft2 only enlarges: {h}x{w} -> {nh}x{nw}")
    scale = (nh * nw) / (h * w)
    out = np.zeros((nh, nw) + xf.shape[2:], dtype=xf.dtype)
    mh, mw = (h + 1) // 2, (w + 1) // 2  # ceil((N-1)/2) + 1 positive-frequency rows/cols
    out[:mh, :mw] = xf[:mh, :mw]
    out[:mh, nw - (w - mw):] = xf[:mh, mw:]
    out[nh - (h - mh):, :mw] = xf[mh:, :mw]
    out[nh - (h - mh):, nw - (w - mw):] = xf[mh:, mw:]
    return out * scale
