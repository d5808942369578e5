"""BACF and AutoTrack fidelity against the authors' MATLAB results, and speed against MATLAB and CSRT.

For every shared sequence with a published result of the tracker (``<shared>/data/results/<ds>/BACF/``
or ``.../AutoTrack/<seq>.txt``) this runs ours (``--trackers bacf,autotrack``; default bacf) on the
pre-decoded frames and prints: DP@20 and AUC of ours and of theirs (OTB
MATLAB convention, :mod:`adtrack.evaluation.metrics`), the mean IoU between our boxes and theirs, the
first frame (1-based) where that IoU drops below 0.5, and the FPS of ours, MATLAB's (index.tsv) and
OpenCV CSRT run single-threaded in the same process on the same frames. Both are timed by the
thread's CPU time, which on a shared virtual machine leaves out CPU steal (see benchmarks/speed.py).

Our boxes equal MATLAB's to the pixel on every frame of the five shared sequences ("exact" counts
the leading frames that do) because patches are resampled with a port of OpenCV 2.4.2's
``cv::resize`` (:mod:`adtrack.cf.resize_cv24`), the version the reference mexResize is linked
against. ``--resize opencv`` runs the installed cv2.resize instead: a one-grey-level difference in a
few resampled pixels flips a near-tie between two scales or two sides of the integer translation,
and wakeboard7 (frame 16) and car16_1 (frame 51) then leave the MATLAB run.

AutoTrack cannot match frame for frame over whole sequences (spec §8 Q1, §11): its response
variation divides by the previous response, so near-zero cells amplify float rounding (FFT engine,
JPEG decoder, fHOG's rsqrt) into different skip decisions and spatial weights. Its rows show how many
leading frames match, the mean IoU with the published boxes and the DP/AUC of both; the summary line
gives the mean AUC of ours and theirs and the mean per-sequence |dAUC|.

Usage::

    ADTRACK_SHARED=/work/shared NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 \\
        .venv/bin/python benchmarks/fidelity.py [--trackers bacf,autotrack] [--frames N]
            [--sequences wakeboard7 S0601] [--no-csrt] [--resize opencv24|opencv]
            [--set autotrack:spectrum=full]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

import adtrack
from adtrack.datasets.sequence import read_frame
from adtrack.evaluation.metrics import evaluate_sequence, iou
from adtrack.evaluation.published import read_boxes_txt, read_index_tsv
from adtrack.paths import shared_dir

# our registered name -> the folder of its published results under <shared>/data/results/<dataset>/
PUBLISHED_NAMES: dict[str, str] = {"bacf": "BACF", "autotrack": "AutoTrack"}

SEQUENCES: tuple[tuple[str, str], ...] = (
    ("UAV123_10fps", "building5"),
    ("UAV123_10fps", "car14"),
    ("UAV123_10fps", "car16_1"),
    ("UAV123_10fps", "wakeboard7"),
    ("UAVDT", "S0601"),
)


@dataclass
class FidelityRow:
    """One sequence's comparison (boxes are 0-based)."""

    dataset: str
    sequence: str
    n_frames: int
    ours: np.ndarray
    theirs: np.ndarray
    gt: np.ndarray
    seconds: float
    matlab_fps: float | None = None
    csrt_fps: float | None = None
    tracker: str = "bacf"

    @property
    def box_iou(self) -> np.ndarray:
        return iou(self.ours, self.theirs)

    @property
    def mean_iou(self) -> float:
        return float(np.mean(self.box_iou))

    @property
    def first_divergence(self) -> int | None:
        """First 1-based frame whose IoU with the MATLAB box is below 0.5."""
        bad = np.nonzero(self.box_iou < 0.5)[0]
        return int(bad[0]) + 1 if bad.size else None

    def scores(self) -> tuple[float, float, float, float]:
        """(DP ours, AUC ours, DP theirs, AUC theirs)."""
        a = evaluate_sequence(self.ours, self.gt)
        b = evaluate_sequence(self.theirs, self.gt)
        return a.dp, a.auc, b.dp, b.auc

    @property
    def exact_frames(self) -> int:
        """How many leading frames equal the MATLAB boxes to the pixel."""
        off = np.nonzero(np.abs(self.ours - self.theirs).max(axis=1) >= 0.5)[0]
        return int(off[0]) if off.size else self.n_frames

    @property
    def fps(self) -> float:
        return self.n_frames / self.seconds


