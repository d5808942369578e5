"""Interrupted and failing benchmark runs (issue 8): ``adtrack eval`` killed with SIGKILL mid-run and
restarted completes the set with results identical to an uninterrupted run; a tracker raising on one
sequence is logged and the rest completes; an unwritable results folder fails at the start."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pytest

from adtrack.boxes import Box
from adtrack.cli.main import main
from adtrack.datasets import load_dataset
from adtrack.evaluation import run_benchmark
from adtrack.evaluation import runner as runner_module
from adtrack.evaluation.runner import is_finished, result_path
from adtrack.registry import register
from adtrack.trackers.base import Tracker

ADTRACK = Path(sys.executable).with_name("adtrack")  # the venv's console script
N_SEQUENCES, N_FRAMES = 6, 30
H, W = 90, 120


def make_dataset(root: Path, n_sequences: int = N_SEQUENCES, n_frames: int = N_FRAMES) -> Path:
    """OTB layout: <seq>/img/0001.jpg..., groundtruth_rect.txt (1-based), a textured target drifting."""
    rng = np.random.default_rng(7)
    for k in range(n_sequences):
        background = cv2.GaussianBlur(rng.integers(0, 256, (H, W, 3), dtype=np.uint8), (5, 5), 0)
        texture = rng.integers(0, 256, (20, 20, 3), dtype=np.uint8)
        folder = root / f"seq{k}" / "img"
        folder.mkdir(parents=True)
        rows = []
        for i in range(n_frames):
            frame = background.copy()
            x, y = 30 + i, 30 + i // 2
            frame[y : y + 20, x : x + 20] = texture
            assert cv2.imwrite(str(folder / f"{i + 1:04d}.jpg"), frame)
            rows.append(f"{x + 1},{y + 1},20,20")
        (root / f"seq{k}" / "groundtruth_rect.txt").write_text("\n".join(rows) + "\n")
    return root


def eval_command(root: Path, results: Path, tracker: str = "bacf") -> list[str]:
    return [
        str(ADTRACK),
        "eval",
        str(root),
        "--trackers",
        tracker,
        "--results",
        str(results),
        "--no-progress",
    ]


def cli_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update(NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    return env


def result_files(folder: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in sorted(folder.glob("*.txt")) if not p.name.endswith("_time.txt")}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_dataset(tmp_path_factory.mktemp("data") / "Tiny")


@pytest.fixture(scope="module")
def reference(dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """An uninterrupted run of the CLI."""
    results = tmp_path_factory.mktemp("reference")
    proc = subprocess.run(
        eval_command(dataset, results), capture_output=True, text=True, env=cli_env(), timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    assert f"{N_SEQUENCES} runs completed" in proc.stdout
    files = result_files(results / "Tiny" / "bacf")
    assert len(files) == N_SEQUENCES
    return files


def test_sigkill_mid_run_then_restart_gives_identical_results(
    dataset: Path, reference: dict[str, str], tmp_path: Path
) -> None:
    results = tmp_path / "results"
    out_dir = results / "Tiny" / "bacf"
    proc = subprocess.Popen(
        eval_command(dataset, results), stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=cli_env()
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if out_dir.is_dir() and result_files(out_dir):
                break
            time.sleep(0.005)
        assert proc.poll() is None, "the run finished before it could be killed: make the dataset longer"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
        proc.stdout.close()
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL

    # What the killed run left: only complete result files, each with its timing file.
    finished = result_files(out_dir)
    assert 1 <= len(finished) < N_SEQUENCES, "the kill should land mid-run"
    for name, text in finished.items():
        assert text == reference[name], f"{name} differs from the uninterrupted run"
        assert (out_dir / name.replace(".txt", "_time.txt")).is_file()
    assert not [
        p for p in out_dir.glob("*.txt") if p.name not in finished and not p.name.endswith("_time.txt")
    ]

    proc2 = subprocess.run(
        eval_command(dataset, results), capture_output=True, text=True, env=cli_env(), timeout=300
    )
    assert proc2.returncode == 0, proc2.stderr
    assert f"{N_SEQUENCES - len(finished)} runs completed, {len(finished)} already done" in proc2.stdout
    assert result_files(out_dir) == reference  # byte-identical to the uninterrupted run
    times = sorted(p.name for p in out_dir.glob("*_time.txt"))
    assert times == sorted(name.replace(".txt", "_time.txt") for name in reference)
    assert not list(out_dir.glob(".*.tmp")), "temporary files left behind"


def test_a_kill_between_the_two_writes_leaves_nothing_half_done(
    dataset: Path, reference: dict[str, str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Simulate a crash inside write_result (after the first of its two files): on resume the sequence is
    redone, so a result file never exists without its timing file, and no temporary file survives."""
    sequences = list(load_dataset(dataset))[:2]
    results = tmp_path / "results"
    real_write = runner_module._atomic_write
    calls = {"n": 0}

    def crash_on_second_write(path: Path, text: str) -> None:
        calls["n"] += 1
        if calls["n"] == 2:
            # leave a temp file as a SIGKILL during the write would, then die
            (path.parent / f".{path.name}.abc123.tmp").write_text(text[: len(text) // 2])
            raise KeyboardInterrupt
        real_write(path, text)

    monkeypatch.setattr(runner_module, "_atomic_write", crash_on_second_write)
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(sequences, ["bacf"], results, "Tiny", progress=False)
    monkeypatch.setattr(runner_module, "_atomic_write", real_write)
    out_dir = results / "Tiny" / "bacf"
    for p in out_dir.glob("*.txt"):
        if not p.name.endswith("_time.txt"):
            assert (out_dir / p.name.replace(".txt", "_time.txt")).is_file(), f"{p.name} without timings"
    summary = run_benchmark(sequences, ["bacf"], results, "Tiny", progress=False)
    assert summary.ok and len(summary.completed) == 2
    assert result_files(out_dir) == {k: reference[k] for k in ("seq0.txt", "seq1.txt")}
    assert not list(out_dir.glob(".*.tmp"))


def test_ctrl_c_in_process_stops_the_run_at_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """KeyboardInterrupt inside a sequence stops the whole run (not just that sequence) and keeps the
    sequences already finished."""
    sequences = list(load_dataset(make_dataset(tmp_path / "Tiny", n_sequences=4, n_frames=4)))
    started: list[str] = []
    real = runner_module.run_job

    def interrupt_third(job):
        started.append(job.sequence.name)
        if len(started) == 3:
            raise KeyboardInterrupt
        return real(job)

    monkeypatch.setattr(runner_module, "run_job", interrupt_third)
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(sequences, ["opencv_kcf"], tmp_path / "results", "Tiny", progress=False)
    assert started == ["seq0", "seq1", "seq2"]  # seq3 never started
    out_dir = tmp_path / "results" / "Tiny" / "opencv_kcf"
    assert sorted(result_files(out_dir)) == ["seq0.txt", "seq1.txt"]


@dataclass(frozen=True)
class _FlakyConfig:
    fail_on_update: int = 2


class _FlakyTracker(Tracker):
    """Follows the init box; raises inside update on sequences whose first pixel is pure red."""

    def _init(self, frame: np.ndarray, box: Box) -> None:
        self._box = box
        self._frames = 0
        self._explode = bool(np.array_equal(frame[0, 0], [255, 0, 0]))

    def _update(self, frame: np.ndarray) -> Box:
        self._frames += 1
        if self._explode and self._frames == self.config.fail_on_update:
            raise ZeroDivisionError("float division by zero")
        return self._box


register("_reliability_flaky", _FlakyTracker, _FlakyConfig, "test tracker that raises on marked sequences")


def test_tracker_exception_is_logged_with_the_sequence_and_the_rest_completes(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    root = make_dataset(tmp_path / "Tiny", n_sequences=3, n_frames=5)
    first = root / "seq1" / "img" / "0001.png"  # PNG keeps the marker pixel exact
    image = cv2.imread(str(root / "seq1" / "img" / "0001.jpg"))
    image[0, 0] = (0, 0, 255)  # BGR red
    (root / "seq1" / "img" / "0001.jpg").unlink()
    assert cv2.imwrite(str(first), image)
    results = tmp_path / "results"
    capfd.readouterr()
    code = main(
        [
            "eval",
            str(root),
            "--trackers",
            "_reliability_flaky,opencv_mosse",
            "--results",
            str(results),
            "--no-progress",
        ]
    )
    out, err = capfd.readouterr()
    assert code == 1
    assert "5 runs completed, 0 already done (skipped), 1 failed" in out
    failures = [line for line in err.splitlines() if line.startswith("adtrack: failed:")]
    assert len(failures) == 1
    line = failures[0]
    assert "_reliability_flaky on seq1" in line and "ZeroDivisionError" in line and "float division" in line
    assert "test_interrupt.py" in line  # where it was raised
    assert "Traceback" not in err
    flaky = results / "Tiny" / "_reliability_flaky"
    assert sorted(result_files(flaky)) == ["seq0.txt", "seq2.txt"]
    assert sorted(result_files(results / "Tiny" / "opencv_mosse")) == ["seq0.txt", "seq1.txt", "seq2.txt"]
    # A rerun retries only the failed pair.
    code = main(
        [
            "eval",
            str(root),
            "--trackers",
            "_reliability_flaky,opencv_mosse",
            "--results",
            str(results),
            "--no-progress",
        ]
    )
    out, _ = capfd.readouterr()
    assert code == 1 and "0 runs completed, 5 already done (skipped), 1 failed" in out


@pytest.mark.parametrize("kind", ["parent_is_a_file", "results_is_a_file", "read_only"])
def test_unwritable_results_folder_fails_before_any_tracking(
    tmp_path: Path, kind: str, capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    root = make_dataset(tmp_path / "Tiny", n_sequences=2, n_frames=3)
    blocker = tmp_path / "blocker"
    blocker.write_text("not a folder")
    if kind == "parent_is_a_file":
        results = blocker / "results"
    elif kind == "results_is_a_file":
        results = blocker
    else:
        if os.geteuid() == 0:
            pytest.skip("root can write into a read-only folder")
        results = tmp_path / "ro"
        results.mkdir()
        results.chmod(0o500)
    ran: list[str] = []
    monkeypatch.setattr(runner_module, "run_job", lambda job: ran.append(job.sequence.name))
    capfd.readouterr()
    started = time.perf_counter()
    try:
        code = main(["eval", str(root), "--trackers", "bacf", "--results", str(results), "--no-progress"])
    finally:
        if kind == "read_only":
            results.chmod(0o700)
    _, err = capfd.readouterr()
    assert code == 2 and ran == []
    assert time.perf_counter() - started < 10
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "not writable" in lines[0] and str(results) in lines[0]


def test_results_folder_that_becomes_unwritable_mid_run_stops_with_a_clear_error(
    tmp_path: Path, capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The disk filling up (ENOSPC) after the start check: one line naming the problem, exit 2."""
    root = make_dataset(tmp_path / "Tiny", n_sequences=3, n_frames=3)
    results = tmp_path / "results"
    real = runner_module._atomic_write
    calls = {"n": 0}

    def disk_full(path: Path, text: str) -> None:
        calls["n"] += 1
        if calls["n"] > 2:
            raise OSError(28, "No space left on device", str(path))
        real(path, text)

    monkeypatch.setattr(runner_module, "_atomic_write", disk_full)
    capfd.readouterr()
    code = main(["eval", str(root), "--trackers", "opencv_kcf", "--results", str(results), "--no-progress"])
    _, err = capfd.readouterr()
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "No space left on device" in lines[0], err
    out_dir = results / "Tiny" / "opencv_kcf"
    assert sorted(result_files(out_dir)) == ["seq0.txt"]
    assert is_finished(result_path(results, "Tiny", "opencv_kcf", "seq0"), 3)


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="needs Linux /proc")
def test_sigkill_with_worker_processes_leaves_no_orphans_and_resumes(
    dataset: Path, reference: dict[str, str], tmp_path: Path
) -> None:
    results = tmp_path / "results"
    out_dir = results / "Tiny" / "bacf"
    command = [*eval_command(dataset, results), "--workers", "2"]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=cli_env())
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if out_dir.is_dir() and result_files(out_dir):
                break
            time.sleep(0.005)
        assert proc.poll() is None, "the run finished before it could be killed"
        workers = _children(proc.pid)
        assert workers, "no worker processes found"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline and any(Path(f"/proc/{w}").exists() for w in workers):
            time.sleep(0.1)
        orphans = [w for w in workers if Path(f"/proc/{w}").exists()]
        assert not orphans, f"worker processes {orphans} outlived the killed run"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=60)
        for w in workers:  # only the processes this test started
            with contextlib.suppress(ProcessLookupError):
                os.kill(w, signal.SIGKILL)
    finished = result_files(out_dir)
    assert all(text == reference[name] for name, text in finished.items())
    proc2 = subprocess.run(
        eval_command(dataset, results), capture_output=True, text=True, env=cli_env(), timeout=300
    )
    assert proc2.returncode == 0, proc2.stderr
    assert result_files(out_dir) == reference


def test_ctrl_c_of_the_cli_exits_130_and_keeps_finished_results(
    dataset: Path, reference: dict[str, str], tmp_path: Path
) -> None:
    results = tmp_path / "results"
    out_dir = results / "Tiny" / "bacf"
    proc = subprocess.Popen(
        eval_command(dataset, results),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=cli_env(),
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if out_dir.is_dir() and result_files(out_dir):
            break
        time.sleep(0.005)
    assert proc.poll() is None, "the run finished before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "adtrack: interrupted" in err and "Traceback" not in err
    finished = result_files(out_dir)
    assert 1 <= len(finished) < N_SEQUENCES
    assert all(text == reference[name] for name, text in finished.items())
    assert not list(out_dir.glob(".*.tmp"))
