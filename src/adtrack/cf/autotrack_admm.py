"""AutoTrack's automatic spatio-temporal regularisation and its ADMM (``AutoTrack_optimized.m``).

Spec sections cited as "§n" are those of ``docs/autotrack-spec.md`` (shared data). The reference
works on **full** spectra: the Fourier shift of the training sample and the complex h of the h-step
make them slightly non-Hermitian, and it keeps every bin. ``spectrum="half"`` (a departure) keeps the
``rfft2`` halves (H, W//2 + 1, D) instead: h is real (``irfft2``, the real scaling, ``rfft2``), so
every spectrum is Hermitian and the other half is implied; about half the work.

- :func:`init_reg_window`: ``init_regwindow.m``, the binary spatial weight (1e5 outside a
  ``reg_sz`` box of 1e-3 centred at index ``floor(n/2)``, 0-based).
- :func:`response_variation`: the local response variation Pi (``AT:180-182``).
- :func:`spectral_norm`: MATLAB ``norm(A, 2)`` (largest singular value) without LAPACK.
- :func:`update_ref_mu`: ``updateRefmu.m`` (reference temporal weight and the skip rule).
- :func:`variation_window`: the inside-box weights ``delta * log(Pi + 1)`` (``AT:184-186``).
- :func:`train_autotrack`: the 4-iteration ADMM with the temporal term (``AT:237-281``).

Precision follows MATLAB's rules: arrays are single (float32 / complex64); a double scalar meeting a
single array is rounded to single first; once ``mu`` is computed from single data (iterations 2-4
of frames >= 3) the ADMM coefficients are single arithmetic too. Complex arithmetic runs in numba
kernels without fastmath, with the reference's operation order, so results do not depend on the
CPU (numpy's SIMD complex loops may fuse multiply-adds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..jit import njit
from .fourier import fft2, half_to_full, ifft2, irfft2, rfft2
from .lanes import conj_dot2

MuNorm = Literal["element", "spectral"]
Spectrum = Literal["full", "half"]
_F32_MAX = np.float32(np.finfo(np.float32).max)


# -- spatial regulariser ------------------------------------------------------------------------
def init_reg_window(use_sz: tuple[int, int], reg_sz: tuple[int, int], outside: float = 1e5,
                    inside: float = 1e-3) -> tuple[np.ndarray, slice, slice]:
    """``init_regwindow(use_sz, reg_sz)``: the float64 window and its box's (row, col) slices.

    ``range = [0, r-1] - floor(r/2)`` about the 1-based centre ``floor(n/2) + 1`` (``:8-14``), i.e.
    0-based rows ``n//2 - r//2 .. n//2 - r//2 + r - 1``. A box larger than the grid (aspect ratio
    above about 25, where MATLAB errors) is clipped to it; ``r = 0`` gives an empty box, as MATLAB's
    empty colon range does.
    """
    w = np.full((int(use_sz[0]), int(use_sz[1])), float(outside), dtype=np.float64)
    slices = []
    for n, r in zip(use_sz, reg_sz, strict=True):
        n, r = int(n), max(int(r), 0)
        start = n // 2 - r // 2
        slices.append(slice(min(max(start, 0), n), min(max(start + r, 0), n)))
    w[slices[0], slices[1]] = float(inside)
    return w, slices[0], slices[1]


# -- response variation -------------------------------------------------------------------------
def response_variation(response: np.ndarray, disp: tuple[float, float], response_pre: np.ndarray,
                       disp_pre: tuple[float, float]) -> np.ndarray:
    """``abs(abs(Rs - Rps) ./ Rps)`` with ``Rs = circshift(R, -floor(disp))``, likewise ``Rps``.

    float32 like the reference. Where ``Rps`` is exactly 0 the reference divides by zero (Inf, or
    NaN for 0/0, on which its ``norm`` then errors, spec §8 Q1): here such a cell is 0 when the two
    responses agree there and the largest float32 otherwise (so the skip rule fires).
    """
    rs = np.roll(response, (-math.floor(disp[0]), -math.floor(disp[1])), axis=(0, 1))
    rps = np.roll(response_pre, (-math.floor(disp_pre[0]), -math.floor(disp_pre[1])), axis=(0, 1))
    out = np.empty(response.shape, dtype=np.float32)
    _variation_kernel(np.ascontiguousarray(rs, dtype=np.float32),
                      np.ascontiguousarray(rps, dtype=np.float32), out)
    return out


@njit
def _variation_kernel(rs, rps, out):  # pragma: no cover - numba
    """``out = abs(abs(rs - rps) / rps)`` elementwise in float32 (a 0 divisor: see the wrapper)."""
    n_rows, n_cols = rs.shape
    for i in range(n_rows):
        for j in range(n_cols):
            num = abs(rs[i, j] - rps[i, j])
            den = rps[i, j]
            if den == 0:
                out[i, j] = np.float32(0.0) if num == 0 else _F32_MAX
            else:
                out[i, j] = abs(num / den)


def spectral_norm(a: np.ndarray) -> float:
    """MATLAB ``norm(A, 2)`` of a real or complex matrix: its largest singular value (float64).

    Computed as sqrt of the largest eigenvalue of the Gram matrix ``A^H A`` by repeated squaring
    (each square renormalised) and a final Rayleigh quotient, in float64 with a fixed summation order:
    no LAPACK, so the same bits on every CPU. Relative accuracy ~1e-15 unless the two largest
    singular values nearly coincide, where it is still ~1e-8 (the quotient's error is quadratic).
    """
    m = np.ascontiguousarray(a, dtype=np.complex128 if np.iscomplexobj(a) else np.float64)
    if m.ndim != 2:
        raise ValueError(f"spectral_norm needs a matrix, got shape {a.shape}")
    if m.size == 0:
        return 0.0
    return float(_spectral_norm_kernel(m))


@njit(inline="always")
def _max_abs(m):  # pragma: no cover - numba
    big = 0.0
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            v = abs(m[i, j])
            if v > big:
                big = v
    return big


@njit
def _spectral_norm_kernel(a):  # pragma: no cover - numba
    n_rows, n_cols = a.shape
    scale = _max_abs(a)
    if scale == 0.0 or not np.isfinite(scale):
        return scale
    b = np.empty((n_rows, n_cols), dtype=a.dtype)
    for i in range(n_rows):
        for j in range(n_cols):
            b[i, j] = a[i, j] / scale
    # Gram matrix g = b^H b, accumulated over rows in order
    g = np.zeros((n_cols, n_cols), dtype=a.dtype)
    for r in range(n_rows):
        for p in range(n_cols):
            bp = b[r, p].conjugate()
            for q in range(n_cols):
                g[p, q] += bp * b[r, q]
    p_mat = g.copy()
    tmp = np.empty_like(g)
    for _ in range(10):  # p_mat ~ g^(2^10) / norm
        big = _max_abs(p_mat)
        if big == 0.0:
            break
        for i in range(n_cols):
            for j in range(n_cols):
                p_mat[i, j] /= big
        for i in range(n_cols):
            for j in range(n_cols):
                tmp[i, j] = 0
            for k in range(n_cols):
                pik = p_mat[i, k]
                for j in range(n_cols):
                    tmp[i, j] += pik * p_mat[k, j]
        p_mat, tmp = tmp, p_mat
    # the column of largest norm approximates the dominant eigenvector
    best = -1.0
    col = 0
    for j in range(n_cols):
        s = 0.0
        for i in range(n_cols):
            s += abs(p_mat[i, j]) ** 2
        if s > best:
            best = s
            col = j
    v = np.empty(n_cols, dtype=a.dtype)
    for i in range(n_cols):
        v[i] = p_mat[i, col]
    num = 0.0
    den = 0.0
    for i in range(n_cols):
        gv = g[i, 0] * v[0]
        for j in range(1, n_cols):
            gv += g[i, j] * v[j]
        num += (v[i].conjugate() * gv).real
        den += abs(v[i]) ** 2
    if den == 0.0:
        return 0.0
    lam = num / den
    return scale * math.sqrt(lam if lam > 0.0 else 0.0)


@dataclass(frozen=True)
class RefMu:
    """``updateRefmu``'s result: the reference temporal weight, the skip flag and ``eta``."""

    ref_mu: np.float32
    occluded: bool
    eta: float


def update_ref_mu(variation: np.ndarray, zeta: float = 13.0, nu: float = 0.2, phi: float = 0.3,
                  eta_scale: float = 1e4, occluded_mu: float = 50.0) -> RefMu:
    """``updateRefmu.m``: ``eta = norm(Pi, 2)/1e4``; below ``phi``: ``zeta / (1 + log(nu eta + 1))``.

    Single precision as MATLAB computes it (``norm`` of a single matrix is single, so is everything
    derived from it). At or above ``phi`` the update is skipped (``occluded``) and ``ref_mu`` is the
    unused 50. The logarithm is taken in float64 and rounded (CPU-independent; the correctly rounded
    single result but in astronomically rare ties).
    """
    eta = np.float32(np.float32(spectral_norm(variation)) / np.float32(eta_scale))
    if eta < phi:
        inner = np.float32(np.float32(nu) * eta + np.float32(1.0))
        denom = np.float32(np.float32(1.0) + np.float32(math.log(float(inner))))
        return RefMu(np.float32(np.float32(zeta) / denom), False, float(eta))
    return RefMu(np.float32(occluded_mu), True, float(eta))


def variation_window(w: np.ndarray, variation: np.ndarray, rows: slice, cols: slice,
                     delta: float = 0.2) -> None:
    """``Pi = circshift(Pi, floor(size/2)); w(box) = delta * log(Pi(box) + 1)``, in place on ``w``.

    The box values are replaced (the 1e-3 floor is not added), computed in single and stored in the
    double window (``AT:184-186``).
    """
    shifted = np.roll(variation, (variation.shape[0] // 2, variation.shape[1] // 2), axis=(0, 1))
    box = np.ascontiguousarray(shifted[rows, cols], dtype=np.float32)
    out = np.empty(box.shape, dtype=np.float32)
    _log_weights(box, np.float32(delta), out)
    w[rows, cols] = out


@njit
def _log_weights(pi, delta, out):  # pragma: no cover - numba
    """``out = delta * log(pi + 1)`` in single; the log in float64, rounded to single."""
    n_rows, n_cols = pi.shape
    for i in range(n_rows):
        for j in range(n_cols):
            p1 = pi[i, j] + np.float32(1.0)
            out[i, j] = delta * np.float32(math.log(np.float64(p1)))


# -- ADMM -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AutoTrackADMM:
    """The ADMM's constants (``run_AutoTrack.m:62-66``, ``AT:241-243``)."""

    iterations: int = 4
    lam: float = 1.0  # weight of the spatial term (multiplies w^2)
    epsilon: float = 1.0  # the mu update's z = ||dg||^2 / (2 epsilon)
    gamma: float = 1.0  # initial penalty
    beta: float = 10.0  # penalty growth per iteration
    gamma_max: float = 1e4
    mu_norm: MuNorm = "element"  # "element": g_f(D) (published results); "spectral": HEAD's line
    spectrum: Spectrum = "full"  # "full": the reference's spectra; "half": rfft2 halves, a real h


@dataclass
class ADMMWorkspace:
    """Buffers of one sequence (shape (H, W, D) complex64 unless noted), allocated on first use."""

    shape: tuple[int, ...] = ()
    arrays: dict[str, np.ndarray] = field(default_factory=dict)

    def get(self, shape: tuple[int, ...]) -> dict[str, np.ndarray]:
        if self.shape != shape:
            h, w = shape[0], shape[1]
            self.arrays = {name: np.empty(shape, np.complex64) for name in ("g", "h", "l", "v")}
            self.arrays["s_xx"] = np.empty((h, w), np.float32)
            self.arrays["s_gx"] = np.empty((h, w), np.complex64)
            self.shape = shape
        return self.arrays


def _coefficients(gamma: float, mu: float | np.float32, T: int) -> tuple[np.float32, ...]:
    """The g-step scalars ``1/(T(g+m)), 1/(g+m), g/(g+m), m/(g+m), T(g+m)`` as the reference forms them:
    in double while ``mu`` is double, in single once ``mu`` is single (MATLAB's mixed arithmetic)."""
    if isinstance(mu, np.float32):
        g32 = np.float32(gamma)
        gm = np.float32(g32 + mu)
        tgm = np.float32(np.float32(T) * gm)
        one = np.float32(1.0)
        return (np.float32(one / tgm), np.float32(one / gm), np.float32(g32 / gm), np.float32(mu / gm), tgm)
    gm = gamma + float(mu)
    return (np.float32(1.0 / (T * gm)), np.float32(1.0 / gm), np.float32(gamma / gm),
            np.float32(float(mu) / gm), np.float32(T * gm))


def delta_g_norm(g: np.ndarray, g_pre: np.ndarray, mu_norm: MuNorm, width: int) -> np.float32:
    """The mu step's ``norm(dg)`` in single, ``dg = g - g_pre`` of full or half spectra.

    ``"element"``: ``|dg(D)|`` at MATLAB's linear index D (column-major (row, col, channel), old
    AT:268); ``"spectral"``: ``norm(dg(:, :, D), 2)``. ``width`` is the spatial W: with half spectra
    (W//2 + 1 columns) an element of the other half is the conjugate of its mirror, and the spectral
    norm is taken of the Hermitian completion (:func:`~.fourier.half_to_full`), so both are the values
    of the full spectra the halves stand for.
    """
    h_dim, n_cols, d_dim = g.shape
    if mu_norm == "element":
        lin = d_dim - 1
        row, col, ch = lin % h_dim, (lin // h_dim) % width, lin // (h_dim * width)
        if col >= n_cols:  # |conj(a) - conj(b)| = |a - b|: the mirrored element, same bits
            row, col = (-row) % h_dim, width - col
        d = g[row, col, ch] - g_pre[row, col, ch]
        return np.float32(np.hypot(np.float32(d.real), np.float32(d.imag)))
    dg = g[:, :, -1] - g_pre[:, :, -1]
    if n_cols != width:
        dg = half_to_full(dg, width)
    return np.float32(spectral_norm(dg))


def train_autotrack(xf: np.ndarray, yf: np.ndarray, g_pre: np.ndarray, w: np.ndarray, mu0: float,
                    ref_mu: np.float32 | None, settings: AutoTrackADMM,
                    workspace: ADMMWorkspace | None = None) -> np.ndarray:
    """The filter ``g_f`` of one frame (``AT:238-279``), from zero, tied to ``g_pre`` by ``mu``.

    ``xf`` (H, W, D) complex64 is the training sample, ``yf`` (H, W) complex64 the label spectrum,
    ``g_pre`` the previous filter (zeros in frame 1), ``w`` the (H, W) float64 spatial window. ``mu0``
    is the temporal weight of the first iteration (0 in frame 1, zeta later). With ``ref_mu`` given
    (frames >= 3) the weight after iterations 1..N-1 becomes ``ref_mu - z`` (spec §5.7 step 3).
    With ``settings.spectrum == "half"`` the spectra ``xf``, ``yf``, ``g_pre`` and the result are
    ``rfft2`` halves (W//2 + 1 columns; ``w`` stays (H, W)).
    Returns the workspace's ``g`` buffer (overwritten by the next call with the same workspace).
    """
    if xf.dtype != np.complex64 or xf.ndim != 3 or not xf.flags.c_contiguous:
        raise ValueError("train_autotrack needs a C-contiguous (H, W, D) complex64 sample")
    half = settings.spectrum == "half"
    h_dim, w_dim = w.shape
    if xf.shape[:2] != (h_dim, w_dim // 2 + 1 if half else w_dim):
        raise ValueError(f"train_autotrack: a {settings.spectrum} spectrum of the {w.shape} window "
                         f"has {w_dim // 2 + 1 if half else w_dim} columns, got shape {xf.shape}")
    ws = (workspace or ADMMWorkspace()).get(xf.shape)
    T = h_dim * w_dim
    g, h_f, l_f, v, s_xx, s_gx = ws["g"], ws["h"], ws["l"], ws["v"], ws["s_xx"], ws["s_gx"]
    h_f[...] = 0
    l_f[...] = 0
    _init_sums(xf, np.ascontiguousarray(g_pre, dtype=np.complex64), s_xx, s_gx)
    y = np.ascontiguousarray(yf, dtype=np.complex64)
    gp = np.ascontiguousarray(g_pre, dtype=np.complex64)
    w = np.ascontiguousarray(w, dtype=np.float64)
    lhd = np.empty((h_dim, w_dim), np.float32)
    mu: float | np.float32 = float(mu0)
    gamma = float(settings.gamma)
    last = settings.iterations - 1
    gamma_l = np.float32(0.0)  # the previous iteration's l-step, done in this g-step's pass
    for it in range(settings.iterations):
        c1, c2, c3, c4, tgm = _coefficients(gamma, mu, T)
        # l = l + gamma_prev (g_prev - h) (from iteration 2), then g, then v = gamma (g + l) for the
        # h-step (not after the last): one pass over the spectra
        _g_step(xf, y, h_f, l_f, gp, s_xx, s_gx, c1, c2, c3, c4, tgm, g, it > 0, gamma_l, it < last,
                np.float32(gamma), v)
        if it == last:
            break  # the reference's last h-, mu- and l-steps do not reach g_f: skipped (same g_f)
        # h-step: h = T ./ (lambda w^2 + gamma T) .* ifft2(gamma (g + l)); h_f = fft2(h)
        _lhd_kernel(w, float(settings.lam), gamma * T, float(T), lhd)
        if half:  # h real: irfft2, the real scaling (float32 products), rfft2
            h = irfft2(v, (h_dim, w_dim))
            _scale_rows(h, lhd)
            h_f = np.ascontiguousarray(rfft2(h), dtype=np.complex64)
        else:
            ifft2(v, out=v)
            _scale_rows(v, lhd)
            fft2(v, out=v)  # in place; v is then this iteration's h_f and the old h_f the next scratch
            h_f, v = v, h_f
        if ref_mu is not None:  # after iterations 1..N-1 (frame > 2 && iter < admm_iterations)
            nrm = delta_g_norm(g, gp, settings.mu_norm, w_dim)
            z = np.float32(np.float32(nrm * nrm) / np.float32(2.0 * settings.epsilon))
            mu = np.float32(np.float32(ref_mu) - z)
        gamma_l = np.float32(gamma)  # l = l + gamma (g - h) with this h, in the next g-step
        gamma = min(settings.beta * gamma, settings.gamma_max)
    return g


@njit
def _lhd_kernel(w, lam, gamma_t, t, out):  # pragma: no cover - numba
    """``out = single(T ./ (lambda * w.^2 + gamma * T))`` in double, as numpy evaluates it (same bits)."""
    n_rows, n_cols = w.shape
    for i in range(n_rows):
        for j in range(n_cols):
            w2 = lam * (w[i, j] * w[i, j])
            out[i, j] = np.float32(t / (w2 + gamma_t))


@njit(inline="always")
def _conj_dot(a, b, i, j):  # pragma: no cover - numba
    """``sum_d conj(a[i, j, d]) b[i, j, d]`` of complex64 spectra, d in order, as (re, im) float32."""
    re = np.float32(0.0)
    im = np.float32(0.0)
    for d in range(a.shape[2]):
        ar = a[i, j, d].real
        ai = a[i, j, d].imag
        br = b[i, j, d].real
        bi = b[i, j, d].imag
        re += ar * br + ai * bi
        im += ar * bi - ai * br
    return re, im


@njit
def channel_response(g_f, xtf, out):  # pragma: no cover - numba
    """``out = sum_d conj(g_f) .* xtf`` (AT:170) on complex64 spectra (full or half), d summed in order."""
    n_rows, n_cols = xtf.shape[0], xtf.shape[1]
    for i in range(n_rows):
        for j in range(n_cols):
            re, im = _conj_dot(g_f, xtf, i, j)
            out[i, j] = complex(re, im)


@njit
def _init_sums(xf, g_pre, s_xx, s_gx):  # pragma: no cover - numba
    """``S_xx = sum_d conj(x) x`` (real) and ``sum_d conj(x) g_pre``, summed over d in order (the g-step
    forms ``Sgx_pre = x .* sum_d conj(x) g_pre`` per channel)."""
    n_rows, n_cols, n_ch = xf.shape
    for i in range(n_rows):
        for j in range(n_cols):
            sr = np.float32(0.0)
            for d in range(n_ch):
                a = xf[i, j, d].real
                b = xf[i, j, d].imag
                sr += a * a + b * b
            s_xx[i, j] = sr
            gr, gi = _conj_dot(xf, g_pre, i, j)
            s_gx[i, j] = complex(gr, gi)


@njit
def _g_step(xf, yf, h_f, l_f, g_pre, s_xx, s_gx, c1, c2, c3, c4, tgm, out, update_l, gamma_l, write_v,
            gamma_v, v):  # pragma: no cover - numba
    """The Sherman-Morrison g-step of ``AT:254-259`` in its operation order, per frequency::

        g = ((c1 (y x) - c2 l) + c3 h) + c4 g_pre
            - (((c1 (x (S_xx y)) + c4 Sgx_pre) - c2 (x Slx)) + c3 (x Shx)) / (S_xx + T (gamma + mu))

    with ``Shx = sum_d conj(x) h``, ``Slx = sum_d conj(x) l`` in the fixed vector order of
    :mod:`.lanes` (the last ``n_ch % 8`` channels after, in order); complex64 throughout.

    Fused with its neighbours, per frequency (the same operations as separate passes, the same bits):
    with ``update_l`` first the previous l-step ``l = l + gamma_l (out - h)`` (``out`` still holding the
    previous g), with ``write_v`` after it the h-step's input ``v = gamma_v (g + l)``; both act on the
    (re, im) parts.
    """
    n_rows, n_cols, n_ch = xf.shape
    xv = xf.reshape(-1).view(np.float32)
    hv = h_f.reshape(-1).view(np.float32)
    lv = l_f.reshape(-1).view(np.float32)
    c8 = n_ch - n_ch % 8
    for i in range(n_rows):
        for j in range(n_cols):
            off = 2 * (i * n_cols + j) * n_ch
            if update_l:
                for d in range(n_ch):
                    gd = out[i, j, d]
                    hd = h_f[i, j, d]
                    ld = l_f[i, j, d]
                    l_f[i, j, d] = complex(ld.real + gamma_l * (gd.real - hd.real),
                                           ld.imag + gamma_l * (gd.imag - hd.imag))
            shr, shi, slr, sli = conj_dot2(xv, hv, lv, off, n_ch)
            for d in range(c8, n_ch):  # the channels past the vector groups, in order
                a = xf[i, j, d].real
                b = xf[i, j, d].imag
                hr = h_f[i, j, d].real
                hi = h_f[i, j, d].imag
                lr = l_f[i, j, d].real
                li = l_f[i, j, d].imag
                shr += a * hr + b * hi
                shi += a * hi - b * hr
                slr += a * lr + b * li
                sli += a * li - b * lr
            yr = yf[i, j].real
            yi = yf[i, j].imag
            s = s_xx[i, j]
            gxr = s_gx[i, j].real
            gxi = s_gx[i, j].imag
            syr = s * yr  # S_xx .* yf (S_xx is real)
            syi = s * yi
            den = s + tgm
            for d in range(n_ch):
                a = xf[i, j, d].real
                b = xf[i, j, d].imag
                # c1 (y x) - c2 l + c3 h + c4 g_pre
                pr = yr * a - yi * b
                pi = yr * b + yi * a
                tr = c1 * pr - c2 * l_f[i, j, d].real
                ti = c1 * pi - c2 * l_f[i, j, d].imag
                tr = tr + c3 * h_f[i, j, d].real
                ti = ti + c3 * h_f[i, j, d].imag
                tr = tr + c4 * g_pre[i, j, d].real
                ti = ti + c4 * g_pre[i, j, d].imag
                # c1 (x (S_xx y)) + c4 Sgx - c2 (x Slx) + c3 (x Shx)
                # Sgx_pre = x .* sum_d conj(x) g_pre, formed here in single (not stored)
                ur = c1 * (a * syr - b * syi) + c4 * (a * gxr - b * gxi)
                ui = c1 * (a * syi + b * syr) + c4 * (a * gxi + b * gxr)
                ur = ur - c2 * (a * slr - b * sli)
                ui = ui - c2 * (a * sli + b * slr)
                ur = ur + c3 * (a * shr - b * shi)
                ui = ui + c3 * (a * shi + b * shr)
                out[i, j, d] = complex(tr - ur / den, ti - ui / den)
            if write_v:
                for d in range(n_ch):
                    gd = out[i, j, d]
                    ld = l_f[i, j, d]
                    v[i, j, d] = complex(gamma_v * (gd.real + ld.real), gamma_v * (gd.imag + ld.imag))


def scale_rows(x: np.ndarray, weights: np.ndarray) -> None:
    """``x = weights .* x`` in place: a real (H, W) float32 ``weights`` over the channels of a
    C-contiguous (H, W, D) float32 or complex64 ``x`` (float32 products, as numpy's, without its slow
    broadcast loop)."""
    if x.ndim != 3 or x.dtype not in (np.float32, np.complex64) or not x.flags.c_contiguous:
        raise ValueError(f"scale_rows needs a C-contiguous (H, W, D) float32 or complex64 array, got "
                         f"{x.dtype} {x.shape}")
    if weights.dtype != np.float32 or weights.shape != x.shape[:2]:
        raise ValueError(f"scale_rows needs float32 weights of shape {x.shape[:2]}, got {weights.dtype} "
                         f"{weights.shape}")
    _scale_rows(x, weights)


@njit
def _scale_rows(x, lhd):  # pragma: no cover - numba
    """``x = lhd .* x`` in place, the real (H, W) ``lhd`` broadcast over the channels; ``x`` is
    (H, W, D) complex64 (both parts scaled) or float32."""
    n_rows, n_cols = lhd.shape
    xv = x.reshape(-1).view(np.float32)
    m = xv.size // (n_rows * n_cols)  # floats per (i, j): 2 D or D
    for i in range(n_rows):
        for j in range(n_cols):
            s = lhd[i, j]
            base = (i * n_cols + j) * m
            for t in range(base, base + m):
                xv[t] = s * xv[t]