def published_path(root: Path, dataset: str, sequence: str, tracker: str = "bacf") -> Path:
    """The published MATLAB result file of our ``tracker`` on ``dataset/sequence``."""
    return root / "data" / "results" / dataset / PUBLISHED_NAMES[tracker] / f"{sequence}.txt"


def load_sequence(root: Path, dataset: str, sequence: str, max_frames: int | None = None,
                  tracker: str = "bacf") -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Decoded RGB frames, 0-based ground truth and 0-based published boxes of ``tracker`` (same length)."""
    folder = root / "data" / "sequences" / dataset / sequence
    paths = sorted((folder / "img").glob("*.jpg"))
    gt = read_boxes_txt(folder / "groundtruth_rect.txt")
    theirs = read_boxes_txt(published_path(root, dataset, sequence, tracker))
    n = min(len(paths), len(gt), len(theirs))
    if max_frames is not None:
        n = min(n, max_frames)
    frames = [read_frame(p) for p in paths[:n]]
    one = np.array([1.0, 1.0, 0.0, 0.0])
    return frames, gt[:n] - one, theirs[:n] - one


def run_tracker(name: str, frames: list[np.ndarray], init_box: np.ndarray, **overrides: object
                ) -> tuple[np.ndarray, float]:
    """Our tracker ``name`` over ``frames``: 0-based boxes (frame 1 = the tracker's own first rect,
    ``current_box()``) and seconds spent inside the tracker (init + updates, as the MATLAB toolkit
    times it)."""
    tracker = adtrack.create(name, **overrides)
    boxes = np.empty((len(frames), 4))
    t0 = time.thread_time()
    tracker.init(frames[0], init_box)
    seconds = time.thread_time() - t0
    boxes[0] = tracker.current_box()
    for i in range(1, len(frames)):
        t0 = time.thread_time()
        boxes[i] = tracker.update(frames[i])
        seconds += time.thread_time() - t0
    return boxes, seconds


def run_bacf(frames: list[np.ndarray], init_box: np.ndarray, **overrides: object) -> tuple[np.ndarray, float]:
    """:func:`run_tracker` for ``"bacf"``."""
    return run_tracker("bacf", frames, init_box, **overrides)


def csrt_fps(frames: list[np.ndarray], init_box: np.ndarray) -> float:
    """OpenCV CSRT's FPS (init + updates), single-threaded, on the same decoded frames."""
    previous = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        bgr = [cv2.cvtColor(f, cv2.COLOR_RGB2BGR) for f in frames]
        tracker = cv2.TrackerCSRT_create()
        x, y, w, h = (int(round(v)) for v in init_box)
        t0 = time.thread_time()
        tracker.init(bgr[0], (x, y, max(w, 1), max(h, 1)))
        for f in bgr[1:]:
            tracker.update(f)
        return len(frames) / (time.thread_time() - t0)
    finally:
        cv2.setNumThreads(previous)


def evaluate(dataset: str, sequence: str, max_frames: int | None = None, with_csrt: bool = True,
             root: Path | None = None, tracker: str = "bacf", **overrides: object) -> FidelityRow:
    """Run our ``tracker`` on one sequence and compare it with the published result."""
    root = root or shared_dir()
    if root is None:
        raise SystemExit("shared data folder not found (set ADTRACK_SHARED)")
    frames, gt, theirs = load_sequence(root, dataset, sequence, max_frames, tracker)
    run_tracker(tracker, frames[:3], gt[0], **overrides)  # warm-up: loads the numba kernels (not timed)
    ours, seconds = run_tracker(tracker, frames, gt[0], **overrides)
    index = read_index_tsv(root / "data" / "results" / "index.tsv")
    row = FidelityRow(dataset, sequence, len(frames), ours, theirs, gt, seconds,
                      matlab_fps=index.get((dataset, PUBLISHED_NAMES[tracker], sequence)), tracker=tracker)
    if with_csrt:
        row.csrt_fps = csrt_fps(frames, gt[0])
    return row


