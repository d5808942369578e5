"""The portable log and log1p: within a unit in the last place, IEEE special values, and the same
bits whatever the array's length or alignment (so whatever SIMD lanes the loop runs in)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adtrack import portable_math

HAS_LONG_DOUBLE = np.finfo(np.longdouble).nmant > np.finfo(np.float64).nmant


def _ulp_error(got: np.ndarray, exact: np.ndarray) -> float:
    ulp = np.spacing(np.abs(exact.astype(np.float64))).astype(np.longdouble)
    return float(np.max(np.abs((got.astype(np.longdouble) - exact) / ulp)))


@pytest.mark.skipif(not HAS_LONG_DOUBLE, reason="needs a long double wider than float64")
@pytest.mark.parametrize("lo,hi,log_space", [(0.0, 1.5, False), (1 - 1e-3, 1 + 1e-3, False),
                                             (-700.0, 700.0, True), (0.0, 1e-310, False)])
def test_log_within_an_ulp(lo: float, hi: float, log_space: bool) -> None:
    x = np.random.default_rng(0).uniform(lo, hi, 200_000)
    x = np.exp(x) if log_space else x
    x = x[x > 0]
    assert _ulp_error(portable_math.log(x), np.log(x.astype(np.longdouble))) < 1.0


@pytest.mark.skipif(not HAS_LONG_DOUBLE, reason="needs a long double wider than float64")
@pytest.mark.parametrize("lo,hi", [(-1e-9, 1e-9), (-0.999, 0.0), (0.0, 3.0), (0.0, 1e6)])
def test_log1p_within_an_ulp_and_a_quarter(lo: float, hi: float) -> None:
    y = np.random.default_rng(1).uniform(lo, hi, 200_000)
    assert _ulp_error(portable_math.log1p(y), np.log1p(y.astype(np.longdouble))) < 1.25


def test_special_values() -> None:
    x = np.array([0.0, -0.0, -1.0, np.inf, -np.inf, np.nan, 5e-324, 1.0, 2.0, 0.5, np.finfo(float).max])
    got = portable_math.log(x)
    with np.errstate(divide="ignore", invalid="ignore"):
        want = np.log(x)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    inf = np.isinf(want)
    np.testing.assert_array_equal(got[inf], want[inf])
    ok = np.isfinite(want)
    assert np.all(np.abs(got[ok] - want[ok]) <= np.spacing(np.abs(want[ok])))
    assert got[7] == 0.0 and got[8] == math.log(2.0)
    y = portable_math.log1p(np.array([-1.0, -2.0, np.inf, np.nan, 0.0, -0.0, 1e-300, -1e-300]))
    assert y[0] == -np.inf and np.isnan(y[1]) and y[2] == np.inf and np.isnan(y[3])
    assert y[4] == 0.0 and math.copysign(1.0, y[5]) == -1.0 and y[6] == 1e-300 and y[7] == -1e-300


def test_same_bits_at_every_length_and_offset() -> None:
    # the compiled loop runs vector lanes and a scalar remainder: each element must not care which
    x = np.random.default_rng(2).uniform(0.0, 2.0, 1031)
    ref_log, ref_log1p = portable_math.log(x), portable_math.log1p(x)
    for start in range(0, 9):
        for stop in (start + 1, start + 7, 1031 - start):
            assert portable_math.log(x[start:stop]).tobytes() == ref_log[start:stop].tobytes()
            assert portable_math.log1p(x[start:stop]).tobytes() == ref_log1p[start:stop].tobytes()
    scalars = np.array([portable_math.log(float(v))[()] for v in x[:50]])
    assert scalars.tobytes() == ref_log[:50].tobytes()
