"""Channel sums and channel-wise updates as explicit 16-lane LLVM vectors, in one fixed order on
every CPU.

numba's loops sum a row of channels one after another (a chain of dependent additions) unless
``fastmath`` lets LLVM reassociate, and then the order depends on the CPU's vector width. These
intrinsics fix a vectorised order instead: channels are taken 8 complex (16 float) at a time into 16
lane-wise partial sums, in ascending order, and the lanes are then added by a fixed halving tree
(lanes 0-7 + 8-15, then 0-3 + 4-7, ...). LLVM splits the vectors for narrower CPUs into the same
per-lane operations, so the bits do not change. Channels past the last multiple of 8 are left to the
caller (added after, in order).

The updates (:data:`g_q_update` and friends) are elementwise, so their bits never depended on the
order; they are written as vectors because LLVM does not vectorise numba's complex64 loops. Each
lane does exactly what numba's complex arithmetic does: ``(a + ib)(c + id) = (ac - bd) + i(ad + bc)``,
and a float32 factor is first made the complex ``(s + 0i)``, so its products keep the ``0 * x`` terms
(they decide the sign of a zero and propagate inf/NaN as numba's code does).
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["blend_conj", "blend_mirrored", "cmul_add", "conj_dot2", "conj_dot2_at", "g_q_update",
           "g_q_update_other", "g_q_zero", "g_q_zero_other", "l_add", "l_set", "sq_norm"]

_F32_1D = types.Array(types.float32, 1, "C")
_LANES = 16
_I32 = ir.IntType(32)
_VF = ir.VectorType(ir.FloatType(), _LANES)
# swaps the (re, im) float pair of every complex lane
_PAIR = ir.Constant(ir.VectorType(_I32, _LANES), [t + 1 if t % 2 == 0 else t - 1 for t in range(_LANES)])
# +1 on the even (x_re * b_im) lanes, -1 on the odd (x_im * b_re) ones: Im(conj(x) b)
_SIGN = ir.Constant(_VF, [1.0 if t % 2 == 0 else -1.0 for t in range(_LANES)])
# the even (real) lanes of the first operand and the odd (imaginary) lanes of the second
_MERGE = ir.Constant(ir.VectorType(_I32, _LANES), [t if t % 2 == 0 else _LANES + t for t in range(_LANES)])
_ZERO = ir.Constant(_VF, [0.0] * _LANES)


def _vptr(builder, base, offset):
    return builder.bitcast(builder.gep(base, [offset]), _VF.as_pointer())


def _tree(builder, v):
    """The fixed halving sum of the 16 lanes of ``v``."""
    n = _LANES
    while n > 1:
        h = n // 2
        lo = builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(_I32, h), list(range(h))))
        hi = builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(_I32, h), list(range(h, n))))
        v = builder.fadd(lo, hi)
        n = h
    return builder.extract_element(v, ir.Constant(_I32, 0))


def _group_loop(context, builder, n_ch, offset, body):
    """Run ``body(float_offset)`` for each group of 8 complex channels, in ascending order."""
    intp_t = offset.type
    with cgutils.for_range(builder, builder.sdiv(n_ch, intp_t(8))) as loop:
        body(builder.add(offset, builder.mul(loop.index, intp_t(_LANES))))


def _conj_dot2_codegen(split: bool):
    def codegen(context, builder, signature, args):
        at = signature.args
        xs, as_, bs = (context.make_array(at[n])(context, builder, args[n]).data for n in range(3))
        off = context.cast(builder, args[3], at[3], types.intp)
        off_b = context.cast(builder, args[4], at[4], types.intp) if split else off
        nch = context.cast(builder, args[-1], at[-1], types.intp)
        acc = [cgutils.alloca_once_value(builder, ir.Constant(_VF, [0.0] * _LANES)) for _ in range(4)]
        delta = builder.sub(off_b, off)

        def body(o):
            xv = builder.load(_vptr(builder, xs, o), align=4)
            av = builder.load(_vptr(builder, as_, o), align=4)
            bv = builder.load(_vptr(builder, bs, builder.add(o, delta)), align=4)
            terms = (builder.fmul(xv, av), builder.fmul(xv, builder.shuffle_vector(av, av, _PAIR)),
                     builder.fmul(xv, bv), builder.fmul(xv, builder.shuffle_vector(bv, bv, _PAIR)))
            for slot, t in zip(acc, terms, strict=True):
                builder.store(builder.fadd(builder.load(slot), t), slot)

        _group_loop(context, builder, nch, off, body)
        signed = (False, True, False, True)  # the imaginary parts: even lanes minus odd lanes
        vals = [_tree(builder, builder.fmul(builder.load(slot), _SIGN) if s else builder.load(slot))
                for slot, s in zip(acc, signed, strict=True)]
        return context.make_tuple(builder, signature.return_type, vals)

    return codegen


def _dot_args_ok(x, a, b, *ints) -> bool:
    return x == _F32_1D and a == _F32_1D and b == _F32_1D and all(isinstance(t, types.Integer) for t in ints)


@intrinsic
def conj_dot2(typingctx, x, a, b, offset, n_ch):
    """``(Re, Im) sum_c conj(x_c) a_c`` and the same for ``b``, over the first ``8 * (n_ch // 8)``
    complex channels starting at float ``offset`` of 1-D float32 (re, im) views: ``(ar, ai, br, bi)``."""
    if not _dot_args_ok(x, a, b, offset, n_ch):
        return None
    return types.UniTuple(types.float32, 4)(x, a, b, offset, n_ch), _conj_dot2_codegen(False)


@intrinsic
def conj_dot2_at(typingctx, x, a, b, offset, offset_b, n_ch):
    """:func:`conj_dot2` with ``b``'s channels at float ``offset_b`` (``b`` in another layout)."""
    if not _dot_args_ok(x, a, b, offset, offset_b, n_ch):
        return None
    return types.UniTuple(types.float32, 4)(x, a, b, offset, offset_b, n_ch), _conj_dot2_codegen(True)


@intrinsic
def sq_norm(typingctx, x, offset, n_ch):
    """``sum_c |x_c|^2`` over the first ``8 * (n_ch // 8)`` complex channels at float ``offset`` of a
    1-D float32 (re, im) view (float32)."""
    if x != _F32_1D or not (isinstance(offset, types.Integer) and isinstance(n_ch, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        at = signature.args
        xs = context.make_array(at[0])(context, builder, args[0]).data
        off = context.cast(builder, args[1], at[1], types.intp)
        nch = context.cast(builder, args[2], at[2], types.intp)
        acc = cgutils.alloca_once_value(builder, ir.Constant(_VF, [0.0] * _LANES))

        def body(o):
            xv = builder.load(_vptr(builder, xs, o), align=4)
            builder.store(builder.fadd(builder.load(acc), builder.fmul(xv, xv)), acc)

        _group_loop(context, builder, nch, off, body)
        return _tree(builder, builder.load(acc))

    return types.float32(x, offset, n_ch), codegen


def _splat(builder, s):
    v = builder.insert_element(ir.Constant(_VF, ir.Undefined), s, ir.Constant(_I32, 0))
    return builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(_I32, _LANES), [0] * _LANES))


def _cmul(builder, sr, si, v):
    """numba's complex64 product ``(sr + i si) v`` of splat scalars and 8 complex lanes."""
    p = builder.fmul(sr, v)
    q = builder.fmul(si, builder.shuffle_vector(v, v, _PAIR))
    return builder.shuffle_vector(builder.fsub(p, q), builder.fadd(p, q), _MERGE)


def _scalar(context, builder, signature, args, n):
    return _splat(builder, context.cast(builder, args[n], signature.args[n], types.float32))


def _intp(context, builder, signature, args, *ns):
    return tuple(context.cast(builder, args[n], signature.args[n], types.intp) for n in ns)


def _arrays(context, builder, signature, args, count):
    return [context.make_array(signature.args[n])(context, builder, args[n]).data for n in range(count)]


def _g_q_intrinsic(name: str, with_l: bool, with_other: bool):
    """The ADMM's G step and H-step input for the 8-channel groups of one frequency (see
    :func:`adtrack.cf.admm.g_and_q_step_fm`): ``g = yt x - l / mu + h`` and ``q = mu g + l + c h_o``
    (without the ``l``, ``h`` terms when ``with_l`` is false, without ``c h_o`` when ``with_other``
    is false), each operation in numba's order. ``x``, ``l``, ``g`` at float ``offset``; ``h``,
    ``h_o``, ``q`` at ``offset_t`` (the H step's layout)."""

    def typer(typingctx, x, l, h, h_o, g, q, offset, offset_t, n_ch, yt_re, yt_im, inv_mu, mu, c_other):
        if not all(a == _F32_1D for a in (x, l, h, h_o, g, q)):
            return None

        def codegen(context, builder, signature, args):
            xs, ls, hs, hos, gs, qs = _arrays(context, builder, signature, args, 6)
            off, off_t, nch = _intp(context, builder, signature, args, 6, 7, 8)
            yr, yi, im, m, co = (_scalar(context, builder, signature, args, n) for n in range(9, 14))
            delta = builder.sub(off_t, off)

            def body(o):
                ot = builder.add(o, delta)
                gv = _cmul(builder, yr, yi, builder.load(_vptr(builder, xs, o), align=4))
                if with_l:
                    lv = builder.load(_vptr(builder, ls, o), align=4)
                    hv = builder.load(_vptr(builder, hs, ot), align=4)
                    gv = builder.fadd(builder.fsub(gv, _cmul(builder, im, _ZERO, lv)), hv)
                qv = _cmul(builder, m, _ZERO, gv)
                if with_l:
                    qv = builder.fadd(qv, lv)
                if with_other:
                    hov = builder.load(_vptr(builder, hos, ot), align=4)
                    qv = builder.fadd(qv, _cmul(builder, co, _ZERO, hov))
                builder.store(gv, _vptr(builder, gs, o), align=4)
                builder.store(qv, _vptr(builder, qs, ot), align=4)

            _group_loop(context, builder, nch, off, body)
            return context.get_dummy_value()

        return (types.none(x, l, h, h_o, g, q, offset, offset_t, n_ch, yt_re, yt_im, inv_mu, mu, c_other),
                codegen)

    typer.__name__ = typer.__qualname__ = name
    return intrinsic(typer)


def _l_intrinsic(name: str, accumulate: bool):
    """The multiplier update ``l = l_mu (g - h) (+ l)`` of the 8-channel groups of one frequency
    (``g``, ``l`` at float ``offset``, ``h`` at ``offset_t``)."""

    def typer(typingctx, g, h, l, offset, offset_t, n_ch, l_mu):
        if not all(a == _F32_1D for a in (g, h, l)):
            return None

        def codegen(context, builder, signature, args):
            gs, hs, ls = _arrays(context, builder, signature, args, 3)
            off, off_t, nch = _intp(context, builder, signature, args, 3, 4, 5)
            lm = _scalar(context, builder, signature, args, 6)
            delta = builder.sub(off_t, off)

            def body(o):
                d = builder.fsub(builder.load(_vptr(builder, gs, o), align=4),
                                 builder.load(_vptr(builder, hs, builder.add(o, delta)), align=4))
                lv = _cmul(builder, lm, _ZERO, d)
                lp = _vptr(builder, ls, o)
                if accumulate:
                    lv = builder.fadd(lv, builder.load(lp, align=4))
                builder.store(lv, lp, align=4)

            _group_loop(context, builder, nch, off, body)
            return context.get_dummy_value()

        return types.none(g, h, l, offset, offset_t, n_ch, l_mu), codegen

    typer.__name__ = typer.__qualname__ = name
    return intrinsic(typer)


g_q_update = _g_q_intrinsic("g_q_update", with_l=True, with_other=False)
g_q_update_other = _g_q_intrinsic("g_q_update_other", with_l=True, with_other=True)
g_q_zero = _g_q_intrinsic("g_q_zero", with_l=False, with_other=False)
g_q_zero_other = _g_q_intrinsic("g_q_zero_other", with_l=False, with_other=True)
l_set = _l_intrinsic("l_set", accumulate=False)
l_add = _l_intrinsic("l_add", accumulate=True)


# -- the scale filter's per-frequency updates (cf.scale_fast) ---------------------------------------
_I8 = ir.VectorType(_I32, _LANES // 2)
_REAL_DUP = ir.Constant(ir.VectorType(_I32, _LANES), [t - t % 2 for t in range(_LANES)])
_IMAG_DUP = ir.Constant(ir.VectorType(_I32, _LANES), [t - t % 2 + 1 for t in range(_LANES)])
_EVEN = ir.Constant(_I8, list(range(0, _LANES, 2)))
_ODD = ir.Constant(_I8, list(range(1, _LANES, 2)))
# the 8 complex lanes in reverse order, each (re, im) pair kept
_REVERSE = ir.Constant(ir.VectorType(_I32, _LANES), [_LANES - 2 - t + 2 * (t % 2) for t in range(_LANES)])
# (re, -im): the second operand is the negated vector
_CONJ = ir.Constant(ir.VectorType(_I32, _LANES), [t if t % 2 == 0 else _LANES + t for t in range(_LANES)])
_VF8 = ir.VectorType(ir.FloatType(), _LANES // 2)


def _cmul_lanes(builder, a, x):
    """numba's complex64 product of 8 complex lanes by 8: ``(ar xr - ai xi) + i (ar xi + ai xr)``."""
    p = builder.fmul(builder.shuffle_vector(a, a, _REAL_DUP), x)
    q = builder.fmul(builder.shuffle_vector(a, a, _IMAG_DUP), builder.shuffle_vector(x, x, _PAIR))
    return builder.shuffle_vector(builder.fsub(p, q), builder.fadd(p, q), _MERGE)


def _ptr8(builder, base, offset):
    return builder.bitcast(builder.gep(base, [offset]), _VF8.as_pointer())


@intrinsic
def cmul_add(typingctx, out, a, x, out_offset, a_offset, x_offset):
    """``out += a * x`` for 8 complex lanes of 1-D float32 (re, im) views at the given float offsets,
    with numba's complex64 product and sum (``out[s] += a[s] * x[s]``)."""
    if not all(t == _F32_1D for t in (out, a, x)):
        return None

    def codegen(context, builder, signature, args):
        os_, as_, xs = _arrays(context, builder, signature, args, 3)
        oo, ao, xo = _intp(context, builder, signature, args, 3, 4, 5)
        op = _vptr(builder, os_, oo)
        prod = _cmul_lanes(builder, builder.load(_vptr(builder, as_, ao), align=4),
                           builder.load(_vptr(builder, xs, xo), align=4))
        builder.store(builder.fadd(builder.load(op, align=4), prod), op, align=4)
        return context.get_dummy_value()

    return types.none(out, a, x, out_offset, a_offset, x_offset), codegen


def _blend_intrinsic(name: str, mirrored: bool):
    """The scale model update of 8 scales of one row, as :func:`adtrack.cf.scale_fast._scale_blend_kernel`
    computes it: ``sf = a sf + b (ysf w)`` with ``w = conj(v)`` the conjugated sample spectrum, and
    ``den += |v|^2`` (``re^2 + im^2``, 8 float32 lanes). ``mirrored``: the scales past the half
    spectrum, ``v = conj(half[n - s])``, so ``w`` is 8 half-spectrum values loaded from the lowest
    ``n - s`` up and taken in reverse order; else ``w = conj(half[s])``."""

    def typer(typingctx, sf, half, ysf, den, sf_offset, h_offset, y_offset, den_offset, a, b):
        if not all(t == _F32_1D for t in (sf, half, ysf, den)):
            return None

        def codegen(context, builder, signature, args):
            ss, hs, ys, ds = _arrays(context, builder, signature, args, 4)
            so, ho, yo, do = _intp(context, builder, signature, args, 4, 5, 6, 7)
            va, vb = (_scalar(context, builder, signature, args, n) for n in (8, 9))
            v = builder.load(_vptr(builder, hs, ho), align=4)
            if mirrored:
                w = builder.shuffle_vector(v, v, _REVERSE)
            else:
                w = builder.shuffle_vector(v, builder.fneg(v), _CONJ)
            sp = _vptr(builder, ss, so)
            t2 = _cmul_lanes(builder, builder.load(_vptr(builder, ys, yo), align=4), w)
            new = builder.fadd(_cmul(builder, va, _ZERO, builder.load(sp, align=4)),
                               _cmul(builder, vb, _ZERO, t2))
            builder.store(new, sp, align=4)
            sq = builder.fmul(w, w)
            pairs = builder.fadd(builder.shuffle_vector(sq, sq, _EVEN), builder.shuffle_vector(sq, sq, _ODD))
            dp = _ptr8(builder, ds, do)
            builder.store(builder.fadd(builder.load(dp, align=4), pairs), dp, align=4)
            return context.get_dummy_value()

        return types.none(sf, half, ysf, den, sf_offset, h_offset, y_offset, den_offset, a, b), codegen

    typer.__name__ = typer.__qualname__ = name
    return intrinsic(typer)


blend_conj = _blend_intrinsic("blend_conj", mirrored=False)
blend_mirrored = _blend_intrinsic("blend_mirrored", mirrored=True)
