"""Precompiled first-frame kernels shipped with the package, so a new machine does not wait for numba.

numba compiles adtrack's kernels for the CPU it runs on and caches the machine code per machine, so a
fresh install waits for the compiler on its first frame (about 50 s of CPU on a slow 2-core machine).
The package ships that cache for two x86-64 levels instead (``data/kernels_<cpu>.zip``: the kernels
of every numba tracker's first frame, :mod:`adtrack.compile_cache`'s manifest, compiled for LLVM's
``skylake-avx512`` and ``haswell`` CPUs), and :func:`seed` copies the one this CPU can run (the
first of :data:`TARGETS` whose features it has) into its numba cache, under its own keys, before
the first frame. The code is what numba compiles with ``NUMBA_CPU_NAME=<cpu>``, whose boxes and
state are the same bits as every other x86-64 target's (the ``avx2`` kind of
:mod:`adtrack.reproducibility` is the haswell target; tested), so seeding changes no result, only the
wait.

A bundle is used only where it is that code: Linux x86-64, a CPU with every feature of the target,
no ``NUMBA_CPU_NAME`` of the user's, the numba version and Python that built it, and unchanged kernel
sources (each kernel module's sha256 is in the bundle). ``ADTRACK_KERNEL_BUNDLE=off`` never uses
one, ``=haswell`` picks that one. ``python -m adtrack.kernel_bundle --build`` rebuilds them after a
kernel changes (``--write-manifest`` of :mod:`adtrack.compile_cache` first, if its kernels changed).
"""

from __future__ import annotations

import hashlib
import importlib
import io
import json
import os
import pickle
import platform
import re
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

__all__ = ["TARGETS", "bundle_path", "bundle_usable", "host_target", "kernel_sources", "seed"]

_DATA = Path(__file__).parent / "data"
# LLVM CPU name -> the features its code may use beyond x86-64's baseline; the first one this CPU
# has is used (an AVX-512 CPU gets 512-bit code, as a native compile would give it)
_HASWELL = ("avx", "avx2", "bmi", "bmi2", "cx16", "f16c", "fma", "lzcnt", "movbe", "popcnt", "sse3",
            "sse4.1", "sse4.2", "ssse3", "xsave")
TARGETS: dict[str, tuple[str, ...]] = {
    "skylake-avx512": _HASWELL + ("avx512f", "avx512cd", "avx512bw", "avx512dq", "avx512vl"),
    "haswell": _HASWELL,
}
_PACKAGE = Path(__file__).parent
_DEFINES_KERNELS = re.compile(rb"^\s*@(?:njit|intrinsic)\b|\bnjit\(", re.MULTILINE)


def bundle_path(target: str) -> Path:
    """Where the bundle of ``target`` (a key of :data:`TARGETS`) is shipped."""
    return _DATA / f"kernels_{target}.zip"


def kernel_sources() -> dict[str, str]:
    """``{path relative to the package: sha256}`` of every module that defines numba code."""
    out = {}
    for path in sorted(_PACKAGE.rglob("*.py")):
        text = path.read_bytes()
        if _DEFINES_KERNELS.search(text):
            out[path.relative_to(_PACKAGE).as_posix()] = hashlib.sha256(text).hexdigest()
    return out


def _meta(target: str) -> dict:
    import numba

    return {"numba": numba.__version__, "python": sys.implementation.cache_tag, "target": target}


def host_target() -> tuple[str | None, str]:
    """(the bundle target this process can run, or None, and why not)."""
    import numba

    mode = os.environ.get("ADTRACK_KERNEL_BUNDLE", "auto").strip().lower()
    if mode == "off":
        return None, "ADTRACK_KERNEL_BUNDLE=off"
    if mode not in ("auto", *TARGETS):
        return None, f"ADTRACK_KERNEL_BUNDLE must be auto, off or one of {', '.join(TARGETS)}, got {mode!r}"
    if not sys.platform.startswith("linux") or platform.machine().lower() not in ("x86_64", "amd64"):
        return None, "not Linux x86-64"
    if numba.config.CPU_NAME not in (None, ""):  # the user picked numba's target: compile for it
        return None, f"NUMBA_CPU_NAME={numba.config.CPU_NAME}"
    import llvmlite.binding as ll

    features = ll.get_host_cpu_features()
    for target, needed in TARGETS.items():
        if mode in ("auto", target) and all(features.get(f, False) for f in needed):
            return target, ""
    return None, "the CPU lacks a feature of " + (mode if mode != "auto" else "Haswell")


