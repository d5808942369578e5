"""log and log1p with the same bits on every CPU, for the per-frame path (float64).

numpy's float64 ``log`` and ``log1p`` are Intel's SVML kernels on AVX-512 CPUs (the Linux wheels
link them) and the C library's functions elsewhere, and the two round some results differently in
the last bit. The enhancer takes a log of every pixel of every patch, so those bits would depend on
the machine. These kernels use only IEEE basic operations (no FMA contraction, no approximate
instruction, no library call), each element on its own, so every SIMD width gives the same bits:
the argument is split as ``x = 2^k m`` with ``m`` in [sqrt(1/2), sqrt(2)), and
``log m = log((1 + s) / (1 - s)) = 2s + 2s^3/3 + 2s^5/5 + ...`` with ``s = (m - 1) / (m + 1)``,
``|s| <= 0.1716``, summed to 12 terms (the remainder is below 2^-60 of the sum), with ``k ln 2``
in two parts. The error is within a unit in the last place of the exact logarithm.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from .jit import njit

__all__ = ["log", "log1p"]


@intrinsic
def _bits(typingctx, x):
    """The IEEE bits of a float64 as an int64."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(x), codegen


@intrinsic
def _from_bits(typingctx, b):
    """The float64 whose IEEE bits are the int64 ``b``."""
    if b != types.int64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(b), codegen


_LN2_HI = 0.6931467056274414  # ln 2 to 21 bits (bits 0x3fe62e4200000000): k * _LN2_HI is exact
_LN2_LO = 4.7493250390316726e-07  # ln 2 - _LN2_HI
_SQRT2 = 1.4142135623730951
_MIN_NORMAL = 2.2250738585072014e-308
_TWO54 = 18014398509481984.0
_MAGIC = 0x4330000000000000  # bits of 2^52: OR-ing an integer e < 2^52 into them gives 2^52 + e
_MANTISSA = 0x000FFFFFFFFFFFFF
_ONE = 0x3FF0000000000000
# 2 / (2n + 1) for n = 1..12: the series of log((1+s)/(1-s)) / s - 2 in z = s^2
_C = tuple(2.0 / (2 * n + 1) for n in range(1, 13))
_C1, _C2, _C3, _C4, _C5, _C6, _C7, _C8, _C9, _C10, _C11, _C12 = _C


@njit(inline="always")
def log_scalar(x: float) -> float:  # pragma: no cover - compiled
    """Natural log of one float64 (``-inf`` at 0, NaN below, ``x`` itself at +inf and NaN)."""
    tiny = x < _MIN_NORMAL
    xs = x * _TWO54 if tiny else x  # subnormals scaled into the normal range
    b = _bits(xs)
    e = b >> 52  # biased exponent (the sign is 0 where this is used)
    kd = (_from_bits(_MAGIC | e) - 4503599627370496.0) - 1023.0  # exact, no int-to-float conversion
    kd = kd - 54.0 if tiny else kd
    m = _from_bits((b & _MANTISSA) | _ONE)  # [1, 2)
    big = m > _SQRT2
    m = m * 0.5 if big else m  # exact
    kd = kd + 1.0 if big else kd
    f = m - 1.0  # exact (Sterbenz)
    s = f / (2.0 + f)
    z = s * s
    # Estrin's scheme (a short dependency chain; the terms' rounding is far below the sum's last bit)
    z2 = z * z
    z4 = z2 * z2
    p01 = _C1 + z * _C2
    p23 = _C3 + z * _C4
    p45 = _C5 + z * _C6
    p67 = _C7 + z * _C8
    p89 = _C9 + z * _C10
    p1011 = _C11 + z * _C12
    q0 = p01 + z2 * p23
    q1 = p45 + z2 * p67
    q2 = p89 + z2 * p1011
    r = z * (q0 + z4 * (q1 + z4 * q2))
    hfsq = 0.5 * f * f
    # log m = f - hfsq + s (hfsq + r): f exact, the small terms' rounding far below f's last bit
    out = kd * _LN2_HI - ((hfsq - (s * (hfsq + r) + kd * _LN2_LO)) - f)
    out = out if x < np.inf else x  # +inf and NaN
    out = -np.inf if x == 0.0 else out
    return np.nan if x < 0.0 else out


@njit(inline="always")
def log1p_scalar(y: float) -> float:  # pragma: no cover - compiled
    """``log(1 + y)`` of one float64, accurate for small ``y``."""
    u = 1.0 + y
    # (y - (u - 1)) is the rounding error of 1 + y (u - 1 is exact); divided by u it corrects log u
    out = log_scalar(u) + (y - (u - 1.0)) / u
    out = y if u == 1.0 else out  # |y| < 2^-53: log1p(y) rounds to y (and keeps the sign of -0)
    out = out if y < np.inf else y
    out = -np.inf if y == -1.0 else out
    return np.nan if y < -1.0 else out


@njit
def _log_flat(x, out):  # pragma: no cover - compiled
    for i in range(x.size):
        out[i] = log_scalar(x[i])


@njit
def _log1p_flat(x, out):  # pragma: no cover - compiled
    for i in range(x.size):
        out[i] = log1p_scalar(x[i])


def log(x: np.ndarray | float) -> np.ndarray:
    """Elementwise natural log (float64), the same bits on every CPU."""
    arr = np.ascontiguousarray(x, dtype=np.float64)
    out = np.empty_like(arr)
    _log_flat(arr.reshape(-1), out.reshape(-1))
    return out


def log1p(x: np.ndarray | float) -> np.ndarray:
    """Elementwise ``log(1 + x)`` (float64), the same bits on every CPU."""
    arr = np.ascontiguousarray(x, dtype=np.float64)
    out = np.empty_like(arr)
    _log1p_flat(arr.reshape(-1), out.reshape(-1))
    return out
