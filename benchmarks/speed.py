"""Single-threaded speed of ADTrack (day and night mode), BACF, AutoTrack, OpenCV CSRT and KCF on the same
frames.

The shared real sequences are decoded once into memory (decode time excluded); every tracker then
runs in this process on the same frames with numba, BLAS, scipy.fft and OpenCV limited to one
thread. Prints FPS per tracker and sequence, the ratios ADTrack / CSRT, BACF / CSRT and AutoTrack / CSRT, and
ADTrack's time per stage in ms per frame. Stage times come from wrapping the functions the tracker
module calls (no instrumentation in the tracker itself), so they add a microsecond or so per call.

FPS are timed by the thread's CPU time by default (see CLOCKS); the table ends with the CPU time
other threads of the process spent, which must stay near zero for that clock to be fair.

    ADTRACK_SHARED=../shared .venv/bin/python benchmarks/speed.py [--max-frames 150] [--repeat 1]
        [--clock cpu|wall] [--interleave]
    .venv/bin/python benchmarks/speed.py --memory   # peak memory of a 1920x1080 night run
    .venv/bin/python benchmarks/speed.py --first-call  # numba compilation cost, cold and warm cache
    .venv/bin/python benchmarks/speed.py --cold-start [--how cli|library|lazy] [--repeat 2]  # to the 1st box
"""

from __future__ import annotations

import os
import sys

if "numba" not in sys.modules:  # numba reads NUMBA_NUM_THREADS once, at import
    for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import dataclasses  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections import defaultdict  # noqa: E402
from collections.abc import Callable, Iterator  # noqa: E402

import numpy as np  # noqa: E402

import adtrack  # noqa: E402
from adtrack.cf import fourier  # noqa: E402
from adtrack.datasets.loaders import load_image_folder, shared_sequences  # noqa: E402
from adtrack.evaluation.runner import single_threaded  # noqa: E402
from adtrack.paths import shared_dir  # noqa: E402

TRACKERS = (("adtrack_day", "adtrack", {"mode": "day"}), ("adtrack_night", "adtrack", {"mode": "night"}),
            ("bacf", "bacf", {}), ("autotrack", "autotrack", {}), ("opencv_csrt", "opencv_csrt", {}),
            ("opencv_kcf", "opencv_kcf", {}), ("allday", "allday", {}), ("adtrack", "adtrack", {}))
# --night: the frames darkened (adtrack.synthetic.low_light overrides), e.g. where tracking fails
NIGHT = {"night": {}, "night_dark": {"exposure": 0.015},
         "night_noisy": {"full_well": 1500.0, "read_noise": 0.006}}
# --plain: the same trackers on their plain (fast=False) reference paths, and AutoTrack on the
# reference's full spectra, for before/after in one run
PLAIN = (("adtrack_day_plain", "adtrack", {"mode": "day", "fast": False}),
         ("adtrack_night_plain", "adtrack", {"mode": "night", "fast": False}),
         ("bacf_plain", "bacf", {"fast": False}), ("autotrack_full", "autotrack", {"spectrum": "full"}))

# The clock of every FPS figure. "cpu" is this thread's CPU time: the trackers are single-threaded,
# so on a dedicated core it equals wall time, and on a shared virtual machine it leaves out the time
# the hypervisor gives the core to others (CPU steal, which here reaches half of the wall time and
# lands unevenly on the trackers run one after another). "wall" is time.perf_counter.
CLOCKS: dict[str, Callable[[], float]] = {"cpu": time.thread_time, "wall": time.perf_counter}
CLOCK: Callable[[], float] = time.thread_time

# stage -> functions in the namespaces of the tracker's module and of its steps' module (adtrack.py,
# adtrack_fast.py), or tracker attributes (names starting with "_", dotted for attributes' attributes)
STAGES = {
    "patch+enhance": ("extract_patch", "_enhance_patch"),
    "features": ("_features",),
    "fft": ("rfft2", "irfft2", "half_to_full", "shift_sample"),
    "admm": ("train_dual",),
    "detection": ("resp_newton", "_response_kernel"),
    "scale filter": ("_scale.detect", "_scale.update"),
}


