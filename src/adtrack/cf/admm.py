"""The BACF ADMM pieces on Fourier-domain arrays (single filter, optional coupling to a second one).

Notation (``BACF_optimized.m``, ADTrack ``run_training.m``): ``xf`` (H, W', C) features' spectrum,
``yf`` (H, W') label spectrum, ``g_f`` the unconstrained filter, ``h_f`` the filter cropped to its
support, ``l_f`` the Lagrange multiplier, ``T = H*W``, ``mu`` the penalty. Every function accepts
full spectra (W' = W) or half spectra (W' = W//2 + 1, ``half=True`` where it matters); the steps
are elementwise per frequency except the H step, which crops in the spatial domain.

ADTrack's dual-filter coupling enters only the H step: ``h = T/(mu*T + eta + lambda) *
ifft2(mu*g + l + (eta/T)*h_other)`` (spec §6); pass ``eta`` and ``h_other_f`` for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..jit import njit
from .fourier import fft, fft2, ifft, ifft2, irfft, irfft2, rfft, rfft2
from .lanes import conj_dot2_at, g_q_update, g_q_update_other, g_q_zero, g_q_zero_other, l_add, l_set, sq_norm
from .matmul import SupportChain


def g_step(
    xf: np.ndarray,
    yf: np.ndarray,
    h_f: np.ndarray,
    l_f: np.ndarray,
    mu: float,
    T: float,
    s_xx: np.ndarray | None = None,
) -> np.ndarray:
    """Sherman-Morrison solution of the G subproblem, per frequency.

    ``g = yf*x/(T mu) - l/mu + h - x * (S_xx yf/(T mu) - S_lx/mu + S_hx) / (S_xx + T mu)`` with
    ``S_xx = sum_c |x|^2``, ``S_lx = sum_c conj(x) l``, ``S_hx = sum_c conj(x) h``.
    """
    if s_xx is None:
        s_xx = sum_xx(xf)
    xc = np.conj(xf)
    s_lx = np.einsum("ijk,ijk->ij", xc, l_f)
    s_hx = np.einsum("ijk,ijk->ij", xc, h_f)
    inv_tmu = 1.0 / (T * mu)
    inv_mu = 1.0 / mu
    coef = (s_xx * yf * inv_tmu - s_lx * inv_mu + s_hx) / (s_xx + T * mu)
    return (yf * inv_tmu)[:, :, None] * xf - inv_mu * l_f + h_f - xf * coef[:, :, None]


def sum_xx(xf: np.ndarray) -> np.ndarray:
    """``S_xx = sum_c conj(x) .* x`` (real, same dtype precision as ``xf``)."""
    if xf.dtype == np.complex64 and xf.ndim == 3:
        return _sum_xx_sequential(xf)
    return sum_xx_einsum(xf)


def sum_xx_einsum(xf: np.ndarray) -> np.ndarray:
    """:func:`sum_xx` as two einsums (the reference formulation)."""
    return np.einsum("ijk,ijk->ij", xf.real, xf.real) + np.einsum("ijk,ijk->ij", xf.imag, xf.imag)


@njit
def _sum_xx_sequential(xf):  # pragma: no cover - numba
    # the einsums' arithmetic in one pass: on the strided real/imag views einsum sums the channels
    # one after another in float32, so these are its bits (a test checks it)
    n_rows, n_cols, n_ch = xf.shape
    out = np.empty((n_rows, n_cols), dtype=np.float32)
    for i in range(n_rows):
        for j in range(n_cols):
            re = np.float32(0.0)
            im = np.float32(0.0)
            for c in range(n_ch):
                v = xf[i, j, c]
                re += v.real * v.real
                im += v.imag * v.imag
            out[i, j] = re + im
    return out


def support_slices(size_hw: tuple[int, int], support_hw: tuple[int, int]) -> tuple[slice, slice]:
    """The filter support: ``floor(N/2) + (1:s) - floor(s/2)`` (1-based), clipped to the grid.

    The reference crops around the grid centre (``get_subwindow_no_window(h, floor(use_sz/2), s)``);
    a support larger than the grid (very elongated targets) is clipped to it.
    """
    out = []
    for n, s in zip(size_hw, support_hw, strict=True):
        n, s = int(n), int(s)
        start = n // 2 - s // 2
        out.append(slice(max(start, 0), min(start + s, n)))
    return out[0], out[1]


def h_step(
    g_f: np.ndarray,
    l_f: np.ndarray,
    mu: float,
    T: float,
    lam: float,
    size_hw: tuple[int, int],
    support_hw: tuple[int, int],
    half: bool,
    eta: float = 0.0,
    h_other_f: np.ndarray | None = None,
) -> np.ndarray:
    """H subproblem: back to space, scale, keep only the filter support, zero-pad, forward FFT.

    ``h = T/(mu T + eta + lam) * ifft2(mu g + l [+ (eta/T) h_other])``. With full spectra the
    spatial filter stays complex, as in MATLAB; with half spectra it is real.
    """
    q = mu * g_f + l_f
    if h_other_f is not None and eta != 0.0:
        q = q + (eta / T) * h_other_f
    factor = T / (mu * T + eta + lam)
    h = irfft2(q, size_hw) if half else ifft2(q)
    rs, cs = support_slices(size_hw, support_hw)
    t = np.zeros_like(h)
    t[rs, cs] = h[rs, cs] * factor
    return rfft2(t).astype(g_f.dtype, copy=False) if half else fft2(t).astype(g_f.dtype, copy=False)


def l_step(l_f: np.ndarray, g_f: np.ndarray, h_f: np.ndarray, mu: float) -> np.ndarray:
    """Multiplier update ``l += mu (g - h)``."""
    return l_f + mu * (g_f - h_f)


def next_mu(mu: float, beta: float = 10.0, mu_max: float = 1e4) -> float:
    """Penalty schedule ``mu = min(beta mu, mu_max)``."""
    return min(beta * mu, mu_max)


@dataclass(frozen=True)
class ADMMSettings:
    """BACF's solver settings (``BACF_optimized.m:240-247``)."""

    iterations: int = 2
    lam: float = 0.01
    mu: float = 1.0
    beta: float = 10.0
    mu_max: float = 1e4