def bundle_usable() -> tuple[bool, str]:
    """(whether :func:`seed` would use a bundle here, why not)."""
    target, reason = host_target()
    if target is None:
        return False, reason
    path = bundle_path(target)
    try:
        with zipfile.ZipFile(path) as zf:
            meta = json.loads(zf.read("meta.json"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return False, f"no bundle at {path}"
    if {k: meta.get(k) for k in ("numba", "python", "target")} != _meta(target):
        return False, f"bundle built for {meta.get('numba')}/{meta.get('python')}, this is {_meta(target)}"
    if meta.get("sources") != kernel_sources():
        return False, "kernel sources changed since the bundle was built"
    return True, ""


def seed(kernels: list[tuple[str, str]]) -> bool:
    """Copy the bundle's machine code of ``kernels`` (``(module, function)`` names) into this machine's
    numba cache, keyed for this process, where not cached yet. True when every one of them is then
    in the cache (nothing left for the first frame to compile); False when the bundle cannot be used
    here or lacks one."""
    ok, _ = bundle_usable()
    if not ok:
        return False
    with zipfile.ZipFile(bundle_path(host_target()[0])) as zf:
        entries = pickle.loads(zf.read("kernels.pickle"))
    complete = True
    for module, name in kernels:
        try:
            disp = getattr(importlib.import_module(module), name)
            cache = disp._cache
            cache_file = cache._cache_file
        except (ImportError, AttributeError):
            complete = False
            continue
        stored = entries.get(f"{module}.{name}")
        if not stored:
            complete = False
            continue
        codegen = disp.targetctx.codegen()
        for sig, code_hashes, payload in stored:
            key = cache._index_key(sig, codegen)
            if key[2] != code_hashes:  # a stale entry (the sources check should have caught it)
                complete = False
                continue
            if key in cache_file._load_index():
                continue
            try:
                cache._impl.locator.ensure_cache_path()
                cache_file.save(key, pickle.loads(payload))
            except OSError:  # an unwritable cache: the kernels compile as they would without us
                return False
    return complete


def _collect(target: str) -> None:
    """In a process compiling for ``target`` into an empty cache: compile the manifest's kernels and
    write the bundle from numba's index and data files."""
    from . import compile_cache

    entries = [e for group in compile_cache._manifest().values() for e in group]
    compile_cache._compile(entries)
    kernels: dict[str, list] = {}
    for kernel in sorted({e["kernel"] for e in entries}):
        module, _, name = kernel.rpartition(".")
        cache = getattr(importlib.import_module(module), name)._cache
        cache_file = cache._cache_file
        stored = []
        for key, data_name in cache_file._load_index().items():
            sig, _magic, code_hashes = key
            stored.append((sig, code_hashes, Path(cache_file._data_path(data_name)).read_bytes()))
        kernels[kernel] = stored
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as zf:
        zf.writestr("meta.json", json.dumps({**_meta(target), "sources": kernel_sources()}, indent=1))
        zf.writestr("kernels.pickle", pickle.dumps(kernels, protocol=4))
    out = bundle_path(target)
    tmp = out.with_suffix(".tmp")
    tmp.write_bytes(buf.getvalue())
    os.replace(tmp, out)


def build(targets: list[str] | None = None) -> None:
    """Rebuild the bundles: for each target a child process compiles into an empty cache (the host
    need not run the code: LLVM generates it for the named CPU)."""
    for target in targets or list(TARGETS):
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CPU_NAME=target, NUMBA_CPU_FEATURES="", NUMBA_CACHE_DIR=cache,
                       ADTRACK_PRECOMPILE="0", ADTRACK_KERNEL_BUNDLE="off")
            subprocess.run([sys.executable, "-m", "adtrack.kernel_bundle", "--collect", target], env=env,
                           check=True)
        print(f"wrote {bundle_path(target)} ({bundle_path(target).stat().st_size / 1e6:.1f} MB)")


def _main(argv: list[str]) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m adtrack.kernel_bundle",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--build", action="store_true", help="rebuild every target's bundle")
    parser.add_argument("--collect", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.collect:
        _collect(args.collect)
    elif args.build:
        build()
    else:
        ok, why = bundle_usable()
        print(f"the {host_target()[0]} bundle is used on this machine" if ok else f"not used here: {why}")
        return 0 if ok else 1
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
