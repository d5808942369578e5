"""Intel's SSE estimates ``RSQRTPS`` / ``RCPPS``, bit for bit, on any CPU.

The reference fHOG MEX (pdollar's ``gradientMex.cpp``) takes the gradient norm as
``rcp(min(rsqrt(m2), 1e10))``; the published MATLAB results were computed on Intel CPUs. The two
instructions are only specified to a relative error of 1.5 * 2^-12, and AMD's (and ARM's estimate
instructions) return other values, so the hardware instruction alone would make features, and
through near-ties the boxes, depend on the CPU vendor. This module is a software model of Intel's
results, used wherever the running CPU's instruction is not proved to give the same bits.

Where the facts come from:

- The special cases are the Intel SDM's (vol. 2, RCPSS/RSQRTSS): a zero or denormal source gives
  an infinity of its sign (denormals are read as zeros), a negative source (other than zero) gives
  the QNaN "indefinite" for RSQRT, a NaN is returned quieted, results too small for a normal number
  are flushed to a zero of the operand's sign (RCP), and the rounding mode does not matter.
- The structure, publicly described for Intel's implementation, is a table lookup: a 2^11-entry
  table of 12-bit significands, indexed by the lowest exponent bit and the top 10 significand bits
  (RSQRT) or by the top 11 significand bits (RCP); the exponent of the result is computed apart.
- The table entries: each is the exact function at the *midpoint* of its input interval, rounded to
  12 fraction bits, ``round(4096 * (2 * f(midpoint) - 1))`` with the result's exponent taken out.
  This closed form was found and checked on an Intel Xeon (Sapphire Rapids class) against the
  hardware instruction on every one of the 2^32 single-precision inputs, for both instructions
  (``benchmarks/sse_model_check.py --exhaustive``); ``tests/test_sse_approx.py`` pins it against
  stored Intel outputs and the SDM's special cases.

:func:`rsqrt` and :func:`rcp` are the model on arrays; the fHOG kernels use :func:`rsqrt_into`
and :func:`rcp_into`. :func:`approx_mode` decides once per process (verdict cached per CPU on
disk) whether the hardware instruction may be used instead: only on x86-64, and only when it equals
the model on every relevant input (:func:`hardware_matches_model`). ``ADTRACK_SSE_APPROX=model``
forces the model, ``=hardware`` the instruction (x86-64 only; for measurements).
"""

from __future__ import annotations

import json
import os
import platform

import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ..errors import ConfigError
from ..jit import njit
from ..paths import cache_dir

__all__ = [
    "APPROX_EXACT",
    "APPROX_HARDWARE",
    "APPROX_MODEL",
    "HARDWARE_AVAILABLE",
    "RCP_TABLE",
    "RSQRT_TABLE",
    "approx_mode",
    "hardware_matches_model",
    "hardware_rcp",
    "hardware_rsqrt",
    "rcp",
    "rcp_into",
    "rsqrt",
    "rsqrt_into",
]

APPROX_EXACT = 0  # exact 1/sqrt and 1/x (a named departure from the reference)
APPROX_MODEL = 1  # the software model of Intel's estimates
APPROX_HARDWARE = 2  # the CPU's own rsqrtps/rcpps (x86-64, where proved equal to the model)

HARDWARE_AVAILABLE: bool = platform.machine().lower() in ("x86_64", "amd64")

_SIGN = np.uint32(0x80000000)
_QUIET = np.uint32(0x00400000)
_INF = np.uint32(0x7F800000)
_INDEFINITE = np.uint32(0xFFC00000)


def _rsqrt_table() -> np.ndarray:
    """Entry ``p << 10 | j``: exponent parity ``p`` (1 = odd, the input's significand read as
    [1, 2); 0 = even, read as [2, 4)), ``j`` the top 10 significand bits."""
    j = np.arange(1024, dtype=np.float64)
    mid = 1.0 + (j + 0.5) / 1024.0
    even = np.floor(4096.0 * (2.0 / np.sqrt(2.0 * mid) - 1.0) + 0.5)
    odd = np.floor(4096.0 * (2.0 / np.sqrt(mid) - 1.0) + 0.5)
    return np.concatenate([even, odd]).astype(np.uint32)


