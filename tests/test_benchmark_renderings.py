"""The night renderings of benchmarks/accuracy.py (another camera, a street-lit night) are the same
bits on every CPU, so the scores on them are too: pinned digests of the renderings (before the JPEG
round trip, libjpeg-turbo's) recorded on an AMD EPYC, and the exact gamma encoding."""

from __future__ import annotations

import hashlib
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from adtrack import synthetic

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "accuracy.py"


@pytest.fixture(scope="module")
def accuracy():
    spec = importlib.util.spec_from_file_location("adtrack_benchmark_accuracy", _PATH)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def _digest(img: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(img).tobytes()).hexdigest()[:20]


def test_renderings_equal_the_pinned_digests(accuracy) -> None:
    frame = synthetic.make_sequence(night=False, n_frames=1).frame(0)
    assert _digest(accuracy.night_isp_raw(frame, 3)) == "170f98b1aad8244860e2"
    assert _digest(accuracy.night_lights_raw(frame, 7, 2)) == "00a4f0cf5d9366dfb720"


@pytest.mark.parametrize("gamma", [2.2, 2.4])
def test_gamma_encoding_is_exact(accuracy, gamma: float) -> None:
    rng = np.random.default_rng(0)
    v = np.concatenate([rng.random(200_000, dtype=np.float32), rng.random(1000, dtype=np.float32) * 1e-4,
                        np.array([0.0, 1.0, 1e-7, 1e-6], np.float32)])
    thresholds = np.array([math.pow((k - 0.5) / 255.0, gamma) for k in range(1, 256)])
    want = np.searchsorted(thresholds, v.astype(np.float64), side="right")
    got = accuracy._encode(v, gamma)
    assert got.dtype == np.uint8 and np.array_equal(got, want)
    # and it is the rounding of 255 v^(1/gamma) everywhere except at a few near-ties
    approx = np.round(255.0 * v.astype(np.float64) ** (1.0 / gamma))
    assert np.mean(approx != got) < 1e-4
