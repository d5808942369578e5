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
from typing import Literal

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

    ``h``, ``l`` and ``q`` are scratch (from ``workspace`` when given): while ``fresh`` (h = l = 0)
    no kernel reads them, the first H step overwrites h and the first L step sets l = mu (g - h).
    An L step is deferred into the filter's next G step (``pending_l``: its mu and whether l was 0).
    ``g`` is returned to the caller, so it is always a new array (allocated by :func:`_train_dual_fast`).
    """

    __slots__ = ("xf", "s_xx", "g", "q", "h", "l", "mu", "lam", "fresh", "pending_l")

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
        self.s_xx = admm.sum_xx_c64(xf, out=s_xx)
        self.mu = mu
        self.lam = lam
        self.fresh = True  # h = l = 0 until its first step
        self.pending_l: tuple[float, bool] | None = None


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
    returned, so those cannot change it.
    """
    T = float(size_hw[0] * size_hw[1])
    transform = admm.support_transform(size_hw, support_hw, np.complex64, s.h_step_order)
    hq_t = transform.transposed_layout
    h_step = transform.transposed if hq_t else transform
    yf = np.ascontiguousarray(yf, dtype=np.complex64)
    ctx = _FastFilter(model_xf, s.mu, s.lam, workspace, "context", hq_t)
    tgt = (_FastFilter(model_xf_m, s.mu_target, s.lam_target, workspace, "target", hq_t)
           if model_xf_m is not None else None)
    eta = s.eta
    if tgt is None and eta != 0.0:
        raise ValueError("the context filter cannot be trained alone with a mutual constraint eta != 0")
    # (filter, coupled filter, filter whose live mu the multiplier update uses; None = its own)
    steps: list[tuple[_FastFilter, _FastFilter | None, _FastFilter | None]] = []
    lm_from = None if s.fix_lm_penalty else ctx  # the reference updates l_m with the context mu
    if s.schedule == "reference":
        for i in range(s.iterations):
            steps.append((ctx, tgt, None))
            if i == 0 and tgt is not None:
                steps.extend((tgt, ctx, lm_from) for _ in range(s.iterations_target))
    elif s.schedule == "paper":
        for e in range(max(s.iterations, s.iterations_target if tgt is not None else 0)):
            if e < s.iterations:
                steps.append((ctx, tgt, None))
            if tgt is not None and e < s.iterations_target:
                steps.append((tgt, ctx, lm_from))
    else:
        raise ValueError(f"unknown ADMM schedule {s.schedule!r}; expected 'reference' or 'paper'")
    for f in (ctx, tgt):
        if f is not None:
            # a filter with no step returns g = 0, as the plain path; otherwise its first G step writes g
            f.g = np.empty_like(f.xf) if any(g is f for g, _, _ in steps) else np.zeros_like(f.xf)
    # whether a later step reads this step's l (a later step of the same filter) or h (also: a later
    # step coupled to this filter), found in one backward pass
    needs: list[tuple[bool, bool]] = []
    later_f: set[int] = set()
    later_o: set[int] = set()
    for f, other, _ in reversed(steps):
        need_l = id(f) in later_f
        need_h = need_l or id(f) in later_o
        needs.append((need_h, need_l))
        later_f.add(id(f))
        if other is not None:
            later_o.add(id(other))
    needs.reverse()
    for (f, other, l_from), (need_h, need_l) in zip(steps, needs, strict=True):
        coupled = other is not None and not other.fresh  # a zero h_other adds nothing to q
        l_mu, l_zero = f.pending_l if f.pending_l is not None else (None, False)
        admm.g_and_q_step_fm(f.xf, yf, f.h, f.l, f.s_xx, f.mu, T, eta / T if coupled else 0.0,
                             other.h if coupled else None, f.g, f.q, f.fresh, l_mu, l_zero, hq_t)
        f.pending_l = None
        if need_h:
            h_step(f.q, T / (f.mu * T + eta + f.lam), f.h)
        if need_l:  # l += mu (g - h) with this step's g and h, applied by the filter's next G step
            f.pending_l = (f.mu if l_from is None else l_from.mu, f.fresh)
        f.fresh = False
        f.mu = next_mu(f.mu, s.beta, s.mu_max)
    return ctx.g, (tgt.g if tgt is not None else None)
