"""The fixed vector order of the channel sums (cf.lanes), pinned against a numpy transcription."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from adtrack.cf.lanes import (
    conj_dot2,
    conj_dot2_at,
    g_q_update,
    g_q_update_other,
    g_q_zero,
    g_q_zero_other,
    l_add,
    l_set,
    sq_norm,
)


@numba.njit
def _sums(xv, av, bv, off, n_ch):
    return conj_dot2(xv, av, bv, off, n_ch)


@numba.njit
def _norm(xv, off, n_ch):
    return sq_norm(xv, off, n_ch)


def _tree(lanes: np.ndarray) -> np.float32:
    v = lanes.astype(np.float32)
    while v.size > 1:
        v = v[: v.size // 2] + v[v.size // 2:]
    return v[0]


def _defined_order(x: np.ndarray, a: np.ndarray, n_ch: int) -> tuple[np.float32, np.float32, np.float32]:
    """16 float lanes summed over groups of 8 channels in order, then halved: numpy float32 ops."""
    xf, af = x.view(np.float32), a.view(np.float32)
    re = np.zeros(16, np.float32)
    im = np.zeros(16, np.float32)
    sq = np.zeros(16, np.float32)
    swap = np.arange(16) ^ 1
    for g in range(n_ch // 8):
        xs, as_ = xf[16 * g: 16 * g + 16], af[16 * g: 16 * g + 16]
        re = re + xs * as_
        im = im + xs * as_[swap]
        sq = sq + xs * xs
    sign = np.where(np.arange(16) % 2 == 0, 1, -1).astype(np.float32)
    return _tree(re), _tree(im * sign), _tree(sq)


@pytest.mark.parametrize("n_ch", [8, 16, 31, 42, 7])
def test_sums_have_the_defined_order(n_ch: int) -> None:
    rng = np.random.default_rng(n_ch)
    x, a, b = ((rng.standard_normal(n_ch) + 1j * rng.standard_normal(n_ch)).astype(np.complex64)
               for _ in range(3))
    ar, ai, br, bi = _sums(x.view(np.float32), a.view(np.float32), b.view(np.float32), 0, n_ch)
    want_re, want_im, want_sq = _defined_order(x, a, n_ch)
    assert (np.float32(ar), np.float32(ai)) == (want_re, want_im)
    assert np.float32(br) == _defined_order(x, b, n_ch)[0]
    assert np.float32(_norm(x.view(np.float32), 0, n_ch)) == want_sq
    c8 = n_ch - n_ch % 8  # the caller adds the rest; the vector part is accurate on its own
    ref = np.sum(np.conj(x[:c8].astype(np.complex128)) * a[:c8])
    assert abs(complex(ar, ai) - ref) <= 1e-5 * max(1.0, abs(ref))
    assert bi == pytest.approx(np.sum(np.conj(x[:c8].astype(np.complex128)) * b[:c8]).imag, abs=1e-5)


def test_offset_selects_the_row() -> None:
    rng = np.random.default_rng(3)
    x = (rng.standard_normal((3, 16)) + 1j * rng.standard_normal((3, 16))).astype(np.complex64)
    flat = x.reshape(-1).view(np.float32)
    assert np.float32(_norm(flat, 2 * 16 * 2, 16)) == _defined_order(x[2], x[2], 16)[2]


def test_conj_dot2_at_reads_b_at_its_own_offset() -> None:
    rng = np.random.default_rng(4)
    x, a = ((rng.standard_normal((2, 16)) + 1j * rng.standard_normal((2, 16))).astype(np.complex64)
            for _ in range(2))
    b = (rng.standard_normal((5, 16)) + 1j * rng.standard_normal((5, 16))).astype(np.complex64)
    xv, av, bv = (m.reshape(-1).view(np.float32) for m in (x, a, b))
    got = _sums_at(xv, av, bv, 32, 4 * 32, 16)
    assert got == _sums(x[1].view(np.float32), a[1].view(np.float32), b[4].view(np.float32), 0, 16)


@numba.njit
def _sums_at(xv, av, bv, off, off_b, n_ch):
    return conj_dot2_at(xv, av, bv, off, off_b, n_ch)


@numba.njit
def _updates_vector(x, l, h, h_o, g, q, off, off_t, n_ch, yt, inv_mu, mu, c_other, kind):
    xv, lv, hv, hov, gv, qv = (x.view(np.float32), l.view(np.float32), h.view(np.float32),
                               h_o.view(np.float32), g.view(np.float32), q.view(np.float32))
    if kind == 0:
        g_q_update(xv, lv, hv, hov, gv, qv, off, off_t, n_ch, yt.real, yt.imag, inv_mu, mu, c_other)
    elif kind == 1:
        g_q_update_other(xv, lv, hv, hov, gv, qv, off, off_t, n_ch, yt.real, yt.imag, inv_mu, mu, c_other)
    elif kind == 2:
        g_q_zero(xv, lv, hv, hov, gv, qv, off, off_t, n_ch, yt.real, yt.imag, inv_mu, mu, c_other)
    elif kind == 3:
        g_q_zero_other(xv, lv, hv, hov, gv, qv, off, off_t, n_ch, yt.real, yt.imag, inv_mu, mu, c_other)
    elif kind == 4:
        l_set(gv, hv, lv, off, off_t, n_ch, mu)
    else:
        l_add(gv, hv, lv, off, off_t, n_ch, mu)


@numba.njit
def _updates_scalar(x, l, h, h_o, g, q, k, kt, n_ch, yt, inv_mu, mu, c_other, kind):
    # numba's own complex64 arithmetic, the definition the vectors reproduce
    for c in range(n_ch):
        if kind == 0:
            g[k + c] = yt * x[k + c] - inv_mu * l[k + c] + h[kt + c]
            q[kt + c] = mu * g[k + c] + l[k + c]
        elif kind == 1:
            g[k + c] = yt * x[k + c] - inv_mu * l[k + c] + h[kt + c]
            q[kt + c] = mu * g[k + c] + l[k + c] + c_other * h_o[kt + c]
        elif kind == 2:
            g[k + c] = yt * x[k + c]
            q[kt + c] = mu * g[k + c]
        elif kind == 3:
            g[k + c] = yt * x[k + c]
            q[kt + c] = mu * g[k + c] + c_other * h_o[kt + c]
        elif kind == 4:
            l[k + c] = mu * (g[k + c] - h[kt + c])
        else:
            l[k + c] = mu * (g[k + c] - h[kt + c]) + l[k + c]


@pytest.mark.parametrize("kind", range(6))
def test_channel_updates_are_numbas_complex_arithmetic(kind: int) -> None:
    # the 8-channel vector updates of the ADMM against numba's complex64 expressions, bit for bit,
    # with exact and signed zeros and infinities among the operands (the 0 * x terms of a float
    # factor made complex decide their results)
    rng = np.random.default_rng(kind)
    n, n_ch = 6, 16
    arrays = []
    for _ in range(6):
        a = (rng.standard_normal(n * n_ch) + 1j * rng.standard_normal(n * n_ch)).astype(np.complex64)
        f = a.view(np.float32)
        f[rng.integers(0, f.size, 20)] = 0.0
        f[rng.integers(0, f.size, 20)] = -0.0
        f[rng.integers(0, f.size, 2)] = np.inf
        arrays.append(a)
    x, l, h, h_o, g, q = arrays
    f32 = np.float32
    yt, inv_mu, mu, c_other = np.complex64(0.7 - 1.3j), f32(0.1), f32(10.0), f32(0.25)
    k, kt = 2 * n_ch, 5 * n_ch  # complex offsets of the frequency in the two layouts
    want = [a.copy() for a in arrays]
    _updates_scalar(*want, k, kt, n_ch, yt, inv_mu, mu, c_other, kind)
    got = [a.copy() for a in arrays]
    _updates_vector(*got, 2 * k, 2 * kt, n_ch, yt, inv_mu, mu, c_other, kind)
    for w, o in zip(want, got, strict=True):
        assert w.view(np.uint32).tobytes() == o.view(np.uint32).tobytes()


@numba.njit
def _blend_scalar(sf_num, sf_den, half, ysf, a, b):
    # the scale model update as numba's complex64 loops compute it (the specification of the vectors)
    n_d, n_s = sf_num.shape
    n_half = half.shape[1]
    den = np.zeros(n_s, dtype=np.float32)
    for d in range(n_d):
        for s in range(n_s):
            v = half[d, s] if s < n_half else half[d, n_s - s].conjugate()
            sf_num[d, s] = a * sf_num[d, s] + b * (ysf[s] * v.conjugate())
            den[s] += v.real * v.real + v.imag * v.imag
    for s in range(n_s):
        sf_den[s] = a * sf_den[s] + b * den[s]


@numba.njit
def _num_scalar(sf_num, xsf, out):
    n_d, n_s = xsf.shape
    for s in range(n_s):
        out[s] = 0
    for d in range(n_d):
        for s in range(n_s):
            out[s] += sf_num[d, s] * xsf[d, s]


@pytest.mark.parametrize(("n_d", "n_scales"), [(992, 33), (40, 17), (25, 32), (9, 7)])
def test_scale_kernels_are_numbas_complex_loops(n_d: int, n_scales: int) -> None:
    from adtrack.cf.scale_fast import _scale_blend_kernel, _scale_num_kernel

    rng = np.random.default_rng(n_scales)

    def spec(*shape: int) -> np.ndarray:
        a = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)).astype(np.complex64)
        f = a.reshape(-1).view(np.float32)
        f[rng.integers(0, f.size, max(f.size // 15, 1))] = 0.0
        f[rng.integers(0, f.size, max(f.size // 15, 1))] = -0.0
        return a

    sf_num, half, ysf = spec(n_d, n_scales), spec(n_d, n_scales // 2 + 1), spec(n_scales)
    half.reshape(-1).view(np.float32)[5] = np.inf
    sf_den = np.abs(rng.standard_normal(n_scales)).astype(np.float32)
    a, b = np.float32(0.977), np.float32(0.023)
    want = (sf_num.copy(), sf_den.copy())
    _blend_scalar(*want, half, ysf, a, b)
    got = (sf_num.copy(), sf_den.copy())
    _scale_blend_kernel(*got, half, ysf, a, b)
    assert all(w.tobytes() == g.tobytes() for w, g in zip(want, got, strict=True))
    want_num = np.empty(n_scales, np.complex64)
    got_num = np.empty(n_scales, np.complex64)
    _num_scalar(sf_num, half, want_num)
    _scale_num_kernel(sf_num, half, got_num)
    n_half = half.shape[1]
    assert want_num[:n_half].tobytes() == got_num[:n_half].tobytes()