def train_bacf(
    model_xf: np.ndarray,
    yf: np.ndarray,
    size_hw: tuple[int, int],
    support_hw: tuple[int, int],
    settings: ADMMSettings = ADMMSettings(),
    half: bool = True,
    fast: bool = True,
    workspace: tuple[np.ndarray, ...] | None = None,
) -> np.ndarray:
    """Train a BACF filter from zero (g = h = l = 0) and return ``g_f`` (what the tracker detects with).

    With ``fast``, half spectra take a fused path (numba G/L steps, H step by FFTs over the filter
    support's rows, :class:`SupportCrop`); it computes the same steps as :func:`g_step`,
    :func:`h_step`, :func:`l_step` up to rounding. ``fast=False`` runs those plain numpy steps.

    ``workspace`` (fast path): four C-contiguous arrays of ``model_xf``'s shape and dtype that hold g,
    q, h and l, the first returned as ``g_f``. A tracker passes the same ones every frame: fresh
    arrays of this size are returned to the OS when freed, and faulting their pages in again cost
    as much as the steps themselves.
    """
    T = float(size_hw[0] * size_hw[1])
    s_xx = sum_xx(model_xf)
    mu = settings.mu
    if fast and half and model_xf.ndim == 3:
        xf = np.ascontiguousarray(model_xf)
        if settings.iterations < 1:
            return np.zeros_like(xf)
        # h = l = 0 at the start: the first G step and L update take them as zeros without reading,
        # so none of these buffers needs clearing
        if workspace is None:
            workspace = tuple(np.empty_like(xf) for _ in range(4))
        elif len(workspace) != 4 or any(b.shape != xf.shape or b.dtype != xf.dtype or not b.flags.c_contiguous
                                        for b in workspace):
            raise ValueError(f"train_bacf workspace must be 4 C-contiguous {xf.dtype} arrays of shape "
                             f"{xf.shape}")
        g_f, q, h_f, l_f = workspace
        # the reference's own H step (inverse FFT, crop, FFT), on the support's rows only: its rounding
        # is the MATLAB code's kind, and scipy.fft gives the same bits on every CPU
        crop = SupportCrop(size_hw, support_hw)
        yf = np.ascontiguousarray(yf, dtype=xf.dtype)
        for it in range(settings.iterations):
            _g_and_q(xf, yf, h_f, l_f, s_xx, mu, T, g_f, q, it == 0)
            if it == settings.iterations - 1:
                break  # only g is returned: the last H and L steps would not change it
            crop(q, T / (mu * T + settings.lam), out=h_f)
            _l_update(l_f, g_f, h_f, mu, it == 0)
            mu = next_mu(mu, settings.beta, settings.mu_max)
        return g_f
    g_f = np.zeros_like(model_xf)
    h_f = np.zeros_like(model_xf)
    l_f = np.zeros_like(model_xf)
    for _ in range(settings.iterations):
        g_f = g_step(model_xf, yf, h_f, l_f, mu, T, s_xx)
        h_f = h_step(g_f, l_f, mu, T, settings.lam, size_hw, support_hw, half)
        l_f = l_step(l_f, g_f, h_f, mu)
        mu = next_mu(mu, settings.beta, settings.mu_max)
    return g_f


