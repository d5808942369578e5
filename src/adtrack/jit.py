"""The numba options of all of adtrack's kernels, in one place.

numba types and compiles the overloads a kernel uses (``np.empty``, array indexing, ``min``, ...)
once per set of compile options of the kernel calling them: kernels with other options
(``error_model``, ``nogil``) compile them all again. With one set for every kernel, a cold first
frame compiles about a sixth less. The set: cached on disk; the GIL released during a call;
numpy's error model (no zero-division checks: a float division by zero gives inf or NaN as numpy
does; the kernels divide by non-zero values only, so the choice changes no result); no C-callable
wrapper (the kernels are called from Python and from each other, never as first-class functions,
so the wrapper every kernel would otherwise compile is not needed).
"""

from __future__ import annotations

import warnings

import numba
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

if numba.config.USING_SVML:  # numba was imported before adtrack set NUMBA_DISABLE_INTEL_SVML
    warnings.warn("numba vectorises with Intel SVML in this process, so adtrack's results may differ "
                  "in the last bits between CPUs; set NUMBA_DISABLE_INTEL_SVML=1 (or import adtrack "
                  "before numba) for the same boxes on every machine", RuntimeWarning, stacklevel=2)

OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy", "no_cfunc_wrapper": True}


def njit(fn=None, **options):
    """``numba.njit`` with :data:`OPTIONS` (and ``options``, e.g. ``inline="always"``), used bare
    (``@njit``) or called (``@njit(inline="always")``)."""
    decorator = numba.njit(**OPTIONS, **options)
    return decorator if fn is None else decorator(fn)



@intrinsic
def prefetch(typingctx, arr, index):
    """A hint to bring the cache line of ``arr.flat[index]`` (a C-contiguous array) towards the core:
    no effect on any value, not even a fault for an index out of bounds (it is not checked)."""
    if not (isinstance(arr, types.Array) and arr.layout == "C" and isinstance(index, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        i = context.cast(builder, args[1], signature.args[1], types.intp)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = builder.module.declare_intrinsic("llvm.prefetch", [i8p],
                                              ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]))
        # read, locality 3 (keep in every cache level), data cache
        builder.call(fn, [builder.bitcast(builder.gep(data, [i]), i8p), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return types.void(arr, index), codegen
