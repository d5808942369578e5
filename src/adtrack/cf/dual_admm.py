"""ADTrack's dual-filter training (spec section 6): a context filter and a target-focused filter
coupled through the mutual constraint eta, solved with the shared BACF ADMM steps of
:mod:`adtrack.cf.admm`.

Two schedules:

- ``"reference"``: what ``run_training.m`` actually runs (its inner counter is never reset): one
  context iteration (mu = 1, no coupling yet), then all target iterations (mu_m = 1, 10, 100 ...)
  coupled to that context filter, then the remaining context iterations coupled to the final target
  filter. The target multiplier update uses the *context* penalty mu (a bug in the code that
  produced the published numbers) unless ``fix_lm_penalty``.
- ``"paper"``: the alternation the paper describes: one context iteration, then one target
  iteration, repeated.

Both return the unconstrained filters g and g_m (not h), as the code does.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numba
import numpy as np

from . import admm
from .admm import g_step, l_step, next_mu, sum_xx

Schedule = Literal["reference", "paper"]


@dataclass(frozen=True)
class DualADMMSettings:
    iterations: int = 3  # context filter (admm_iterations1)
    iterations_target: int = 3  # target-focused filter (admm_iterations2)
    lam: float = 0.01
    lam_target: float = 0.01
    mu: float = 1.0
    mu_target: float = 1.0
    beta: float = 10.0
    mu_max: float = 1e4
    eta: float = 180.0  # mutual constraint (the paper's mu)
    schedule: Schedule = "reference"
    fix_lm_penalty: bool = False  # departure: update l_m with mu_m instead of the code's mu


class SupportDFT:
    """The H step of :func:`adtrack.cf.admm.h_step` on half spectra, by partial DFTs.

    Only the filter support (a few cells of the 40x40 grid) survives the crop, so instead of a full
    inverse and forward 2-D FFT of every channel this evaluates the inverse DFT at the support rows
    and columns and the forward DFT of the support only, as small matrix products (same result to
    rounding; several times fewer operations for the usual supports).
    """

    def __init__(self, size_hw: tuple[int, int], support_hw: tuple[int, int], dtype: type = np.complex64):
        H, W = int(size_hw[0]), int(size_hw[1])
        rs, cs = admm.support_slices((H, W), support_hw)
        rows = np.arange(H)[rs]
        cols = np.arange(W)[cs]
        ky = np.arange(H)
        kx = np.arange(W // 2 + 1)
        # irfft weights: DC (and Nyquist for even W) once, the other half-spectrum columns twice
        wk = np.full(kx.size, 2.0)
        wk[0] = 1.0
        if W % 2 == 0:
            wk[-1] = 1.0
        self.inv_y = (np.exp(2j * np.pi * np.outer(rows, ky) / H) / H).astype(dtype)  # (sr, H)
        self.inv_x = (wk[:, None] * np.exp(2j * np.pi * np.outer(kx, cols) / W) / W).astype(dtype)  # (Wh, sc)
        self.fwd_y = np.exp(-2j * np.pi * np.outer(ky, rows) / H).astype(dtype)  # (H, sr)
        self.fwd_x = np.exp(-2j * np.pi * np.outer(cols, kx) / W).astype(dtype)  # (sc, Wh)
        self.size_hw = (H, W)

    def __call__(self, g_f: np.ndarray, l_f: np.ndarray, mu: float, T: float, lam: float,
                 eta: float = 0.0, h_other_f: np.ndarray | None = None) -> np.ndarray:
        q = mu * g_f + l_f
        if h_other_f is not None and eta != 0.0:
            q += (eta / T) * h_other_f
        return self.from_q(q, mu, T, lam, eta)

    def from_q(self, q: np.ndarray, mu: float, T: float, lam: float, eta: float = 0.0) -> np.ndarray:
        """The H step given its input spectrum ``q = mu g + l + (eta/T) h_other``."""
        H, Wh, C = q.shape
        sr = self.inv_y.shape[0]
        a = (self.inv_y @ q.reshape(H, Wh * C)).reshape(sr, Wh, C).transpose(0, 2, 1)  # (sr, C, Wh)
        h = (a @ self.inv_x).real  # (sr, C, sc): the spatial filter on its support
        h *= T / (mu * T + eta + lam)
        b = h.astype(q.dtype) @ self.fwd_x  # (sr, C, Wh)
        out = (self.fwd_y @ b.reshape(sr, C * Wh)).reshape(H, C, Wh)
        return np.ascontiguousarray(out.transpose(0, 2, 1))


@numba.njit(cache=True, nogil=True)
def _g_and_q_kernel(xf, yf, h_f, l_f, s_xx, mu, T, c_other, h_other, g_out, q_out):  # pragma: no cover
    # admm.g_step fused with the H step's input q = mu*g + l + c_other*h_other, one pass per frequency
    n_rows, n_cols, n_ch = xf.shape
    one = np.float32(1.0)
    inv_tmu = one / (T * mu)
    inv_mu = one / mu
    tmu = T * mu
    zero = np.complex64(0.0)
    for i in range(n_rows):
        for j in range(n_cols):
            s_lx = zero
            s_hx = zero
            for c in range(n_ch):
                xc = xf[i, j, c].conjugate()
                s_lx += xc * l_f[i, j, c]
                s_hx += xc * h_f[i, j, c]
            sxx = s_xx[i, j]
            y = yf[i, j]
            coef = (sxx * y * inv_tmu - s_lx * inv_mu + s_hx) / (sxx + tmu)
            yt = y * inv_tmu
            for c in range(n_ch):
                x = xf[i, j, c]
                lv = l_f[i, j, c]
                g = yt * x - inv_mu * lv + h_f[i, j, c] - x * coef
                g_out[i, j, c] = g
                q = mu * g + lv
                if c_other != 0:
                    q += c_other * h_other[i, j, c]
                q_out[i, j, c] = q


@numba.njit(cache=True, nogil=True)
def _l_kernel(l_f, g_f, h_f, mu):  # pragma: no cover - compiled
    flat_l = l_f.reshape(-1)
    flat_g = g_f.reshape(-1)
    flat_h = h_f.reshape(-1)
    for k in range(flat_l.size):
        flat_l[k] += mu * (flat_g[k] - flat_h[k])


def fused_g_step(
    xf: np.ndarray, yf: np.ndarray, h_f: np.ndarray, l_f: np.ndarray, s_xx: np.ndarray, mu: float, T: float,
    eta: float = 0.0, h_other_f: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(g, q): :func:`adtrack.cf.admm.g_step` and the H step input ``mu g + l + (eta/T) h_other``."""
    g = np.empty_like(xf)
    q = np.empty_like(xf)
    c_other = eta / T if h_other_f is not None else 0.0
    other = h_other_f if h_other_f is not None else h_f
    f32 = np.float32
    _g_and_q_kernel(xf, yf.astype(xf.dtype, copy=False), h_f, l_f, s_xx.astype(f32, copy=False),
                    f32(mu), f32(T), f32(c_other), other, g, q)
    return g, q