def _rcp_table() -> np.ndarray:
    """Entry ``i``: the top 11 significand bits of the input."""
    i = np.arange(2048, dtype=np.float64)
    return np.floor(4096.0 * (2.0 / (1.0 + (i + 0.5) / 2048.0) - 1.0) + 0.5).astype(np.uint32)


# sqrt and division are correctly rounded in IEEE arithmetic, so these tables are the same on every
# machine (and no entry lies near a rounding tie: tests/test_sse_approx.py checks the margin)
RSQRT_TABLE: np.ndarray = _rsqrt_table()
RCP_TABLE: np.ndarray = _rcp_table()


@njit(inline="always")
def _rsqrt_bits(b, table):  # pragma: no cover - numba
    e = (b >> np.uint32(23)) & np.uint32(0xFF)
    m = b & np.uint32(0x7FFFFF)
    neg = (b & _SIGN) != 0
    if e == 0:  # zero or denormal: read as a zero of the same sign
        return (b & _SIGN) | _INF
    if e == 255 and m != 0:  # NaN: quieted
        return b | _QUIET
    if neg:  # negative (incl. -inf): indefinite
        return _INDEFINITE
    if e == 255:  # +inf
        return np.uint32(0)
    idx = ((e & np.uint32(1)) << np.uint32(10)) | (m >> np.uint32(13))
    return (((np.uint32(380) - e) >> np.uint32(1)) << np.uint32(23)) | (table[idx] << np.uint32(11))


@njit(inline="always")
def _rcp_bits(b, table):  # pragma: no cover - numba
    e = (b >> np.uint32(23)) & np.uint32(0xFF)
    m = b & np.uint32(0x7FFFFF)
    sign = b & _SIGN
    if e == 0:  # zero or denormal
        return sign | _INF
    if e == 255:
        return b | _QUIET if m != 0 else sign  # NaN quieted; 1/inf = 0
    if e >= 253:  # the reciprocal is below the normal range: flushed to zero
        return sign
    return sign | ((np.uint32(253) - e) << np.uint32(23)) | (table[m >> np.uint32(12)] << np.uint32(11))


@njit
def rsqrt_into(src, dst):  # pragma: no cover - numba
    """The model of ``rsqrtps`` on a float32 1-D array into ``dst`` (may be ``src``)."""
    s = src.view(np.uint32)
    d = dst.view(np.uint32)
    for i in range(s.size):
        d[i] = _rsqrt_bits(s[i], RSQRT_TABLE)


@njit
def rcp_into(src, dst):  # pragma: no cover - numba
    """The model of ``rcpps`` on a float32 1-D array into ``dst`` (may be ``src``)."""
    s = src.view(np.uint32)
    d = dst.view(np.uint32)
    for i in range(s.size):
        d[i] = _rcp_bits(s[i], RCP_TABLE)


def _map(fn, values: np.ndarray) -> np.ndarray:
    arr = np.ascontiguousarray(values, dtype=np.float32)
    out = np.empty_like(arr)
    fn(arr.reshape(-1), out.reshape(-1))
    return out


def rsqrt(values: np.ndarray) -> np.ndarray:
    """Intel's ``rsqrtps`` of every element (float32), computed in software."""
    return _map(rsqrt_into, values)


def rcp(values: np.ndarray) -> np.ndarray:
    """Intel's ``rcpps`` of every element (float32), computed in software."""
    return _map(rcp_into, values)


# -- the hardware instructions (x86-64 only) -------------------------------------------------------

