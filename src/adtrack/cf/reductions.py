"""numpy's float64 sums, bit for bit, inside compiled kernels.

``np.add.reduce`` of a contiguous float64 array is ``0.0 + pairwise(a)``: below 8 elements one
running sum; up to 128 elements eight interleaved running sums combined as
``((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))``, then the remainder one by one; above 128 the
two halves (the first a multiple of 8 long) summed so and added (numpy's ``pairwise_sum``, plain C
with no reassociation: the same bits on every CPU). Kernels that need ``x.mean()`` or
``x.std(ddof=1)`` of float64 values compute them so instead of handing an array back to numpy for
it; ``tests/test_reductions.py`` checks them against numpy.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import njit

_BLOCK = 128  # numpy's PW_BLOCKSIZE


@njit
def _block_sum(a, s, n):  # pragma: no cover - numba
    # numpy's pairwise_sum for n <= 128: one running sum below 8, else eight interleaved ones
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[s + i]
        return res
    r0, r1, r2, r3 = a[s], a[s + 1], a[s + 2], a[s + 3]
    r4, r5, r6, r7 = a[s + 4], a[s + 5], a[s + 6], a[s + 7]
    m = n - n % 8
    for i in range(8, m, 8):
        p = s + i
        r0 += a[p]
        r1 += a[p + 1]
        r2 += a[p + 2]
        r3 += a[p + 3]
        r4 += a[p + 4]
        r5 += a[p + 5]
        r6 += a[p + 6]
        r7 += a[p + 7]
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for i in range(m, n):
        res += a[s + i]
    return res


@njit
def pairwise_sum(a, start, n):  # pragma: no cover - numba
    """numpy's pairwise sum of ``a[start:start + n]`` (1-D float64), without the ``0.0 +``.

    numpy recurses (halves, the first a multiple of 8 long, down to blocks of <= 128); numba cannot
    cache a recursive function, so the same tree is walked with an explicit stack (depth <= 64)."""
    if n <= _BLOCK:
        return _block_sum(a, start, n)
    starts = np.empty(64, np.int64)
    sizes = np.empty(64, np.int64)
    state = np.zeros(64, np.int64)  # 0: left half next, 1: right half next, 2: both summed
    left = np.empty(64, np.float64)
    right = np.empty(64, np.float64)
    starts[0], sizes[0], state[0] = start, n, 0
    sp = 1
    result = 0.0
    while sp > 0:
        t = sp - 1
        m = sizes[t]
        if m <= _BLOCK or state[t] == 2:
            v = _block_sum(a, starts[t], m) if m <= _BLOCK else left[t] + right[t]
            sp -= 1
            if sp == 0:
                result = v
            elif state[sp - 1] == 1:  # the parent has pushed its left half: this is it
                left[sp - 1] = v
            else:
                right[sp - 1] = v
            continue
        n2 = m // 2
        n2 -= n2 % 8
        if state[t] == 0:
            state[t] = 1
            starts[sp], sizes[sp], state[sp] = starts[t], n2, 0
        else:
            state[t] = 2
            starts[sp], sizes[sp], state[sp] = starts[t] + n2, m - n2, 0
        sp += 1
    return result


@njit
def array_sum(a):  # pragma: no cover - numba
    """``float(np.sum(a))`` of a 1-D contiguous float64 array."""
    return 0.0 + pairwise_sum(a, 0, a.size)


@njit
def region_mean_std(d, r0, r1, c0, c1):  # pragma: no cover - numba
    """``c.mean()`` and ``c.std(ddof=1)`` (0.0 for one element) of
    ``c = d[r0:r1, c0:c1].astype(np.float64)``, with numpy's bits; ``d`` a 2-D array, the region
    non-empty."""
    n = (r1 - r0) * (c1 - c0)
    buf = np.empty(n, np.float64)
    k = 0
    for i in range(r0, r1):
        for j in range(c0, c1):
            buf[k] = np.float64(d[i, j])
            k += 1
    mean = array_sum(buf) / n
    if n < 2:
        return mean, 0.0
    for k in range(n):  # numpy's _var: x = c - mean; x = x * x; sum(x) / (n - ddof); sqrt
        v = buf[k] - mean
        buf[k] = v * v
    return mean, math.sqrt(array_sum(buf) / (n - 1))
