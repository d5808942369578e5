"""Accuracy and speed of AllDay (and its ablations), ADTrack, AutoTrack, BACF and OpenCV CSRT on the
shared annotated sequences, by day and on night renderings (:func:`adtrack.synthetic.low_light` at
several darkness and noise levels, and another camera model, :func:`night_isp`).

Prints DP@20px / AUC / FPS per sequence and the means over sequences (OTB MATLAB toolkit
convention, :mod:`adtrack.evaluation.metrics`). Trackers run single-threaded; frame decoding and the
night rendering stay outside the timed region.

Examples::

    ADTRACK_SHARED=/work/shared .venv/bin/python benchmarks/accuracy.py
    .venv/bin/python benchmarks/accuracy.py --trackers adtrack,adtrack_aed --conditions night \\
        --sequences wakeboard7,S0601 --max-frames 50
    .venv/bin/python benchmarks/accuracy.py --trackers adtrack --set adtrack:schedule=paper
"""

from __future__ import annotations

import argparse
import ast
import math
import os
import sys
import time
from collections.abc import Sequence as Seq
from dataclasses import dataclass
from functools import lru_cache

# numba refuses a changed NUMBA_NUM_THREADS once its threads run, so only set it before the import
if "numba" not in sys.modules:
    for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_name, "1")

import numpy as np  # noqa: E402

import adtrack  # noqa: E402
from adtrack.cf import libm  # noqa: E402
from adtrack.datasets.loaders import shared_sequences  # noqa: E402
from adtrack.datasets.sequence import Sequence  # noqa: E402
from adtrack.evaluation.metrics import SequenceScore, aggregate, evaluate_sequence  # noqa: E402
from adtrack.evaluation.runner import single_threaded  # noqa: E402
from adtrack.synthetic import low_light  # noqa: E402

DEFAULT_TRACKERS = ("allday", "adtrack", "autotrack", "bacf", "opencv_csrt",
                    "allday_no_denoise", "allday_no_guard", "allday_skip", "allday_night_nocn",
                    "allday_denoise2", "allday_altm")
ALIASES = {"csrt": "opencv_csrt"}


@dataclass
class Run:
    tracker: str
    condition: str
    score: SequenceScore
    mode: str | None


def parse_sets(items: Seq[str]) -> dict[str, dict[str, object]]:
    """``tracker:key=value`` overrides; values are Python literals when they parse, else strings."""
    out: dict[str, dict[str, object]] = {}
    for item in items:
        try:
            name, assignment = item.split(":", 1)
            key, raw = assignment.split("=", 1)
        except ValueError:
            raise SystemExit(f"--set expects tracker:key=value, got {item!r}") from None
        try:
            value: object = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            value = raw
        out.setdefault(ALIASES.get(name, name), {})[key] = value
    return out


def run_tracker(name: str, seq: Sequence, frames: list[np.ndarray], overrides: dict[str, object]
                ) -> tuple[np.ndarray, float, str | None]:
    """Boxes (0-based), tracker seconds (init + updates) and the decided mode, if any."""
    tracker = adtrack.create(name, **overrides)
    boxes = np.empty((len(frames), 4))
    boxes[0] = seq.init_box
    with single_threaded():
        t0 = time.perf_counter()
        tracker.init(frames[0], seq.init_box)
        for i in range(1, len(frames)):
            boxes[i] = tracker.update(frames[i])
        seconds = time.perf_counter() - t0
    return boxes, seconds, getattr(tracker, "mode", None)


# night renderings: synthetic.low_light at several darkness / noise levels, and "night_isp", a camera
# model unlike low_light (auto gain, spatially correlated noise, cold cast, JPEG), for validation
NIGHT_RENDERINGS: dict[str, dict[str, float]] = {
    "night": {},  # LowLightConfig defaults
    "night_dark": {"exposure": 0.015},  # darker: ~2.3x less light, more relative shot noise
    "night_noisy": {"full_well": 1500.0, "read_noise": 0.006},  # a small sensor: 4x shot, 2.4x read noise
}
CONDITIONS = ("day", *NIGHT_RENDERINGS, "night_isp", "night_lights")


# The renderings below use only operations with the same bits on every CPU (numpy's float power and
# exp are SVML on AVX-512 CPUs, OpenCV's float blur picks SIMD code per CPU): powers of the 256 pixel
# values and the Gaussians' 1-D factors by the C library, IEEE arithmetic elsewhere, scipy's blur,
# and the gamma encoding by thresholds; so the scores on them are the same on every machine.


@lru_cache(maxsize=4)
def _decode_lut(gamma: float) -> np.ndarray:
    """``(v / 255) ** gamma`` for the 256 values of ``v`` (float32)."""
    return np.array([math.pow(v / 255.0, gamma) for v in range(256)]).astype(np.float32)