def _x86_scalar_intrinsic(llvm_name: str):
    """A numba float32 -> float32 function emitting the given ``llvm.x86.sse.*.ss`` intrinsic."""

    @intrinsic
    def _op(typingctx, x):
        if x != types.float32:
            return None

        def codegen(context, builder, signature, args):
            from llvmlite import ir

            vec_t = ir.VectorType(ir.FloatType(), 4)
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vec_t, [vec_t]), llvm_name)
            lane = ir.Constant(ir.IntType(32), 0)
            vec = builder.insert_element(ir.Constant(vec_t, [0.0] * 4), args[0], lane)
            return builder.extract_element(builder.call(fn, [vec]), lane)

        return types.float32(types.float32), codegen

    return _op


def _x86_packed_intrinsic(llvm_name: str):
    """A numba ``op(src, dst, i)`` applying the 4-lane ``llvm.x86.sse.*.ps`` intrinsic to
    ``src[i:i+4]`` into ``dst[i:i+4]`` (1-D float32 arrays, bounds not checked)."""

    @intrinsic
    def _op(typingctx, src, dst, i):
        arr_t = types.Array(types.float32, 1, "C")
        if src != arr_t or dst != arr_t or not isinstance(i, types.Integer):
            return None

        def codegen(context, builder, signature, args):
            from llvmlite import ir

            vec_t = ir.VectorType(ir.FloatType(), 4)
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vec_t, [vec_t]), llvm_name)
            src_a = context.make_array(signature.args[0])(context, builder, args[0])
            dst_a = context.make_array(signature.args[1])(context, builder, args[1])
            idx = context.cast(builder, args[2], signature.args[2], types.intp)
            sp = builder.bitcast(builder.gep(src_a.data, [idx]), vec_t.as_pointer())
            dp = builder.bitcast(builder.gep(dst_a.data, [idx]), vec_t.as_pointer())
            vec = builder.load(sp, align=4)
            builder.store(builder.call(fn, [vec]), dp, align=4)
            return context.get_dummy_value()

        return types.void(src, dst, i), codegen

    return _op


if HARDWARE_AVAILABLE:
    _hw_rsqrt1 = _x86_scalar_intrinsic("llvm.x86.sse.rsqrt.ss")
    _hw_rcp1 = _x86_scalar_intrinsic("llvm.x86.sse.rcp.ss")
    _hw_rsqrt4 = _x86_packed_intrinsic("llvm.x86.sse.rsqrt.ps")
    _hw_rcp4 = _x86_packed_intrinsic("llvm.x86.sse.rcp.ps")

    @njit
    def hardware_rsqrt_into(src, dst):  # pragma: no cover - numba
        """``rsqrtps`` of the running CPU on a float32 1-D array into ``dst``."""
        n = src.size
        n4 = n - n % 4
        for i in range(0, n4, 4):
            _hw_rsqrt4(src, dst, i)
        for i in range(n4, n):
            dst[i] = _hw_rsqrt1(src[i])

    @njit
    def hardware_rcp_into(src, dst):  # pragma: no cover - numba
        """``rcpps`` of the running CPU on a float32 1-D array into ``dst``."""
        n = src.size
        n4 = n - n % 4
        for i in range(0, n4, 4):
            _hw_rcp4(src, dst, i)
        for i in range(n4, n):
            dst[i] = _hw_rcp1(src[i])
else:  # no such instruction: the model stands in (never selected by approx_mode)
    hardware_rsqrt_into = rsqrt_into
    hardware_rcp_into = rcp_into


def hardware_rsqrt(values: np.ndarray) -> np.ndarray:
    """The running CPU's ``rsqrtps`` of every element (the model where there is none)."""
    return _map(hardware_rsqrt_into, values)


def hardware_rcp(values: np.ndarray) -> np.ndarray:
    """The running CPU's ``rcpps`` of every element (the model where there is none)."""
    return _map(hardware_rcp_into, values)


# -- proving the hardware equal to the model -------------------------------------------------------

