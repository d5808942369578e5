"""MATLAB hann, BACF / ADTrack windows, Gaussian labels peaked at index 0."""

from __future__ import annotations

import numpy as np
import pytest

from adtrack.cf import centered_offsets, gaussian_label_2d, hann, hann2d, scale_label_1d, trimmed_hann2d


def test_hann_matches_matlab_values() -> None:
    np.testing.assert_allclose(hann(5), [0, 0.5, 1, 0.5, 0], atol=1e-15)
    np.testing.assert_allclose(hann(4), [0, 0.75, 0.75, 0], atol=1e-15)
    assert hann(1).tolist() == [1.0]
    w = hann(33)
    np.testing.assert_array_equal(w, w[::-1])
    assert w[16] == 1.0 and w[0] == 0.0
    with pytest.raises(ValueError):
        hann(0)


def test_windows_2d() -> None:
    w = hann2d((6, 8))
    assert w.dtype == np.float32 and w.shape == (6, 8)
    np.testing.assert_allclose(w, np.outer(hann(6), hann(8)), rtol=1e-6)
    t = trimmed_hann2d((40, 40))
    assert t.shape == (40, 40) and t.min() > 0
    np.testing.assert_allclose(t, np.outer(hann(42), hann(42))[1:-1, 1:-1], rtol=1e-6)


def test_centered_offsets() -> None:
    np.testing.assert_array_equal(centered_offsets(40), list(range(0, 21)) + list(range(-19, 0)))
    np.testing.assert_array_equal(centered_offsets(5), [0, 1, 2, -2, -1])


def test_gaussian_label_peak_and_symmetry() -> None:
    y = gaussian_label_2d((40, 50), 2.5)
    assert y.shape == (40, 50)
    assert np.unravel_index(np.argmax(y), y.shape) == (0, 0) and y[0, 0] == 1.0
    assert y[1, 0] == pytest.approx(np.exp(-0.5 / 2.5**2))
    assert y[-1, 0] == pytest.approx(y[1, 0]) and y[0, -1] == pytest.approx(y[0, 1])
    with pytest.raises(ValueError):
        gaussian_label_2d((4, 4), 0.0)


def test_scale_label_peak_in_middle() -> None:
    ys = scale_label_1d(33, np.sqrt(33) * 0.5)
    assert int(np.argmax(ys)) == 16 and ys[16] == 1.0
    assert ys[15] == pytest.approx(np.exp(-0.5 / (33 * 0.25)))
