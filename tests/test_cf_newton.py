"""resp_newton: the numba kernel against a direct numpy transcription, sub-cell accuracy, scale choice."""

from __future__ import annotations

import numpy as np
import pytest

from adtrack.cf import centered_offsets, fft2, gaussian_label_2d, grid_argmax, resp_newton, shift_sample


def _reference_newton(response: np.ndarray, responsef: np.ndarray, iterations: int
                      ) -> tuple[float, float, int]:
    """Plain numpy transcription of resp_newton.m (matrix products per scale)."""
    h, w, n = response.shape
    ky = centered_offsets(h)[None, :]
    kx = centered_offsets(w)[:, None]
    out = []
    for s in range(n):
        r = response[:, :, s]
        R = responsef[:, :, s].astype(np.complex128)
        idx = np.argmax(r.ravel(order="F"))
        row, col = idx % h, idx // h
        y0 = 2 * np.pi * (np.mod(row + (h - 1) // 2, h) - (h - 1) // 2) / h
        x0 = 2 * np.pi * (np.mod(col + (w - 1) // 2, w) - (w - 1) // 2) / w
        y, x = y0, x0
        ey, ex = np.exp(1j * ky * y), np.exp(1j * kx * x)
        for _ in range(iterations):
            y_resp = ey @ R
            resp_x = R @ ex
            grad_y = -np.imag((ky * ey) @ resp_x)[0, 0]
            grad_x = -np.imag(y_resp @ (kx * ex))[0, 0]
            ival = 1j * (ey @ resp_x)
            h_yy = np.real(-(ky**2 * ey) @ resp_x + ival)[0, 0]
            h_xx = np.real(-y_resp @ (kx**2 * ex) + ival)[0, 0]
            h_xy = np.real(-(ky * ey) @ (R @ (kx * ex)))[0, 0]
            det = h_yy * h_xx - h_xy * h_xy
            y = y - (h_xx * grad_y - h_xy * grad_x) / det
            x = x - (h_yy * grad_x - h_xy * grad_y) / det
            ey, ex = np.exp(1j * ky * y), np.exp(1j * kx * x)
        score = np.real(ey @ R @ ex)[0, 0] / (h * w)
        if score < r.max():
            score, y, x = r.max(), y0, x0
        out.append((score, y, x))
    sind = int(np.argmax([o[0] for o in out]))
    _, y, x = out[sind]
    def wrap(v: float, n: int) -> float:
        return ((v + np.pi) % (2 * np.pi) - np.pi) / (2 * np.pi) * n

    return wrap(y, h), wrap(x, w), sind


def _shifted_peaks(size: tuple[int, int], shifts: list[tuple[float, float]], amps: list[float]):
    ky, kx = centered_offsets(size[0]), centered_offsets(size[1])
    base = fft2(gaussian_label_2d(size, 2.0))
    fs = []
    for (dy, dx), a in zip(shifts, amps, strict=True):
        # shift_sample with +s moves the content by -s: put the peak at (dy, dx)
        fs.append(a * shift_sample(base, (-2 * np.pi * dy / size[0], -2 * np.pi * dx / size[1]), ky, kx))
    responsef = np.stack(fs, axis=2)
    response = np.real(np.fft.ifft2(responsef, axes=(0, 1)))
    return response, responsef


def test_grid_argmax_is_column_major_first() -> None:
    r = np.zeros((4, 5, 1))
    r[2, 1, 0] = r[1, 3, 0] = 1.0  # tie: MATLAB's max picks column 1 first
    rows, cols, vals = grid_argmax(r)
    assert (rows[0], cols[0], vals[0]) == (2, 1, 1.0)


@pytest.mark.parametrize("iterations", [5, 50])
def test_kernel_matches_numpy_transcription(iterations: int) -> None:
    rng = np.random.default_rng(3)
    response, responsef = _shifted_peaks((20, 24), [(3.3, -2.6), (-1.2, 4.7), (0.4, 0.2)], [1.0, 1.05, 0.9])
    response = response + 0.01 * rng.standard_normal(response.shape)
    responsef = np.fft.fft2(response, axes=(0, 1))
    ref = _reference_newton(response, responsef, iterations)
    got = resp_newton(response, responsef, iterations)
    assert got.scale_index == ref[2]
    assert got.row == pytest.approx(ref[0], abs=1e-6) and got.col == pytest.approx(ref[1], abs=1e-6)


def test_subcell_peak_and_best_scale() -> None:
    response, responsef = _shifted_peaks((40, 40), [(2.3, -5.6), (-3.25, 1.4)], [1.0, 1.2])
    peak = resp_newton(response, responsef, 50)
    assert peak.scale_index == 1
    assert peak.row == pytest.approx(-3.25, abs=0.05) and peak.col == pytest.approx(1.4, abs=0.05)
    assert peak.score >= response[:, :, 1].max()
    single = resp_newton(response[:, :, 0], responsef[:, :, 0], 5)
    assert single.scale_index == 0
    assert single.row == pytest.approx(2.3, abs=0.05) and single.col == pytest.approx(-5.6, abs=0.05)


def test_zero_iterations_gives_grid_peak() -> None:
    response, responsef = _shifted_peaks((16, 16), [(3.0, -2.0)], [1.0])
    peak = resp_newton(response, responsef, 0)
    assert (peak.row, peak.col) == pytest.approx((3.0, -2.0), abs=1e-9)


def test_half_spectra_give_the_same_peak_bit_for_bit() -> None:
    """``half=True`` expands the rfft2 half inside the kernel: the very same Peak as the full input."""
    from adtrack.cf import half_to_full
    from adtrack.cf.fourier import irfft2, rfft2

    rng = np.random.default_rng(4)
    for h, w in ((12, 10), (9, 7), (46, 46)):
        resp = rng.standard_normal((h, w, 3)).astype(np.float32)
        resp[h // 3, w // 4, 1] += 8.0
        half = rfft2(resp).astype(np.complex64)
        response = irfft2(half, (h, w))
        a = resp_newton(response, half_to_full(half, w), 50)
        b = resp_newton(response, half, 50, half=True)
        assert (a.row, a.col, a.scale_index, a.score) == (b.row, b.col, b.scale_index, b.score)
        assert np.array_equal(a.scale_scores, b.scale_scores)


def _scalar_newton(rf, ky, kx, init_y, init_x, iterations, tol):  # pragma: no cover - numba
    """The kernel's maths with each sum as one scalar loop (the order the reference's mtimesx uses)."""
    n_s, h, w = rf.shape
    pos_y, pos_x, final = init_y.copy(), init_x.copy(), np.empty(n_s)
    ey = np.empty(h, dtype=np.complex128)
    ex = np.empty(w, dtype=np.complex128)
    kex = np.empty(w, dtype=np.complex128)
    y_resp = np.empty(w, dtype=np.complex128)
    for s in range(n_s):
        y, x = pos_y[s], pos_x[s]
        for i in range(h):
            ey[i] = np.exp(1j * ky[i] * y)
        for j in range(w):
            ex[j] = np.exp(1j * kx[j] * x)
        for _ in range(iterations):
            for j in range(w):
                kex[j] = kx[j] * ex[j]
                acc = 0j
                for i in range(h):
                    acc += ey[i] * rf[s, i, j]
                y_resp[j] = acc
            gy, f, hyy, hxy = 0j, 0j, 0j, 0j
            for i in range(h):
                rx, rkx = 0j, 0j
                for j in range(w):
                    rx += rf[s, i, j] * ex[j]
                    rkx += rf[s, i, j] * kex[j]
                kye = ky[i] * ey[i]
                gy += kye * rx
                f += ey[i] * rx
                hyy += (ky[i] * ky[i] * ey[i]) * rx
                hxy += kye * rkx
            gx, hxx = 0j, 0j
            for j in range(w):
                gx += y_resp[j] * kex[j]
                hxx += y_resp[j] * (kx[j] * kx[j] * ex[j])
            ival = 1j * f
            grad_y, grad_x = -gy.imag, -gx.imag
            h_yy, h_xx, h_xy = (-hyy + ival).real, (-hxx + ival).real, (-hxy).real
            det = h_yy * h_xx - h_xy * h_xy
            step_y = (h_xx * grad_y - h_xy * grad_x) / det
            step_x = (h_yy * grad_x - h_xy * grad_y) / det
            y, x = y - step_y, x - step_x
            for i in range(h):
                ey[i] = np.exp(1j * ky[i] * y)
            for j in range(w):
                ex[j] = np.exp(1j * kx[j] * x)
            if tol > 0 and abs(step_y) < tol and abs(step_x) < tol:
                break
        for j in range(w):
            acc = 0j
            for i in range(h):
                acc += ey[i] * rf[s, i, j]
            y_resp[j] = acc
        f = 0j
        for j in range(w):
            f += y_resp[j] * ex[j]
        final[s], pos_y[s], pos_x[s] = f.real, y, x
    return pos_y, pos_x, final


@pytest.mark.parametrize(("size", "iterations", "tol"), [((50, 50), 50, 1e-10), ((23, 17), 50, 0.0),
                                                         ((7, 30), 5, 0.0), ((3, 4), 50, 1e-10)])
def test_vectorised_kernel_has_the_scalar_loops_bits(
    size: tuple[int, int], iterations: int, tol: float
) -> None:
    """The kernel reorders its loops (output index innermost) without changing any sum's order."""
    import numba

    from adtrack.cf.newton import _newton_kernel

    scalar = numba.njit(error_model="numpy")(_scalar_newton)
    rng = np.random.default_rng(sum(size))
    h, w = size
    response = 0.02 * rng.standard_normal((5, h, w))
    response[:, 1, 2] += 1.0
    rf = np.fft.fft2(response, axes=(1, 2))
    ky, kx = centered_offsets(h).astype(np.float64), centered_offsets(w).astype(np.float64)
    y0, x0 = 0.3 * rng.standard_normal(5), 0.3 * rng.standard_normal(5)
    got = _newton_kernel(rf, ky, kx, y0, x0, iterations, tol)
    want = scalar(rf, ky, kx, y0, x0, iterations, tol)
    for a, b in zip(got, want, strict=True):
        assert np.array_equal(a.view(np.uint64), b.view(np.uint64))


def _numpy_peak(response: np.ndarray, rf: np.ndarray, iterations: int, tol: float):
    """resp_newton's selection in numpy around the Newton kernel (what the fused kernel replaces)."""
    from adtrack.cf.newton import _newton_kernel

    h, w, _ = response.shape
    ky, kx = centered_offsets(h).astype(np.float64), centered_offsets(w).astype(np.float64)
    rows, cols, init_max = grid_argmax(response)
    init_y = 2.0 * np.pi * (np.mod(rows + (h - 1) // 2, h) - (h - 1) // 2) / h
    init_x = 2.0 * np.pi * (np.mod(cols + (w - 1) // 2, w) - (w - 1) // 2) / w
    pos_y, pos_x, final = _newton_kernel(rf, ky, kx, init_y, init_x, iterations, tol)
    final = final / (h * w)
    revert = (final < init_max) | ~np.isfinite(final)
    final = np.where(revert, init_max, final)
    pos_y, pos_x = np.where(revert, init_y, pos_y), np.where(revert, init_x, pos_x)
    sind = int(np.argmax(final))
    row = (np.mod(pos_y[sind] + np.pi, 2 * np.pi) - np.pi) / (2 * np.pi) * h
    col = (np.mod(pos_x[sind] + np.pi, 2 * np.pi) - np.pi) / (2 * np.pi) * w
    return row, col, sind, final


@pytest.mark.parametrize("case", ["plain", "ties", "nan"])
def test_fused_peak_selection_equals_the_numpy_one(case: str) -> None:
    rng = np.random.default_rng(7)
    response = 0.05 * rng.standard_normal((17, 22, 4))
    response[3, 5, :] += 1.0
    if case == "ties":
        response[:, :, 1] = 0.25
        response[2, 9, 2] = response[11, 4, 2] = 2.0
    if case == "nan":
        response[4, 0, 3] = np.nan
    responsef = np.fft.fft2(response, axes=(0, 1))
    rf = np.ascontiguousarray(np.moveaxis(responsef, 2, 0))
    with np.errstate(invalid="ignore"):
        want = _numpy_peak(response, rf, 50, 1e-10)
        got = resp_newton(response, responsef, 50, tol=1e-10)
    assert got.scale_index == want[2]
    assert np.float64(got.row).tobytes() == np.float64(want[0]).tobytes()
    assert np.float64(got.col).tobytes() == np.float64(want[1]).tobytes()
    np.testing.assert_array_equal(got.scale_scores, want[3])