class SupportCrop:
    """``rfft2(zero_pad(crop(irfft2(q) * factor)))`` for half spectra, transforming only what survives.

    The inverse column transform (along W) is needed only on the support rows and the forward one
    only there too (the other rows are zero), so those passes shrink to the support height.
    """

    def __init__(self, size_hw: tuple[int, int], support_hw: tuple[int, int]) -> None:
        self.size_hw = (int(size_hw[0]), int(size_hw[1]))
        self.rows, self.cols = support_slices(self.size_hw, support_hw)

    def __call__(self, q: np.ndarray, factor: float, out: np.ndarray | None = None) -> np.ndarray:
        H, W = self.size_hw
        a = ifft(q, axis=0)[self.rows]  # (sr, Wh, C)
        h = irfft(a, n=W, axis=1)  # (sr, W, C) real
        t = np.zeros_like(h)
        t[:, self.cols] = h[:, self.cols] * factor
        b = rfft(t, axis=1)  # (sr, Wh, C)
        full = np.zeros((H,) + b.shape[1:], dtype=b.dtype)
        full[self.rows] = b
        res = fft(full, axis=0)
        if out is None:
            return res
        out[...] = res
        return out


def chain_order(support_hw: tuple[int, int]) -> str:
    """The cheaper order of the H step's partial DFTs for a support of (rows, columns): "columns"
    when the support has clearly fewer columns than rows (at most 4/5 as many; below that the extra
    moves of its layout cost what it saves, measured), else "rows"."""
    rows, cols = int(support_hw[0]), int(support_hw[1])
    return "columns" if 5 * cols <= 4 * rows else "rows"


