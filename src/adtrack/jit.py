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

import numba

OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy", "no_cfunc_wrapper": True}


def njit(fn=None, **options):
    """``numba.njit`` with :data:`OPTIONS` (and ``options``, e.g. ``inline="always"``), used bare
    (``@njit``) or called (``@njit(inline="always")``)."""
    decorator = numba.njit(**OPTIONS, **options)
    return decorator if fn is None else decorator(fn)
