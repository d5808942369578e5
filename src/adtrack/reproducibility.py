"""Same boxes on every CPU: digests of the trackers' boxes, natively and on emulated CPUs.

Every library on the result path picks code by the CPU it runs on: numba compiles for the host
(AVX-512, AVX2 or SSE lanes), numpy dispatches its loops (AVX-512, AVX2, baseline), OpenBLAS picks a
kernel per CPU family, ducc0 picks an ISA level. This module runs the trackers on the embedded
synthetic clips and hashes the exact bits of every box; ``--emulate`` re-runs them in child
processes told to generate and dispatch code as another CPU would (a subset of the host's features,
so any x86-64 host with them can play the part) and compares the digests:

- ``avx2``: an AVX2 + FMA CPU without AVX-512 (AMD Zen 2/3, Intel Haswell to Comet Lake): numba
  targets Haswell, numpy's AVX-512 loops are disabled, OpenBLAS runs its Haswell kernels, ducc0 its
  AVX2 build, 2 threads everywhere, and the SSE estimates come from the software model;
- ``sse``: an x86-64 CPU with SSE4.2 at most (no AVX, no FMA): the generic x86-64 target, numpy's
  baseline loops, OpenBLAS's Nehalem kernels, ducc0's SSE2 build, the C library's non-FMA exp/cos,
  the model. Here numpy's complex products and the C library round some last bits differently
  (they use FMA on the other kinds), so only the boxes are expected to agree, not every state bit.

``python -m adtrack.reproducibility --emulate all`` prints the comparison and exits 1 on any
difference. ``--pinned`` compares this machine with the digests the release recorded
(``data/pinned_digests.json``, recorded on another machine): the boxes must be the same bits on every
CPU, and the state digests too wherever the CPU has FMA (on SSE-only x86-64 some state bits differ).
It cannot emulate another vendor's rsqrtps (that is what the software model is for,
:mod:`adtrack.features.sse_approx`) nor another architecture (aarch64).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["EMULATIONS", "box_digests", "emulation_env", "pinned_digests", "run_emulated",
           "state_digest"]

PINNED_FILE = Path(__file__).parent / "data" / "pinned_digests.json"

# tracker name -> overrides; each runs on a day and a night clip
DEFAULT_TRACKERS: dict[str, dict] = {"bacf": {}, "adtrack": {}, "autotrack": {}, "allday": {}}


def _numpy_dispatch() -> tuple[list[str], list[str]]:
    from numpy._core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__

    return list(__cpu_baseline__), list(__cpu_dispatch__)


def _host_features() -> dict[str, bool]:
    from numpy._core._multiarray_umath import __cpu_features__

    return dict(__cpu_features__)


def emulation_env(name: str) -> dict[str, str] | None:
    """Environment overrides that make a child process compute as CPU kind ``name``, or None when
    this host cannot play that part (not x86-64, or missing the features the kind has)."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return None
    feats = _host_features()
    baseline, dispatch = _numpy_dispatch()
    if name == "avx2":
        if not (feats.get("AVX2") and feats.get("FMA3")):
            return None
        drop = [d for d in dispatch if d not in baseline and ("AVX512" in d or d == "X86_V4")]
        return {"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": "",
                "NPY_DISABLE_CPU_FEATURES": " ".join(drop), "OPENBLAS_CORETYPE": "Haswell",
                "DUCC0_MAX_PSABI_LEVEL": "3", "ADTRACK_SSE_APPROX": "model",
                "NUMBA_NUM_THREADS": "2", "OMP_NUM_THREADS": "2", "OPENBLAS_NUM_THREADS": "2"}
    if name == "sse":
        keep = {"SSE", "SSE2", "SSE3", "SSSE3", "SSE41", "POPCNT", "SSE42", "X86_V2"}
        drop = [d for d in dispatch if d not in baseline and d not in keep]
        return {"NUMBA_CPU_NAME": "x86-64", "NUMBA_CPU_FEATURES": "",
                "NPY_DISABLE_CPU_FEATURES": " ".join(drop), "OPENBLAS_CORETYPE": "Nehalem",
                "DUCC0_MAX_PSABI_LEVEL": "2", "ADTRACK_SSE_APPROX": "model",
                "GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4,-AVX512F,-AVX"}
    raise ValueError(f"unknown CPU kind {name!r}; expected one of {', '.join(EMULATIONS)}")


EMULATIONS = ("avx2", "sse")


def _arrays(obj: object, depth: int = 0) -> list[tuple[str, np.ndarray]]:
    found = []
    for key, value in sorted(vars(obj).items()):
        if isinstance(value, np.ndarray) and value.dtype.kind in "fc":
            found.append((key, value))
        elif depth < 2 and hasattr(value, "__dict__") and type(value).__module__.startswith("adtrack."):
            found += [(f"{key}.{k}", v) for k, v in _arrays(value, depth + 1)]
    return found


def state_digest(tracker: object) -> str:
    """sha256 of the bits of every float array a tracker holds (filters, models, windows, scale
    filter): boxes are quantised (integer translation, discrete scales), the state is not."""
    h = hashlib.sha256()
    for key, arr in _arrays(tracker):
        h.update(key.encode())
        h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()[:20]


