"""How much white sensor noise a frame carries: Immerkær's fast estimate (CVIU 1996).

The frame is filtered with the difference of two Laplacians ``[[1, -2, 1], [-2, 4, -2], [1, -2, 1]]``,
which cancels smooth image structure (to second order) and keeps pixel-independent noise; the noise
standard deviation is ``sqrt(pi / 2) / (6 (W - 2) (H - 2)) * sum |response|``. Noise that a codec or
an ISP has already smoothed (correlated over a few pixels) barely registers, and that is the point:
it is the noise a small smoothing filter can remove. Integer sums, so the figure is the same on every
CPU.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import BadFrameError
from .jit import njit


def noise_sigma_and_mean(frame: np.ndarray) -> tuple[float, float]:
    """Immerkær's noise standard deviation and the mean intensity of a uint8 HxW or HxWxC frame, both
    in grey levels (channels pooled)."""
    f = np.asarray(frame)
    if f.ndim == 2:
        f = f[:, :, None]
    if f.dtype != np.uint8 or f.ndim != 3 or f.shape[0] < 3 or f.shape[1] < 3:
        raise BadFrameError(f"noise estimate needs a uint8 HxW(xC) frame of at least 3x3, got {f.dtype} "
                            f"{f.shape}")
    abs_sum, total = _laplacian_sums(np.ascontiguousarray(f))
    h, w, c = f.shape
    sigma = math.sqrt(math.pi / 2.0) * float(abs_sum) / (6.0 * (w - 2) * (h - 2) * c)
    return sigma, float(total) / (h * w * c)


def noise_to_signal(frame: np.ndarray) -> float:
    """Immerkær's noise sigma over the mean intensity (0 for a black frame)."""
    sigma, mean = noise_sigma_and_mean(frame)
    return sigma / mean if mean > 0 else 0.0


@njit(inline="always")
def _second_difference(f, i, j, k):  # pragma: no cover - numba
    return np.int32(f[i, j - 1, k]) - 2 * np.int32(f[i, j, k]) + np.int32(f[i, j + 1, k])


@njit
def _laplacian_sums(f):  # pragma: no cover - numba
    h, w, ch = f.shape
    abs_sum = np.int64(0)
    total = np.int64(0)
    for i in range(h):
        for j in range(w):
            for k in range(ch):
                total += f[i, j, k]
    for i in range(1, h - 1):
        for j in range(1, w - 1):
            for k in range(ch):
                # the mask is the outer product of [1, -2, 1] with itself
                r = _second_difference(f, i - 1, j, k) - 2 * _second_difference(f, i, j, k) \
                    + _second_difference(f, i + 1, j, k)
                abs_sum += r if r >= 0 else -r
    return abs_sum, total
