"""The optimised per-frame paths against the plain reference implementations of the same maths.

Trackers (BACF, ADTrack in day and night mode): ``fast=True`` (default) and ``fast=False`` must give
the same boxes to 1e-3 px on short real shared sequences. Kernels: the batched fHOG, the OpenCV
area-resize port, the partial-DFT H step and the batched scale sample against their one-at-a-time /
numpy / OpenCV counterparts.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

import adtrack
from adtrack.cf import admm
from adtrack.cf.admm import ADMMSettings, SupportTransform, chain_order, h_step, train_bacf
from adtrack.cf.fourier import rfft2
from adtrack.cf.matmul import cmatmul, cmatmul_batched
from adtrack.cf.sampling import mex_resize, resize_area_uint8
from adtrack.cf.scale_filter import ScaleFilter, ScaleFilterConfig
from adtrack.datasets.loaders import load_otb_sequence
from adtrack.errors import BadFrameError
from adtrack.features.fhog import fhog, fhog_stack

TOL_PX = 1e-3


def _boxes(name: str, frames: list[np.ndarray], init_box: np.ndarray, **overrides) -> np.ndarray:
    tracker = adtrack.create(name, **overrides)
    tracker.init(frames[0], init_box)
    return np.array([tracker.update(f) for f in frames[1:]], dtype=np.float64)


def _frames(shared_sequences: Path, dataset: str, name: str, n: int):
    folder = shared_sequences / dataset / name
    if not folder.is_dir():
        pytest.skip(f"shared sequence {dataset}/{name} missing")
    seq = load_otb_sequence(folder)
    return [seq.frame(i) for i in range(min(n, len(seq)))], seq.init_box


SEQUENCES = [("UAV123_10fps", "wakeboard7", 25), ("UAVDT", "S0601", 25)]


@pytest.mark.parametrize(("dataset", "name", "n"), SEQUENCES)
def test_bacf_fast_equals_plain(shared_sequences: Path, dataset: str, name: str, n: int) -> None:
    frames, box = _frames(shared_sequences, dataset, name, n)
    fast = _boxes("bacf", frames, box, fast=True)
    plain = _boxes("bacf", frames, box, fast=False)
    assert np.abs(fast - plain).max() <= TOL_PX
    assert np.ptp(fast[:, :2], axis=0).max() > 1.0  # the target moved: the comparison is not vacuous


@pytest.mark.parametrize("mode", ["day", "night"])
@pytest.mark.parametrize(("dataset", "name", "n"), SEQUENCES)
def test_adtrack_fast_equals_plain(shared_sequences: Path, dataset: str, name: str, n: int,
                                   mode: str) -> None:
    frames, box = _frames(shared_sequences, dataset, name, n)
    fast = _boxes("adtrack", frames, box, mode=mode, fast=True)
    plain = _boxes("adtrack", frames, box, mode=mode, fast=False)
    assert np.abs(fast - plain).max() <= TOL_PX
    assert np.ptp(fast[:, :2], axis=0).max() > 1.0


def test_fhog_stack_equals_per_image() -> None:
    rng = np.random.default_rng(3)
    # the stack's per-pixel stages run on the images side by side: every bit as one image at a time,
    # also for images 2 or 3 pixels wide (all border columns) and a scale filter's 33 samples
    for shape, cell in [((4, 37, 29, 3), 4), ((3, 30, 30, 1), 3), ((2, 9, 13, 3), 4), ((33, 32, 16, 3), 4),
                        ((5, 8, 2, 3), 1), ((3, 6, 3, 1), 2), ((2, 12, 12, 2), 4),
                        # too wide for side by side: one at a time
                        ((3, 12, 700, 3), 4), ((3, 10, 70, 1), 4)]:
        stack = rng.integers(0, 256, shape, dtype=np.uint8)
        stack[0, :, :2] = 7  # flat borders: zero gradients, ties between channels
        expected = np.stack([fhog(img, cell_size=cell) for img in stack])
        assert fhog_stack(stack, cell).tobytes() == expected.tobytes()
        assert fhog_stack(stack.astype(np.float32), cell).tobytes() == expected.tobytes()
    with pytest.raises(BadFrameError):
        fhog_stack(np.zeros((2, 8, 8), np.uint8))


def test_area_resize_is_bit_identical_to_opencv() -> None:
    rng = np.random.default_rng(4)
    tested = 0
    for _ in range(400):
        sh, sw = (int(v) for v in rng.integers(2, 120, 2))
        dh, dw = int(rng.integers(1, sh + 1)), int(rng.integers(1, sw + 1))
        cn = int(rng.choice([1, 3]))
        src = rng.integers(0, 256, (sh, sw, cn), dtype=np.uint8)
        got = resize_area_uint8(src, (dh, dw))
        if got is None:  # integer factors: OpenCV's other path
            continue
        ref = cv2.resize(src, (dw, dh), interpolation=cv2.INTER_AREA).reshape(dh, dw, cn)
        np.testing.assert_array_equal(got, ref, err_msg=f"{sh}x{sw}x{cn} -> {dh}x{dw}")
        tested += 1
    assert tested > 300
    # strided (cropped) input, and the zoom / integer cases that stay with OpenCV
    frame = rng.integers(0, 256, (90, 120, 3), dtype=np.uint8)
    view = frame[10:73, 5:70]
    np.testing.assert_array_equal(mex_resize(view, (50, 41), fast=True), mex_resize(view, (50, 41)))
    assert resize_area_uint8(frame, (45, 60)) is None and resize_area_uint8(frame, (100, 100)) is None


@pytest.mark.parametrize(("size", "support"), [((34, 34), (12, 3)), ((15, 13), (4, 7)), ((10, 10), (12, 3))])
def test_support_transform_equals_h_step(size: tuple[int, int], support: tuple[int, int]) -> None:
    rng = np.random.default_rng(5)
    q = rfft2(rng.standard_normal(size + (3,)))
    T, mu, lam = float(size[0] * size[1]), 10.0, 0.01
    expected = h_step(q / mu, np.zeros_like(q), mu, T, lam, size, support, half=True)
    got = SupportTransform(size, support, np.complex128)(q, T / (mu * T + lam))
    np.testing.assert_allclose(got, expected, atol=1e-12 * np.abs(expected).max())
    got32 = SupportTransform(size, support)(q.astype(np.complex64), T / (mu * T + lam))
    np.testing.assert_allclose(got32, expected, atol=1e-5 * np.abs(expected).max())


@pytest.mark.parametrize(("size", "support", "channels"), [((40, 40), (13, 4), 42), ((34, 30), (12, 3), 31),
                                                           ((15, 13), (4, 7), 1), ((20, 20), (8, 8), 9),
                                                           ((40, 40), (40, 1), 42), ((41, 37), (30, 2), 13)])
def test_support_transform_columns_order_equals_its_four_products(
        size: tuple[int, int], support: tuple[int, int], channels: int) -> None:
    # columns first: t = inv_x q[r] per row, h = Re(inv_y t) * factor, c = fwd_y h, out = fwd_x c[r]
    # per row; the compiled chain has the bits of those four products, signed zeros included, in
    # the standard layout and in its own (W', H, C) one
    rng = np.random.default_rng(9)
    q = rfft2(rng.standard_normal(size + (channels,))).astype(np.complex64)
    if channels > 1:
        q[..., -1] = 0
    q[0, 0, 0] = -0.0
    tr = SupportTransform(size, support, order="columns")
    assert tr.transposed_layout
    factor = 1.0 / 3.7
    (H, Wh, C), sr, sc = q.shape, tr.inv_y.shape[0], tr.inv_x.shape[0]
    t = cmatmul_batched(tr.inv_x, q)
    h = cmatmul(tr.inv_y, t.reshape(H, sc * C)).reshape(sr, sc, C)
    h.imag = 0.0
    h *= factor
    c = cmatmul(tr.fwd_y, h.reshape(sr, sc * C)).reshape(H, sc, C)
    expected = cmatmul_batched(tr.fwd_x, c)
    assert tr(q, factor).tobytes() == expected.tobytes()
    q_t = np.ascontiguousarray(q.transpose(1, 0, 2))
    out_t = tr.transposed(q_t, factor, np.empty((Wh, H, C), np.complex64))
    assert np.ascontiguousarray(out_t.transpose(1, 0, 2)).tobytes() == expected.tobytes()
    rows = SupportTransform(size, support)(q, factor)  # the other order: other rounding, same values
    np.testing.assert_allclose(expected, rows, rtol=0, atol=2e-6 * np.abs(rows).max())
    with pytest.raises(ValueError):
        SupportTransform(size, support).transposed(q, factor, np.empty_like(q))


def test_chain_order_takes_columns_for_tall_supports() -> None:
    assert chain_order((13, 4)) == chain_order((10, 6)) == "columns"
    assert chain_order((8, 7)) == chain_order((8, 8)) == chain_order((4, 13)) == "rows"
    assert SupportTransform((40, 40), (13, 4), order="auto").order == "columns"
    with pytest.raises(ValueError):
        SupportTransform((40, 40), (13, 4), order="diagonal")


def test_g_and_q_step_fm_in_the_columns_layout_has_the_same_bits() -> None:
    # h, h_other and q held as (W', H, C): the same values per frequency, bit for bit
    rng = np.random.default_rng(10)
    shape = (12, 7, 42)

    def spec(*s: int) -> np.ndarray:
        return (rng.standard_normal(s) + 1j * rng.standard_normal(s)).astype(np.complex64)

    xf, h_f, l_f, h_other, g_prev = (spec(*shape) for _ in range(5))
    yf = spec(*shape[:2])
    s_xx = admm.sum_xx_c64(xf)

    def t(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a.transpose(1, 0, 2))

    g0, q0, l0 = g_prev.copy(), np.empty_like(xf), l_f.copy()
    admm.g_and_q_step_fm(xf, yf, h_f, l0, s_xx, 10.0, 84.0, 0.3, h_other, g0, q0, False, 1.0, False)
    g1, q1, l1 = g_prev.copy(), np.empty((7, 12, 42), np.complex64), l_f.copy()
    admm.g_and_q_step_fm(xf, yf, t(h_f), l1, s_xx, 10.0, 84.0, 0.3, t(h_other), g1, q1, False, 1.0, False,
                         hq_transposed=True)
    assert g1.tobytes() == g0.tobytes() and l1.tobytes() == l0.tobytes() and q1.tobytes() == t(q0).tobytes()
    with pytest.raises(ValueError):  # the standard layout where the transposed one is declared
        admm.g_and_q_step_fm(xf, yf, h_f, l1, s_xx, 10.0, 84.0, 0.3, h_other, g1, q0, hq_transposed=True)


def test_train_bacf_fast_equals_plain() -> None:
    rng = np.random.default_rng(6)
    x = rng.standard_normal((20, 22, 5)).astype(np.float32)
    y = np.exp(-0.5 * ((np.arange(20)[:, None] - 10.0) ** 2 + (np.arange(22)[None, :] - 11.0) ** 2) / 4.0)
    xf, yf = rfft2(x).astype(np.complex64), rfft2(y).astype(np.complex64)
    fast = train_bacf(xf, yf, (20, 22), (6, 5), ADMMSettings(iterations=3), fast=True)
    plain = train_bacf(xf, yf, (20, 22), (6, 5), ADMMSettings(iterations=3), fast=False)
    np.testing.assert_allclose(fast, plain, atol=1e-4 * np.abs(plain).max())


def test_batched_scale_sample_equals_per_scale() -> None:
    rng = np.random.default_rng(7)
    image = cv2.GaussianBlur(rng.integers(0, 256, (160, 200, 3), dtype=np.uint8), (5, 5), 0)
    args = ((30.0, 22.0), (30.0, 22.0), (120.0, 120.0), image.shape[:2])
    fast = ScaleFilter(ScaleFilterConfig(fast=True), *args)
    plain = ScaleFilter(ScaleFilterConfig(fast=False), *args)
    for pos, scale in [((80.0, 100.0), 1.0), ((20.0, 15.0), 1.3), ((150.0, 190.0), 0.8)]:
        np.testing.assert_array_equal(fast.sample(image, pos, scale), plain.sample(image, pos, scale))


@pytest.mark.parametrize("schedule", ["reference", "paper"])
def test_dual_training_workspace_reuse_and_zero_iterations(schedule: str) -> None:
    from adtrack.cf.dual_admm import DualADMMSettings, train_dual

    rng = np.random.default_rng(8)

    def spectrum(*shape: int) -> np.ndarray:
        return (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)).astype(np.complex64)

    workspace: dict = {}
    for iterations in (0, 1, 3):
        settings = DualADMMSettings(iterations=iterations, iterations_target=max(iterations, 1), eta=180.0,
                                    schedule=schedule)
        for _ in range(2):  # the second call reuses the scratch spectra of the first
            xf, xf_m, yf = spectrum(20, 11, 5), spectrum(20, 11, 5), spectrum(20, 11)
            reused = train_dual(xf, xf_m, yf, (20, 20), (6, 4), settings, workspace=workspace)
            fresh = train_dual(xf, xf_m, yf, (20, 20), (6, 4), settings)
            plain = train_dual(xf, xf_m, yf, (20, 20), (6, 4), settings, fast_path=False)
            for a, b, p in zip(reused, fresh, plain, strict=True):
                np.testing.assert_array_equal(a, b)
                np.testing.assert_allclose(a, p, atol=1e-4 * max(np.abs(p).max(), 1e-6))
    assert len(workspace) == 2


@pytest.mark.parametrize(("size", "support", "channels"), [((40, 40), (9, 11), 42), ((34, 30), (12, 3), 31),
                                                           ((15, 13), (4, 7), 1), ((40, 40), (1, 40), 42),
                                                           ((37, 41), (2, 30), 13)])
def test_support_transform_one_call_equals_its_four_products(size: tuple[int, int], support: tuple[int, int],
                                                              channels: int) -> None:
    # The H step's compiled chain against the four fixed-order products, one call each, and numpy's
    # real part and scaling between them: the same bits, signed zeros included.
    rng = np.random.default_rng(8)
    q = rfft2(rng.standard_normal(size + (channels,))).astype(np.complex64)
    if channels > 1:
        q[..., -1] = 0  # exact zeros all along the chain: the signed zeros must agree too
    q[0, 0, 0] = -0.0
    tr = SupportTransform(size, support)
    factor = 1.0 / 3.7
    got = tr(q, factor, out=np.empty_like(q))
    (H, Wh, C), sr = q.shape, tr.inv_y.shape[0]
    a = cmatmul(tr.inv_y, q.reshape(H, Wh * C)).reshape(sr, Wh, C)
    h = cmatmul_batched(tr.inv_x, a)
    h.imag = 0.0
    h *= factor
    b = cmatmul_batched(tr.fwd_x, h)
    expected = cmatmul(tr.fwd_y, b.reshape(sr, Wh * C)).reshape(H, Wh, C)
    assert got.tobytes() == expected.tobytes()
    assert tr(q, factor).tobytes() == expected.tobytes()  # without a buffer: a new array
    assert np.abs(got).max() > 0