class StageClock:
    """Accumulates wall time per stage through wrapped callables."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)

    def wrap(self, stage: str, fn: Callable) -> Callable:
        def timed(*args, **kwargs):
            t0 = CLOCK()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[stage] += CLOCK() - t0

        return timed


@contextlib.contextmanager
def staged(tracker: adtrack.Tracker, clock: StageClock) -> Iterator[None]:
    """Wrap the module functions and tracker attributes of STAGES for the duration."""
    modules = [sys.modules[type(tracker).__module__]]
    steps = getattr(tracker, "_steps", None)
    if steps is not None and type(steps).__module__ != modules[0].__name__:
        modules.append(sys.modules[type(steps).__module__])
    restore: list[tuple[object, str, object, bool]] = []
    for stage, names in STAGES.items():
        for name in names:
            owner_name, _, attr = name.rpartition(".")
            if name.startswith("_") and not any(hasattr(m, name) for m in modules):
                owners = [getattr(tracker, owner_name, None) if owner_name else tracker]
            else:
                owners = list(modules)
            for owner in owners:
                if owner is None or not hasattr(owner, attr):
                    continue
                own = owner in modules or attr in vars(owner)  # else a method, shadowed then removed
                original = getattr(owner, attr)
                restore.append((owner, attr, original, own))
                setattr(owner, attr, clock.wrap(stage, original))
    try:
        yield
    finally:
        for owner, attr, original, own in reversed(restore):
            if own:
                setattr(owner, attr, original)
            else:
                delattr(owner, attr)


def run(name: str, overrides: dict, frames: list[np.ndarray], box: np.ndarray,
        clock: StageClock | None = None) -> float:
    """FPS of one tracker over ``frames`` (init + updates, as the MATLAB toolkit counts)."""
    tracker = adtrack.create(name, **overrides)
    ctx = contextlib.nullcontext()
    if clock is not None:
        tracker.init(frames[0], box)  # attributes like _scale exist only after init
        tracker = adtrack.create(name, **overrides)
    t0 = CLOCK()
    tracker.init(frames[0], box)
    if clock is not None:
        ctx = staged(tracker, clock)
        t0 = CLOCK()  # stage timing covers updates only
    with ctx:
        for frame in frames[1:]:
            tracker.update(frame)
    elapsed = CLOCK() - t0
    n = len(frames) if clock is None else len(frames) - 1
    return n / elapsed


def run_interleaved(trackers: tuple, frames: list[np.ndarray], box: np.ndarray) -> dict[str, float]:
    """FPS of every tracker, stepped together frame by frame (each init and update timed on its own).

    On a machine whose speed drifts (CPU steal on a shared VM), running the trackers one after the
    other lets a slow minute land on one of them; interleaving spreads it over all of them, so the
    ratios between trackers are stable even when the FPS are not. The order is shuffled every frame
    (a fixed seed): a tracker run right after CSRT finds the caches full of CSRT's data and loses
    about 10% (measured), so no tracker may always follow the same one.
    """
    live = [(label, adtrack.create(tname, **ov)) for label, tname, ov in trackers]
    seconds = dict.fromkeys((label for label, _ in live), 0.0)
    order = np.random.default_rng(0)
    for i, frame in enumerate(frames):
        for j in order.permutation(len(live)):
            label, tracker = live[j]
            t0 = CLOCK()
            if i == 0:
                tracker.init(frame, box)
            else:
                tracker.update(frame)
            seconds[label] += CLOCK() - t0
    return {label: len(frames) / seconds[label] for label in seconds}


def _ratios(fps: dict[str, float]) -> str:
    """The AD-day, AD-night, BACF and AutoTrack columns over CSRT ('-' for a tracker not run)."""
    csrt = fps["opencv_csrt"]
    cells = [(label, w) for label, w in (("adtrack_day", 11), ("adtrack_night", 13), ("bacf", 9),
                                         ("autotrack", 14))]
    cells += [("allday", 13), ("adtrack", 14)]
    return "".join(f" {fps[label] / csrt:{w}.2f}" if label in fps else f" {'-':>{w}s}" for label, w in cells)


def _has_fields(name: str, overrides: dict) -> bool:
    return set(overrides) <= {f.name for f in dataclasses.fields(adtrack.make_config(name))}


def scaled_box(box: np.ndarray, factor: float, frame_hw: tuple[int, int]) -> np.ndarray:
    """``box`` (x, y, w, h) grown by ``factor`` about its centre, kept inside the frame: a larger
    target on the same frames, to see how each tracker's cost grows with the target."""
    x, y, w, h = (float(v) for v in box)
    fh, fw = frame_hw
    w2, h2 = min(w * factor, fw - 1.0), min(h * factor, fh - 1.0)
    x2 = min(max(x + w / 2 - w2 / 2, 0.0), fw - w2)
    y2 = min(max(y + h / 2 - h2 / 2, 0.0), fh - h2)
    return np.array([x2, y2, w2, h2])


