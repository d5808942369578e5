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

import functools
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..jit import njit
from . import admm
from .admm import _g_and_q_c64_fm, _sum_xx_c64, g_step, l_step, next_mu, sum_xx
from .matmul import _support_chain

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
    # the fast path's order of the H step's partial DFTs (admm.SupportTransform): rounding only;
    # "auto" = the cheaper one for the support's shape (admm.chain_order)
    h_step_order: Literal["auto", "rows", "columns"] = "auto"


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
    workspace: dict | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Train both filters from zero; return (g_f, g_f_m).

    ``model_xf_m`` None trains the context filter alone (the target filter would not influence
    anything: eta = 0 and no weighted response); ``g_f_m`` is then None. ``fast_path`` (complex64
    half spectra only) runs the same steps as fused numba kernels and partial DFTs
    (:func:`_train_dual_fast`); False runs the shared :mod:`adtrack.cf.admm` functions one by one.
    ``workspace``: a dict owned by the caller (one per tracker) in which the fast path keeps its
    scratch spectra between calls, so that they are allocated once per sequence.
    """
    T = float(size_hw[0] * size_hw[1])
    s = settings
    if half and fast_path and model_xf.dtype == np.complex64 and model_xf.ndim == 3 and (
            model_xf_m is None or model_xf_m.dtype == np.complex64):
        return _train_dual_fast(model_xf, model_xf_m, yf, size_hw, support_hw, s, workspace)
    ctx = _Filter(model_xf, s.mu, s.lam)
    tgt = _Filter(model_xf_m, s.mu_target, s.lam_target) if model_xf_m is not None else None
    eta = s.eta
    if tgt is None and eta != 0.0:
        raise ValueError("the context filter cannot be trained alone with a mutual constraint eta != 0")

    def step(f: _Filter, other: _Filter | None, l_mu: float | None = None) -> None:
        h_other = other.h if other is not None else None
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


class _FastFilter:
    """One filter's spectra and penalty in :func:`_train_dual_fast`; every buffer is written in place.

    ``h``, ``l``, ``q`` and ``s_xx`` are scratch (from ``workspace`` when given): until the filter's
    first step (h = l = 0) no kernel reads h or l, the first H step overwrites h and the first L step
    sets l = mu (g - h); an L step is deferred into the filter's next G step
    (:func:`_dual_schedule_kernel` runs them all). ``g`` is returned to the caller, so it is always a
    new array (allocated by :func:`_train_dual_fast`).
    """

    __slots__ = ("xf", "s_xx", "g", "q", "h", "l", "mu", "lam")

    def __init__(self, xf: np.ndarray, mu: float, lam: float, workspace: dict | None, role: str,
                 transposed: bool = False) -> None:
        xf = np.ascontiguousarray(xf)
        self.xf = xf
        self.g = xf  # placeholder: _train_dual_fast allocates g once the schedule is known
        key = (role, xf.shape, xf.dtype.str, transposed)
        bufs = workspace.get(key) if workspace is not None else None
        if bufs is None:
            # q and h in the H step's layout: (W', H, C) for the columns order
            hq_shape = (xf.shape[1], xf.shape[0], xf.shape[2]) if transposed else xf.shape
            bufs = (np.empty(hq_shape, xf.dtype), np.empty(hq_shape, xf.dtype), np.empty_like(xf),
                    np.empty(xf.shape[:2], np.float32))
            if workspace is not None:
                workspace[key] = bufs
        self.q, self.h, self.l, s_xx = bufs
        self.s_xx = s_xx  # sum_c |xf|^2, written by _dual_schedule_kernel first
        self.mu = mu
        self.lam = lam


def _train_dual_fast(
    model_xf: np.ndarray,
    model_xf_m: np.ndarray | None,
    yf: np.ndarray,
    size_hw: tuple[int, int],
    support_hw: tuple[int, int],
    s: DualADMMSettings,
    workspace: dict | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """The fast path of :func:`train_dual`: the same steps in the same order, with fewer passes.

    Fused, vectorised complex64 G + H-input kernel (:func:`adtrack.cf.admm.g_and_q_step_fm`; its sums
    over h and l are skipped while they are still zero), a one-pass S_xx
    (:func:`~adtrack.cf.admm.sum_xx_c64`), the H step as partial DFTs without transposes
    (:class:`adtrack.cf.admm.SupportTransform`; columns first for tall supports, with q and h then
    kept in that order's (W', H, C) layout: ``settings.h_step_order``, which changes rounding only),
    the L steps folded into the next G step of the same
    filter (one pass fewer over l, g and h), and no H or L step whose result no later step
    reads (the filters' last multiplier updates, the context filter's last H step): only g is
    returned, so those cannot change it. The whole schedule runs in one compiled call
    (:func:`_dual_schedule_kernel`: no Python between the steps).
    """
    T = float(size_hw[0] * size_hw[1])
    transform = admm.support_transform(size_hw, support_hw, np.complex64, s.h_step_order)
    hq_t = transform.transposed_layout
    yf = np.ascontiguousarray(yf, dtype=np.complex64)
    ctx = _FastFilter(model_xf, s.mu, s.lam, workspace, "context", hq_t)
    tgt = (_FastFilter(model_xf_m, s.mu_target, s.lam_target, workspace, "target", hq_t)
           if model_xf_m is not None else None)
    eta = s.eta
    if tgt is None and eta != 0.0:
        raise ValueError("the context filter cannot be trained alone with a mutual constraint eta != 0")
    table = _schedule_table(s.schedule, s.iterations, s.iterations_target if tgt is not None else None,
                            s.fix_lm_penalty)
    for k, f in enumerate((ctx, tgt)):
        if f is not None:
            # a filter with no step returns g = 0, as the plain path; otherwise its first G step writes g
            f.g = np.empty_like(f.xf) if k in table[5] else np.zeros_like(f.xf)
    t = tgt if tgt is not None else ctx  # no target: its arrays are never read (no step names it)
    chain = transform._chain
    lead = chain._wh if hq_t else chain._h
    _dual_schedule_kernel(
        ctx.xf, ctx.s_xx, ctx.h, ctx.l, ctx.g, ctx.q, t.xf, t.s_xx, t.h, t.l, t.g, t.q, yf,
        *chain.planes(), lead, *table[:5], T, float(eta), float(ctx.mu), float(t.mu), float(ctx.lam),
        float(t.lam), float(s.beta), float(s.mu_max), hq_t)
    return ctx.g, (tgt.g if tgt is not None else None)


@functools.lru_cache(maxsize=16)
def _schedule_table(schedule: str, iterations: int, iterations_target: int | None,
                    fix_lm_penalty: bool) -> tuple:
    """The steps of one training as the arrays :func:`_dual_schedule_kernel` runs (0 = the context
    filter, 1 = the target filter; ``iterations_target`` None: no target filter). Per step: the
    filter; the coupled filter (-1 none); whether a later step reads its h and its l (a later step
    of the same filter reads l; h also a later step coupled to it: no H or L step whose result no
    later step reads); the filter whose live mu its multiplier update uses (-1 its own; the
    reference updates l_m with the context mu). Read-only arrays (cached), then the set of the
    filters that have a step."""
    has_tgt = iterations_target is not None
    n_tgt = iterations_target or 0
    lm_from = -1 if fix_lm_penalty else 0
    steps: list[tuple[int, int, int]] = []  # (filter, coupled filter, mu's filter)
    if schedule == "reference":
        for i in range(iterations):
            steps.append((0, 1 if has_tgt else -1, -1))
            if i == 0 and has_tgt:
                steps.extend((1, 0, lm_from) for _ in range(n_tgt))
    elif schedule == "paper":
        for e in range(max(iterations, n_tgt)):
            if e < iterations:
                steps.append((0, 1 if has_tgt else -1, -1))
            if has_tgt and e < n_tgt:
                steps.append((1, 0, lm_from))
    else:
        raise ValueError(f"unknown ADMM schedule {schedule!r}; expected 'reference' or 'paper'")
    n = len(steps)
    who = np.array([f for f, _, _ in steps], np.int64).reshape(n)
    other = np.array([o for _, o, _ in steps], np.int64).reshape(n)
    l_from = np.array([m for _, _, m in steps], np.int64).reshape(n)
    need_h = np.zeros(n, np.bool_)
    need_l = np.zeros(n, np.bool_)
    later_f: set[int] = set()
    later_o: set[int] = set()
    for i in range(n - 1, -1, -1):  # one backward pass
        need_l[i] = steps[i][0] in later_f
        need_h[i] = need_l[i] or steps[i][0] in later_o
        later_f.add(steps[i][0])
        if steps[i][1] >= 0:
            later_o.add(steps[i][1])
    for arr in (who, other, need_h, need_l, l_from):
        arr.flags.writeable = False
    return who, other, need_h, need_l, l_from, frozenset(f for f, _, _ in steps)


@njit
def _dual_schedule_kernel(xf0, sxx0, h0, l0, g0, q0, xf1, sxx1, h1, l1, g1, q1, yf,
                          p1_re, p1_im, p2_re, p2_im, p3_re, p3_im, p4_re, p4_im, lead,
                          who, other, need_h, need_l, l_from, T, eta, mu0, mu1, lam0, lam1, beta,
                          mu_max, hq_t):  # pragma: no cover - numba
    # the loop of _train_dual_fast's steps in one call, with the arithmetic of its Python: mu, the
    # coupling c = eta / T and the H step's factor T / (mu T + eta + lam) in float64, rounded to
    # float32 where admm.g_and_q_step_fm and SupportChain.__call__ round them; the G + H-input
    # kernel and the H step's chain are the same compiled functions
    f32 = np.float32
    _sum_xx_c64(xf0, sxx0)
    if (who == 1).any():
        _sum_xx_c64(xf1, sxx1)
    mu = np.array([mu0, mu1])
    lam = np.array([lam0, lam1])
    fresh = np.ones(2, np.bool_)
    pending = np.zeros(2, np.bool_)
    pending_zero = np.zeros(2, np.bool_)
    pending_mu = np.zeros(2)
    for i in range(who.shape[0]):
        f = who[i]
        o = other[i]
        if f == 0:
            xf, sxx, h, lv, g, q = xf0, sxx0, h0, l0, g0, q0
        else:
            xf, sxx, h, lv, g, q = xf1, sxx1, h1, l1, g1, q1
        coupled = o >= 0 and not fresh[o]
        c_other = f32(eta / T) if coupled else f32(0.0)
        h_other = h
        if coupled and eta / T != 0.0:
            h_other = h0 if o == 0 else h1
        l_mu = f32(pending_mu[f]) if pending[f] else f32(0.0)
        _g_and_q_c64_fm(xf, yf, h, lv, sxx, f32(mu[f]), f32(T), c_other, h_other, fresh[f], pending[f],
                        l_mu, pending_zero[f], hq_t, g, q)
        pending[f] = False
        if need_h[i]:
            factor = f32(T / (mu[f] * T + eta + lam[f]))
            qv = q.reshape(-1).view(np.float32).reshape(lead, -1)
            hv = h.reshape(-1).view(np.float32).reshape(lead, -1)
            _support_chain(p1_re, p1_im, qv, p2_re, p2_im, p3_re, p3_im, p4_re, p4_im, factor, hv)
        if need_l[i]:
            pending[f] = True
            pending_mu[f] = mu[f] if l_from[i] < 0 else mu[l_from[i]]
            pending_zero[f] = fresh[f]
        fresh[f] = False
        mu[f] = min(beta * mu[f], mu_max)