@lru_cache(maxsize=16)
def _support_dft(size_hw: tuple[int, int], support_hw: tuple[int, int]) -> SupportDFT:
    return SupportDFT(size_hw, support_hw)


class _Filter:
    """g, h, l and the penalty of one filter during training."""

    __slots__ = ("xf", "s_xx", "g", "h", "l", "mu", "lam")

    def __init__(self, xf: np.ndarray, mu: float, lam: float) -> None:
        xf = np.ascontiguousarray(xf)
        self.xf = xf
        self.s_xx = sum_xx(xf)
        self.g = np.zeros_like(xf)
        self.h = np.zeros_like(xf)
        self.l = np.zeros_like(xf)
        self.mu = mu
        self.lam = lam


def train_dual(
    model_xf: np.ndarray,
    model_xf_m: np.ndarray | None,
    yf: np.ndarray,
    size_hw: tuple[int, int],
    support_hw: tuple[int, int],
    settings: DualADMMSettings,
    half: bool = True,
    fast_path: bool = True,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Train both filters from zero; return (g_f, g_f_m).

    ``model_xf_m`` None trains the context filter alone (the target filter would not influence
    anything: eta = 0 and no weighted response); ``g_f_m`` is then None. ``fast_path`` (complex64
    half spectra only) runs the same steps as fused numba kernels and partial DFTs; False runs the
    shared :mod:`adtrack.cf.admm` functions one by one.
    """
    T = float(size_hw[0] * size_hw[1])
    s = settings
    fast = half and model_xf.dtype == np.complex64 and fast_path
    fast_h = _support_dft(tuple(size_hw), tuple(support_hw)) if fast else None
    ctx = _Filter(model_xf, s.mu, s.lam)
    tgt = _Filter(model_xf_m, s.mu_target, s.lam_target) if model_xf_m is not None else None
    eta = s.eta
    if tgt is None and eta != 0.0:
        raise ValueError("the context filter cannot be trained alone with a mutual constraint eta != 0")

    def step(f: _Filter, other: _Filter | None, l_mu: float | None = None) -> None:
        h_other = other.h if other is not None else None
        if fast_h is not None:
            f.g, q = fused_g_step(f.xf, yf, f.h, f.l, f.s_xx, f.mu, T, eta, h_other)
            f.h = fast_h.from_q(q, f.mu, T, f.lam, eta)
            _l_kernel(f.l, f.g, f.h, np.float32(f.mu if l_mu is None else l_mu))
        else:
            f.g = g_step(f.xf, yf, f.h, f.l, f.mu, T, f.s_xx)
            f.h = admm.h_step(f.g, f.l, f.mu, T, f.lam, size_hw, support_hw, half, eta, h_other)
            f.l = l_step(f.l, f.g, f.h, f.mu if l_mu is None else l_mu)
        f.mu = next_mu(f.mu, s.beta, s.mu_max)

    def target_step() -> None:
        assert tgt is not None
        # the reference multiplies the l_m update by the context filter's current mu
        step(tgt, ctx, None if s.fix_lm_penalty else ctx.mu)

    if s.schedule == "reference":
        for i in range(s.iterations):
            step(ctx, tgt)
            if i == 0 and tgt is not None:
                for _ in range(s.iterations_target):
                    target_step()
    elif s.schedule == "paper":
        for e in range(max(s.iterations, s.iterations_target if tgt is not None else 0)):
            if e < s.iterations:
                step(ctx, tgt)
            if tgt is not None and e < s.iterations_target:
                target_step()
    else:
        raise ValueError(f"unknown ADMM schedule {s.schedule!r}; expected 'reference' or 'paper'")
    return ctx.g, (tgt.g if tgt is not None else None)