@lru_cache(maxsize=4)
def _encode_tables(gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Per bin of float32 bit patterns (the top 19 bits, relative width 2^-10): the number of
    thresholds at or below the bin's start, and the one threshold inside it (inf if none); the
    thresholds are at least 0.8% apart, so a bin holds one at most."""
    thresholds = np.array([math.pow((k - 0.5) / 255.0, gamma) for k in range(1, 256)])
    n_bins = (int(np.float32(1.0).view(np.uint32)) >> 13) + 2
    starts = (np.arange(n_bins + 1, dtype=np.uint32) << 13).view(np.float32).astype(np.float64)
    count = np.searchsorted(thresholds, starts, side="right")
    if np.any(np.diff(count) > 1):
        raise AssertionError("two gamma thresholds in one bin")
    inner = np.full(n_bins, np.inf)
    has = np.flatnonzero(np.diff(count) == 1)  # a threshold in (start_b, start_b+1]
    inner[has] = thresholds[count[has]]
    return count[:-1].astype(np.uint8), inner


def _encode(v: np.ndarray, gamma: float) -> np.ndarray:
    """``round(255 v ** (1 / gamma))`` of linear float32 values ``v`` in [0, 1], as uint8: the number
    of the 255 thresholds ``((k - 1/2) / 255) ** gamma`` at or below ``v`` (exact, by two lookups)."""
    count, inner = _encode_tables(gamma)
    bins = np.ascontiguousarray(v, dtype=np.float32).view(np.uint32) >> 13
    return count[bins] + (v >= inner[bins])


def _jpeg(rgb: np.ndarray, quality: int) -> np.ndarray:
    import cv2  # libjpeg-turbo's integer DCTs: the same bytes on every CPU

    ok, buf = cv2.imencode(".jpg", rgb[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, quality])
    return np.ascontiguousarray(cv2.imdecode(buf, cv2.IMREAD_COLOR)[:, :, ::-1])


def night_isp(frame: np.ndarray, seed: int = 0) -> np.ndarray:
    """Another night camera: exposure cut to 4%, noise (shot + read) blurred by demosaicing/ISP
    denoising (correlated over ~2 px), auto gain x1.5, a cold (LED/moonlight) cast, gamma 2.4, then JPEG
    quality 75. Deterministic for ``seed``; not :func:`adtrack.synthetic.low_light`'s model."""
    return _jpeg(night_isp_raw(frame, seed), 75)


def night_isp_raw(frame: np.ndarray, seed: int = 0) -> np.ndarray:
    """:func:`night_isp` before the JPEG round trip."""
    from scipy.ndimage import gaussian_filter

    rng = np.random.default_rng([seed, 7])
    lin = _decode_lut(2.4)[frame] * np.float32(0.04)
    lin *= np.array([0.8, 1.0, 1.2], np.float32)
    sigma = np.sqrt(lin / np.float32(3000.0) + np.float32(0.004) ** 2)
    noise = rng.standard_normal(lin.shape, dtype=np.float32)
    # correlated, std restored roughly; "mirror" is OpenCV's default border (reflect-101)
    noise = gaussian_filter(noise, (1.0, 1.0, 0.0), mode="mirror") * np.float32(2.0)
    chroma = gaussian_filter(rng.standard_normal(lin.shape[:2], dtype=np.float32), 3.0, mode="mirror")
    v = np.clip((lin + sigma * noise + np.float32(0.002) * chroma[:, :, None]) * np.float32(1.5), 0, 1)
    return _encode(v, 2.4)


def night_lights(frame: np.ndarray, index: int, seed: int = 0) -> np.ndarray:
    """A street-lit night: a dim blue ambient light (0.4% of the day's) plus four warm (sodium) pools
    of light, Gaussian, a quarter of the frame height wide, at 3-15% of the day's light, drifting
    slowly across the frame as a moving camera sees them, so a target crosses light and shadow; then
    shot and read noise, gamma 2.2 and JPEG quality 80. The pools depend on ``seed`` (one layout per
    sequence), the noise on ``index``. Not :func:`adtrack.synthetic.low_light`'s model."""
    return _jpeg(night_lights_raw(frame, index, seed), 80)


def night_lights_raw(frame: np.ndarray, index: int, seed: int = 0) -> np.ndarray:
    """:func:`night_lights` before the JPEG round trip."""
    h, w = frame.shape[:2]
    layout = np.random.default_rng([seed, 11])
    centres = layout.random((4, 2)) * np.array([h, w])
    drift = (layout.random((4, 2)) - 0.5) * np.array([h, w]) * 0.004  # pixels per frame
    strength = 0.03 + 0.12 * layout.random(4)
    two_r2 = 2.0 * (h / 4.0) ** 2
    light = np.zeros((h, w))
    for (cy, cx), (dy, dx), k in zip(centres, drift, strength, strict=True):
        py, px = (cy + dy * index) % h, (cx + dx * index) % w
        # exp(-(dy^2 + dx^2) / 2r^2) as the product of its two 1-D factors
        dy2, dx2 = (np.arange(h) - py) ** 2, (np.arange(w) - px) ** 2
        gy, gx = libm.exp(-dy2 / two_r2), libm.exp(-dx2 / two_r2)
        light += k * np.outer(gy, gx)
    illum = light.astype(np.float32)[:, :, None] * np.array([1.0, 0.72, 0.4], np.float32)
    illum += np.array([0.003, 0.004, 0.006], np.float32)
    lin = _decode_lut(2.2)[frame] * illum
    rng = np.random.default_rng([seed, index, 13])
    sigma = np.sqrt(lin / np.float32(4000.0) + np.float32(0.003) ** 2)
    v = np.clip(lin + sigma * rng.standard_normal(lin.shape, dtype=np.float32), 0, 1)
    return _encode(v, 2.2)


def _frames(seq: Sequence, n: int, condition: str) -> list[np.ndarray]:
    frames = [seq.frame(i) for i in range(n)]
    if condition in NIGHT_RENDERINGS:
        frames = [low_light(f, seed=i, **NIGHT_RENDERINGS[condition]) for i, f in enumerate(frames)]
    elif condition == "night_isp":
        frames = [night_isp(f, seed=i) for i, f in enumerate(frames)]
    elif condition == "night_lights":
        frames = [night_lights(f, i) for i, f in enumerate(frames)]
    return frames


def _print_table(runs: list[Run], trackers: list[str], conditions: list[str]) -> None:
    for condition in conditions:
        print(f"\n== {condition} ==")
        print(f"{'tracker':<16}{'sequence':<28}{'mode':<7}{'DP':>7}{'AUC':>7}{'FPS':>8}")
        for name in trackers:
            chosen = [r for r in runs if r.tracker == name and r.condition == condition]
            for r in chosen:
                fps = r.score.fps or 0.0
                print(f"{name:<16}{r.score.sequence:<28}{r.mode or '-':<7}{r.score.dp:7.3f}"
                      f"{r.score.auc:7.3f}{fps:8.1f}")
            if chosen:
                agg = aggregate([r.score for r in chosen])
                prec = agg.precision[20]
                print(f"{name:<16}{'MEAN (' + str(len(chosen)) + ' seqs)':<28}{'':<7}{prec:7.3f}"
                      f"{float(np.mean(agg.success)):7.3f}{agg.fps or 0.0:8.1f}")


def main(argv: Seq[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trackers", default=",".join(DEFAULT_TRACKERS),
                    help="comma-separated registered names (csrt = opencv_csrt)")
    ap.add_argument("--sequences", default="", help="comma-separated name substrings (default: all)")
    ap.add_argument("--conditions", default=",".join(CONDITIONS),
                    help="comma-separated: " + ", ".join(CONDITIONS))
    ap.add_argument("--max-frames", type=int, default=0, help="use only the first N frames (0 = all)")
    ap.add_argument("--set", action="append", default=[], metavar="TRACKER:KEY=VALUE",
                    help="configuration override, repeatable (e.g. adtrack:schedule=paper)")
    ap.add_argument("--label", action="append", default=[], metavar="LABEL=TRACKER",
                    help="run TRACKER under the name LABEL (so one tracker can run with two --set)")
    args = ap.parse_args(argv)

    labels = dict(item.split("=", 1) for item in args.label)
    trackers = [ALIASES.get(t, t) for t in args.trackers.split(",") if t]
    overrides = parse_sets(args.set)
    available = set(adtrack.available())
    for t in trackers:
        if labels.get(t, t) not in available:
            raise SystemExit(f"unknown tracker {t!r}; available: {', '.join(sorted(available))}")
    conditions = [c for c in args.conditions.split(",") if c]
    if any(c not in CONDITIONS for c in conditions):
        raise SystemExit(f"--conditions takes {', '.join(CONDITIONS)}, got {args.conditions!r}")
    seqs = shared_sequences()
    wanted = [s for s in args.sequences.split(",") if s]
    if wanted:
        seqs = [s for s in seqs if any(w.lower() in f"{s.dataset}/{s.name}".lower() for w in wanted)]
    if not seqs:
        raise SystemExit("no shared sequences selected")

    runs: list[Run] = []
    for seq in seqs:
        n = len(seq) if args.max_frames <= 0 else min(len(seq), args.max_frames)
        gt = seq.ground_truth[:n]
        for condition in conditions:
            frames = _frames(seq, n, condition)
            for name in trackers:
                boxes, seconds, mode = run_tracker(labels.get(name, name), seq, frames,
                                                   overrides.get(name, {}))
                score = evaluate_sequence(boxes, gt, f"{seq.dataset}/{seq.name}", seconds=seconds)
                runs.append(Run(name, condition, score, mode))
                print(f"{condition:<6}{name:<16}{seq.dataset}/{seq.name:<22}{mode or '-':<7}"
                      f"DP {score.dp:.3f} AUC {score.auc:.3f} FPS {score.fps or 0.0:.1f}",
                      file=sys.stderr, flush=True)
    _print_table(runs, trackers, conditions)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
