"""Reports (Table IV, attributes, files, plots), benchmark statistics and the illumination table."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from adtrack.datasets.sequence import Sequence
from adtrack.errors import AnnotationError, DatasetError
from adtrack.evaluation import (
    benchmark_statistics,
    build_report,
    dataset_statistics,
    illumination_table,
    statistics_table,
)
from adtrack.evaluation.runner import write_result


def _gt(n: int, x0: float, step: float, size: float = 30.0) -> np.ndarray:
    return np.array([[x0 + step * i, 10.0, size, size] for i in range(n)])


def _setup(tmp_path: Path) -> tuple[Path, Path]:
    """Two datasets in OTB layout and results of two trackers (1-based files, 0-based in memory)."""
    seqs = tmp_path / "seqs"
    results = tmp_path / "results"
    cases = {"D1": {"fast": _gt(8, 10, 25), "slow": _gt(6, 10, 1)}, "D2": {"tiny": _gt(5, 5, 1, size=15)}}
    for ds, per in cases.items():
        for name, gt in per.items():
            d = seqs / ds / name
            d.mkdir(parents=True)
            np.savetxt(d / "groundtruth_rect.txt", gt + [1, 1, 0, 0], fmt="%g", delimiter=",")
            write_result(results / ds / "Good" / f"{name}.txt", gt, np.full(len(gt), 0.01))  # 100 fps
            drift = gt + [[8.0 * i, 0, 0, 0] for i in range(len(gt))]
            write_result(results / ds / "Drift" / f"{name}.txt", drift, np.full(len(gt), 0.1))  # 10 fps
    return seqs, results


def test_report_tables_and_files(tmp_path: Path) -> None:
    seqs, results = _setup(tmp_path)
    report = build_report(results, root=seqs, out_dir=tmp_path / "rep")
    assert report.datasets == ["D1", "D2"] and report.ranking() == ["Good", "Drift"]
    allsum = report.summary("all")
    assert allsum["Good"].dp == 1.0 and allsum["Good"].n_sequences == 3
    assert allsum["Good"].fps == pytest.approx(100.0) and allsum["Drift"].fps == pytest.approx(10.0)
    # "all" is averaged by sequences, not by datasets
    d1, d2 = report.summary("D1")["Drift"], report.summary("D2")["Drift"]
    assert allsum["Drift"].auc == pytest.approx((2 * d1.auc + d2.auc) / 3)
    table = report.terminal_table()
    assert table.index("Good") < table.index("Drift") and "all AUC" in table
    names = {p.name for p in report.files}
    for f in ("report.md", "report.csv", "report.json", "attributes.md", "all_precision.png",
              "all_precision.pdf", "D1_success.png", "D2_success.pdf"):
        assert f in names
    data = json.loads((tmp_path / "rep" / "report.json").read_text())
    per_seq = data["trackers"]["Drift"]["datasets"]["D1"]["per_sequence"]
    assert set(per_seq) == {"fast", "slow"} and 0 <= per_seq["fast"]["auc"] < 1
    assert data["trackers"]["Good"]["datasets"]["all"]["dp"] == 1.0
    assert (tmp_path / "rep" / "all_success.png").stat().st_size > 5000


def test_attribute_table_uses_computed_fm_and_lr(tmp_path: Path) -> None:
    seqs, results = _setup(tmp_path)
    report = build_report(results, root=seqs, out_dir=tmp_path / "rep", plots=False)
    per = report.attribute_summary("all")["Good"]
    assert per["FM"].n_sequences == 1  # "fast" moves 25 px a frame
    assert per["LR"].n_sequences == 1  # "tiny" is 15x15 = 225 < 400 pixels
    md = report.attribute_markdown()
    assert "FM DP" in md and "LR AUC" in md


def test_dataset_filter_and_missing_ground_truth(tmp_path: Path) -> None:
    seqs, results = _setup(tmp_path)
    report = build_report(results, root=seqs, dataset="D2", out_dir=tmp_path / "rep", plots=False)
    assert report.datasets == ["D2"]
    with pytest.raises(AnnotationError):
        build_report(results, root=tmp_path / "nowhere", out_dir=tmp_path / "rep2", plots=False)
    with pytest.raises(AnnotationError):
        build_report(tmp_path / "no_results", root=seqs)


def test_length_mismatch_is_a_warning(tmp_path: Path) -> None:
    seqs, results = _setup(tmp_path)
    write_result(results / "D1" / "Short" / "fast.txt", _gt(3, 10, 25))
    report = build_report(results, root=seqs, out_dir=tmp_path / "rep", plots=False)
    assert "Short" not in report.trackers and any("Short" in w for w in report.warnings)


def test_benchmark_statistics() -> None:
    seqs = [Sequence(name=str(n), ground_truth=np.zeros((n, 4)), frames_in_memory=[None] * n)
            for n in (5, 9, 13)]
    s = benchmark_statistics("Toy", seqs)
    assert (s.sequences, s.min_frames, s.max_frames, s.mean_frames, s.total_frames) == (3, 5, 13, 9.0, 27)
    assert benchmark_statistics("N", [216, 4571]).total_frames == 4787
    text = statistics_table([s])
    assert "Toy" in text and "27" in text
    with pytest.raises(DatasetError):
        benchmark_statistics("empty", [])


def test_dataset_statistics_of_shared(shared: Path) -> None:
    s = dataset_statistics(shared / "data" / "sequences" / "UAV123_10fps")
    counts = [len((p / "groundtruth_rect.txt").read_text().split()) for p in
              sorted((shared / "data" / "sequences" / "UAV123_10fps").iterdir())]
    assert s.sequences == 4 and s.total_frames == sum(counts) and s.max_frames == max(counts)


def test_illumination_table(tmp_path: Path) -> None:
    def seq(root: Path, name: str, level: int) -> None:
        d = root / name / "img"
        d.mkdir(parents=True)
        for i, lv in enumerate((level, 250)):  # only the first frame must matter
            cv2.imwrite(str(d / f"{i + 1:04d}.jpg"), np.full((16, 16, 3), lv, np.uint8))

    day, night = tmp_path / "day", tmp_path / "night"
    seq(day, "d1", 200)
    seq(day, "d2", 36)  # L = 36/255 = 0.141: day, but below tau = 0.15
    seq(night, "n1", 10)
    table = illumination_table([day], [night], taus=(0.12, 0.15, 0.9))
    assert table.success_rate == pytest.approx([1.0, 2 / 3, 1 / 3])
    assert table.best_tau() == 0.12
    assert "success rate" in str(table)
    with pytest.raises(DatasetError):
        illumination_table([tmp_path / "missing"], [night])


def test_shared_illumination_decider(shared: Path) -> None:
    seqs = shared / "data" / "sequences"
    table = illumination_table([seqs / "UAV123_10fps"], [seqs / "UAVDark135_noGT"], taus=(0.148,))
    assert len(table.day_luminance) == 4 and len(table.night_luminance) == 1
    assert table.success_rate[0] == 1.0
