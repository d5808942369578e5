"""``resp_newton.m``: sub-cell peak of a correlation response by Newton's method (SRDCF/BACF/ADTrack).

The response is the trigonometric interpolant of its DFT. Starting from the grid argmax of each
scale, Newton iterations maximise the interpolant; a scale whose refined score is below its grid
score reverts to the grid peak; the best scale wins. BACF runs 50 iterations, ADTrack 5; the code
is the same. The reference Hessian diagonal includes the term ``real(1i * f)`` (``ival``); it is
kept for fidelity.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..jit import njit
from .labels import centered_offsets


class Peak(NamedTuple):
    """Displacement of the peak in cells (row, col), wrapped to [-N/2, N/2), its scale index, its
    score and the (refined or reverted) score of every scale."""

    row: float
    col: float
    scale_index: int
    score: float
    scale_scores: np.ndarray


def grid_argmax(response: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per scale, MATLAB's first maximum in column-major order: (rows, cols, values), 0-based."""
    h, w = response.shape[0], response.shape[1]
    flat = response.reshape(h * w, -1, order="F")  # column-major position per scale
    idx = np.argmax(flat, axis=0)
    vals = flat[idx, np.arange(flat.shape[1])]
    return idx % h, idx // h, vals


def resp_newton(
    response: np.ndarray,
    responsef: np.ndarray,
    iterations: int,
    ky: np.ndarray | None = None,
    kx: np.ndarray | None = None,
    tol: float = 0.0,
    half: bool = False,
) -> Peak:
    """Port of ``resp_newton(response, responsef, iterations, ky, kx, use_sz)``.

    ``response`` is (H, W) or (H, W, S) real, ``responsef`` its full (not half) DFT of the same
    shape, or with ``half`` its ``rfft2`` half (H, W//2 + 1[, S]), expanded here by Hermitian
    symmetry (the values of :func:`~adtrack.cf.fourier.half_to_full`). ``ky``/``kx`` default to
    :func:`~adtrack.cf.labels.centered_offsets`. With ``tol > 0`` the loop stops once every Newton
    step is below ``tol`` radians (the remaining iterations of the reference would not move the
    estimate; ``tol=0`` runs all of them).
    """
    if response.ndim == 2:
        response = response[:, :, None]
        responsef = responsef[:, :, None]
    h, w, n_scales = response.shape
    if ky is None:
        ky = centered_offsets(h)
    if kx is None:
        kx = centered_offsets(w)
    ky = np.asarray(ky, dtype=np.float64)
    kx = np.asarray(kx, dtype=np.float64)

    if half:
        rf = _full_spectra(responsef, w)
    else:
        rf = np.ascontiguousarray(np.moveaxis(responsef, 2, 0), dtype=np.complex128)  # (S, H, W)
    disp_row, disp_col, sind, final = _peak_kernel(np.ascontiguousarray(response), rf, ky, kx,
                                                   int(iterations), float(tol))
    return Peak(float(disp_row), float(disp_col), int(sind), float(final[sind]), final)


@njit
def _peak_kernel(response, rf, ky, kx, iterations, tol):  # pragma: no cover - numba
    """The whole of ``resp_newton`` after the spectra: grid peaks (as :func:`grid_argmax`, NaN first as
    ``np.argmax``), Newton, the reverts, the best scale (first maximum) and its wrapped displacement in
    cells. Returns (row, col, scale index, per-scale scores)."""
    h, w, n_s = response.shape
    half_h = (h - 1) // 2
    half_w = (w - 1) // 2
    init_y = np.empty(n_s)
    init_x = np.empty(n_s)
    init_max = np.empty(n_s)
    for s in range(n_s):
        best = response[0, 0, s]
        bi = 0
        bj = 0
        if not np.isnan(best):
            for j in range(w):  # column-major: MATLAB's first maximum
                for i in range(h):
                    v = response[i, j, s]
                    if np.isnan(v):
                        best, bi, bj = v, i, j
                        break
                    if v > best:
                        best, bi, bj = v, i, j
                if np.isnan(best):
                    break
        init_max[s] = best
        init_y[s] = 2.0 * np.pi * ((bi + half_h) % h - half_h) / h
        init_x[s] = 2.0 * np.pi * ((bj + half_w) % w - half_w) / w
    pos_y, pos_x, final = _newton_kernel(rf, ky, kx, init_y, init_x, iterations, tol)
    sind = 0
    for s in range(n_s):
        f = final[s] / (h * w)
        # NaN scores (singular Hessian) compare False in MATLAB too, so they are kept; guard them here
        if f < init_max[s] or not np.isfinite(f):
            f = init_max[s]
            pos_y[s] = init_y[s]
            pos_x[s] = init_x[s]
        final[s] = f
    best = final[0]
    if not np.isnan(best):
        for s in range(1, n_s):  # np.argmax: the first maximum, a NaN first of all
            if np.isnan(final[s]):
                sind = s
                break
            if final[s] > best:
                best = final[s]
                sind = s
    two_pi = 2 * np.pi
    disp_row = (np.mod(pos_y[sind] + np.pi, two_pi) - np.pi) / two_pi * h
    disp_col = (np.mod(pos_x[sind] + np.pi, two_pi) - np.pi) / two_pi * w
    return disp_row, disp_col, sind, final


