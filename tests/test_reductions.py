"""adtrack.cf.reductions: numpy's float64 sum, mean and N-1 std, bit for bit, in compiled code."""

import numpy as np
import pytest

from adtrack.cf.reductions import array_sum, region_mean_std


@pytest.mark.parametrize("seed", range(3))
def test_array_sum_is_numpys_bits(seed):
    rng = np.random.default_rng(seed)
    sizes = list(range(1, 300)) + [511, 512, 513, 1000, 4097, 8192, 8193, 40000]
    for n in sizes:
        # magnitudes over six decades: any change of the summation order shows in the last bits
        x = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 3, n)
        assert array_sum(x) == np.add.reduce(x), n
        assert array_sum(x) / n == x.mean(), n


def test_array_sum_order_matters_here():
    # the check above can fail: a plain running sum differs from numpy's on these values
    rng = np.random.default_rng(7)
    x = rng.standard_normal(1000) * 10.0 ** rng.uniform(-3, 3, 1000)
    running = 0.0
    for v in x.tolist():
        running += v
    assert running != np.add.reduce(x)
    assert array_sum(x) == np.add.reduce(x)


def test_region_mean_std_is_numpys_bits():
    rng = np.random.default_rng(11)
    for _ in range(1500):
        h, w = (int(v) for v in rng.integers(1, 90, 2))
        d = (rng.standard_normal((h + 7, w + 5)) * rng.uniform(1e-3, 3.0)).astype(np.float32)
        r0, c0 = int(rng.integers(0, 7)), int(rng.integers(0, 5))
        c = d[r0:r0 + h, c0:c0 + w].astype(np.float64)
        mean, std = region_mean_std(d, r0, r0 + h, c0, c0 + w)
        assert mean == float(c.mean())
        assert std == (float(c.std(ddof=1)) if c.size > 1 else 0.0)