def _relevant_inputs() -> np.ndarray:
    """Every input class the results depend on: all 2^24 (exponent parity, significand) pairs at two
    exponents of each parity, every exponent with 64 significands of both signs, and the specials."""
    m = np.arange(1 << 23, dtype=np.uint32)
    blocks = [(np.uint32(e) << np.uint32(23)) | m for e in (127, 128)]
    exps = np.arange(256, dtype=np.uint32)
    sig = np.linspace(0, (1 << 23) - 1, 64).astype(np.uint32)
    grid = ((exps[:, None] << np.uint32(23)) | sig[None, :]).reshape(-1)
    blocks += [grid, grid | _SIGN]
    # the SDM's "may or may not be tiny" window of RCP lies at exponents 252-253: all significands
    blocks += [(np.uint32(e) << np.uint32(23)) | m for e in (252, 253)]
    blocks.append(np.array([0, 0x80000000, 1, 0x807FFFFF, 0x7F800000, 0xFF800000, 0x7F800001, 0x7FC00000,
                            0xFFC00001, 0x00800000, 0x7F7FFFFF, 0xBF800000], dtype=np.uint32))
    return np.concatenate(blocks).view(np.float32)


def hardware_matches_model() -> bool:
    """True when this CPU's rsqrtps and rcpps equal the model on every relevant input."""
    if not HARDWARE_AVAILABLE:
        return False
    x = _relevant_inputs()
    for model, hw in ((rsqrt_into, hardware_rsqrt_into), (rcp_into, hardware_rcp_into)):
        a = np.empty_like(x)
        b = np.empty_like(x)
        model(x, a)
        hw(x, b)
        if not np.array_equal(a.view(np.uint32), b.view(np.uint32)):
            return False
    return True


def _cpu_identity() -> str:
    """A key for the verdict cache: processor name, family/model/stepping and microcode."""
    fields: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                key, _, value = line.partition(":")
                key = key.strip()
                if key in ("vendor_id", "cpu family", "model", "model name", "stepping", "microcode"):
                    fields.setdefault(key, value.strip())
                if not line.strip() and fields:
                    break
    except OSError:
        pass
    base = "|".join(f"{k}={v}" for k, v in sorted(fields.items())) or platform.processor()
    return f"{platform.machine()}|{base}|numba={numba.__version__}"


_MODE: int | None = None


def approx_mode() -> int:
    """How the reference's estimates are computed in this process: :data:`APPROX_HARDWARE` where the
    CPU's instructions were proved equal to the model, else :data:`APPROX_MODEL`."""
    global _MODE
    if _MODE is not None:
        return _MODE
    forced = os.environ.get("ADTRACK_SSE_APPROX", "auto").strip().lower()
    if forced not in ("auto", "model", "hardware"):
        raise ConfigError(f"ADTRACK_SSE_APPROX must be auto, model or hardware, got {forced!r}")
    if forced == "model" or not HARDWARE_AVAILABLE:
        if forced == "hardware":
            raise ConfigError("ADTRACK_SSE_APPROX=hardware needs an x86-64 CPU")
        _MODE = APPROX_MODEL
        return _MODE
    if forced == "hardware":
        _MODE = APPROX_HARDWARE
        return _MODE
    _MODE = APPROX_HARDWARE if _cached_verdict() else APPROX_MODEL
    return _MODE


def _cached_verdict() -> bool:
    key = _cpu_identity()
    path = cache_dir() / "sse_approx_verdict.json"
    try:
        known = json.loads(path.read_text())
    except (OSError, ValueError):
        known = {}
    if isinstance(known, dict) and isinstance(known.get(key), bool):
        return known[key]
    verdict = hardware_matches_model()
    if not isinstance(known, dict):
        known = {}
    known[key] = verdict
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(known, indent=1))
        os.replace(tmp, path)
    except OSError:  # a read-only cache only costs the check again next time
        pass
    return verdict
