"""``adtrack demo``: ADTrack and BACF on the embedded synthetic day and night clips (no files, no network)."""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..datasets.sequence import Sequence
from ..errors import AdtrackError
from ..registry import create
from ..video import EXTRA_COLORS, PREDICTION_COLOR, AnnotatedVideoWriter, draw_annotations
from .common import check_trackers

DEMO_FPS = 30.0  # frame rate of the written videos
WARMUP_UPDATES = 2  # untimed updates before timing, so JIT/cache loading does not count as tracking time


@dataclass
class DemoRun:
    tracker: str
    clip: str
    boxes: np.ndarray  # (N, 4) 0-based
    seconds: float  # tracker time over the whole clip (init + updates)
    mode: str | None


def _frames(sequence: Sequence) -> list[np.ndarray]:
    return (
        list(sequence.frames_in_memory) if sequence.frames_in_memory is not None else list(sequence.frames())
    )


def _warm_up(name: str, frames: list[np.ndarray], box: np.ndarray) -> None:
    tracker = create(name)
    tracker.init(frames[0], box)
    for frame in frames[1 : 1 + WARMUP_UPDATES]:
        tracker.update(frame)


def _run(name: str, clip: str, frames: list[np.ndarray], first_box: np.ndarray) -> DemoRun:
    tracker = create(name)
    boxes = np.empty((len(frames), 4), dtype=np.float64)
    start = time.perf_counter()
    tracker.init(frames[0], first_box)
    seconds = time.perf_counter() - start
    boxes[0] = first_box
    for i in range(1, len(frames)):
        start = time.perf_counter()
        boxes[i] = tracker.update(frames[i])
        seconds += time.perf_counter() - start
    mode = getattr(tracker, "mode", None)
    return DemoRun(name, clip, boxes, seconds, None if mode is None else str(mode))


def _write_video(path: Path, frames: list[np.ndarray], ground_truth: np.ndarray, runs: list[DemoRun]) -> None:
    colors = [PREDICTION_COLOR, *EXTRA_COLORS]
    legend = ["green: ground truth"]
    for i, run in enumerate(runs):
        color_name = ("red", "blue", "yellow", "magenta", "cyan")[i % 5]
        legend.append(f"{color_name}: {run.tracker}" + (f" ({run.mode} mode)" if run.mode else ""))
    writer = AnnotatedVideoWriter(path, DEMO_FPS)
    try:
        for index, frame in enumerate(frames):
            extra = [(run.boxes[index], colors[i % len(colors)]) for i, run in enumerate(runs)][::-1]
            writer.write(
                draw_annotations(frame, None, [*legend, f"frame {index}"], ground_truth[index], extra)
            )
    except BaseException:
        writer.discard()
        raise
    writer.close()


def run_demo(args: argparse.Namespace) -> int:
    from ..evaluation.metrics import aggregate, evaluate_sequence
    from ..evaluation.plots import precision_plot, success_plot
    from ..illumination import DEFAULT_TAU, log_average_luminance
    from ..synthetic import make_sequence

    check_trackers(args.trackers)
    out = Path(args.out).expanduser()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise AdtrackError(f"cannot create demo folder {out}: {exc.strerror}") from None

    clips = {
        "synthetic_day": make_sequence(night=False, seed=args.seed, n_frames=args.frames),
        "synthetic_night": make_sequence(night=True, seed=args.seed, n_frames=args.frames),
    }
    clip_frames = {clip: _frames(seq) for clip, seq in clips.items()}
    day_frames, day_seq = clip_frames["synthetic_day"], clips["synthetic_day"]
    from ..compile_cache import prepare as prepare_kernels

    prepare_kernels(list(args.trackers))
    for name in args.trackers:
        _warm_up(name, day_frames, day_seq.ground_truth[0])

    scores: dict[str, dict[str, object]] = {clip: {} for clip in clips}  # clip -> tracker -> SequenceScore
    all_scores: dict[str, list] = {name: [] for name in args.trackers}
    print(f"{'clip':<16} {'tracker':<12} {'L_avg':>6} {'mode':<6} {'DP@20':>6} {'AUC':>6} {'FPS':>7}")
    written: list[Path] = []
    for clip, seq in clips.items():
        frames = clip_frames[clip]
        gt = np.asarray(seq.ground_truth, dtype=np.float64)
        lum = log_average_luminance(frames[0])
        runs = []
        for name in args.trackers:
            run = _run(name, clip, frames, gt[0])
            score = evaluate_sequence(run.boxes, gt, name=clip, seconds=run.seconds)
            scores[clip][name] = score
            all_scores[name].append(score)
            runs.append(run)
            fps = score.fps if score.fps is not None else float("nan")
            print(
                f"{clip:<16} {name:<12} {lum:>6.3f} {run.mode or '-':<6} {score.dp:>6.3f} {score.auc:>6.3f} "
                f"{fps:>7.1f}"
            )
        if not args.no_video:
            path = out / f"{clip}.mp4"
            _write_video(path, frames, gt, runs)
            written.append(path)
        summary = {name: aggregate([score]) for name, score in scores[clip].items()}
        title = f"on {clip.replace('_', ' ')}"
        written += precision_plot(summary, out / f"{clip}_precision", title=title, formats=("png",))
        written += success_plot(summary, out / f"{clip}_success", title=title, formats=("png",))
    overall = {name: aggregate(s) for name, s in all_scores.items()}
    print(
        "mean over both clips: "
        + ", ".join(f"{name} DP {agg.dp:.3f} AUC {agg.auc:.3f}" for name, agg in overall.items())
    )
    print(f"L_avg: log-average luminance of frame 1; ADTrack picks night mode if L_avg < {DEFAULT_TAU}")
    print("FPS: frames per second of tracker time (init + updates)")
    print(f"wrote {len(written)} files to {out}: " + ", ".join(p.name for p in written))
    return 0
