"""Fixed-order matrix products: numpy's values, one defined order of operations, tiles = loops."""

from __future__ import annotations

import numpy as np
import pytest

from adtrack.cf import matmul as mm


def _c(rng: np.random.Generator, *shape: int) -> np.ndarray:
    return (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)).astype(np.complex64)


def _loop_reference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The defined order, scalar by scalar: o = (o + a_re b) + a_im (i b), k ascending, float32."""
    m, kn = a.shape
    out = np.zeros((m, b.shape[1]), dtype=np.complex64)
    br, bi = b.real.astype(np.float32), b.imag.astype(np.float32)
    for i in range(m):
        orr = np.zeros(b.shape[1], np.float32)
        oi = np.zeros(b.shape[1], np.float32)
        for k in range(kn):
            ar, ai = np.float32(a[i, k].real), np.float32(a[i, k].imag)
            orr = (orr + ar * br[k]) + ai * (-bi[k])
            oi = (oi + ar * bi[k]) + ai * br[k]
        out[i] = orr + 1j * oi
    return out


@pytest.mark.parametrize(("m", "k", "n"), [(12, 50, 1092), (50, 12, 1092), (5, 7, 9), (3, 46, 100),
                                           (13, 30, 31), (1, 1, 1), (4, 24, 8), (7, 25, 17),
                                           (40, 1, 33), (40, 13, 200), (6, 2, 16)])
def test_complex_product_has_the_defined_bits(m: int, k: int, n: int) -> None:
    rng = np.random.default_rng(m * 1000 + k * 10 + n)
    a, b = _c(rng, m, k), _c(rng, k, n)
    got = mm.cmatmul(a, b)
    np.testing.assert_array_equal(got.view(np.uint64), _loop_reference(a, b).view(np.uint64))
    np.testing.assert_allclose(got, a.astype(np.complex128) @ b.astype(np.complex128), rtol=0,
                               atol=1e-5 * np.sqrt(k) * 4)


def test_strided_and_batched_operands() -> None:
    rng = np.random.default_rng(1)
    a = _c(rng, 24, 30)[::2]  # a strided view
    b = _c(rng, 5, 30, 40)
    got = mm.cmatmul_batched(a, b)
    for s in range(5):
        np.testing.assert_array_equal(got[s].view(np.uint64), _loop_reference(a, b[s]).view(np.uint64))


@pytest.mark.parametrize(("m", "k", "n"), [(33, 34, 34), (7, 3, 5), (744, 33, 34), (2, 40, 70),
                                           (40, 1, 17), (9, 2, 40), (40, 13, 64)])
def test_real_product_tiles_equal_the_loop(m: int, k: int, n: int) -> None:
    rng = np.random.default_rng(k)
    a = rng.standard_normal((m, k)).astype(np.float32)
    b = rng.standard_normal((k, n)).astype(np.float32)
    tiled = mm.matmul(a, b)
    loop = np.empty_like(tiled)
    mm._accumulate(a, np.empty((0, 0), np.float32), b, b, loop)
    np.testing.assert_array_equal(tiled.view(np.uint32), loop.view(np.uint32))
    np.testing.assert_allclose(tiled, a.astype(np.float64) @ b, rtol=0, atol=1e-4 * np.sqrt(k))
    stack = rng.standard_normal((3, k, n)).astype(np.float32)
    got = mm.matmul_batched(a, stack)
    for s in range(3):
        np.testing.assert_array_equal(got[s], mm.matmul(a, stack[s]))


def test_bad_operands_are_refused() -> None:
    rng = np.random.default_rng(2)
    with pytest.raises(ValueError, match="do not chain"):
        mm.cmatmul(_c(rng, 3, 4), _c(rng, 5, 6))
    with pytest.raises(TypeError, match="complex64"):
        mm.cmatmul(_c(rng, 3, 4).astype(np.complex128), _c(rng, 4, 6))
    with pytest.raises(ValueError, match="C-contiguous"):
        mm.cmatmul(_c(rng, 3, 4), _c(rng, 4, 6), out=np.empty((3, 7), np.complex64))
