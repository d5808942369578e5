"""FFT helpers (single thread) and Fourier-domain shifts.

Arrays are (H, W) or (H, W, C[, S]); the 2-D transforms act on axes 0 and 1 unless ``axes`` says
otherwise. The normalisation is numpy's (and MATLAB's): forward unscaled, inverse divided by the
transform size. "Half" spectra are the ``rfft2`` layout (H, W//2 + 1, ...): the trackers keep
Hermitian-symmetric spectra as halves to halve the work.

Two interchangeable engines compute them: ``scipy`` (scipy.fft, the default) and ``ducc0``
(pocketfft's successor). They agree to float rounding, but only scipy.fft gives the same bits on
every x86-64 CPU: ducc0 picks an SSE2, AVX2 or AVX-512 build of itself at run time (its
``DUCC0_MAX_PSABI_LEVEL``), and those builds round differently, which is enough to move a box on a
near-tie. :func:`set_backend` switches engines (benchmarks compare the two in one process).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.fft as sfft

from ..errors import ConfigError
from .labels import centered_offsets

try:
    import ducc0.fft as _ducc
except ImportError:  # pragma: no cover - ducc0 is a declared dependency
    _ducc = None

try:  # the C++ transforms scipy.fft's functions end in: called directly, they skip its dispatch
    from scipy.fft._pocketfft import pypocketfft as _pfft
except ImportError:  # pragma: no cover - a scipy that moved it: its public functions, the same calls
    _pfft = None

_AXES = (0, 1)
FFT_BACKENDS = ("ducc0", "scipy")
_backend = "scipy"  # the same bits on every x86-64 CPU (see the module docstring)


def set_backend(name: str) -> str:
    """Select the FFT engine (``"ducc0"`` or ``"scipy"``) for every tracker; returns the previous one."""
    global _backend
    if name not in FFT_BACKENDS:
        raise ConfigError(f"FFT backend must be one of {', '.join(FFT_BACKENDS)}, got {name!r}")
    if name == "ducc0" and _ducc is None:
        raise ConfigError("FFT backend 'ducc0' needs the ducc0 package (pip install ducc0)")
    previous, _backend = _backend, name
    return previous


def get_backend() -> str:
    """The FFT engine in use."""
    return _backend


def _floating(x: np.ndarray) -> np.ndarray:
    a = np.asarray(x)
    return a if a.dtype.kind in "fc" and a.dtype.itemsize >= 4 else a.astype(np.float64)


def _complex(x: np.ndarray) -> np.ndarray:
    a = np.asarray(x)
    return a if a.dtype.kind == "c" else a.astype(np.result_type(a, np.complex64))


def _into(result: np.ndarray, out: np.ndarray | None) -> np.ndarray:
    if out is None:
        return result
    if result.ctypes.data != out.ctypes.data or result.strides != out.strides:  # not already in place
        out[...] = result
    return out


_REAL = (np.dtype(np.float32), np.dtype(np.float64))
_CPLX = (np.dtype(np.complex64), np.dtype(np.complex128))


def _direct(x: object, dtypes: tuple[np.dtype, ...], min_ndim: int = 2) -> bool:
    """Whether ``x`` goes to pocketfft as scipy.fft would pass it (a native, aligned array of one of
    ``dtypes``: scipy's ``_asfarray`` returns such an array unchanged): its result is then the same
    call's, bit for bit, without scipy's uarray dispatch and argument handling (about 10 us a call)."""
    return (_pfft is not None and type(x) is np.ndarray and x.dtype in dtypes  # type: ignore[union-attr]
            and x.flags.aligned and x.ndim >= min_ndim)  # type: ignore[union-attr]


def fft2(x: np.ndarray, axes: Sequence[int] = _AXES, out: np.ndarray | None = None) -> np.ndarray:
    """Full 2-D FFT over ``axes``; ``out`` (optional) receives it and may be ``x`` (then in place)."""
    if _backend == "ducc0":
        return _ducc.c2c(_floating(x), axes=tuple(axes), forward=True, nthreads=1, out=out)
    return _into(sfft.fft2(x, axes=axes, workers=1, overwrite_x=out is x), out)


def ifft2(x: np.ndarray, axes: Sequence[int] = _AXES, out: np.ndarray | None = None) -> np.ndarray:
    """Full 2-D inverse FFT over ``axes`` (complex result); ``out`` as for :func:`fft2`."""
    if _backend == "ducc0":
        return _ducc.c2c(_floating(x), axes=tuple(axes), forward=False, inorm=2, nthreads=1, out=out)
    return _into(sfft.ifft2(x, axes=axes, workers=1, overwrite_x=out is x), out)


def rfft2(x: np.ndarray, axes: Sequence[int] = _AXES) -> np.ndarray:
    """Half spectrum of a real array over ``axes``: the last of them shrinks to n//2 + 1."""
    if _backend == "ducc0":
        return _ducc.r2c(_floating(x), axes=tuple(axes), forward=True, nthreads=1)
    if axes is _AXES and _direct(x, _REAL):
        return _pfft.r2c(x, _AXES, True, 0, None, 1)  # scipy.fft.rfft2: forward, unscaled
    return sfft.rfft2(x, axes=axes, workers=1)


def irfft2(x: np.ndarray, size_hw: tuple[int, int], axes: Sequence[int] = _AXES) -> np.ndarray:
    """Real inverse of a half spectrum: MATLAB's ``ifft2(X, 'symmetric')`` for spatial size ``size_hw``."""
    if _backend == "ducc0":
        return _ducc.c2r(_complex(x), axes=tuple(axes), lastsize=int(size_hw[1]), forward=False,
                         inorm=2, nthreads=1)
    h, w = int(size_hw[0]), int(size_hw[1])
    if axes is _AXES and _direct(x, _CPLX) and x.shape[0] == h and x.shape[1] == w // 2 + 1 and h > 0 \
            and w > 0:
        return _pfft.c2r(x, _AXES, w, False, 2, None, 1)  # scipy.fft.irfft2: backward, divided by h w
    return sfft.irfft2(x, s=(h, w), axes=axes, workers=1)


def fft(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """1-D FFT along ``axis``."""
    if _backend == "ducc0":
        return _ducc.c2c(_floating(x), axes=(axis,), forward=True, nthreads=1)
    return sfft.fft(x, axis=axis, workers=1)


def ifft(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """1-D inverse FFT along ``axis`` (divided by its length)."""
    if _backend == "ducc0":
        return _ducc.c2c(_floating(x), axes=(axis,), forward=False, inorm=2, nthreads=1)
    if _direct(x, _CPLX, 1):
        return _pfft.c2c(x, (axis,), False, 2, None, 1)  # scipy.fft.ifft: backward, divided by n
    return sfft.ifft(x, axis=axis, workers=1)


def rfft(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """1-D half spectrum of a real array along ``axis``."""
    if _backend == "ducc0":
        return _ducc.r2c(_floating(x), axes=(axis,), forward=True, nthreads=1)
    return sfft.rfft(x, axis=axis, workers=1)


def irfft(x: np.ndarray, n: int, axis: int = -1) -> np.ndarray:
    """1-D real inverse of a half spectrum, ``n`` samples long."""
    if _backend == "ducc0":
        return _ducc.c2r(_complex(x), axes=(axis,), lastsize=int(n), forward=False, inorm=2, nthreads=1)
    return sfft.irfft(x, n=n, axis=axis, workers=1)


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
