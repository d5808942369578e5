"""``cv::resize`` of uint8 images as OpenCV 2.4.2 computes it, bit for bit.

The reference trackers resample every patch with ``mexResize``, a mex linked against the OpenCV
2.4.2 DLLs shipped with the code (spec: ``utils/``). Later OpenCV releases changed the rounding of
two paths, so ``cv2.resize`` of today gives patches that differ by one grey level here and there:

- ``INTER_AREA`` decimation by a non-integer factor: 2.4.2 accumulates each source row into the
  output row with weights that already hold the whole cell area, in float32, in source-row order;
  OpenCV >= 2.4.5 normalises per axis and sums in another order.
- ``INTER_AREA`` by an integer factor: 2.4.2 rounds ``sum * (1/area)`` half to even; OpenCV >= 3
  rounds ``(sum + area/2) / area`` half up for 2x2 blocks.
- ``INTER_LINEAR``: the fixed-point arithmetic (11-bit coefficients) is the same, but which output
  elements go through the SSE2 approximation (``mulhi`` of pre-shifted rows) and which through the
  exact scalar rounding depends on the vector loop tails, which differ between versions.

The trackers choose this port or ``cv2.resize`` with their ``resize`` setting. The kernels read
(H, W, C) uint8 sources with C <= 4 through a flat view (element (y, x, c) at ``y * rs + x * ps + c``)
and resample crops of them, clamping crop rows and columns that fall outside (replicate padding),
so that a tracker resamples all its patches of a frame in one compiled call without copying crops.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ..errors import BadFrameError
from ..jit import njit

_COEF_BITS = 11
_COEF_SCALE = 1 << _COEF_BITS
_DBL_EPS = 2.220446049250313e-16


_ROUND_MAGIC = np.float32(2.0**23)


def _lanes_ptr(context, builder, aryty, ary, idx, vec_t):
    """LLVM pointer to ``vec_t`` lanes starting at element ``idx`` (an intp value) of a 1-D array."""
    data = context.make_array(aryty)(context, builder, ary).data
    return builder.bitcast(builder.gep(data, [idx]), vec_t.as_pointer())


@intrinsic
def _vresize8(typingctx, h0, h1, b0, b1, out, i, o):
    """``out[o:o + 8] = min((((h0 >> 4) * b0 >> 16) + ((h1 >> 4) * b1 >> 16) + 2) >> 2, 255)`` over
    ``h0[i:i + 8]``, ``h1[i:i + 8]`` in 8 int32 lanes (the products stay below 2**31: h >> 4 <= 32640
    and the weights are <= 2048), i.e. the scalar expression of :func:`_vresize_row` per lane."""
    i32 = types.Array(types.int32, 1, "C")
    if h0 != i32 or h1 != i32 or out != types.Array(types.uint8, 1, "C"):
        return None

    def codegen(context, builder, signature, args):
        h0_v, h1_v, b0_v, b1_v, out_v, i_v, o_v = args
        lane_t = ir.IntType(32)
        vec_t = ir.VectorType(lane_t, 8)
        byte_t = ir.VectorType(ir.IntType(8), 8)
        idx = context.cast(builder, i_v, signature.args[5], types.intp)

        def splat(value):
            return ir.Constant(vec_t, [value] * 8)

        def weight(value, ty):
            w = context.cast(builder, value, ty, types.int32)
            wv = builder.insert_element(ir.Constant(vec_t, None), w, ir.Constant(lane_t, 0))
            return builder.shuffle_vector(wv, wv, ir.Constant(ir.VectorType(lane_t, 8), [0] * 8))

        def term(h_v, h_t, w_v, w_t):
            v = builder.load(_lanes_ptr(context, builder, h_t, h_v, idx, vec_t), align=4)
            return builder.ashr(builder.mul(builder.ashr(v, splat(4)), weight(w_v, w_t)), splat(16))

        v = builder.add(term(h0_v, signature.args[0], b0_v, signature.args[2]),
                        term(h1_v, signature.args[1], b1_v, signature.args[3]))
        v = builder.ashr(builder.add(v, splat(2)), splat(2))
        v = builder.select(builder.icmp_signed(">", v, splat(255)), splat(255), v)
        pos = builder.add(context.cast(builder, o_v, signature.args[6], types.intp), idx)
        data = context.make_array(signature.args[4])(context, builder, out_v).data
        ptr = builder.bitcast(builder.gep(data, [pos]), byte_t.as_pointer())
        builder.store(builder.trunc(v, byte_t), ptr, align=1)
        return context.get_dummy_value()

    return types.void(h0, h1, b0, b1, out, i, o), codegen


@intrinsic
def _pair_sums(typingctx, out, o, src, i, wts, j):
    """``out[o + c] = src[i + c] * wts[j + c] + src[i + 3 + c] * wts[j + 4 + c]`` for c < 4 (a 3-channel
    pixel and the next one): one 8-lane int32 product of the uint8 ``src`` widened and the sum of its
    halves (exact integers); reads ``src[i:i + 8]``, bounds not checked."""
    i32 = types.Array(types.int32, 1, "C")
    if out != i32 or src != types.Array(types.uint8, 1, "C") or wts != i32:
        return None

    def codegen(context, builder, signature, args):
        out_v, o_v, src_v, i_v, wts_v, j_v = args
        lane_t = ir.IntType(32)
        vec8 = ir.VectorType(lane_t, 8)
        vec4 = ir.VectorType(lane_t, 4)
        at = signature.args
        o_i, i_i, j_i = (context.cast(builder, v, t, types.intp)
                         for v, t in ((o_v, at[1]), (i_v, at[3]), (j_v, at[5])))
        v = builder.load(_lanes_ptr(context, builder, at[2], src_v, i_i, ir.VectorType(ir.IntType(8), 8)),
                         align=1)
        v = builder.zext(v, vec8)
        v = builder.shuffle_vector(v, v, ir.Constant(vec8, [0, 1, 2, 3, 3, 4, 5, 6]))
        w = builder.load(_lanes_ptr(context, builder, at[4], wts_v, j_i, vec8), align=4)
        p = builder.mul(v, w)
        lo = builder.shuffle_vector(p, p, ir.Constant(vec4, [0, 1, 2, 3]))
        hi = builder.shuffle_vector(p, p, ir.Constant(vec4, [4, 5, 6, 7]))
        builder.store(builder.add(lo, hi), _lanes_ptr(context, builder, at[0], out_v, o_i, vec4), align=4)
        return context.get_dummy_value()

    return types.void(out, o, src, i, wts, j), codegen


@njit
def _round_u8(v):  # pragma: no cover - numba
    """``saturate_cast<uchar>(float)``: cvRound (half to even) then clamp to [0, 255].

    Clamping first gives the same integer (0 and 255 are fixed points of the rounding), and for
    0 <= v <= 255 ``(v + 2**23) - 2**23`` is float32 round-half-to-even.
    """
    v = min(max(v, np.float32(0.0)), np.float32(255.0))
    return np.uint8(np.int32((v + _ROUND_MAGIC) - _ROUND_MAGIC))


@njit
def _area_table(ssize, dsize, scale_x, area_scale):  # pragma: no cover - numba
    """2.4.2's ``DecimateAlpha`` table, grouped by destination: start of each destination's run
    (plus the end), source pixel and float32 weight (which already holds the whole cell area)."""
    start = np.empty(dsize + 1, dtype=np.int64)
    si = np.empty(2 * ssize + 2, dtype=np.int64)
    alpha = np.empty(2 * ssize + 2, dtype=np.float32)
    k = 0
    for dx in range(dsize):
        start[dx] = k
        fsx1 = dx * scale_x
        fsx2 = fsx1 + scale_x
        sx1 = min(int(math.ceil(fsx1)), ssize - 1)
        sx2 = min(int(math.floor(fsx2)), ssize - 1)
        if sx1 > fsx1:
            si[k] = sx1 - 1
            alpha[k] = np.float32((sx1 - fsx1) * area_scale)
            k += 1
        for sx in range(sx1, sx2):
            si[k] = sx
            alpha[k] = np.float32(area_scale)
            k += 1
        if fsx2 - sx2 > 1e-3:
            si[k] = sx2
            alpha[k] = np.float32((fsx2 - sx2) * area_scale)
            k += 1
    start[dsize] = k
    return start, si, alpha


@njit
def _load_row(flat, rowbase, ps, bw, cn, left, sw, buf):  # pragma: no cover - numba
    """Columns ``clamp(left + x, 0, bw - 1)``, ``x < sw``, of the source row at ``flat[rowbase]`` into
    the uint8 ``buf[:sw * cn]`` (replicate padding, as :func:`~adtrack.cf.sampling.crop_indices`; one
    buffer dtype for every caller, so that this compiles once).

    Pixel ``x`` of the row is ``flat[rowbase + x * ps : ... + cn]``; the in-frame run is one stride-1
    copy when pixels are packed (``ps == cn``), so it vectorises.
    """
    x0 = min(max(-left, 0), sw)  # columns left of the frame
    x1 = max(min(bw - left, sw), x0)  # end of the in-frame columns
    if x0 > 0:
        for c in range(cn):
            buf[c] = flat[rowbase + c]
        _repeat_pixel(buf, 0, x0, cn)
    if ps == cn:
        p = rowbase + (left + x0) * cn
        n = (x1 - x0) * cn
        src = flat[p:p + n]
        dst = buf[x0 * cn:x0 * cn + n]
        for i in range(n):
            dst[i] = src[i]
    elif cn == 1:  # a channel of a colour frame
        p = rowbase + left * ps
        for x in range(x0, x1):
            buf[x] = flat[p + x * ps]
    else:
        for x in range(x0, x1):
            p = rowbase + (left + x) * ps
            for c in range(cn):
                buf[x * cn + c] = flat[p + c]
    if x1 < sw:
        last = rowbase + (bw - 1) * ps
        for c in range(cn):
            buf[x1 * cn + c] = flat[last + c]
        _repeat_pixel(buf, x1, sw, cn)


@njit(inline="always")
def _repeat_pixel(buf, x_from, x_to, cn):  # pragma: no cover - numba
    """Pixels ``x_from + 1 .. x_to - 1`` of ``buf`` (``cn`` elements each) = pixel ``x_from``: doubling
    block copies (long contiguous runs the compiler vectorises) instead of a per-pixel loop."""
    start = x_from * cn
    end = x_to * cn
    filled = cn
    while start + filled < end:
        n = min(filled, end - start - filled)
        dst = start + filled
        for i in range(n):  # an element loop, not a slice copy (that compiles numba's error formatting)
            buf[dst + i] = buf[start + i]
        filled += n


# source rows per vector: one AVX-512 register of float32 (LLVM splits the vectors on other CPUs)
_LANES = 16


def _perfect_shuffle_rounds(builder, rows, lo_mask, hi_mask):
    """Transpose of 16 vectors by 4 rounds of perfect shuffles: ``new[2i], new[2i + 1]`` = the low and
    high interleaves of ``old[i]`` and ``old[i + 8]`` (lane blocks of 16 transposed independently)."""
    half = len(rows) // 2
    for _ in range(4):
        rows = [builder.shuffle_vector(rows[i], rows[i + half], m)
                for i in range(half) for m in (lo_mask, hi_mask)]
    return rows


def _interleave_masks(n, block):
    """Low and high interleave masks of two ``n``-lane vectors within each ``block`` of lanes."""
    i32 = ir.IntType(32)
    lo, hi = [], []
    for b0 in range(0, n, block):
        for m in range(block // 2):
            lo += [b0 + m, n + b0 + m]
            hi += [b0 + block // 2 + m, n + b0 + block // 2 + m]
    return ir.Constant(ir.VectorType(i32, n), lo), ir.Constant(ir.VectorType(i32, n), hi)


def _array_data(context, builder, aryty, ary):
    return context.make_array(aryty)(context, builder, ary).data


def _vec_ptr(builder, data, idx, vec_t):
    return builder.bitcast(builder.gep(data, [idx]), vec_t.as_pointer())


@intrinsic
def _transpose_rows_u8(typingctx, src, starts, cols, n_groups):
    """Element-major copy of 16 uint8 rows: ``cols[16 * e + r] = src[starts[r] + e]`` for
    ``e < 64 * n_groups``, 64 columns of the 16 rows per step (bounds not checked)."""
    def u8(a):
        return isinstance(a, types.Array) and a.dtype == types.uint8 and a.ndim == 1 and a.layout == "C"
    if not (u8(src) and u8(cols) and starts == types.Array(types.int64, 1, "C")
            and isinstance(n_groups, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        at = signature.args
        src = _array_data(context, builder, at[0], args[0])
        dst = _array_data(context, builder, at[2], args[2])
        stp = _array_data(context, builder, at[1], args[1])
        ng = context.cast(builder, args[3], at[3], types.intp)
        intp_t = ng.type
        starts_v = [builder.load(builder.gep(stp, [intp_t(r)])) for r in range(16)]
        v64 = ir.VectorType(ir.IntType(8), 64)
        v16 = ir.VectorType(ir.IntType(8), 16)
        lo, hi = _interleave_masks(64, 16)
        parts = [ir.Constant(ir.VectorType(ir.IntType(32), 16), list(range(16 * t, 16 * t + 16)))
                 for t in range(4)]
        with cgutils.for_range(builder, ng) as loop:
            e0 = builder.mul(loop.index, intp_t(64))
            rows_v = [builder.load(_vec_ptr(builder, src, builder.add(starts_v[r], e0), v64),
                                   align=1) for r in range(16)]
            cols_v = _perfect_shuffle_rounds(builder, rows_v, lo, hi)
            base = builder.mul(e0, intp_t(16))
            for t in range(4):  # lane block t of column vector i holds column 16 t + i
                for i in range(16):
                    v = builder.shuffle_vector(cols_v[i], cols_v[i], parts[t])
                    pos = builder.add(base, intp_t(16 * (16 * t + i)))
                    builder.store(v, _vec_ptr(builder, dst, pos, v16), align=1)
        return context.get_dummy_value()

    return types.void(src, starts, cols, n_groups), codegen


@intrinsic
def _lane_sums(typingctx, cols, offs, wts, base, k, dest, first, count, sums):
    """``sums[16 x + r] = ((c[o0 + r] * w0 + c[o1 + r] * w1) + ...)`` for the ``count`` elements
    ``x = dest[first + i]`` whose runs have ``k`` terms ``o = offs[base + i * k + j]``,
    ``w = wts[base + i * k + j]``, ``c`` the uint8 ``cols`` converted to float32: 16 source rows per
    vector op, each lane the scalar expression of its row."""
    i32a = types.Array(types.int32, 1, "C")
    f32a = types.Array(types.float32, 1, "C")
    if (cols != types.Array(types.uint8, 1, "C") or offs != i32a or wts != f32a or dest != i32a
            or sums != f32a or not all(isinstance(v, types.Integer) for v in (base, k, first, count))):
        return None

    def codegen(context, builder, signature, args):
        at = signature.args
        src = _array_data(context, builder, at[0], args[0])
        off = _array_data(context, builder, at[1], args[1])
        wt = _array_data(context, builder, at[2], args[2])
        tb, kk, e0, n = (context.cast(builder, args[i], at[i], types.intp) for i in (3, 4, 6, 7))
        dp = _array_data(context, builder, at[5], args[5])
        dst = _array_data(context, builder, at[8], args[8])
        intp_t = kk.type
        vf = ir.VectorType(ir.FloatType(), 16)
        v8 = ir.VectorType(ir.IntType(8), 16)
        zero_mask = ir.Constant(ir.VectorType(ir.IntType(32), 16), [0] * 16)
        acc = cgutils.alloca_once(builder, vf)
        acc2 = cgutils.alloca_once(builder, vf)

        def term(j):
            o = builder.sext(builder.load(builder.gep(off, [j])), intp_t)
            w = builder.load(builder.gep(wt, [j]))
            wv = builder.insert_element(ir.Constant(vf, None), w, ir.Constant(ir.IntType(32), 0))
            wv = builder.shuffle_vector(wv, wv, zero_mask)
            v = builder.uitofp(builder.load(_vec_ptr(builder, src, o, v8), align=1), vf)
            return builder.fmul(v, wv)

        def store(a, i):
            x = builder.sext(builder.load(builder.gep(dp, [builder.add(e0, i)])), intp_t)
            builder.store(builder.load(a), _vec_ptr(builder, dst, builder.mul(x, intp_t(16)), vf), align=4)

        # two elements' chains interleaved (the latency of one chain of adds is not hidden otherwise)
        n2 = builder.mul(builder.sdiv(n, intp_t(2)), intp_t(2))
        with cgutils.for_range(builder, builder.sdiv(n, intp_t(2))) as loop:
            i = builder.mul(loop.index, intp_t(2))
            j0 = builder.add(tb, builder.mul(i, kk))
            j1 = builder.add(j0, kk)
            builder.store(term(j0), acc)
            builder.store(term(j1), acc2)
            with cgutils.for_range(builder, kk, start=intp_t(1)) as inner:
                t = term(builder.add(j0, inner.index))
                builder.store(builder.fadd(builder.load(acc), t), acc)
                t = term(builder.add(j1, inner.index))
                builder.store(builder.fadd(builder.load(acc2), t), acc2)
            store(acc, i)
            store(acc2, builder.add(i, intp_t(1)))
        with cgutils.for_range(builder, n, start=n2) as loop:
            j0 = builder.add(tb, builder.mul(loop.index, kk))
            builder.store(term(j0), acc)
            with cgutils.for_range(builder, kk, start=intp_t(1)) as inner:
                t = term(builder.add(j0, inner.index))
                builder.store(builder.fadd(builder.load(acc), t), acc)
            store(acc, loop.index)
        return context.get_dummy_value()

    return types.void(cols, offs, wts, base, k, dest, first, count, sums), codegen


@intrinsic
def _lane_vsteps(typingctx, sums, acc, n_tiles, n_full, n_rows, emit, mul, carry, dst_row, out, tail):
    """2.4.2's vertical step for ``n_rows`` (<= 16) source rows whose sums are element-major
    (``sums[16 x + r]``), 16 elements at a time: each 16x16 tile is transposed in registers, then for
    row ``r`` ``v = acc + h * mul[r]`` is computed and either kept as ``acc`` (``emit[r] == 0``) or
    stored as :func:`_round_u8` into ``out[dst_row[r]:]``, ``acc`` restarting at ``h * carry[r]``.
    ``mul`` is 1 except for a split row (``h * 1`` and ``h * 0`` are exact, so the rows that 2.4.2 adds
    whole get its sums). Tiles from ``n_full`` on (past the row's end) emit into ``tail[16 r:]``
    instead; ``acc`` has ``16 * n_tiles`` elements."""
    f32a = types.Array(types.float32, 1, "C")
    i64a = types.Array(types.int64, 1, "C")
    if (sums != f32a or acc != f32a or mul != f32a or carry != f32a or emit != i64a or dst_row != i64a
            or out != types.Array(types.uint8, 1, "C") or tail != out):
        return None

    def codegen(context, builder, signature, args):
        at = signature.args
        src = _array_data(context, builder, at[0], args[0])
        accp = _array_data(context, builder, at[1], args[1])
        nt, nf, nr = (context.cast(builder, args[i], at[i], types.intp) for i in (2, 3, 4))
        emitp, mulp, carp, rowp, outp, tailp = (_array_data(context, builder, at[i], args[i])
                                                 for i in range(5, 11))
        intp_t = nt.type
        vf = ir.VectorType(ir.FloatType(), 16)
        v8 = ir.VectorType(ir.IntType(8), 16)
        vi = ir.VectorType(ir.IntType(32), 16)
        zero_mask = ir.Constant(vi, [0] * 16)
        fzero = ir.Constant(vf, [0.0] * 16)
        f255 = ir.Constant(vf, [255.0] * 16)
        magic = ir.Constant(vf, [float(2.0 ** 23)] * 16)
        lo, hi = _interleave_masks(16, 16)

        def splat(ptr, r):
            w = builder.load(builder.gep(ptr, [intp_t(r)]))
            wv = builder.insert_element(ir.Constant(vf, None), w, ir.Constant(ir.IntType(32), 0))
            return builder.shuffle_vector(wv, wv, zero_mask)

        with cgutils.for_range(builder, nt) as loop:
            x0 = builder.mul(loop.index, intp_t(16))
            full = builder.icmp_signed("<", loop.index, nf)
            base = builder.mul(x0, intp_t(16))
            tile = [builder.load(_vec_ptr(builder, src, builder.add(base, intp_t(16 * c)), vf), align=4)
                    for c in range(16)]
            rows_v = _perfect_shuffle_rounds(builder, tile, lo, hi)
            a = builder.load(_vec_ptr(builder, accp, x0, vf), align=4)
            for r in range(16):  # rows from n_rows on leave acc as it is
                h = rows_v[r]
                used = builder.icmp_signed("<", intp_t(r), nr)
                v = builder.fadd(a, builder.fmul(h, splat(mulp, r)))
                out_row = builder.icmp_signed("!=", builder.load(builder.gep(emitp, [intp_t(r)])), intp_t(0))
                a_next = builder.select(out_row, builder.fmul(h, splat(carp, r)), v)
                a = builder.select(used, a_next, a)
                with builder.if_then(builder.and_(used, out_row)):
                    u = builder.select(builder.fcmp_ordered("<", v, fzero), fzero, v)
                    u = builder.select(builder.fcmp_ordered(">", u, f255), f255, u)
                    u = builder.fsub(builder.fadd(u, magic), magic)
                    b = builder.trunc(builder.fptosi(u, vi), v8)
                    pos = builder.add(builder.load(builder.gep(rowp, [intp_t(r)])), x0)
                    ptr = builder.select(full, _vec_ptr(builder, outp, pos, v8),
                                         _vec_ptr(builder, tailp, intp_t(16 * r), v8))
                    builder.store(b, ptr, align=1)
            builder.store(a, _vec_ptr(builder, accp, x0, vf), align=4)
        return context.get_dummy_value()

    return types.void(sums, acc, n_tiles, n_full, n_rows, emit, mul, carry, dst_row, out, tail), codegen


@njit
def _lane_table(start, si, alpha, d_lo, d_hi, cn):  # pragma: no cover - numba
    """The area table per output element (pixel times channel) of the pixels ``d_lo <= d < d_hi``,
    elements grouped by the length of their run (so that no padding terms are added): group ``n``
    lists ``count[n]`` elements ``dest[first[n]:]`` whose terms, byte offsets ``16 * source element``
    into the element-major rows and float32 weights, are ``offs[base[n]:]``, ``wts[base[n]:]``, ``n``
    per element."""
    dw = start.size - 1
    k_max = 1
    for d in range(dw):
        k_max = max(k_max, start[d + 1] - start[d])
    # integer arrays zeroed by a fill: np.zeros would compile once more for every dtype
    count = np.empty(k_max + 1, dtype=np.int64)
    count[:] = 0
    for d in range(d_lo, d_hi):
        count[start[d + 1] - start[d]] += cn
    first = np.empty(k_max + 1, dtype=np.int64)
    base = np.empty(k_max + 1, dtype=np.int64)
    first[0] = base[0] = 0
    for n in range(1, k_max + 1):
        first[n] = first[n - 1] + count[n - 1]
        base[n] = base[n - 1] + count[n - 1] * (n - 1)
    dest = np.empty(dw * cn, dtype=np.int32)
    offs = np.empty(start[dw] * cn, dtype=np.int32)
    wts = np.empty(start[dw] * cn, dtype=np.float32)
    fill = np.empty(k_max + 1, dtype=np.int64)
    fill[:] = 0
    for d in range(d_lo, d_hi):
        k0 = start[d]
        n = start[d + 1] - k0
        for c in range(cn):
            i = fill[n]
            fill[n] += 1
            dest[first[n] + i] = d * cn + c
            for k in range(n):
                offs[base[n] + i * n + k] = _LANES * (si[k0 + k] * cn + c)
                wts[base[n] + i * n + k] = alpha[k0 + k]
    return offs, wts, dest, base, first, count


@njit
def _value_tables(start, alpha, d_lo, d_hi):  # pragma: no cover - numba
    """``t[d - d_lo, v]`` = the run of output pixel ``d`` over a constant value ``v`` (0..255):
    ``((v w0 + v w1) + ...)`` in float32, the lane sums' operations and order."""
    t = np.empty((d_hi - d_lo, 256), dtype=np.float32)
    fv = np.empty(256, dtype=np.float32)
    for v in range(256):
        fv[v] = np.float32(v)
    for d in range(d_lo, d_hi):
        k0, k1 = start[d], start[d + 1]
        row = t[d - d_lo]
        w = alpha[k0]
        for v in range(256):  # the 256 chains side by side (vectorised), each in the lanes' order
            row[v] = fv[v] * w
        for k in range(k0 + 1, k1):
            w = alpha[k]
            for v in range(256):
                row[v] = row[v] + fv[v] * w
    return t


@njit(inline="always")
def _table_sums(table, i, d, col, cols, cn, sums):  # pragma: no cover - numba
    # the lanes' sums of output pixel d from row i of its value table, indexed by each lane's byte of
    # the padding column ``col`` (element-major ``cols``)
    row = table[i]
    for c in range(cn):
        src = _LANES * (col * cn + c)
        dst = _LANES * (d * cn + c)
        for r in range(_LANES):
            sums[dst + r] = row[cols[src + r]]


@njit
def _area_kernel(flat, rs, ps, bh, bw, cn, top, left, sh, sw, out, dh, dw, scale_x, scale_y
                 ):  # pragma: no cover - numba
    """2.4.2 ``resizeArea_<uchar, float>``: one pass over the source rows, float32 sums.

    Sixteen source rows at a time (copied first if they need replicate padding or would be read past
    the source's end) are transposed to an element-major layout (:func:`_transpose_rows_u8`) and
    reduced with one row per vector lane (:func:`_lane_sums`: every lane runs the same float32
    operations as 2.4.2 for its row, ``float32(u8) * w`` being the same product); the rows' sums are
    then accumulated in source-row order as 2.4.2 does (:func:`_lane_vsteps`).
    """
    width = dw * cn
    start, si, alpha = _area_table(sw, dw, scale_x, 1.0 / (scale_x * scale_y))
    # Output pixels whose whole run lies in the replicated columns left (right) of the frame see one
    # value per row and channel, the frame's first (last) pixel: their sums come from tables of the
    # 256 possible values, built with the same float32 operations, so that the columns past the frame
    # are neither transposed nor summed row by row (a lost target's crop can be 5x the frame).
    x0 = min(max(-left, 0), sw)  # crop columns left of the frame
    x1 = max(min(bw - left, sw), x0)  # end of the crop columns inside it
    pad_lo = 0
    while pad_lo < dw and si[start[pad_lo + 1] - 1] < x0:
        pad_lo += 1
    pad_hi = 0
    while pad_hi < dw - pad_lo and si[start[dw - pad_hi - 1]] >= x1:
        pad_hi += 1
    if x0 == sw or x1 == 0:  # the crop lies beside the frame entirely: no table (plain sums)
        pad_lo = pad_hi = 0
    offs, wts, dest, base, first, count = _lane_table(start, si, alpha, pad_lo, dw - pad_hi, cn)
    c_lo = si[start[pad_lo]] if pad_lo < dw - pad_hi else x0  # crop columns the lane sums read
    c_hi = si[start[dw - pad_hi] - 1] + 1 if pad_lo < dw - pad_hi else x0
    if pad_lo:
        c_lo = min(c_lo, x0 - 1)  # a left padding column: its bytes are the tables' index
    if pad_hi:
        c_hi = max(c_hi, x1 + 1)
    t_lo = _value_tables(start, alpha, np.int64(0), pad_lo)  # not a literal 0: one signature
    t_hi = _value_tables(start, alpha, dw - pad_hi, dw)
    col_off = c_lo * cn
    n_cols = (c_hi - c_lo) * cn
    n_groups = ((c_hi - c_lo) * cn + 63) // 64
    stride = (sw * cn + 63) // 64 * 64
    # (the 64-byte groups from an unaligned first column read and write up to 63 bytes further)
    rows = np.empty(_LANES * stride + 64, dtype=np.uint8)  # fills, not np.zeros/ones (see _lane_table)
    rows[:] = 0
    cols = np.empty(_LANES * (stride + 64), dtype=np.uint8)
    n_tiles = (width + 15) // 16
    wpad = 16 * n_tiles
    sums = np.zeros(_LANES * wpad, dtype=np.float32)
    acc = np.zeros(wpad, dtype=np.float32)
    n_full = width // 16
    tail = np.empty(16 * _LANES, dtype=np.uint8)  # the last elements of the output rows, if width % 16
    emits = np.empty(_LANES, dtype=np.int64)
    mul = np.empty(_LANES, dtype=np.float32)
    carry = np.zeros(_LANES, dtype=np.float32)
    dst_row = np.empty(_LANES, dtype=np.int64)
    starts = np.empty(_LANES, dtype=np.int64)
    emits[:] = 0
    mul[:] = 1
    dst_row[:] = 0
    starts[:] = 0
    copies = np.empty(_LANES, dtype=np.int64)  # the rows' first column the lane sums read
    for t in range(_LANES):
        copies[t] = t * stride + col_off
    direct = ps == cn and left >= 0 and left + sw <= bw  # the crop's rows are stride-1 runs of the source
    scale_y_f = np.float32(sh) / np.float32(dh)
    zero = np.float32(0.0)
    one = np.float32(1.0)
    cur_dy = 0
    sy = 0
    held = -1  # the source row whose sums fill every lane of ``sums`` now (-1: none)
    while sy < sh and cur_dy < dh:  # past the last output row 2.4.2 keeps nothing
        n_rows = min(_LANES, sh - sy)
        for t in range(_LANES):  # rows past the crop repeat its last one (their sums are not used)
            starts[t] = min(max(top + sy + min(t, n_rows - 1), 0), bh - 1) * rs
        # clamped rows are monotone, so equal ends mean one row in every lane
        row0 = starts[0] if starts[0] == starts[_LANES - 1] else -1
        reuse = row0 >= 0 and row0 == held
        if reuse:
            pass  # a block of padding rows again: ``sums`` already holds them (the cost stays bounded
            # by the rows inside the frame however far the crop reaches past it)
        elif direct and starts[_LANES - 1] + left * cn + stride <= flat.size:  # the largest start
            for t in range(_LANES):
                starts[t] += left * cn
            _transpose_rows_u8(flat, starts, cols, stride // 64)
        else:
            for t in range(n_rows):  # the columns the sums read only
                o = t * stride + col_off
                _load_row(flat, starts[t], ps, bw, cn, left + c_lo, c_hi - c_lo, rows[o:o + n_cols])
            _transpose_rows_u8(rows, copies, cols[_LANES * col_off:], n_groups)
        if not reuse:
            for n in range(1, count.size):
                if count[n]:
                    _lane_sums(cols, offs, wts, base[n], n, dest, first[n], count[n], sums)
            for d in range(pad_lo):
                _table_sums(t_lo, d, d, x0 - 1, cols, cn, sums)
            for d in range(dw - pad_hi, dw):
                _table_sums(t_hi, d - (dw - pad_hi), d, x1, cols, cn, sums)
            held = row0
        n_used = n_rows
        for t in range(n_rows):
            row = sy + t
            edge = np.float32(cur_dy + 1) * scale_y_f
            emit = edge <= np.float32(row + 1) or row == sh - 1
            if emit and cur_dy >= dh:
                n_used = t
                break
            b = max(np.float32(row + 1) - edge, zero)
            emits[t] = emit
            mul[t] = one
            carry[t] = zero
            if emit:
                if abs(b) >= 1e-3:  # the row is split between this output row and the next
                    mul[t] = one - b
                    carry[t] = b
                dst_row[t] = cur_dy * width
                cur_dy += 1
        _lane_vsteps(sums, acc, n_tiles, n_full, n_used, emits, mul, carry, dst_row, out, tail)
        for t in range(n_used if n_full < n_tiles else 0):
            if emits[t]:
                for x in range(16 * n_full, width):
                    out[dst_row[t] + x] = tail[16 * t + x - 16 * n_full]
        sy += n_rows


@njit
def _area_fast_kernel(flat, rs, ps, bh, bw, cn, top, left, sw, out, dh, dw, iscale_x, iscale_y
                      ):  # pragma: no cover - numba
    """2.4.2 ``resizeAreaFast_<uchar, int>`` (integer factors): integer block sums times float 1/area."""
    scale = np.float32(1.0) / np.float32(iscale_x * iscale_y)
    width = dw * cn
    first = np.empty(width, dtype=np.int64)
    for x in range(width):
        first[x] = (x // cn) * iscale_x * cn + x % cn
    s = np.empty(sw * cn, dtype=np.uint8)
    total = np.empty(width, dtype=np.int32)
    for dy in range(dh):
        total[:] = 0
        for k in range(iscale_y):
            row = min(max(top + dy * iscale_y + k, 0), bh - 1)
            _load_row(flat, row * rs, ps, bw, cn, left, sw, s)
            for x in range(width):
                p = first[x]
                t = 0
                for j in range(iscale_x):
                    t += s[p + j * cn]
                total[x] += t
        dst = out[dy * width:(dy + 1) * width]
        for x in range(width):
            dst[x] = _round_u8(np.float32(total[x]) * scale)


@njit
def _linear_coeffs(ssize, dsize, scale, inv_scale, area_mode, clamp):  # pragma: no cover - numba
    """Source index and 11-bit weights per output index (``resize``'s ``xofs``/``ialpha`` or
    ``yofs``/``ibeta``), and the first index with no right neighbour. ``clamp`` applies the border
    rule of the horizontal axis; the vertical axis clips rows later and keeps its weights."""
    ofs = np.empty(dsize, dtype=np.int64)
    w0 = np.empty(dsize, dtype=np.int32)
    w1 = np.empty(dsize, dtype=np.int32)
    limit = dsize
    for d in range(dsize):
        if not area_mode:
            f = np.float32((d + 0.5) * scale - 0.5)
            s = int(math.floor(f))
            f = f - np.float32(s)
        else:
            s = int(math.floor(d * scale))
            f = np.float32((d + 1) - (s + 1) * inv_scale)
            f = np.float32(0.0) if f <= 0 else f - np.float32(math.floor(f))
        if clamp:
            if s < 0:
                f = np.float32(0.0)
                s = 0
            if s + 1 >= ssize:
                limit = min(limit, d)
                if s >= ssize - 1:
                    f = np.float32(0.0)
                    s = ssize - 1
        ofs[d] = s
        w0[d] = np.int32(np.rint(np.float64((np.float32(1.0) - f) * np.float32(_COEF_SCALE))))
        w1[d] = np.int32(np.rint(np.float64(f * np.float32(_COEF_SCALE))))
    return ofs, w0, w1, limit


@njit
def _linear_elements(xofs, a0, a1, xmax, cn):  # pragma: no cover - numba
    """Per output element: offsets of the two source values in the row and their weights. Past
    ``xmax`` 2.4.2 takes ``S[xofs] * 2048``, here the same integer as ``S * 2048 + S * 0``."""
    dw = xofs.size
    width = dw * cn
    i0 = np.empty(width, dtype=np.uint32)
    i1 = np.empty(width, dtype=np.uint32)
    w0 = np.empty(width, dtype=np.int32)
    w1 = np.empty(width, dtype=np.int32)
    for dx in range(dw):
        for c in range(cn):
            x = dx * cn + c
            i0[x] = xofs[dx] * cn + c
            if dx < xmax:
                i1[x] = i0[x] + cn
                w0[x] = a0[dx]
                w1[x] = a1[dx]
            else:
                i1[x] = i0[x]
                w0[x] = _COEF_SCALE
                w1[x] = 0
    return i0, i1, w0, w1


@njit
def _linear_pixels(i0, w0, w1, cn):  # pragma: no cover - numba
    """For 3-channel rows: each output pixel's first source offset and its 8 lane weights (w0 for the
    pixel's channels and the 4th lane, w1 for the next source pixel's)."""
    dw = i0.size // cn
    offs = np.empty(dw, dtype=np.int64)
    lanes = np.empty(8 * dw, dtype=np.int32)
    for d in range(dw):
        offs[d] = i0[d * cn]
        for c in range(4):
            lanes[8 * d + c] = w0[d * cn]
            lanes[8 * d + 4 + c] = w1[d * cn]
    return offs, lanes


@njit
def _hresize_row(s, i0, i1, w0, w1, out):  # pragma: no cover - numba
    """``HResizeLinear<uchar, int, short>``: exact integer sums of one uint8 source row."""
    for x in range(i0.size):
        out[x] = s[i0[x]] * w0[x] + s[i1[x]] * w1[x]


@njit
def _hresize_row3(s, offs, lanes, out):  # pragma: no cover - numba
    """:func:`_hresize_row` of a 3-channel row, a pixel per 8-lane op (:func:`_pair_sums`; ``s`` with 7
    elements of slack, ``out`` with 1; past ``xmax`` the second pixel has weight 0)."""
    for d in range(offs.size):
        _pair_sums(out, 3 * d, s, offs[d], lanes, 8 * d)


@njit
def _vresize_row(h0, h1, b0, b1, out, o):  # pragma: no cover - numba
    """``VResizeLinear`` with 2.4.2's ``VResizeLinearVec_32s8u``: the SSE2 approximation (``mulhi`` of
    rows shifted right by 4) for 16-wide and then 4-wide blocks, the exact scalar rounding for the rest.

    The 2.4 source reads ``x < width - 4`` for the 4-wide loop, which would leave the last 4 elements
    of rows whose width is a multiple of 4 (every translation patch: cell 4 times 3 channels) to the
    scalar rounding. The published BACF boxes are reproduced only with that last block vectorised
    (``x <= width - 4``): with ``<``, UAVDT/S0601 leaves the MATLAB boxes at frame 71, with all-scalar
    rounding at frame 32; with ``<=`` all five shared sequences match box for box.
    """
    width = h0.size
    x = (width // 16) * 16
    while x <= width - 4:
        x += 4
    dst = out[o:o + width]
    x8 = x - x % 8
    for i in range(0, x8, 8):
        _vresize8(h0, h1, b0, b1, out, i, o)
    for i in range(x8, x):  # no saturation can occur: h >> 4 <= 32640 and the weights are <= 2048
        v = (((h0[i] >> 4) * b0) >> 16) + (((h1[i] >> 4) * b1) >> 16)
        dst[i] = np.uint8(min((v + 2) >> 2, 255))
    for i in range(x, width):
        v = (np.int64(h0[i]) * b0 + np.int64(h1[i]) * b1 + (1 << (2 * _COEF_BITS - 1))) >> (2 * _COEF_BITS)
        dst[i] = np.uint8(min(max(v, 0), 255))


@njit
def _linear_kernel(flat, rs, ps, bh, bw, cn, top, left, sh, sw, out, dh, dw, area_mode
                   ):  # pragma: no cover - numba
    """2.4.2 ``resizeGeneric_`` with the uint8 bilinear (or area-mode bilinear) coefficients."""
    inv_x = dw / sw  # cv::resize's inv_scale and scale = 1 / inv_scale, both kept as it computes them
    inv_y = dh / sh
    # np.bool_: a run-time flag, one compiled signature for both axes (literals compile one each)
    xofs, a0, a1, xmax = _linear_coeffs(sw, dw, 1.0 / inv_x, inv_x, area_mode, np.bool_(True))
    i0, i1, w0, w1 = _linear_elements(xofs, a0, a1, xmax, cn)
    offs, lanes = _linear_pixels(i0, w0, w1, cn)
    yofs, b0, b1, _ = _linear_coeffs(sh, dh, 1.0 / inv_y, inv_y, area_mode, np.bool_(False))
    width = dw * cn
    s = np.empty(sw * cn + 8, dtype=np.uint8)  # slack for the 8-lane loads
    row0 = np.empty(width + 1, dtype=np.int32)  # the sums of source rows have0 and have1
    row1 = np.empty(width + 1, dtype=np.int32)
    s[:] = 0  # fills, not np.zeros (see _lane_table)
    row0[:] = 0
    row1[:] = 0
    have0 = -1
    have1 = -1
    for dy in range(dh):
        r0 = min(max(yofs[dy], 0), sh - 1)
        r1 = min(max(yofs[dy] + 1, 0), sh - 1)
        # both rows' load-and-pass stay inline: a shared helper call slowed this loop by a fifth
        if have0 != r0:
            if have1 == r0:  # the next output row moved down one source row: swap, no copy
                row0, row1 = row1, row0
                have0, have1 = have1, have0
            else:
                _load_row(flat, min(max(top + r0, 0), bh - 1) * rs, ps, bw, cn, left, sw, s)
                if cn == 3:
                    _hresize_row3(s, offs, lanes, row0)
                else:
                    _hresize_row(s, i0, i1, w0, w1, row0)
                have0 = r0
        if have1 != r1:
            if r1 == r0:  # an element loop: an array-to-array slice assignment compiles numba's
                for i in range(width + 1):  # shape-mismatch message (str formatting, ~2 s cold)
                    row1[i] = row0[i]
            else:
                _load_row(flat, min(max(top + r1, 0), bh - 1) * rs, ps, bw, cn, left, sw, s)
                if cn == 3:
                    _hresize_row3(s, offs, lanes, row1)
                else:
                    _hresize_row(s, i0, i1, w0, w1, row1)
            have1 = r1
        _vresize_row(row0[:width], row1[:width], b0[dy], b1[dy], out, dy * width)


@njit
def _resize_many(flat, rs, ps, bh, bw, cn, tops, lefts, sizes, area, todo, out):  # pragma: no cover - numba
    """2.4.2 ``cv::resize`` of the crops marked in ``todo`` into ``out[i]`` ((n, dh, dw, cn) uint8,
    C-contiguous): crop ``i`` is the ``sizes[i]`` rows and columns at (``tops[i]``, ``lefts[i]``) of
    the (bh, bw, cn) source, resized with INTER_AREA if ``area[i]`` else INTER_LINEAR. Source element
    (y, x, c) is ``flat[y * rs + x * ps + c]``; crop rows and columns outside the source are clamped
    to it (replicate padding). An unchanged size is a copy, as every 2.4.2 path gives then. The one
    compiled entry point of the module (single crops are runs of one): each entry point would
    optimise and generate the machine code of all the kernels below again."""
    dh, dw = out.shape[1], out.shape[2]
    width = dw * cn
    for i in range(out.shape[0]):
        if not todo[i]:
            continue
        top, left, sh, sw = tops[i], lefts[i], sizes[i, 0], sizes[i, 1]
        dst = out[i].reshape(-1)
        if sh == dh and sw == dw:
            for sy in range(sh):
                row = min(max(top + sy, 0), bh - 1)
                _load_row(flat, row * rs, ps, bw, cn, left, sw, dst[sy * width:(sy + 1) * width])
            continue
        scale_x = 1.0 / (dw / sw)
        scale_y = 1.0 / (dh / sh)
        if area[i] and scale_x >= 1 and scale_y >= 1:
            ix = int(np.rint(scale_x))
            iy = int(np.rint(scale_y))
            if abs(scale_x - ix) < _DBL_EPS and abs(scale_y - iy) < _DBL_EPS:
                _area_fast_kernel(flat, rs, ps, bh, bw, cn, top, left, sw, dst, dh, dw, ix, iy)
            else:
                _area_kernel(flat, rs, ps, bh, bw, cn, top, left, sh, sw, dst, dh, dw, scale_x, scale_y)
        else:
            _linear_kernel(flat, rs, ps, bh, bw, cn, top, left, sh, sw, dst, dh, dw, area[i])


def _resize_one(flat: np.ndarray, rs: int, ps: int, bh: int, bw: int, cn: int, top: int, left: int,
                h: int, w: int, out: np.ndarray, area: bool) -> None:
    """:func:`_resize_many` of one crop into the C-contiguous ``out`` ((dh, dw[, cn]) uint8)."""
    dh, dw = out.shape[0], out.shape[1]
    box = np.array([top, left, h, w], np.int64)  # two small arrays viewed as the five
    flags = np.array([area, True])
    _resize_many(flat, rs, ps, bh, bw, cn, box[0:1], box[1:2], box[2:4].reshape(1, 2), flags[0:1],
                 flags[1:2], out.reshape(1, dh, dw, cn))


def _flat_source(img: np.ndarray) -> tuple[np.ndarray, int, int]:
    """A flat stride-1 read-only uint8 view of an (H, W, C) image with its row and pixel strides in
    elements: C-contiguous images, their crops and channel slices are viewed in place, anything else
    is copied. Always read-only, so that the kernels are compiled for one source type only."""
    sh, sw, cn = img.shape
    if img.flags.c_contiguous:
        flat, rs, ps = img.reshape(-1), sw * cn, cn
    else:
        rs, ps, cs = img.strides
        if rs > 0 and ps > 0 and (cs == 1 or cn == 1):
            flat = np.lib.stride_tricks.as_strided(img, shape=((sh - 1) * rs + (sw - 1) * ps + cn,),
                                                   strides=(1,), writeable=False)
            return flat, rs, ps
        flat, rs, ps = np.ascontiguousarray(img).reshape(-1), sw * cn, cn
    flat.flags.writeable = False  # a view: the image itself stays writeable
    return flat, rs, ps


def resize_cv24(src: np.ndarray, out_size_hw: Sequence[int], area: bool, out: np.ndarray | None = None
                ) -> np.ndarray:
    """OpenCV 2.4.2 ``cv::resize(src, dst, Size(w, h), 0, 0, INTER_AREA if area else INTER_LINEAR)``.

    ``src`` is (H, W) or (H, W, C) uint8 with C <= 4; the result has the same layout. ``out``, if
    given, is a C-contiguous uint8 array of the result's shape to write into.
    """
    if src.dtype != np.uint8 or src.ndim not in (2, 3) or (src.ndim == 3 and not 1 <= src.shape[2] <= 4):
        raise BadFrameError(f"resize_cv24 takes HxW or HxWxC (C <= 4) uint8 images, got {src.dtype} "
                            f"{src.shape}")
    squeeze = src.ndim == 2
    img = src[:, :, None] if squeeze else src
    sh, sw, cn = img.shape
    dh, dw = int(out_size_hw[0]), int(out_size_hw[1])
    if dh < 1 or dw < 1 or sh < 1 or sw < 1:
        raise BadFrameError(f"resize_cv24 cannot resize {sh}x{sw} to {dh}x{dw}")
    shape = (dh, dw) if squeeze else (dh, dw, cn)
    if out is None:
        out = np.empty(shape, dtype=np.uint8)
    elif out.shape != shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
        raise BadFrameError(f"resize_cv24 out must be C-contiguous uint8 {shape}, got {out.dtype} "
                            f"{out.shape}")
    flat, rs, ps = _flat_source(img)
    _resize_one(flat, rs, ps, sh, sw, cn, 0, 0, sh, sw, out, bool(area))
    return out


def resize_cv24_crop(base: np.ndarray, top: int, left: int, size_hw: Sequence[int],
                     out_size_hw: Sequence[int], area: bool, out: np.ndarray | None = None) -> np.ndarray:
    """:func:`resize_cv24` of the crop ``base[top:top+h, left:left+w]`` (``size_hw`` = (h, w)) whose rows
    and columns outside ``base`` are clamped to it (replicate padding, as
    :func:`~adtrack.cf.sampling.crop`), without copying the crop; a crop of the output size is copied.

    ``base`` is (H, W, C) uint8 with C <= 4; the result is a new (or the given C-contiguous) (h', w', C)
    uint8 array, ``out_size_hw`` = (h', w').
    """
    if base.dtype != np.uint8 or base.ndim != 3 or not 1 <= base.shape[2] <= 4:
        raise BadFrameError(f"resize_cv24_crop takes HxWxC (C <= 4) uint8 images, got {base.dtype} "
                            f"{base.shape}")
    h, w = int(size_hw[0]), int(size_hw[1])
    dh, dw = int(out_size_hw[0]), int(out_size_hw[1])
    if min(h, w, dh, dw, base.shape[0], base.shape[1]) < 1:
        raise BadFrameError(f"resize_cv24_crop cannot resize {h}x{w} of {base.shape[:2]} to {dh}x{dw}")
    shape = (dh, dw, base.shape[2])
    if out is None:
        out = np.empty(shape, dtype=np.uint8)
    elif out.shape != shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
        raise BadFrameError(f"resize_cv24_crop out must be C-contiguous uint8 {shape}, got {out.dtype} "
                            f"{out.shape}")
    flat, rs, ps = _flat_source(base)
    _resize_one(flat, rs, ps, base.shape[0], base.shape[1], base.shape[2], int(top), int(left), h, w,
                out, bool(area))
    return out


def resize_cv24_many(base: np.ndarray, tops: np.ndarray, lefts: np.ndarray, sizes: np.ndarray,
                     area: np.ndarray, todo: np.ndarray, out: np.ndarray) -> None:
    """:func:`resize_cv24` of the crops ``base[tops[i]:tops[i]+sizes[i,0], lefts[i]:lefts[i]+sizes[i,1]]``
    with ``area[i]`` into ``out[i]`` for every ``todo[i]``, in one compiled call.

    ``base`` is (H, W, C) uint8, ``out`` C-contiguous (n, h, w, C) uint8. Crops may reach past ``base``:
    their rows and columns are clamped to it (replicate padding, as :func:`~adtrack.cf.sampling.crop`),
    and a crop of the output size is copied.
    """
    bh, bw, cn = base.shape
    if out.ndim != 4 or out.shape[3] != cn or out.dtype != np.uint8 or not out.flags.c_contiguous:
        raise BadFrameError(f"resize_cv24_many out must be C-contiguous uint8 (n, h, w, {cn}), got "
                         f"{out.dtype} {out.shape}")
    sizes = np.asarray(sizes, dtype=np.int64)
    if (sizes[np.asarray(todo, dtype=np.bool_)] < 1).any():
        raise BadFrameError("resize_cv24_many crop sizes must be >= 1")
    flat, rs, ps = _flat_source(base)
    tops = np.asarray(tops, dtype=np.int64)
    lefts = np.asarray(lefts, dtype=np.int64)
    _resize_many(flat, rs, ps, bh, bw, cn, tops, lefts, sizes, np.asarray(area, dtype=np.bool_),
                 np.asarray(todo, dtype=np.bool_), out)
