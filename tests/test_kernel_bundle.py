"""The shipped precompiled kernels (adtrack.kernel_bundle): built from the current kernel sources,
covering every first-frame kernel of the manifest, and, seeded into an empty cache, a first frame
that compiles none of them and tracks the pinned boxes and state bit for bit."""

from __future__ import annotations

import json
import os
import pickle
import platform
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from adtrack import compile_cache, kernel_bundle, reproducibility


def _bundle(target: str) -> tuple[dict, dict]:
    with zipfile.ZipFile(kernel_bundle.bundle_path(target)) as zf:
        return json.loads(zf.read("meta.json")), pickle.loads(zf.read("kernels.pickle"))


def _host_has(target: str) -> bool:
    import llvmlite.binding as ll

    features = ll.get_host_cpu_features()
    return platform.machine().lower() in ("x86_64", "amd64") and sys.platform.startswith("linux") and all(
        features.get(f, False) for f in kernel_bundle.TARGETS[target])


@pytest.mark.parametrize("target", list(kernel_bundle.TARGETS))
def test_bundle_is_built_from_the_current_kernel_sources(target: str) -> None:
    meta, _ = _bundle(target)
    assert meta["sources"] == kernel_bundle.kernel_sources(), (
        "a kernel module changed: rebuild with python -m adtrack.kernel_bundle --build")
    assert meta["target"] == target


@pytest.mark.parametrize("target", list(kernel_bundle.TARGETS))
def test_bundle_covers_every_first_frame_kernel(target: str) -> None:
    _, kernels = _bundle(target)
    manifest = json.loads(compile_cache.MANIFEST.read_text())
    for entries in manifest.values():
        for entry in entries:
            sigs = {str(tuple(sig)) for sig, _, _ in kernels.get(entry["kernel"], [])}
            assert entry["signature"] in sigs, entry


def test_host_checks(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ADTRACK_KERNEL_BUNDLE", "off")
    assert kernel_bundle.bundle_usable() == (False, "ADTRACK_KERNEL_BUNDLE=off")
    assert kernel_bundle.seed([("adtrack.features.fhog", "_fhog_stack_kernel")]) is False
    monkeypatch.setenv("ADTRACK_KERNEL_BUNDLE", "pentium")
    assert kernel_bundle.host_target()[0] is None and "pentium" in kernel_bundle.host_target()[1]
    monkeypatch.setenv("ADTRACK_KERNEL_BUNDLE", "auto")
    best = next((t for t in kernel_bundle.TARGETS if _host_has(t)), None)
    assert kernel_bundle.host_target()[0] == best


_SEEDED_FIRST_FRAMES = """
import json, sys
import numba.core.event as ev
from adtrack import compile_cache, registry, reproducibility
names = sys.argv[1].split(",")
runs = compile_cache.first_frame_runs()
ok = compile_cache.seed_from_bundle(names)
compiled = []
class Recorder(ev.Listener):
    def on_start(self, event):
        d = event.data["dispatcher"]
        compiled.append(d.py_func.__module__ + "." + d.py_func.__name__)
    def on_end(self, event):
        pass
ev.register("numba:compile", Recorder())
for name in names:
    for first, box, second in runs:
        t = registry.create(name)
        t.init(first, box)
        t.update(second)
first_frame = sorted(set(compiled))
digests = reproducibility.box_digests({"adtrack": {}, "allday": {}}, n_frames=20)
print(json.dumps({"seeded": ok, "compiled": first_frame, "digests": digests}))
"""


@pytest.mark.parametrize("target", list(kernel_bundle.TARGETS))
def test_seeded_cache_compiles_no_first_frame_kernel_and_tracks_the_pinned_bits(
    target: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if not _host_has(target):
        pytest.skip(f"this machine cannot run {target} code")
    monkeypatch.setenv("ADTRACK_KERNEL_BUNDLE", target)
    ok, why = kernel_bundle.bundle_usable()
    if not ok:
        pytest.skip(f"the bundle is not for this environment: {why}")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), ADTRACK_KERNEL_BUNDLE=target,
               ADTRACK_PRECOMPILE="0")
    names = ",".join(json.loads(compile_cache.MANIFEST.read_text()))
    out = subprocess.run([sys.executable, "-c", _SEEDED_FIRST_FRAMES, names], env=env, check=True,
                         capture_output=True, text=True, timeout=900).stdout
    result = json.loads(out.strip().splitlines()[-1])
    assert result["seeded"] is True
    manifest_kernels = {e["kernel"] for entries in json.loads(compile_cache.MANIFEST.read_text()).values()
                        for e in entries}
    assert not manifest_kernels & set(result["compiled"])
    pinned = reproducibility.pinned_digests()
    for key, digest in result["digests"].items():
        if key != "portable_math":
            assert digest == {**pinned["exact"], **pinned["state"]}[key], key
