"""Matrix products with one fixed order of operations, so their bits do not depend on the CPU.

numpy's ``@`` hands float products to BLAS, whose kernels are chosen per CPU (OpenBLAS: Haswell,
SkylakeX, Zen, Nehalem, NEON, ...) and block and fuse the sums differently: the same product gives
other bits on another machine (measured: the Nehalem kernel moves a BACF box where the SkylakeX,
Haswell and Zen ones do not). The trackers' small products (partial DFTs) go through these instead:
every output element is ``sum_k a[i, k] * b[k, j]`` accumulated in ascending ``k`` in the operands'
precision, complex products as ``(ar br - ai bi) + i (ar bi + ai br)``, no fused multiply-add. The
loops run along ``j`` (independent outputs), which LLVM vectorises without reordering any sum.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ..jit import njit

__all__ = ["cmatmul", "cmatmul_batched", "matmul", "matmul_batched", "SupportChain"]


@njit
def _accumulate(a_re, a_im, b, b_swapped, out):  # pragma: no cover - numba
    """``out[i] = sum_k (a_re[i, k] b[k] + a_im[i, k] b_swapped[k])`` over rows of length L, k ascending
    (each step adds the two products in that order); ``a_im`` empty: the first term only. Four output
    rows share each loaded row of ``b`` (the loop is memory-bound otherwise)."""
    m, kn = a_re.shape
    two = a_im.size > 0
    zero = out.dtype.type(0)
    i = 0
    while i < m:
        rows = min(4, m - i)
        o0 = out[i]
        o1 = out[i + 1] if rows > 1 else o0
        o2 = out[i + 2] if rows > 2 else o0
        o3 = out[i + 3] if rows > 3 else o0
        o0[:] = zero
        o1[:] = zero
        o2[:] = zero
        o3[:] = zero
        for k in range(kn):
            r = b[k]
            s = b_swapped[k] if two else r
            p0 = a_re[i, k]
            p1 = a_re[i + 1, k] if rows > 1 else zero
            p2 = a_re[i + 2, k] if rows > 2 else zero
            p3 = a_re[i + 3, k] if rows > 3 else zero
            if two:
                q0 = a_im[i, k]
                q1 = a_im[i + 1, k] if rows > 1 else zero
                q2 = a_im[i + 2, k] if rows > 2 else zero
                q3 = a_im[i + 3, k] if rows > 3 else zero
                if rows == 4:
                    for j in range(r.size):
                        rv = r[j]
                        sv = s[j]
                        o0[j] = o0[j] + p0 * rv + q0 * sv
                        o1[j] = o1[j] + p1 * rv + q1 * sv
                        o2[j] = o2[j] + p2 * rv + q2 * sv
                        o3[j] = o3[j] + p3 * rv + q3 * sv
                else:
                    for j in range(r.size):
                        o0[j] = o0[j] + p0 * r[j] + q0 * s[j]
                    if rows > 1:
                        for j in range(r.size):
                            o1[j] = o1[j] + p1 * r[j] + q1 * s[j]
                    if rows > 2:
                        for j in range(r.size):
                            o2[j] = o2[j] + p2 * r[j] + q2 * s[j]
            elif rows == 4:
                for j in range(r.size):
                    rv = r[j]
                    o0[j] = o0[j] + p0 * rv
                    o1[j] = o1[j] + p1 * rv
                    o2[j] = o2[j] + p2 * rv
                    o3[j] = o3[j] + p3 * rv
            else:
                for j in range(r.size):
                    o0[j] = o0[j] + p0 * r[j]
                if rows > 1:
                    for j in range(r.size):
                        o1[j] = o1[j] + p1 * r[j]
                if rows > 2:
                    for j in range(r.size):
                        o2[j] = o2[j] + p2 * r[j]
        i += rows


_F32_2D = types.Array(types.float32, 2, "C")
_TILE_ROWS, _TILE_COLS = 4, 16  # output rows x float32 columns kept in registers over all k


def _make_tile(two: bool, n_rows: int):
    """An ``n_rows`` x 16 register tile of :func:`_accumulate`, as explicit 16-lane LLVM vectors: per k
    one row chunk of ``b`` is loaded once for all the rows (with ``two``, its swapped form ``(-im, re)``
    is made in registers: a lane shuffle and an exact negation), and the accumulators stay in registers
    across k (numba's loops keep them in memory). Each lane computes exactly the scalar
    ``(acc + a_re b) + a_im b_swapped`` of the loop version, from acc = 0, in ascending k: the same
    bits. Vectors wider than the CPU's are split by LLVM into the same per-lane operations."""

    @intrinsic
    def tile(typingctx, a_re, a_im, b, out, i, j):
        if not all(t == _F32_2D for t in (a_re, a_im, b, out)):
            return None
        if not (isinstance(i, types.Integer) and isinstance(j, types.Integer)):
            return None

        def codegen(context, builder, signature, args):
            at = signature.args
            arrs = [context.make_array(at[n])(context, builder, args[n]) for n in range(4)]
            ar, ai, bb, oo = (a.data for a in arrs)
            kn = cgutils.unpack_tuple(builder, arrs[0].shape)[1]
            ldb = cgutils.unpack_tuple(builder, arrs[2].shape)[1]
            ldo = cgutils.unpack_tuple(builder, arrs[3].shape)[1]
            iv = context.cast(builder, args[4], at[4], types.intp)
            jv = context.cast(builder, args[5], at[5], types.intp)
            intp_t = kn.type
            i32 = ir.IntType(32)
            vf = ir.VectorType(ir.FloatType(), _TILE_COLS)
            splat_mask = ir.Constant(ir.VectorType(i32, _TILE_COLS), [0] * _TILE_COLS)
            # lane 2t <- -b[2t + 1] (second operand), lane 2t + 1 <- b[2t]
            lanes = [(_TILE_COLS + t + 1) if t % 2 == 0 else (t - 1) for t in range(_TILE_COLS)]
            swap_mask = ir.Constant(ir.VectorType(i32, _TILE_COLS), lanes)

            def vptr(base, off):
                return builder.bitcast(builder.gep(base, [off]), vf.as_pointer())

            def splat(v):
                t = builder.insert_element(ir.Constant(vf, None), v, ir.Constant(i32, 0))
                return builder.shuffle_vector(t, t, splat_mask)

            accs = [cgutils.alloca_once_value(builder, ir.Constant(vf, [0.0] * _TILE_COLS))
                    for _ in range(n_rows)]
            rows = [builder.mul(builder.add(iv, intp_t(r)), kn) for r in range(n_rows)]
            with cgutils.for_range(builder, kn) as loop:
                k = loop.index
                x = builder.load(vptr(bb, builder.add(builder.mul(k, ldb), jv)), align=4)
                y = builder.shuffle_vector(x, builder.fneg(x), swap_mask) if two else None
                for r in range(n_rows):
                    aoff = builder.add(rows[r], k)
                    acc = builder.fadd(builder.load(accs[r]),
                                       builder.fmul(splat(builder.load(builder.gep(ar, [aoff]))), x))
                    if two:
                        acc = builder.fadd(acc, builder.fmul(splat(builder.load(builder.gep(ai, [aoff]))), y))
                    builder.store(acc, accs[r])
            for r in range(n_rows):
                ooff = builder.add(builder.mul(builder.add(iv, intp_t(r)), ldo), jv)
                builder.store(builder.load(accs[r]), vptr(oo, ooff), align=4)
            return context.get_dummy_value()

        return types.void(a_re, a_im, b, out, i, j), codegen

    return tile


_ctile4, _ctile3, _ctile2, _ctile1 = (_make_tile(True, r) for r in (4, 3, 2, 1))
_rtile4, _rtile3, _rtile2, _rtile1 = (_make_tile(False, r) for r in (4, 3, 2, 1))


@njit(inline="always")
def _tile_columns(two, rows, a_re, a_im, b, out, i, n16):  # pragma: no cover - numba
    """Register tiles of ``rows`` output rows from row ``i`` over the first ``n16`` columns, the tile
    variant chosen once per block of rows (chosen per tile, the dispatch cost as much as a short sum)."""
    if two:
        if rows == 4:
            for j in range(0, n16, _TILE_COLS):
                _ctile4(a_re, a_im, b, out, i, j)
        elif rows == 3:
            for j in range(0, n16, _TILE_COLS):
                _ctile3(a_re, a_im, b, out, i, j)
        elif rows == 2:
            for j in range(0, n16, _TILE_COLS):
                _ctile2(a_re, a_im, b, out, i, j)
        else:
            for j in range(0, n16, _TILE_COLS):
                _ctile1(a_re, a_im, b, out, i, j)
    elif rows == 4:
        for j in range(0, n16, _TILE_COLS):
            _rtile4(a_re, a_re, b, out, i, j)
    elif rows == 3:
        for j in range(0, n16, _TILE_COLS):
            _rtile3(a_re, a_re, b, out, i, j)
    elif rows == 2:
        for j in range(0, n16, _TILE_COLS):
            _rtile2(a_re, a_re, b, out, i, j)
    else:
        for j in range(0, n16, _TILE_COLS):
            _rtile1(a_re, a_re, b, out, i, j)


@njit
def _tiled(a_re, a_im, b, out):  # pragma: no cover - numba
    """:func:`_accumulate` of C-contiguous float32 operands (``a_im`` empty: real products; else ``b``
    holds (re, im) pairs) by register tiles, the last < 16 columns by tiles on a zero-padded copy
    (the same operations per element as the loop version, so the choice never changes a bit; the
    tiles are faster for every sum length, measured from K = 1)."""
    m, kn = a_re.shape
    n = b.shape[1]
    two = a_im.size > 0
    n16 = n - n % _TILE_COLS
    for i in range(0, m, _TILE_ROWS):
        _tile_columns(two, min(_TILE_ROWS, m - i), a_re, a_im, b, out, i, n16)
    if n16 < n:
        # the last columns by one more column of tiles on a zero-padded copy (its extra lanes are
        # dropped): the same operations per element as the loop version, in vector registers
        rest = n - n16
        edge = np.zeros((kn, _TILE_COLS), dtype=b.dtype)
        for k in range(kn):
            for c in range(rest):
                edge[k, c] = b[k, n16 + c]
        res = np.empty((m, _TILE_COLS), dtype=out.dtype)
        for i in range(0, m, _TILE_ROWS):
            _tile_columns(two, min(_TILE_ROWS, m - i), a_re, a_im, edge, res, i, _TILE_COLS)
        for r in range(m):
            for c in range(rest):
                out[r, n16 + c] = res[r, c]


@njit
def _tiled_stack(a_re, a_im, b, out):  # pragma: no cover - numba
    """:func:`_tiled` of every ``b[s]`` into ``out[s]``: complex products on the (S, K, 2N) float32 view of
    a complex64 stack, or real ones with ``a_im`` empty (one entry point for both: each would optimise
    and generate the machine code of :func:`_tiled` again)."""
    for s in range(b.shape[0]):
        _tiled(a_re, a_im, b[s], out[s])


@njit
def _support_chain(p1_re, p1_im, q, p2_re, p2_im, p3_re, p3_im, p4_re, p4_im, factor, out
                   ):  # pragma: no cover - numba
    # the H step's four products along the two axes of q, (n_a, n_b * 2C) float32 (re, im) rows, with
    # the bits of cmatmul / cmatmul_batched: a = p1 @ q (the first axis, m1 rows kept);
    # h = Re(p2 @ a[s]) * factor for every s at once (the second axis, m2 kept; the bits of numpy's
    # ``h.imag = 0; h *= factor``: (re f - 0 * 0) + i (re * 0 + 0 * f), f > 0), kept real;
    # b = p3 @ h[s] for every s at once (h real: re and im by real products); out = p4 @ b. a and b
    # are moved between (m1, n_b, C) and (n_b, m1, C) so that every product is one (M, K) x (K, N)
    # block of tiles. Rows first: q (H, Wh, C), p1..p4 = inv_y, inv_x, fwd_x, fwd_y; columns first:
    # q (Wh, H, C), p1..p4 = inv_x, inv_y, fwd_y, fwd_x
    m1 = p1_re.shape[0]
    m2, n_b = p2_re.shape
    w2 = q.shape[1] // n_b  # 2 C floats
    n_c = w2 // 2
    a = np.empty((m1, n_b * w2), np.float32)
    _tiled(p1_re, p1_im, q, a)
    at = np.empty((n_b, m1 * w2), np.float32)
    for r in range(m1):
        for w in range(n_b):
            for x in range(w2):
                at[w, r * w2 + x] = a[r, w * w2 + x]
    u = np.empty((m2, m1 * w2), np.float32)
    _tiled(p2_re, p2_im, at, u)
    h = np.empty((m2, m1 * n_c), np.float32)
    for c in range(m2):
        for j in range(m1 * n_c):
            h[c, j] = u[c, 2 * j] * factor
    empty = np.empty((0, 0), np.float32)
    b_re = np.empty((n_b, m1 * n_c), np.float32)
    b_im = np.empty((n_b, m1 * n_c), np.float32)
    _tiled(p3_re, empty, h, b_re)
    _tiled(p3_im, empty, h, b_im)
    b = np.empty((m1, n_b * w2), np.float32)
    for r in range(m1):
        for w in range(n_b):
            for x in range(n_c):
                b[r, w * w2 + 2 * x] = b_re[w, r * n_c + x]
                b[r, w * w2 + 2 * x + 1] = b_im[w, r * n_c + x]
    _tiled(p4_re, p4_im, b, out)


def _planes(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.ascontiguousarray(m.real, dtype=np.float32), np.ascontiguousarray(m.imag, dtype=np.float32)


class SupportChain:
    """``Fy (Re(Ax (Ay q)) * factor) Fx``-style chains of complex64 products in one compiled call.

    ``order="rows"``, on (H, Wh, C) spectra: ``a = inv_y @ q`` (rows), ``h = inv_x @ a[s]`` per row,
    ``h = Re(h) * factor``, ``b = fwd_x @ h[s]``, ``out = fwd_y @ b``. ``order="columns"``, on spectra
    in the (Wh, H, C) layout: ``t = inv_x @ q[r]`` per row, ``h = Re(inv_y @ t) * factor``,
    ``c = fwd_y @ h``, ``out = fwd_x @ c[r]`` per row. Either way the same bits as those four
    :func:`cmatmul` / :func:`cmatmul_batched` calls and numpy's ``h.imag = 0; h *= factor`` between
    them, without their per-call overhead. The two orders round differently; the first costs about
    ``sr``, the second about ``sc`` complex products per frequency and channel (the support's rows
    and columns)."""

    def __init__(self, inv_y: np.ndarray, inv_x: np.ndarray, fwd_x: np.ndarray, fwd_y: np.ndarray,
                 order: str = "rows") -> None:
        if order not in ("rows", "columns"):
            raise ValueError(f"support chain order must be 'rows' or 'columns', got {order!r}")
        self.order = order
        self._mats = (*_planes(inv_y), *_planes(inv_x), *_planes(fwd_x), *_planes(fwd_y))
        self._sr, self._sc, self._wh, self._h = inv_y.shape[0], inv_x.shape[0], inv_x.shape[1], fwd_y.shape[0]

    def planes(self) -> tuple[np.ndarray, ...]:
        """The real and imaginary float32 planes of the four matrices in :func:`_support_chain`'s
        argument order for this chain's order (for kernels that run the chain themselves)."""
        iy_re, iy_im, ix_re, ix_im, fx_re, fx_im, fy_re, fy_im = self._mats
        if self.order == "columns":
            return ix_re, ix_im, iy_re, iy_im, fy_re, fy_im, fx_re, fx_im
        return iy_re, iy_im, ix_re, ix_im, fx_re, fx_im, fy_re, fy_im

    def __call__(self, q: np.ndarray, factor: float, out: np.ndarray) -> np.ndarray:
        """``q`` and ``out`` C-contiguous complex64, (H, Wh, C) (``order="rows"``) or (Wh, H, C)
        (``order="columns"``); returns ``out``."""
        cols = self.order == "columns"
        lead = (self._wh, self._h) if cols else (self._h, self._wh)
        if (q.dtype != np.complex64 or out.dtype != np.complex64 or out.shape != q.shape
                or not q.flags.c_contiguous or not out.flags.c_contiguous or q.shape[:2] != lead):
            raise ValueError(f"support chain needs C-contiguous complex64 ({lead[0]}, {lead[1]}, C) arrays, "
                             f"got {q.dtype} {q.shape} and {out.dtype} {out.shape}")
        iy_re, iy_im, ix_re, ix_im, fx_re, fx_im, fy_re, fy_im = self._mats
        qv = q.view(np.float32).reshape(lead[0], -1)
        ov = out.view(np.float32).reshape(lead[0], -1)
        f = np.float32(factor)
        if cols:  # the same chain along the other axis first
            _support_chain(ix_re, ix_im, qv, iy_re, iy_im, fy_re, fy_im, fx_re, fx_im, f, ov)
        else:
            _support_chain(iy_re, iy_im, qv, ix_re, ix_im, fx_re, fx_im, fy_re, fy_im, f, ov)
        return out


def _complex_into(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """(M, K) x (S, K, N) complex64 into ``out`` (S, M, N): real rows of (re, im) pairs, a's parts apart."""
    bf = np.ascontiguousarray(b).view(np.float32)
    _tiled_stack(np.ascontiguousarray(a.real), np.ascontiguousarray(a.imag), bf, out.view(np.float32))


def _check(a: np.ndarray, b: np.ndarray, out: np.ndarray | None, shape: tuple[int, ...], dtype) -> np.ndarray:
    if a.dtype != dtype or b.dtype != dtype:
        raise TypeError(f"matmul operands must both be {np.dtype(dtype)}, got {a.dtype} and {b.dtype}")
    if out is None:
        return np.empty(shape, dtype=dtype)
    if out.shape != shape or out.dtype != dtype or not out.flags.c_contiguous:
        raise ValueError(f"matmul out must be C-contiguous {np.dtype(dtype)} {shape}, "
                         f"got {out.dtype} {out.shape}")
    return out


def cmatmul(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``a @ b`` for complex64 matrices (M, K) x (K, N) in the fixed order above."""
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[0]:
        raise ValueError(f"cmatmul shapes {a.shape} and {b.shape} do not chain")
    out = _check(a, b, out, (a.shape[0], b.shape[1]), np.complex64)
    _complex_into(a, b[None], out[None])
    return out


def cmatmul_batched(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``np.matmul(a, b)`` for a complex64 (M, K) matrix and a stack (S, K, N), in the fixed order."""
    if a.ndim != 2 or b.ndim != 3 or a.shape[1] != b.shape[1]:
        raise ValueError(f"cmatmul_batched shapes {a.shape} and {b.shape} do not chain")
    out = _check(a, b, out, (b.shape[0], a.shape[0], b.shape[2]), np.complex64)
    _complex_into(a, b, out)
    return out


def _real_dtype(a: np.ndarray, name: str) -> np.dtype:
    if a.dtype not in (np.float32, np.float64):
        raise TypeError(f"{name} takes float32 or float64, got {a.dtype}")
    return a.dtype


def matmul(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``a @ b`` for real float32 or float64 matrices (M, K) x (K, N) in the fixed order."""
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[0]:
        raise ValueError(f"matmul shapes {a.shape} and {b.shape} do not chain")
    out = _check(a, b, out, (a.shape[0], b.shape[1]), _real_dtype(a, "matmul"))
    empty = np.empty((0, 0), dtype=a.dtype)
    ac = np.ascontiguousarray(a)
    bc = np.ascontiguousarray(b)
    if a.dtype == np.float32:
        _tiled(ac, empty, bc, out)
    else:
        _accumulate(ac, empty, bc, bc, out)
    return out


def matmul_batched(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``np.matmul(a, b)`` for a real (M, K) matrix and a stack (S, K, N) of the same dtype, fixed order."""
    if a.ndim != 2 or b.ndim != 3 or a.shape[1] != b.shape[1]:
        raise ValueError(f"matmul_batched shapes {a.shape} and {b.shape} do not chain")
    out = _check(a, b, out, (b.shape[0], a.shape[0], b.shape[2]), _real_dtype(a, "matmul_batched"))
    ac, bc = np.ascontiguousarray(a), np.ascontiguousarray(b)
    empty = np.empty((0, 0), dtype=a.dtype)
    if a.dtype == np.float32:
        _tiled_stack(ac, empty, bc, out)
    else:
        for s in range(bc.shape[0]):
            _accumulate(ac, empty, bc[s], bc[s], out[s])
    return out
