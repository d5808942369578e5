"""Whether numba's on-disk cache already holds adtrack's kernels (so the first frame is not a compile).

numba compiles every kernel the first time a process calls it and keeps the machine code on disk
(``NUMBA_CACHE_DIR``, else the package's ``__pycache__`` folders, else numba's per-user cache). On a
new machine the first tracked frame therefore waits for the compiler; the CLI says so beforehand and
compiles the first frame's kernels on all cores (:func:`prepare`, :func:`precompile`: one part in its
own process, the others in child processes writing the disk cache). From a wheel the cache lands in
the installed package's ``__pycache__`` folders, or in numba's per-user cache when site-packages is
read-only; either way later processes reuse it.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import threading
from pathlib import Path

__all__ = ["ensure_compiled", "kernels_cached", "note_if_compiling", "precompile", "prepare",
           "seed_from_bundle"]

# a kernel every numba tracker calls on its first frame (fHOG's), as numba names its index file
_PROBE = "fhog._fhog_stack_kernel-*.nbi"


def _cache_roots() -> list[Path]:
    import numba

    from .features import fhog as _fhog_module  # noqa: F401  (the module whose cache files we look for)

    configured = getattr(numba.config, "CACHE_DIR", "")
    if configured:  # numba then reads and writes there only
        return [Path(configured)]
    module_dir = Path(sys.modules["adtrack.features.fhog"].__file__).parent
    roots = [module_dir / "__pycache__"]
    try:
        from numba.misc.appdirs import AppDirs

        roots.append(Path(AppDirs(appname="numba", appauthor=False).user_cache_dir))
    except Exception:  # numba's private helper moved: the other places still count
        pass
    return roots


def kernels_cached() -> bool:
    """True when numba's cache has adtrack's fHOG kernel (a compiled first frame is then ~1 s away)."""
    return any(root.is_dir() and next(root.rglob(_PROBE), None) is not None for root in _cache_roots())


NOTICE = "adtrack: compiling the trackers' kernels for this machine on all cores (once; 10 to 30 s)..."


def note_if_compiling(tracker_names: list[str]) -> None:
    """One line on stderr when a numba tracker is about to compile its kernels for the first time."""
    if all(name.startswith("opencv") for name in tracker_names) or kernels_cached():
        return
    print(NOTICE, file=sys.stderr, flush=True)


# -- compiling ahead, on every core --------------------------------------------------------------
# The kernels (and numba signatures) a tracker's first frame compiles, with the seconds each took on
# an empty cache: written by ``python -m adtrack.compile_cache --write-manifest`` from runs of the
# trackers on the synthetic day and night clips (first_frame_runs), pinned by tests/test_compile_cache.py.
MANIFEST = Path(__file__).parent / "data" / "first_frame_kernels.json"


def _manifest() -> dict[str, list[dict]]:
    import json

    try:
        return json.loads(MANIFEST.read_text())
    except (OSError, ValueError):
        return {}


def _signature(text: str) -> tuple | None:
    """A manifest signature (numba's repr of the argument types) as numba types; None if not plain."""
    from numba import types

    names = {n: getattr(types, n) for n in ("uint8", "uint16", "int32", "int64", "uint32", "float32",
                                            "float64", "complex64", "complex128")}
    names.update(Array=types.Array, bool=types.boolean)
    try:
        sig = eval(text, {"__builtins__": {}}, names)  # noqa: S307 - our own file, numba type names only
    except Exception:
        return None
    return sig if isinstance(sig, tuple) else None


def _parts(tracker_names: list[str], n: int) -> list[list[dict]]:
    """The manifest's kernels for ``tracker_names`` in ``n`` parts of about equal compile time. One
    module's kernels stay in one part (they share callees, which would be compiled twice)."""
    manifest = _manifest()
    seen: set[tuple[str, str]] = set()
    modules: dict[str, list[dict]] = {}
    for name in tracker_names:
        for entry in manifest.get(name, []):
            key = (entry["kernel"], entry["signature"])
            if key not in seen:
                seen.add(key)
                modules.setdefault(entry["kernel"].rpartition(".")[0], []).append(entry)
    parts: list[list[dict]] = [[] for _ in range(n)]
    load = [0.0] * n
    for group in sorted(modules.values(), key=lambda g: -sum(e["seconds"] for e in g)):
        i = load.index(min(load))
        parts[i] += group
        load[i] += sum(e["seconds"] for e in group)
    return parts


def _compile(entries: list[dict]) -> None:
    import importlib

    for entry in entries:
        module, _, name = entry["kernel"].rpartition(".")
        sig = _signature(entry["signature"])
        try:
            kernel = getattr(importlib.import_module(module), name)
        except (ImportError, AttributeError):
            continue
        if sig is not None:
            kernel.compile(sig)  # loads from the disk cache if there, else compiles and saves it


def _workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def precompile(tracker_names: list[str]) -> None:
    """Compile (or load) the kernels of the trackers' first frame now, split over the CPU's cores:
    one part in this process, the others in child processes writing numba's disk cache, which this
    process then reads. The kernels and their machine code are those the trackers compile lazily
    (same types, same bits); a kernel missed here is still compiled when first called."""
    import subprocess

    n = min(_workers(), 4)
    parts = _parts(tracker_names, n)
    names = ",".join(tracker_names)
    quiet = {"stdin": subprocess.DEVNULL, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    children = [subprocess.Popen([sys.executable, "-m", "adtrack.compile_cache", "--part", f"{i}/{n}", names],
                                 **quiet) for i in range(1, n) if parts[i]]
    try:
        _compile(parts[0])
    finally:
        for child in children:
            child.wait()


def seed_from_bundle(tracker_names: list[str]) -> bool:
    """Copy the package's precompiled first-frame kernels of the trackers into numba's cache where
    this machine can run them (:mod:`adtrack.kernel_bundle`); True when nothing is left to compile."""
    from . import kernel_bundle

    manifest = _manifest()
    kernels = sorted({tuple(e["kernel"].rsplit(".", 1)) for name in tracker_names
                      for e in manifest.get(name, [])})
    return bool(kernels) and kernel_bundle.seed(kernels)


def prepare(tracker_names: list[str]) -> None:
    """The CLI's step before its trackers run: on a cold cache, copy the shipped kernels in where this
    machine can use them (:func:`seed_from_bundle`), else say so in one line and compile the kernels on
    all cores (:func:`precompile`); nothing when they are cached or the trackers are OpenCV's."""
    if all(name.startswith("opencv") for name in tracker_names) or kernels_cached():
        return
    numba_trackers = [name for name in tracker_names if not name.startswith("opencv")]
    if seed_from_bundle(numba_trackers):
        return
    note_if_compiling(tracker_names)
    precompile(numba_trackers)


_ensured: set[str] = set()
_ensure_lock = threading.Lock()


def ensure_compiled(tracker_name: str) -> None:
    """The library's :func:`prepare`, run by a tracker's first ``init``: on a cold cache, log the notice
    (a warning of the ``adtrack`` logger, so one line on stderr unless logging says otherwise) and
    compile the tracker's first-frame kernels on all cores. Once per tracker name and process;
    ``ADTRACK_PRECOMPILE=0`` leaves the kernels to compile lazily, one at a time in this process."""
    if tracker_name in _ensured:
        return
    with _ensure_lock:
        if tracker_name in _ensured:
            return
        _ensured.add(tracker_name)
        if os.environ.get("ADTRACK_PRECOMPILE", "1") == "0" or tracker_name not in _manifest():
            return
        if kernels_cached() or seed_from_bundle([tracker_name]):
            return
        logging.getLogger("adtrack").warning(NOTICE)
        with contextlib.suppress(OSError):  # no usable sys.executable (embedded Python): compile lazily
            precompile([tracker_name])


def first_frame_runs() -> list[tuple]:
    """(frame 0, box, frame 1) of the runs the manifest is recorded from: the synthetic day and night
    clips."""
    from . import synthetic

    clips = [synthetic.make_sequence(night=night, n_frames=2) for night in (False, True)]
    return [(seq.frame(0), tuple(float(v) for v in seq.init_box), seq.frame(1)) for seq in clips]


def _first_frame_kernels(tracker: str) -> list[dict]:
    """The kernels a cold first frame of ``tracker`` compiles (:func:`first_frame_runs`), in call order,
    with their compile seconds (including their callees). Run in a process with an empty cache."""
    import time

    import numba.core.event as ev

    from . import registry

    found: list[dict] = []
    depth = [0]

    class Recorder(ev.Listener):
        def on_start(self, event):
            if depth[0] == 0:
                d = event.data["dispatcher"]
                found.append({"kernel": f"{d.py_func.__module__}.{d.py_func.__name__}",
                              "signature": str(tuple(event.data["args"])), "seconds": -time.perf_counter()})
            depth[0] += 1

        def on_end(self, event):
            depth[0] -= 1
            if depth[0] == 0:
                found[-1]["seconds"] = round(found[-1]["seconds"] + time.perf_counter(), 1)

    runs = first_frame_runs()  # rendered before the recorder listens (the night clip is compiled)
    ev.register("numba:compile", Recorder())
    for first, box, second in runs:
        t = registry.create(tracker)
        t.init(first, box)
        t.update(second)
    return [e for e in found if e["kernel"].startswith("adtrack.") and _signature(e["signature"])]


def _main(argv: list[str]) -> int:
    import argparse
    import json
    import subprocess
    import tempfile

    parser = argparse.ArgumentParser(prog="python -m adtrack.compile_cache")
    parser.add_argument("--part", help="i/n: compile part i of n of the trackers' kernels (a child)")
    parser.add_argument("--record", help="print the kernels of a cold first frame of this tracker")
    parser.add_argument("--write-manifest", action="store_true",
                        help=f"re-record {MANIFEST.name} (each tracker in a process with an empty cache)")
    parser.add_argument("trackers", nargs="?", default="adtrack,bacf,autotrack,allday")
    args = parser.parse_args(argv)
    names = [t for t in args.trackers.split(",") if t]
    if args.part:
        i, n = (int(v) for v in args.part.split("/"))
        _compile(_parts(names, n)[i])
    elif args.record:
        os.environ["ADTRACK_PRECOMPILE"] = "0"  # record what the first frame compiles by itself
        print(json.dumps(_first_frame_kernels(args.record)))
    elif args.write_manifest:
        manifest = {}
        for name in names:
            with tempfile.TemporaryDirectory() as cache:
                out = subprocess.run([sys.executable, "-m", "adtrack.compile_cache", "--record", name],
                                     env=dict(os.environ, NUMBA_CACHE_DIR=cache), check=True,
                                     capture_output=True, text=True).stdout
            manifest[name] = json.loads(out)
        MANIFEST.write_text(json.dumps(manifest, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