def _fmt(v: float | None, spec: str = ".1f") -> str:
    return "-" if v is None else format(v, spec)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trackers", default="bacf",
                        help=f"comma-separated subset of {', '.join(PUBLISHED_NAMES)} (default: bacf)")
    parser.add_argument("--frames", type=int, default=None, help="use only the first N frames")
    parser.add_argument("--sequences", nargs="*", default=None, help="sequence names (default: all)")
    parser.add_argument("--no-csrt", action="store_true", help="skip the OpenCV CSRT timing")
    parser.add_argument("--resize", choices=("opencv24", "opencv"), default=None,
                        help="patch resampling of our trackers (default: the tracker's, opencv24)")
    parser.add_argument("--set", action="append", default=[], metavar="TRACKER:KEY=VALUE",
                        help="configuration override, repeatable (e.g. autotrack:spectrum=full)")
    args = parser.parse_args(argv)
    trackers = [t for t in args.trackers.split(",") if t]
    unknown = [t for t in trackers if t not in PUBLISHED_NAMES]
    if unknown or not trackers:
        parser.error(f"--trackers: choose from {', '.join(PUBLISHED_NAMES)}, got {args.trackers!r}")
    cv2.setNumThreads(1)  # our cv2.resize calls single-threaded too
    if "NUMBA_NUM_THREADS" not in os.environ:
        print("note: set NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 for single-threaded timings", file=sys.stderr)
    root = shared_dir()
    if root is None:
        raise SystemExit("shared data folder not found (set ADTRACK_SHARED)")
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from accuracy import parse_sets  # the sibling benchmark's --set syntax, one definition

    sets = parse_sets(args.set)
    for tracker in trackers:
        chosen = [s for s in SEQUENCES if (args.sequences is None or s[1] in args.sequences)
                  and published_path(root, s[0], s[1], tracker).is_file()
                  and (root / "data" / "sequences" / s[0] / s[1]).is_dir()]
        _table(tracker, chosen, args, root, sets)
    return 0


def _table(tracker: str, chosen: list[tuple[str, str]], args: argparse.Namespace, root: Path,
           sets: dict[str, dict[str, object]]) -> None:
    """One tracker's fidelity table and its summary line."""
    print(f"\n{tracker} against the published MATLAB {PUBLISHED_NAMES[tracker]}")
    header = (f"{'sequence':<24}{'frames':>7}{'DP ours':>9}{'DP them':>9}{'AUC ours':>10}{'AUC them':>10}"
              f"{'dAUC':>8}{'mIoU':>7}{'diverge':>8}{'exact':>6}{'fps':>8}{'matlab':>8}{'csrt':>8}"
              f"{'x csrt':>7}")
    print(header)
    rows = []
    for dataset, sequence in chosen:
        overrides = {} if args.resize is None else {"resize": args.resize}
        overrides.update(sets.get(tracker, {}))
        r = evaluate(dataset, sequence, args.frames, not args.no_csrt, root=root, tracker=tracker,
                     **overrides)
        rows.append(r)
        dp_a, auc_a, dp_b, auc_b = r.scores()
        ratio = r.fps / r.csrt_fps if r.csrt_fps else None
        print(f"{dataset + '/' + sequence:<24}{r.n_frames:>7}{dp_a:>9.3f}{dp_b:>9.3f}{auc_a:>10.3f}"
              f"{auc_b:>10.3f}{auc_a - auc_b:>+8.3f}{r.mean_iou:>7.3f}{_fmt(r.first_divergence, 'd'):>8}"
              f"{r.exact_frames:>6d}"
              f"{r.fps:>8.1f}"
              f"{_fmt(r.matlab_fps):>8}{_fmt(r.csrt_fps):>8}{_fmt(ratio, '.2f'):>7}", flush=True)
    if rows:
        scores = [r.scores() for r in rows]
        d_auc = [abs(s[1] - s[3]) for s in scores]
        mean_iou = np.mean([r.mean_iou for r in rows])
        print(f"mean AUC ours {np.mean([s[1] for s in scores]):.4f} vs published "
              f"{np.mean([s[3] for s in scores]):.4f}   mean |dAUC| = {np.mean(d_auc):.4f}   "
              f"mean IoU vs MATLAB = {mean_iou:.3f}   exact leading frames "
              f"{sum(r.exact_frames for r in rows)}/{sum(r.n_frames for r in rows)}")


if __name__ == "__main__":
    raise SystemExit(main())