def speed_table(max_frames: int, repeat: int, names: list[str] | None, plain: bool = False,
                interleave: bool = False, only: list[str] | None = None, box_scale: float = 1.0,
                night: str | None = None) -> None:
    trackers = TRACKERS + tuple(t for t in PLAIN if _has_fields(t[1], t[2])) if plain else TRACKERS
    if only:  # CSRT stays: every ratio is to it
        trackers = tuple(t for t in trackers if t[0] in only or t[0] == "opencv_csrt")
    seqs = shared_sequences()
    if names:
        seqs = [s for s in seqs if s.name in names]
    if not seqs:
        raise SystemExit("no shared sequences found: set ADTRACK_SHARED")
    if box_scale != 1.0:
        print(f"initial boxes grown {box_scale:g}x about their centres (larger targets, same frames)")
    # warm up numba kernels and the CN table outside the timed runs
    warm = [seqs[0].frame(i) for i in range(3)]
    for _, tname, ov in trackers:
        if not tname.startswith("opencv"):
            run(tname, ov, warm, seqs[0].init_box)
    fps: dict[str, list[float]] = defaultdict(list)
    thread0, process0 = time.thread_time(), time.process_time()
    clocks = {"adtrack_day": StageClock(), "adtrack_night": StageClock()}
    staged_frames = {"adtrack_day": 0, "adtrack_night": 0}
    width = max(13, *(len(label) for label, _, _ in trackers))
    print(f"{'sequence':14s} {'frames':>6s} " + " ".join(f"{label:>{width}s}" for label, _, _ in trackers)
          + f" {'AD-day/CSRT':>11s} {'AD-night/CSRT':>13s} {'BACF/CSRT':>9s} {'AutoTrack/CSRT':>14s}"
          + f" {'AllDay/CSRT':>13s} {'ADTrack/CSRT':>14s}")
    for seq in seqs:
        n = min(len(seq), max_frames)
        frames = [seq.frame(i) for i in range(n)]
        if night is not None:
            from adtrack.synthetic import low_light

            frames = [low_light(f, seed=i, **NIGHT[night]) for i, f in enumerate(frames)]
        box = seq.init_box if box_scale == 1.0 else scaled_box(seq.init_box, box_scale, frames[0].shape[:2])
        row: dict[str, float] = {}
        for _ in range(repeat):
            if interleave:
                got = run_interleaved(trackers, frames, box)
            else:
                got = {label: run(tname, ov, frames, box) for label, tname, ov in trackers}
            row = {label: max(row.get(label, 0.0), v) for label, v in got.items()}
        for label, v in row.items():
            fps[label].append(v)
        for label in clocks:
            if label not in row:
                continue
            _, tname, ov = next(t for t in TRACKERS if t[0] == label)
            run(tname, ov, frames, box, clocks[label])
            staged_frames[label] += n - 1
        print(f"{seq.name:14s} {n:6d} " + " ".join(f"{row[label]:{width}.1f}" for label, _, _ in trackers)
              + _ratios(row))
    mean = {label: float(np.mean(v)) for label, v in fps.items()}
    print(f"{'mean':14s} {'':6s} " + " ".join(f"{mean[label]:{width}.1f}" for label, _, _ in trackers)
          + _ratios(mean))
    names = [s.name for s in seqs]
    lowest = []
    for label, _, _ in trackers:
        if label == "opencv_csrt":
            continue
        ratio = np.array(fps[label]) / np.array(fps["opencv_csrt"])
        k = int(np.argmin(ratio))
        lowest.append(f"{label} {ratio[k]:.2f} ({names[k]})")
    print("lowest ratio to CSRT per tracker: " + ", ".join(lowest))
    own = time.thread_time() - thread0
    others = (time.process_time() - process0) - own
    print(f"CPU time of other threads: {others:.2f} s ({100 * others / max(own, 1e-9):.1f}% of this one's)")
    print("\nADTrack time per stage, ms per frame (updates only, wrapped calls)")
    for label, clock in clocks.items():
        if not staged_frames[label]:
            continue
        parts = ", ".join(f"{stage} {1e3 * clock.seconds.get(stage, 0.0) / staged_frames[label]:.2f}"
                          for stage in STAGES)
        total = 1e3 * sum(clock.seconds.values()) / staged_frames[label]
        print(f"  {label}: {parts}; sum {total:.2f}")