class SupportTransform:
    """:class:`SupportCrop` by partial DFTs: ``rfft2(zero_pad(crop(irfft2(q) * factor)))``.

    Only the ``sr x sc`` support survives the crop, so the inverse DFT is evaluated at the support
    rows and columns only and the forward DFT of the support alone, as four small matrix products on
    (H, W//2+1, C) spectra without transposes: ``a = Ay q`` (sr rows), ``h = Re(Ax a)`` per row
    (sr, sc, C), ``b = Fx h`` (sr, W//2+1, C), ``out = Fy b`` (``order="rows"``), or along the
    columns first (``order="columns"``: ``Ax`` per row, then ``Ay``; ``Fy``, then ``Fx`` per row),
    which costs ``sc / sr`` as much. Same result up to float rounding; ``"auto"``: :func:`chain_order`.
    """

    def __init__(self, size_hw: tuple[int, int], support_hw: tuple[int, int],
                 dtype: np.dtype | type = np.complex64, order: str = "rows") -> None:
        H, W = int(size_hw[0]), int(size_hw[1])
        rs, cs = support_slices((H, W), support_hw)
        if order == "auto":  # the columns order is the compiled complex64 chain's alone
            order = chain_order((rs.stop - rs.start, cs.stop - cs.start)) if np.dtype(dtype) == np.complex64 \
                else "rows"
        if order not in ("rows", "columns"):
            raise ValueError(f"H-step order must be 'rows', 'columns' or 'auto', got {order!r}")
        rows = np.arange(H)[rs].astype(np.float64)
        cols = np.arange(W)[cs].astype(np.float64)
        ky = np.arange(H, dtype=np.float64)
        kx = np.arange(W // 2 + 1, dtype=np.float64)
        # irfft along W: DC (and the Nyquist column for even W) once, the other columns twice
        wk = np.full(kx.size, 2.0)
        wk[0] = 1.0
        if W % 2 == 0:
            wk[-1] = 1.0
        cdt = np.dtype(dtype)
        self.size_hw = (H, W)
        self.rows, self.cols = rs, cs
        self.order = order
        self.inv_y = np.ascontiguousarray(np.exp(2j * np.pi * np.outer(rows, ky) / H) / H, dtype=cdt)
        self.inv_x = np.ascontiguousarray(wk[None, :] * np.exp(2j * np.pi * np.outer(cols, kx) / W) / W,
                                          dtype=cdt)  # (sc, Wh)
        self.fwd_x = np.ascontiguousarray(np.exp(-2j * np.pi * np.outer(kx, cols) / W), dtype=cdt)  # (Wh, sc)
        self.fwd_y = np.ascontiguousarray(np.exp(-2j * np.pi * np.outer(ky, rows) / H), dtype=cdt)  # (H, sr)
        self.dtype = cdt
        if cdt == np.complex64:
            self._chain = SupportChain(self.inv_y, self.inv_x, self.fwd_x, self.fwd_y, order)

    @property
    def transposed_layout(self) -> bool:
        """Whether :meth:`transposed` takes (W//2+1, H, C) spectra (the columns order's own layout)."""
        return self.order == "columns" and self.dtype == np.complex64

    def transposed(self, q_t: np.ndarray, factor: float, out_t: np.ndarray) -> np.ndarray:
        """The transform of complex64 spectra held in the (W//2+1, H, C) layout, for
        ``order="columns"`` (no moves in or out: a caller that keeps q and h so saves two passes)."""
        if not self.transposed_layout:
            raise ValueError("the transposed layout is the complex64 columns order's")
        return self._chain(q_t, factor, out_t)

    def __call__(self, q: np.ndarray, factor: float, out: np.ndarray | None = None) -> np.ndarray:
        H, Wh, C = q.shape
        sr = self.inv_y.shape[0]
        if self.dtype != np.complex64:  # the plain numpy products (BLAS: bits depend on the CPU)
            if self.order == "columns":
                raise ValueError("the columns order is complex64 only")
            a = (self.inv_y @ q.reshape(H, Wh * C)).reshape(sr, Wh, C)
            h = np.matmul(self.inv_x, a)
            h.imag = 0.0
            h *= factor
            b = np.matmul(self.fwd_x, h)
            res = (self.fwd_y @ b.reshape(sr, Wh * C)).reshape(H, Wh, C)
            if out is None:
                return res
            out[...] = res
            return out
        # complex64: the four fixed-order products (cf.matmul) in one compiled call, the same bits on
        # every CPU
        if out is None:
            out = np.empty((H, Wh, C), dtype=self.dtype)
        if self.order == "columns":
            res_t = self._chain(np.ascontiguousarray(q.transpose(1, 0, 2)), factor,
                                np.empty((Wh, H, C), dtype=self.dtype))
            out[...] = res_t.transpose(1, 0, 2)
            return out
        return self._chain(np.ascontiguousarray(q), factor, out)


_TRANSFORMS: dict[tuple, SupportTransform] = {}


def support_transform(size_hw: tuple[int, int], support_hw: tuple[int, int],
                      dtype: np.dtype | type = np.complex64, order: str = "rows") -> SupportTransform:
    """A cached :class:`SupportTransform` (the matrices depend only on the sizes)."""
    key = (int(size_hw[0]), int(size_hw[1]), int(support_hw[0]), int(support_hw[1]), np.dtype(dtype).str,
           order)
    tr = _TRANSFORMS.get(key)
    if tr is None:
        if len(_TRANSFORMS) > 64:
            _TRANSFORMS.clear()
        tr = _TRANSFORMS[key] = SupportTransform(size_hw, support_hw, dtype, order)
    return tr


@njit
def _g_and_q(xf, yf, h_f, l_f, s_xx, mu, T, g_out, q_out, zero_hl=False):  # pragma: no cover - numba
    """:func:`g_step` per frequency, also writing the H-step input ``q = mu g + l``. ``zero_hl``: h and
    l are all zero (the first iteration) and are not read: the sums S_lx and S_hx are +0 and their
    loops are skipped (the same bits: each starts at +0 and adds only signed zeros), and the G and q
    formulas take literal zeros in their place."""
    n_rows, n_cols, n_ch = xf.shape
    inv_tmu = 1.0 / (T * mu)
    inv_mu = 1.0 / mu
    zero = np.complex64(0)
    for i in range(n_rows):
        for j in range(n_cols):
            s_lx = 0j
            s_hx = 0j
            if not zero_hl:
                for c in range(n_ch):
                    xc = xf[i, j, c].conjugate()
                    s_lx += xc * l_f[i, j, c]
                    s_hx += xc * h_f[i, j, c]
            sxx = s_xx[i, j]
            y = yf[i, j]
            coef = (sxx * y * inv_tmu - s_lx * inv_mu + s_hx) / (sxx + T * mu)
            yt = y * inv_tmu
            if zero_hl:
                for c in range(n_ch):
                    x = xf[i, j, c]
                    g = yt * x - inv_mu * zero + zero - x * coef
                    g_out[i, j, c] = g
                    q_out[i, j, c] = mu * g + zero
            else:
                for c in range(n_ch):
                    x = xf[i, j, c]
                    lv = l_f[i, j, c]
                    g = yt * x - inv_mu * lv + h_f[i, j, c] - x * coef
                    g_out[i, j, c] = g
                    q_out[i, j, c] = mu * g + lv


@njit
def _l_update(l_f, g_f, h_f, mu, zero_l=False):  # pragma: no cover - numba
    """``l += mu (g - h)``; ``zero_l``: l is all zero and not read (``0 + mu (g - h)``, the same bits).

    BACF's: ``mu`` is a float64, so the product is complex128 before the store (``_l_update_c64`` takes a
    float32 ``mu``, complex64 throughout: other bits, which BACF's MATLAB match depends on)."""
    a = l_f.reshape(-1)
    g = g_f.reshape(-1)
    h = h_f.reshape(-1)
    if zero_l:
        zero = np.complex64(0)
        for k in range(a.size):
            a[k] = zero + mu * (g[k] - h[k])
    else:
        for k in range(a.size):
            a[k] += mu * (g[k] - h[k])


@njit
def _g_and_q_c64(xf, yf, h_f, l_f, s_xx, mu, T, c_other, h_other, zero_hl, g_out, q_out):  # pragma: no cover
    # complex64 / float32 G step fused with q = mu*g + l + c_other*h_other; zero_hl: h = l = 0 (first
    # iteration from zero), whose sums S_lx, S_hx vanish and are skipped (same values otherwise)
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
            if not zero_hl:
                for c in range(n_ch):
                    xc = xf[i, j, c].conjugate()
                    s_lx += xc * l_f[i, j, c]
                    s_hx += xc * h_f[i, j, c]
            sxx = s_xx[i, j]
            y = yf[i, j]
            coef = (sxx * y * inv_tmu - s_lx * inv_mu + s_hx) / (sxx + tmu)
            yt = y * inv_tmu
            if zero_hl:
                for c in range(n_ch):
                    x = xf[i, j, c]
                    g = yt * x - x * coef
                    g_out[i, j, c] = g
                    q = mu * g
                    if c_other != 0:
                        q += c_other * h_other[i, j, c]
                    q_out[i, j, c] = q
            else:
                for c in range(n_ch):
                    x = xf[i, j, c]
                    lv = l_f[i, j, c]
                    g = yt * x - inv_mu * lv + h_f[i, j, c] - x * coef
                    g_out[i, j, c] = g
                    q = mu * g + lv
                    if c_other != 0:
                        q += c_other * h_other[i, j, c]
                    q_out[i, j, c] = q


def g_and_q_step(
    xf: np.ndarray, yf: np.ndarray, h_f: np.ndarray, l_f: np.ndarray, s_xx: np.ndarray, mu: float, T: float,
    c_other: float, h_other: np.ndarray | None, g_out: np.ndarray, q_out: np.ndarray, zero_hl: bool = False,
) -> None:
    """complex64 G step into ``g_out`` and the H-step input ``q = mu g + l + c_other h_other`` into ``q_out``.

    ``zero_hl`` declares ``h_f = l_f = 0`` (the first iteration from zero) and skips their sums.
    """
    f32 = np.float32
    other = h_other if h_other is not None and c_other != 0.0 else h_f
    _g_and_q_c64(xf, yf, h_f, l_f, s_xx, f32(mu), f32(T), f32(c_other if h_other is not None else 0.0),
                 other, bool(zero_hl), g_out, q_out)


@njit
def _l_update_c64(l_f, g_f, h_f, mu, zero_l):  # pragma: no cover - numba
    a = l_f.reshape(-1)
    g = g_f.reshape(-1)
    h = h_f.reshape(-1)
    if zero_l:
        for k in range(a.size):
            a[k] = mu * (g[k] - h[k])
    else:
        for k in range(a.size):
            a[k] += mu * (g[k] - h[k])


def l_update(l_f: np.ndarray, g_f: np.ndarray, h_f: np.ndarray, mu: float, zero_l: bool = False) -> None:
    """In place ``l += mu (g - h)`` on complex64 spectra; ``zero_l`` declares l = 0 (only written then)."""
    _l_update_c64(l_f, g_f, h_f, np.float32(mu), bool(zero_l))


# -- ADTrack's dual ADMM only (BACF keeps the kernels above, bit for bit) --------------------------
# No fastmath here or anywhere on the result path: reassociated or fused (FMA) sums give bits that
# depend on the CPU's vector width and instruction set. The channel sums take the fixed vector order
# of :mod:`.lanes` (16 lane-wise partial sums, a fixed tree), then the last n_ch % 8 channels in order.


@njit
def _g_and_q_c64_fm(xf, yf, h_f, l_f, s_xx, mu, T, c_other, h_other, zero_hl, pending, l_mu, l_zero,
                    hq_t, g_out, q_out):  # pragma: no cover - numba
    # _g_and_q_c64 on flattened frequencies, one reciprocal per frequency, branches hoisted out of
    # the channel loops; pending first applies the previous step's multiplier update
    # l = l + l_mu (g - h) (l = l_mu (g - h) when l_zero) from the previous g still in g_out.
    # hq_t: h, h_other and q hold their frequencies column by column, (W', H, C), the layout of the
    # columns-first H step. The channels' groups of 8 go through the vector updates of .lanes, the
    # rest (n_ch % 8) through the same complex64 expressions here
    n_rows, n_cols, n_ch = xf.shape
    n = n_rows * n_cols
    x = xf.reshape(n, n_ch)
    hf = h_f.reshape(n, n_ch)
    lf = l_f.reshape(n, n_ch)
    ho = h_other.reshape(n, n_ch)
    go = g_out.reshape(n, n_ch)
    qo = q_out.reshape(n, n_ch)
    yv = yf.reshape(n)
    sv = s_xx.reshape(n)
    one = np.float32(1.0)
    inv_tmu = one / (T * mu)
    inv_mu = one / mu
    tmu = T * mu
    use_other = c_other != 0
    xv = xf.reshape(-1).view(np.float32)
    lvv = l_f.reshape(-1).view(np.float32)
    hvv = h_f.reshape(-1).view(np.float32)
    hov = h_other.reshape(-1).view(np.float32)
    gov = g_out.reshape(-1).view(np.float32)
    qov = q_out.reshape(-1).view(np.float32)
    c8 = n_ch - n_ch % 8
    for k in range(n):
        kt = (k % n_cols) * n_rows + k // n_cols if hq_t else k
        b = 2 * k * n_ch
        bt = 2 * kt * n_ch
        if pending:
            if l_zero:
                l_set(gov, hvv, lvv, b, bt, n_ch, l_mu)
            else:
                l_add(gov, hvv, lvv, b, bt, n_ch, l_mu)
            for c in range(c8, n_ch):
                hv = hf[kt, c]
                lv = l_mu * (go[k, c] - hv)
                if not l_zero:
                    lv += lf[k, c]
                lf[k, c] = lv
        if pending or not zero_hl:
            lr, li, hr, hi = conj_dot2_at(xv, lvv, hvv, b, bt, n_ch)
            for c in range(c8, n_ch):
                p = b + 2 * c
                pt = bt + 2 * c
                xr = xv[p]
                xi = xv[p + 1]
                lr += xr * lvv[p] + xi * lvv[p + 1]
                li += xr * lvv[p + 1] - xi * lvv[p]
                hr += xr * hvv[pt] + xi * hvv[pt + 1]
                hi += xr * hvv[pt + 1] - xi * hvv[pt]
            s_lx = np.complex64(complex(lr, li))
            s_hx = np.complex64(complex(hr, hi))
        else:
            s_lx = np.complex64(0.0)
            s_hx = np.complex64(0.0)
        sxx = sv[k]
        y = yv[k]
        coef = (sxx * y * inv_tmu - s_lx * inv_mu + s_hx) * (one / (sxx + tmu))
        yt = y * inv_tmu - coef  # g = yt x (- l/mu + h)
        yr = yt.real
        yi = yt.imag
        if zero_hl:
            if use_other:
                g_q_zero_other(xv, lvv, hvv, hov, gov, qov, b, bt, n_ch, yr, yi, inv_mu, mu, c_other)
                for c in range(c8, n_ch):
                    g = yt * x[k, c]
                    go[k, c] = g
                    qo[kt, c] = mu * g + c_other * ho[kt, c]
            else:
                g_q_zero(xv, lvv, hvv, hov, gov, qov, b, bt, n_ch, yr, yi, inv_mu, mu, c_other)
                for c in range(c8, n_ch):
                    g = yt * x[k, c]
                    go[k, c] = g
                    qo[kt, c] = mu * g
        elif use_other:
            g_q_update_other(xv, lvv, hvv, hov, gov, qov, b, bt, n_ch, yr, yi, inv_mu, mu, c_other)
            for c in range(c8, n_ch):
                lv = lf[k, c]
                g = yt * x[k, c] - inv_mu * lv + hf[kt, c]
                go[k, c] = g
                qo[kt, c] = mu * g + lv + c_other * ho[kt, c]
        else:
            g_q_update(xv, lvv, hvv, hov, gov, qov, b, bt, n_ch, yr, yi, inv_mu, mu, c_other)
            for c in range(c8, n_ch):
                lv = lf[k, c]
                g = yt * x[k, c] - inv_mu * lv + hf[kt, c]
                go[k, c] = g
                qo[kt, c] = mu * g + lv


def g_and_q_step_fm(
    xf: np.ndarray, yf: np.ndarray, h_f: np.ndarray, l_f: np.ndarray, s_xx: np.ndarray, mu: float, T: float,
    c_other: float, h_other: np.ndarray | None, g_out: np.ndarray, q_out: np.ndarray, zero_hl: bool = False,
    l_mu: float | None = None, l_zero: bool = False, hq_transposed: bool = False,
) -> None:
    """:func:`g_and_q_step` reorganised (multiplier update folded in, one reciprocal per frequency):
    equal up to float32 rounding.

    All arrays contiguous complex64 (``s_xx`` float32). ``l_mu`` (not None) folds in the multiplier update
    of the filter's previous step first, ``l_f += l_mu (g_out - h_f)`` (``l_f = ...`` when ``l_zero``),
    with ``g_out`` still holding that step's g and ``h_f`` its h: :func:`l_update` without its pass.
    ``hq_transposed``: ``h_f``, ``h_other`` and ``q_out`` are (W', H, C), the layout of
    :meth:`SupportTransform.transposed` (the values per frequency are the same bits either way).
    """
    f32 = np.float32
    other = h_other if h_other is not None and c_other != 0.0 else h_f
    pending = l_mu is not None
    if zero_hl and pending:
        raise ValueError("a pending multiplier update needs the previous step's h (zero_hl=False)")
    n_h, n_w, n_c = xf.shape
    hq_shape = (n_w, n_h, n_c) if hq_transposed else xf.shape
    if any(a.shape != hq_shape or not a.flags.c_contiguous for a in (h_f, other, q_out)):
        raise ValueError(f"h, h_other and q must be C-contiguous {hq_shape} arrays")
    _g_and_q_c64_fm(xf, yf, h_f, l_f, s_xx, f32(mu), f32(T), f32(c_other if h_other is not None else 0.0),
                    other, bool(zero_hl), pending, f32(l_mu if pending else 0.0), bool(l_zero),
                    bool(hq_transposed), g_out, q_out)


@njit
def _sum_xx_c64(xf, out):  # pragma: no cover - numba
    n_rows, n_cols, n_ch = xf.shape
    n = n_rows * n_cols
    xv = xf.reshape(-1).view(np.float32)
    o = out.reshape(n)
    c8 = n_ch - n_ch % 8
    for k in range(n):
        acc = sq_norm(xv, 2 * k * n_ch, n_ch)
        for c in range(c8, n_ch):
            p = 2 * (k * n_ch + c)
            acc += xv[p] * xv[p] + xv[p + 1] * xv[p + 1]
        o[k] = acc


def sum_xx_c64(xf: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """:func:`sum_xx` of a contiguous complex64 (H, W', C) spectrum as float32, in one pass."""
    if out is None:
        out = np.empty(xf.shape[:2], dtype=np.float32)
    _sum_xx_c64(xf, out)
    return out