@njit
def _full_spectra(xh, width):  # pragma: no cover - numba
    """(H, W//2 + 1, S) half spectra -> (S, H, W) complex128 full spectra, ``X[k, w] = conj(X[-k, W - w])``
    for the missing columns (a conjugate and a widening: exact)."""
    h, nh, n_s = xh.shape
    out = np.empty((n_s, h, width), dtype=np.complex128)
    for s in range(n_s):
        for i in range(h):
            row = out[s, i]
            for j in range(nh):
                row[j] = np.complex128(xh[i, j, s])
            src = (h - i) % h
            for j in range(nh, width):
                row[j] = np.complex128(xh[src, width - j, s]).conjugate()
    return out


@njit
def _phases(k, t, out):  # pragma: no cover - numba
    """``out = exp(1i * k * t)``."""
    for i in range(k.size):
        out[i] = np.exp(1j * k[i] * t)


@njit
def _row_combination(e, r, out):  # pragma: no cover - numba
    """``out = e R`` (``sum_i e[i] R[i, :]``), summed over i in order, the columns innermost."""
    for j in range(out.size):
        out[j] = 0j
    for i in range(e.size):
        ei = e[i]
        ri = r[i]
        for j in range(out.size):
            out[j] += ei * ri[j]


@njit
def _newton_kernel(rf, ky, kx, init_y, init_x, iterations, tol):  # pragma: no cover - numba
    """Newton iterations per scale; returns final (y, x) in radians and the unnormalised scores.

    The products and sums are taken in the order of the reference's ``mtimesx`` calls (the
    iteration does not always settle, so 50 iterations amplify rounding; mirroring the order keeps
    the trajectories close to MATLAB's): ``y_resp = ey R``, ``resp_x = R ex``,
    ``grad = -imag((ky.ey) resp_x), -imag(y_resp (kx.ex))``, ``ival = 1i (ey resp_x)``,
    ``H_yy = real(-(ky^2.ey) resp_x + ival)``, ``H_xx = real(-y_resp (kx^2.ex) + ival)``,
    ``H_xy = real(-(ky.ey) (R (kx.ex)))``. Each matrix-vector product accumulates over its index in
    that order, one accumulator per output element, with the output index innermost (a row-major
    pass over R and over a transposed copy of it) so that the loops vectorise: the same bits.
    """
    n_s, h, w = rf.shape
    pos_y = init_y.copy()
    pos_x = init_x.copy()
    final = np.empty(n_s)
    ey = np.empty(h, dtype=np.complex128)
    ex = np.empty(w, dtype=np.complex128)
    kex = np.empty(w, dtype=np.complex128)
    y_resp = np.empty(w, dtype=np.complex128)
    rx = np.empty(h, dtype=np.complex128)
    rkx = np.empty(h, dtype=np.complex128)
    rt = np.empty((w, h), dtype=np.complex128)
    for s in range(n_s):
        r = rf[s]
        for i in range(h):
            for j in range(w):
                rt[j, i] = r[i, j]
        y = pos_y[s]
        x = pos_x[s]
        _phases(ky, y, ey)
        _phases(kx, x, ex)
        for _ in range(iterations):
            for j in range(w):
                kex[j] = kx[j] * ex[j]
            # every sum below runs over the same index in the same order as the scalar loops
            _row_combination(ey, r, y_resp)
            for i in range(h):
                rx[i] = 0j
                rkx[i] = 0j
            for j in range(w):
                e = ex[j]
                ke = kex[j]
                tj = rt[j]
                for i in range(h):
                    rx[i] += tj[i] * e
                    rkx[i] += tj[i] * ke
            gy = 0j
            f = 0j
            hyy = 0j
            hxy = 0j
            for i in range(h):
                kye = ky[i] * ey[i]
                gy += kye * rx[i]
                f += ey[i] * rx[i]
                hyy += (ky[i] * ky[i] * ey[i]) * rx[i]
                hxy += kye * rkx[i]
            gx = 0j
            hxx = 0j
            for j in range(w):
                gx += y_resp[j] * kex[j]
                hxx += y_resp[j] * (kx[j] * kx[j] * ex[j])
            ival = 1j * f
            grad_y = -gy.imag
            grad_x = -gx.imag
            h_yy = (-hyy + ival).real
            h_xx = (-hxx + ival).real
            h_xy = (-hxy).real
            det = h_yy * h_xx - h_xy * h_xy
            step_y = (h_xx * grad_y - h_xy * grad_x) / det
            step_x = (h_yy * grad_x - h_xy * grad_y) / det
            y = y - step_y
            x = x - step_x
            _phases(ky, y, ey)
            _phases(kx, x, ex)
            if tol > 0 and abs(step_y) < tol and abs(step_x) < tol:
                break
        _row_combination(ey, r, y_resp)
        f = 0j
        for j in range(w):
            f += y_resp[j] * ex[j]
        final[s] = f.real
        pos_y[s] = y
        pos_x[s] = x
    return pos_y, pos_x, final