def memory_run(n_frames: int) -> None:
    """Track on the shared 1920x1080 night frames and print the peak resident memory."""
    root = shared_dir()
    folder = root / "data" / "sequences" / "UAVDark135_noGT" / "person11" if root else None
    if folder is None or not folder.is_dir():
        raise SystemExit("UAVDark135_noGT/person11 not found: set ADTRACK_SHARED")
    seq = load_image_folder(folder)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    tracker = adtrack.create("adtrack")
    t0 = time.perf_counter()
    decode = 0.0
    for i in range(min(n_frames, len(seq))):
        d0 = time.perf_counter()
        frame = seq.frame(i)
        decode += time.perf_counter() - d0
        if i == 0:
            tracker.init(frame, (900.0, 500.0, 60.0, 90.0))
        else:
            tracker.update(frame)
    elapsed = time.perf_counter() - t0 - decode
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"1920x1080 {tracker.mode} mode, {i + 1} frames: {(i + 1) / elapsed:.1f} FPS (decode excluded); "
          f"peak RSS {peak / 1024:.0f} MiB (before tracking {before / 1024:.0f} MiB)")


def first_call() -> None:
    """Time init + first update in fresh processes: cold numba cache, then warm."""
    code = ("import time,numpy as np;t0=time.perf_counter();import adtrack;from adtrack.synthetic import "
            "make_sequence;s=make_sequence(n_frames=3);t1=time.perf_counter();"
            "tr=adtrack.create('adtrack');tr.init(s.frame(0),s.init_box);tr.update(s.frame(1));"
            "t2=time.perf_counter();tr.update(s.frame(2));t3=time.perf_counter();"
            "print(f'{t1-t0:.2f} {t2-t1:.2f} {1e3*(t3-t2):.1f}')")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold cache", "warm cache"):
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                 check=True).stdout.split()
            print(f"{label}: import {out[0]} s, init + first update {out[1]} s, next update {out[2]} ms")


# child of --cold-start: process start (the parent's clock, passed in the environment) to the first box
_COLD_START_CHILD = """
import os, resource, sys, time
spawned = float(os.environ["ADTRACK_T_SPAWN"])
import adtrack
from adtrack.synthetic import make_sequence
seq = make_sequence(night=sys.argv[1] == "night", n_frames=2)
if sys.argv[2] == "cli":
    from adtrack.compile_cache import prepare
    prepare(["adtrack"])  # as the CLI: on a cold cache, the notice and compiling on all cores
tracker = adtrack.create("adtrack")
tracker.init(seq.frame(0), seq.init_box)
tracker.update(seq.frame(1))
usage = resource.getrusage(resource.RUSAGE_SELF)
children = resource.getrusage(resource.RUSAGE_CHILDREN)
print(time.time() - spawned, usage.ru_utime + usage.ru_stime, children.ru_utime + children.ru_stime,
      tracker.mode)
"""


