"""The benchmark runner: result files, resume, failures, process pool and a local Dask cluster."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from adtrack.boxes import Box
from adtrack.datasets.sequence import Sequence
from adtrack.errors import AdtrackError, UnknownTrackerError
from adtrack.evaluation import run_benchmark
from adtrack.evaluation.published import read_boxes_txt, read_times_txt
from adtrack.evaluation.runner import Job, is_finished, run_job
from adtrack.registry import register
from adtrack.trackers.base import Tracker


def toy_sequence(name: str, n: int = 10, seed: int = 0, nan_init: bool = False) -> Sequence:
    rng = np.random.default_rng(seed)
    bg = rng.integers(0, 80, size=(72, 96, 3), dtype=np.uint8)
    frames, gt = [], []
    for i in range(n):
        f = bg.copy()
        x, y = 20 + 2 * i, 20 + i
        f[y : y + 16, x : x + 16] = [220, 60, 30]
        frames.append(f)
        gt.append([x, y, 16, 16])
    gt_arr = np.asarray(gt, dtype=np.float64)
    if nan_init:
        gt_arr[0] = np.nan
    return Sequence(name=name, ground_truth=gt_arr, frames_in_memory=frames, dataset="Toy")


@dataclass(frozen=True)
class _StillConfig:
    fail_on: str = ""


class _StillTracker(Tracker):
    """Returns the init box shifted by one pixel per frame; raises on the sequence named fail_on."""

    def _init(self, frame: np.ndarray, box: Box) -> None:
        self._b = np.array(box, dtype=np.float64)
        if self.config.fail_on and frame[0, 0, 0] == 255:
            raise RuntimeError("synthetic failure")

    def _update(self, frame: np.ndarray) -> Box:
        self._b[0] += 1.0
        return Box(*self._b)


register("_test_still", _StillTracker, _StillConfig, "test tracker")


def test_writes_one_based_results_and_times(tmp_path: Path) -> None:
    seqs = [toy_sequence("a"), toy_sequence("b", n=7, seed=1)]
    summary = run_benchmark(seqs, ["_test_still"], tmp_path, "Toy", progress=False)
    assert sorted(summary.completed) == [("_test_still", "a"), ("_test_still", "b")] and summary.ok
    res = read_boxes_txt(tmp_path / "Toy" / "_test_still" / "a.txt")
    np.testing.assert_allclose(res[0], seqs[0].ground_truth[0] + [1, 1, 0, 0])
    np.testing.assert_allclose(res[3], seqs[0].ground_truth[0] + [1 + 3, 1, 0, 0])
    times = read_times_txt(tmp_path / "Toy" / "_test_still" / "b_time.txt")
    assert times.shape == (7,) and np.all(times >= 0)
    assert not list((tmp_path / "Toy" / "_test_still").glob("*.tmp"))  # atomic writes left no temp files


def test_resume_skips_finished_and_redoes_truncated(tmp_path: Path) -> None:
    seqs = [toy_sequence("a"), toy_sequence("b")]
    run_benchmark(seqs, ["_test_still"], tmp_path, "Toy", progress=False)
    target = tmp_path / "Toy" / "_test_still" / "b.txt"
    target.write_text("".join(target.read_text().splitlines(keepends=True)[:4]))  # interrupted file
    assert not is_finished(target, 10)
    again = run_benchmark(seqs, ["_test_still"], tmp_path, "Toy", progress=False)
    assert again.skipped == [("_test_still", "a")] and again.completed == [("_test_still", "b")]
    assert is_finished(target, 10)


def test_failure_is_reported_and_the_rest_completes(tmp_path: Path) -> None:
    bad = toy_sequence("bad")
    bad.frames_in_memory[0][0, 0] = 255
    seqs = [toy_sequence("ok1"), bad, toy_sequence("ok2")]
    summary = run_benchmark(seqs, ["_test_still"], tmp_path, "Toy", progress=False,
                            overrides={"_test_still": {"fail_on": "bad"}})
    assert sorted(summary.completed) == [("_test_still", "ok1"), ("_test_still", "ok2")]
    assert len(summary.failed) == 1
    tracker, seq, message = summary.failed[0]
    assert (tracker, seq) == ("_test_still", "bad") and "synthetic failure" in message
    assert "\n" not in message
    assert not (tmp_path / "Toy" / "_test_still" / "bad.txt").exists()


def test_checks_before_any_work(tmp_path: Path) -> None:
    with pytest.raises(UnknownTrackerError):
        run_benchmark([toy_sequence("a")], ["no_such_tracker"], tmp_path, "Toy", progress=False)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(AdtrackError, match="not writable"):
        run_benchmark([toy_sequence("a")], ["_test_still"], blocker / "sub", "Toy", progress=False)
    if os.geteuid() != 0:  # root can write anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        try:
            with pytest.raises(AdtrackError, match="not writable"):
                run_benchmark([toy_sequence("a")], ["_test_still"], ro, "Toy", progress=False)
        finally:
            ro.chmod(0o700)
    assert not (tmp_path / "Toy").exists()


def test_run_job_reports_bad_init_box() -> None:
    result = run_job(Job("_test_still", toy_sequence("n", nan_init=True)))
    assert result.boxes is None and "NaN" in (result.error or "")


def test_process_pool_matches_inline(tmp_path: Path) -> None:
    seqs = [toy_sequence("a"), toy_sequence("b", seed=1), toy_sequence("bad", nan_init=True)]
    inline = run_benchmark(seqs, ["opencv_kcf"], tmp_path / "inline", "Toy", progress=False)
    pooled = run_benchmark(seqs, ["opencv_kcf"], tmp_path / "pool", "Toy", workers=2, progress=False)
    assert sorted(inline.completed) == sorted(pooled.completed) == [("opencv_kcf", "a"), ("opencv_kcf", "b")]
    assert [f[:2] for f in pooled.failed] == [("opencv_kcf", "bad")]
    for s in ("a", "b"):
        np.testing.assert_array_equal(read_boxes_txt(tmp_path / "inline" / "Toy" / "opencv_kcf" / f"{s}.txt"),
                                      read_boxes_txt(tmp_path / "pool" / "Toy" / "opencv_kcf" / f"{s}.txt"))


def test_dask_local_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, processes=True, threads_per_worker=1, dashboard_address=None,
                                  silence_logs=40) as cluster:
        seqs = [toy_sequence("a"), toy_sequence("b", seed=1), toy_sequence("bad", nan_init=True)]
        summary = run_benchmark(seqs, ["opencv_mosse", "opencv_kcf"], tmp_path, "Toy",
                                scheduler=cluster.scheduler_address, progress=False)
    assert len(summary.completed) == 4
    assert sorted(f[:2] for f in summary.failed) == [("opencv_kcf", "bad"), ("opencv_mosse", "bad")]
    for tracker in ("opencv_mosse", "opencv_kcf"):
        for s in ("a", "b"):
            assert is_finished(tmp_path / "Toy" / tracker / f"{s}.txt", 10)
