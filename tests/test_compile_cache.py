"""The one-line notice before numba compiles the trackers' kernels on a new machine."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adtrack import compile_cache
from adtrack.features import fhog

NOTICE = "adtrack: compiling the trackers' kernels for this machine on all cores (once; 10 to 30 s)..."


def test_cache_is_seen_once_kernels_ran() -> None:
    fhog(np.zeros((16, 16, 3), np.uint8))
    assert compile_cache.kernels_cached()


def test_notice_only_when_the_cache_is_cold(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(compile_cache, "_cache_roots", lambda: [tmp_path / "missing", tmp_path])
    assert not compile_cache.kernels_cached()
    compile_cache.note_if_compiling(["opencv_csrt"])  # OpenCV's trackers compile nothing
    assert capsys.readouterr().err == ""
    compile_cache.note_if_compiling(["bacf", "opencv_csrt"])
    assert capsys.readouterr().err.splitlines() == [NOTICE]
    nested = tmp_path / "src" / "adtrack" / "features"
    nested.mkdir(parents=True)
    (nested / "fhog._fhog_stack_kernel-209.py311.nbi").write_bytes(b"")
    assert compile_cache.kernels_cached()
    compile_cache.note_if_compiling(["adtrack"])
    assert capsys.readouterr().err == ""


def test_manifest_signatures_are_numba_types() -> None:
    manifest = json.loads(compile_cache.MANIFEST.read_text())
    assert "adtrack" in manifest
    for entries in manifest.values():
        for entry in entries:
            assert compile_cache._signature(entry["signature"]) is not None, entry


def test_parts_split_the_kernels_by_module() -> None:
    entries = compile_cache._parts(["adtrack", "bacf"], 1)[0]
    parts = compile_cache._parts(["adtrack", "bacf"], 2)
    assert sorted(map(str, entries)) == sorted(str(e) for part in parts for e in part)
    modules = [{e["kernel"].rpartition(".")[0] for e in part} for part in parts]
    assert not modules[0] & modules[1]
    assert all(parts)


# in a fresh process: which kernels the first box of each tracker (day and night) specializes after
# the manifest's kernels were compiled or loaded (a warm cache loads and a cold one compiles them:
# either way every compiled or loaded specialization is in the dispatchers' overloads)
_FIRST_FRAME_AFTER_PRECOMPILE = """
import gc, sys
from numba.core.registry import CPUDispatcher
from adtrack import compile_cache, registry
names = sys.argv[1].split(",")
runs = compile_cache.first_frame_runs()
def specializations():
    return {(d.py_func.__module__ + "." + d.py_func.__name__, str(sig)) for d in gc.get_objects()
            if isinstance(d, CPUDispatcher) and d.py_func.__module__.startswith("adtrack.")
            for sig in d.overloads}
compile_cache._compile(compile_cache._parts(names, 1)[0])
before = specializations()
for name in names:
    for first, box, second in runs:
        t = registry.create(name)
        t.init(first, box)
        t.update(second)
print(sorted(specializations() - before))
"""


@pytest.mark.slow
def test_manifest_covers_the_first_frame() -> None:
    """Stale manifest entries (a kernel's argument types changed) would leave the first frame to
    compile lazily again: ``python -m adtrack.compile_cache --write-manifest`` re-records them."""
    names = ",".join(json.loads(compile_cache.MANIFEST.read_text()))
    out = subprocess.run([sys.executable, "-c", _FIRST_FRAME_AFTER_PRECOMPILE, names], check=True,
                         capture_output=True, text=True, timeout=600).stdout
    assert out.strip() == "[]"


def test_init_compiles_on_every_core_once_per_tracker_on_a_cold_cache(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    import adtrack
    from adtrack import synthetic

    calls: list[list[str]] = []
    monkeypatch.setattr(compile_cache, "_ensured", set())
    monkeypatch.setattr(compile_cache, "kernels_cached", lambda: False)
    monkeypatch.setattr(compile_cache, "seed_from_bundle", lambda names: False)  # no usable bundle
    monkeypatch.setattr(compile_cache, "precompile", lambda names: calls.append(list(names)))
    monkeypatch.delenv("ADTRACK_PRECOMPILE", raising=False)
    seq = synthetic.make_sequence(n_frames=1)
    with caplog.at_level("WARNING", logger="adtrack"):
        for name in ("bacf", "bacf", "opencv_kcf"):
            adtrack.create(name).init(seq.frame(0), seq.init_box)
    assert calls == [["bacf"]]  # once, and OpenCV's trackers compile nothing
    assert [r.getMessage() for r in caplog.records] == [NOTICE]
    monkeypatch.setenv("ADTRACK_PRECOMPILE", "0")
    adtrack.create("adtrack").init(seq.frame(0), seq.init_box)
    assert calls == [["bacf"]]  # switched off: the kernels compile lazily


def test_a_seeded_cache_needs_no_compile_and_no_notice(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture, capsys: pytest.CaptureFixture[str]
) -> None:
    import adtrack
    from adtrack import synthetic

    seeded: list[list[str]] = []
    calls: list[list[str]] = []
    monkeypatch.setattr(compile_cache, "_ensured", set())
    monkeypatch.setattr(compile_cache, "kernels_cached", lambda: False)
    monkeypatch.setattr(compile_cache, "seed_from_bundle", lambda names: seeded.append(names) or True)
    monkeypatch.setattr(compile_cache, "precompile", lambda names: calls.append(list(names)))
    monkeypatch.delenv("ADTRACK_PRECOMPILE", raising=False)
    seq = synthetic.make_sequence(n_frames=1)
    with caplog.at_level("WARNING", logger="adtrack"):
        adtrack.create("bacf").init(seq.frame(0), seq.init_box)
        compile_cache.prepare(["adtrack", "opencv_csrt"])
    assert seeded == [["bacf"], ["adtrack"]] and calls == []
    assert caplog.records == [] and capsys.readouterr().err == ""
