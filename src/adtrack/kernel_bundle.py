"""Precompiled first-frame kernels shipped with the package, so a new machine does not wait for numba.

numba compiles adtrack's kernels for the CPU it runs on and caches the machine code per machine, so a
fresh install waits for the compiler on its first frame (about 30 s of CPU on 2 slow cores). The
package ships that cache for one x86-64 level instead (``data/kernels_haswell.zip``: the kernels of
every numba tracker's first frame, :mod:`adtrack.compile_cache`'s manifest, compiled for LLVM's
``haswell`` CPU: AVX2, FMA, BMI2, as the ``avx2`` kind of :mod:`adtrack.reproducibility`), and
:func:`seed` copies it into this machine's numba cache, under this machine's keys, before the first
frame. The code is what numba compiles with ``NUMBA_CPU_NAME=haswell``, whose boxes and state are the
same bits as every other x86-64 target's (tested), so seeding changes no result, only the wait.

It is used only where it is that code: a Linux x86-64 CPU with every Haswell feature, the numba
version and Python that built it, and unchanged kernel sources (each kernel module's sha256 is in
the bundle). On an AVX-512 CPU a native compile is faster per frame (512-bit vectors), so there
the bundle is left out unless ``ADTRACK_KERNEL_BUNDLE=always``; ``ADTRACK_KERNEL_BUNDLE=off``
never uses it. ``python -m adtrack.kernel_bundle --build`` rebuilds it after a kernel changes.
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

__all__ = ["BUNDLE", "bundle_usable", "kernel_sources", "seed"]

BUNDLE = Path(__file__).parent / "data" / "kernels_haswell.zip"
TARGET = "haswell"
# LLVM's haswell CPU: what its code may use beyond x86-64's baseline
_TARGET_FEATURES = ("avx", "avx2", "bmi", "bmi2", "cx16", "f16c", "fma", "lzcnt", "movbe", "popcnt",
                    "sse3", "sse4.1", "sse4.2", "ssse3", "xsave")
_PACKAGE = Path(__file__).parent
_DEFINES_KERNELS = re.compile(rb"^\s*@(?:njit|intrinsic)\b|\bnjit\(", re.MULTILINE)


def kernel_sources() -> dict[str, str]:
    """``{path relative to the package: sha256}`` of every module that defines numba code."""
    out = {}
    for path in sorted(_PACKAGE.rglob("*.py")):
        text = path.read_bytes()
        if _DEFINES_KERNELS.search(text):
            out[path.relative_to(_PACKAGE).as_posix()] = hashlib.sha256(text).hexdigest()
    return out


def _meta() -> dict:
    import numba

    return {"numba": numba.__version__, "python": sys.implementation.cache_tag, "target": TARGET}


def _host_reason() -> str | None:
    """Why this process cannot run the bundle's code (None when it can)."""
    import numba

    mode = os.environ.get("ADTRACK_KERNEL_BUNDLE", "auto").strip().lower()
    if mode == "off":
        return "ADTRACK_KERNEL_BUNDLE=off"
    if not sys.platform.startswith("linux") or platform.machine().lower() not in ("x86_64", "amd64"):
        return "not Linux x86-64"
    if numba.config.CPU_NAME not in (None, "", TARGET):  # the user picked a target: compile for it
        return f"NUMBA_CPU_NAME={numba.config.CPU_NAME}"
    import llvmlite.binding as ll

    features = ll.get_host_cpu_features()
    if not all(features.get(f, False) for f in _TARGET_FEATURES):
        return "the CPU lacks a Haswell feature"
    if mode != "always" and features.get("avx512f", False):
        return "AVX-512 CPU (a native compile is faster; ADTRACK_KERNEL_BUNDLE=always to use it)"
    return None


def bundle_usable() -> tuple[bool, str]:
    """(whether :func:`seed` would use the bundle here, why not)."""
    reason = _host_reason()
    if reason is not None:
        return False, reason
    try:
        with zipfile.ZipFile(BUNDLE) as zf:
            meta = json.loads(zf.read("meta.json"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return False, f"no bundle at {BUNDLE}"
    if {k: meta.get(k) for k in ("numba", "python", "target")} != _meta():
        return False, f"bundle built for {meta.get('numba')}/{meta.get('python')}, this is {_meta()}"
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
    with zipfile.ZipFile(BUNDLE) as zf:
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


def _collect(out: Path) -> None:
    """In a process compiling for TARGET into an empty cache: compile the manifest's kernels and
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
        zf.writestr("meta.json", json.dumps({**_meta(), "sources": kernel_sources()}, indent=1))
        zf.writestr("kernels.pickle", pickle.dumps(kernels, protocol=4))
    tmp = out.with_suffix(".tmp")
    tmp.write_bytes(buf.getvalue())
    os.replace(tmp, out)


def build(out: Path = BUNDLE) -> None:
    """Rebuild the bundle: a child process compiles for TARGET into an empty cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CPU_NAME=TARGET, NUMBA_CPU_FEATURES="", NUMBA_CACHE_DIR=cache,
                   ADTRACK_PRECOMPILE="0", ADTRACK_KERNEL_BUNDLE="off")
        subprocess.run([sys.executable, "-m", "adtrack.kernel_bundle", "--collect", str(out)], env=env,
                       check=True)


def _main(argv: list[str]) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m adtrack.kernel_bundle",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--build", action="store_true", help=f"rebuild {BUNDLE.name}")
    parser.add_argument("--collect", help=argparse.SUPPRESS)
    parser.add_argument("--check", action="store_true", help="say whether this machine can use it")
    args = parser.parse_args(argv)
    if args.collect:
        _collect(Path(args.collect))
    elif args.build:
        build()
        print(f"wrote {BUNDLE} ({BUNDLE.stat().st_size / 1e6:.1f} MB)")
    else:
        ok, why = bundle_usable()
        print("usable on this machine" if ok else f"not used here: {why}")
        return 0 if ok else 1
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