def portable_math_digest(n: int = 200_000) -> str:
    """sha256 of :mod:`adtrack.portable_math`'s log and log1p over fixed arguments (the enhancer's
    range, near 1, tiny, huge, subnormal): their bits, unlike the boxes, show any last-bit change."""
    from . import portable_math

    rng = np.random.default_rng(20261221)  # exact arguments only (no exp: numpy's differs by CPU)
    x = np.concatenate([rng.uniform(0.0, 1.5, n), 1.0 + rng.uniform(-1e-3, 1e-3, n // 4),
                        np.ldexp(rng.uniform(0.5, 1.0, n // 4), rng.integers(-1020, 1020, n // 4)),
                        rng.uniform(0.0, 1e-310, 256),
                        rng.uniform(-1e-9, 1e-9, n // 8)])
    h = hashlib.sha256(portable_math.log(np.abs(x)).tobytes())
    h.update(portable_math.log1p(x).tobytes())
    return h.hexdigest()[:20]


def box_digests(trackers: dict[str, dict] | None = None, n_frames: int = 30,
                size: tuple[int, int] = (240, 320)) -> dict[str, str]:
    """``{"<tracker>/<clip>": sha256 of the float64 bits of every box}`` on the day and night clips,
    ``"<tracker>/<clip>/state"``: :func:`state_digest` after the last frame, and ``"portable_math"``:
    :func:`portable_math_digest`."""
    from threadpoolctl import threadpool_limits

    from . import registry, synthetic

    out: dict[str, str] = {"portable_math": portable_math_digest()}
    clips = {name: synthetic.make_sequence(night=(name == "night"), n_frames=n_frames, size=size)
             for name in ("day", "night")}
    for clip, seq in clips.items():
        frames = seq.frames_in_memory or []
        out[f"frames/{clip}"] = hashlib.sha256(np.stack(frames).tobytes()).hexdigest()[:20]
        for name, overrides in (trackers or DEFAULT_TRACKERS).items():
            with threadpool_limits(1):
                tracker = registry.create(name, **overrides)
                tracker.init(frames[0], tuple(float(v) for v in seq.init_box))
                boxes = [tuple(tracker.update(f)) for f in frames[1:]]
            bits = np.asarray(boxes, dtype=np.float64).tobytes()
            out[f"{name}/{clip}"] = hashlib.sha256(bits).hexdigest()[:20]
            out[f"{name}/{clip}/state"] = state_digest(tracker)
    return out


def pinned_digests() -> dict:
    """The digests this release recorded: ``{"frames": n, "recorded_on": machine, "exact": {key:
    digest}, "state": {key: digest}}``, keys as :func:`box_digests` makes them with ``n`` frames."""
    return json.loads(PINNED_FILE.read_text())


def _compare_with_pinned(names: Sequence[str]) -> int:
    pinned = pinned_digests()
    native = box_digests({t: {} for t in names}, pinned["frames"])
    print(f"pinned digests recorded on: {pinned['recorded_on']}")
    width = max(len(k) for k in native)
    recorded = {**pinned["exact"], **pinned["state"]}
    boxes_same = state_same = True
    for key, digest in native.items():
        expected = recorded.get(key)
        if expected is None:
            print(f"{key:<{width}}  {digest:<20}  (not pinned)")
            continue
        same = digest == expected
        if key.endswith("/state"):
            state_same &= same
        else:
            boxes_same &= same
        print(f"{key:<{width}}  {digest:<20}  {'same' if same else 'DIFFERENT, pinned ' + expected}")
    if not boxes_same:
        print("DIFFERENT boxes from the pinned ones: please report this machine")
    elif not state_same:
        print("the same boxes; some state bits differ (expected on CPUs without FMA)")
    else:
        print("identical to the pinned digests, boxes and state")
    return 0 if boxes_same else 1


def run_emulated(name: str, trackers: Sequence[str], n_frames: int,
                 timeout: float = 1200.0) -> dict[str, str]:
    """:func:`box_digests` in a child process computing as CPU kind ``name``."""
    env_over = emulation_env(name)
    if env_over is None:
        raise RuntimeError(f"this host cannot emulate the {name!r} CPU kind")
    env = dict(os.environ, **env_over)
    cmd = [sys.executable, "-m", "adtrack.reproducibility", "--json", "--frames", str(n_frames),
           "--trackers", ",".join(trackers)]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"emulated run {name!r} failed: {proc.stderr.strip().splitlines()[-1:]}")
    return json.loads(proc.stdout)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m adtrack.reproducibility",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30, help="frames per clip (default 30)")
    parser.add_argument("--trackers", default=",".join(DEFAULT_TRACKERS),
                        help="comma-separated tracker names")
    parser.add_argument("--emulate", default=None,
                        help=f"compare with emulated CPUs: {', '.join(EMULATIONS)} or all")
    parser.add_argument("--json", action="store_true", help="print this process's digests as JSON")
    parser.add_argument("--pinned", action="store_true",
                        help="compare with the digests this release recorded on another machine")
    args = parser.parse_args(argv)
    names = [t for t in args.trackers.split(",") if t]
    if args.pinned:
        return _compare_with_pinned(names)
    native = box_digests({t: {} for t in names}, args.frames)
    if args.json:
        print(json.dumps(native))
        return 0
    kinds = EMULATIONS if args.emulate == "all" else [k for k in (args.emulate or "").split(",") if k]
    runs = {"native": native}
    for kind in kinds:
        if emulation_env(kind) is None:
            print(f"{kind}: this host cannot emulate it, skipped")
            continue
        runs[kind] = run_emulated(kind, names, args.frames)
    width = max(len(k) for k in native)
    print(f"{'boxes':<{width}}  " + "  ".join(f"{k:<20}" for k in runs))
    same = True
    for key, digest in native.items():
        row = [runs[k].get(key, "-") for k in runs]
        same &= all(v == digest for v in row)
        print(f"{key:<{width}}  " + "  ".join(f"{v:<20}" for v in row))
    print("identical on every CPU kind run" if same else "DIFFERENT bits on some CPU kind")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