def cold_start(repeat: int, how: str) -> None:
    """Seconds from process start to the first box of adtrack, in fresh processes with an empty
    temporary NUMBA_CACHE_DIR (a new machine), then again with the cache they left (warm). ``how``:
    ``cli`` compiles first as the CLI does, ``library`` is ``create``, ``init`` and ``update`` alone
    (``init`` compiles on all cores), ``lazy`` the same with ADTRACK_PRECOMPILE=0 (one kernel at a time).
    Where the CPU can run a shipped kernel bundle (:mod:`adtrack.kernel_bundle`) it is seeded first;
    ADTRACK_KERNEL_BUNDLE=off measures the compile."""
    from adtrack import kernel_bundle

    print(f"cold start to the first box of adtrack ({how}), wall and CPU seconds (CPU of this "
          "process + of its children)")
    usable, why = kernel_bundle.bundle_usable()
    print(f"  shipped kernels: {kernel_bundle.host_target()[0]} bundle seeded" if usable
          else f"  shipped kernels not used ({why}): compiled here")
    for mode in ("day", "night"):
        for r in range(repeat):
            with tempfile.TemporaryDirectory(prefix="nc-cold-") as cache:
                for label in ("cold cache", "warm cache"):
                    env = dict(os.environ, NUMBA_CACHE_DIR=cache, ADTRACK_T_SPAWN=repr(time.time()),
                               ADTRACK_PRECOMPILE="0" if how == "lazy" else "1")
                    out = subprocess.run([sys.executable, "-c", _COLD_START_CHILD, mode, how], env=env,
                                         capture_output=True, text=True, check=True).stdout.split()
                    wall, cpu, child_cpu = (float(v) for v in out[:3])
                    print(f"  {mode:5s} run {r + 1} {label}: {wall:6.2f} s wall, {cpu:6.2f} + "
                          f"{child_cpu:5.2f} s CPU ({out[3]} mode)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--max-frames", type=int, default=150)
    parser.add_argument("--repeat", type=int, default=1, help="runs per tracker; the best counts")
    parser.add_argument("--sequences", default="", help="comma-separated names (default: all shared)")
    parser.add_argument("--plain", action="store_true",
                        help="also run the trackers' plain (fast=False) paths and AutoTrack on full spectra "
                             "(autotrack_full): before/after in one run")
    parser.add_argument("--clock", choices=tuple(CLOCKS), default="cpu",
                        help="time FPS by this thread's CPU time (default; robust to CPU steal) or wall time")
    parser.add_argument("--interleave", action="store_true",
                        help="step all trackers together frame by frame (ratios robust to CPU steal)")
    parser.add_argument("--trackers", default="",
                        help=f"comma-separated subset of {', '.join(t[0] for t in TRACKERS)} (and CSRT)")
    parser.add_argument("--fft", choices=fourier.FFT_BACKENDS, default=fourier.get_backend(),
                        help="FFT engine of our trackers (default: %(default)s)")
    parser.add_argument("--box-scale", type=float, default=1.0,
                        help="grow every initial box by this factor about its centre (large targets)")
    parser.add_argument("--night", choices=sorted(NIGHT), default=None,
                        help="darken the frames with adtrack.synthetic.low_light first (failure cases)")
    parser.add_argument("--memory", action="store_true")
    parser.add_argument("--first-call", action="store_true")
    parser.add_argument("--cold-start", action="store_true",
                        help="seconds to the first box in fresh processes, empty numba cache (day, night)")
    parser.add_argument("--how", choices=("cli", "library", "lazy"), default="library",
                        help="with --cold-start: compile first as the CLI does, or through init on all "
                             "cores (the library's default), or lazily one kernel at a time")
    args = parser.parse_args()
    global CLOCK
    CLOCK = CLOCKS[args.clock]
    fourier.set_backend(args.fft)
    clock_name = "thread CPU time" if args.clock == "cpu" else "wall time"
    print(f"clock: {args.clock} ({clock_name}), FFT: {args.fft}")
    with single_threaded():
        if args.memory:
            memory_run(args.max_frames)
        elif args.first_call:
            first_call()
        elif args.cold_start:
            cold_start(args.repeat, args.how)
        else:
            speed_table(args.max_frames, args.repeat, [s for s in args.sequences.split(",") if s] or None,
                        args.plain, args.interleave, [t for t in args.trackers.split(",") if t] or None,
                        args.box_scale, args.night)


if __name__ == "__main__":
    main()
