"""Reading MATLAB toolkit result files (.mat and txt) and showing them in reports."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from adtrack.errors import AnnotationError
from adtrack.evaluation import build_report, load_results, metrics, read_mat_result
from adtrack.evaluation.published import read_boxes_txt, read_index_tsv


def _write_toolkit_mat(path: Path, res_one_based: np.ndarray, fps: float) -> None:
    cell = np.empty((1, 1), dtype=object)
    cell[0, 0] = {"res": res_one_based, "fps": fps, "type": "rect", "len": len(res_one_based)}
    scipy.io.savemat(str(path), {"results": cell})


def test_read_mat_result_roundtrip(tmp_path: Path) -> None:
    res = np.array([[1.0, 2, 30, 40], [2, 3, 30, 41], [3.5, 4, 29, 40]])
    _write_toolkit_mat(tmp_path / "seq_T.mat", res, 42.5)
    boxes, fps = read_mat_result(tmp_path / "seq_T.mat")
    np.testing.assert_array_equal(boxes, res)
    assert fps == 42.5


def test_read_mat_rejects_other_files(tmp_path: Path) -> None:
    scipy.io.savemat(str(tmp_path / "x.mat"), {"something": np.zeros(3)})
    with pytest.raises(AnnotationError, match="results"):
        read_mat_result(tmp_path / "x.mat")
    (tmp_path / "y.mat").write_bytes(b"not a mat file")
    with pytest.raises(AnnotationError):
        read_mat_result(tmp_path / "y.mat")


def test_read_boxes_txt_separators_and_errors(tmp_path: Path) -> None:
    f = tmp_path / "a.txt"
    f.write_text("1,2,3,4\n5\t6\t7\t8\nNaN,NaN,NaN,NaN\n9 10 11 12\n")
    boxes = read_boxes_txt(f)
    assert boxes.shape == (4, 4) and np.isnan(boxes[2]).all() and boxes[3, 3] == 12
    f.write_text("1,2,3\n")
    with pytest.raises(AnnotationError, match=":1:"):
        read_boxes_txt(f)


def test_mat_and_txt_results_in_one_report(tmp_path: Path) -> None:
    # ground truth in OTB layout (1-based)
    gt1 = np.array([[11.0, 21, 30, 40]] * 6) + np.arange(6)[:, None] * [2, 1, 0, 0]
    seq_dir = tmp_path / "seqs" / "Toy" / "walk"
    seq_dir.mkdir(parents=True)
    np.savetxt(seq_dir / "groundtruth_rect.txt", gt1, fmt="%g", delimiter=",")
    pub = tmp_path / "pub" / "Toy"
    (pub / "MatTracker").mkdir(parents=True)
    (pub / "TxtTracker").mkdir(parents=True)
    _write_toolkit_mat(pub / "MatTracker" / "walk_MatTracker.mat", gt1, 55.0)
    np.savetxt(pub / "TxtTracker" / "walk.txt", gt1 + [25.0, 0, 0, 0], fmt="%g", delimiter=",")
    (tmp_path / "pub" / "index.tsv").write_text(
        "dataset\ttracker\tsequence\tframes\tmatlab_fps\tsource\nToy\tTxtTracker\twalk\t6\t12.5\tx\n")
    entries = {e.tracker: e for e in load_results(tmp_path / "pub", published=True)}
    assert entries["MatTracker"].sequence == "walk" and entries["MatTracker"].fps == 55.0
    np.testing.assert_array_equal(entries["MatTracker"].boxes[0], gt1[0] - [1, 1, 0, 0])
    assert entries["TxtTracker"].fps == 12.5
    report = build_report(tmp_path / "none", root=tmp_path / "seqs", include_published=tmp_path / "pub",
                          out_dir=tmp_path / "rep", plots=False)
    summary = report.summary("Toy")
    assert summary["MatTracker"].dp == 1.0 and summary["MatTracker"].fps == 55.0
    assert summary["TxtTracker"].dp == pytest.approx(1 / 6)  # only frame 1 (replaced by GT)
    assert report.ranking()[0] == "MatTracker"
    assert report.published == {"MatTracker", "TxtTracker"}


def test_shared_published_results_fps_from_index(shared: Path) -> None:
    results = shared / "data" / "results"
    index = read_index_tsv(results / "index.tsv")
    entries = [e for e in load_results(results, published=True) if e.dataset == "UAV123_10fps"]
    assert entries and all(e.fps == index[(e.dataset, e.tracker, e.sequence)] for e in entries)


def test_shared_published_report_table(shared: Path, tmp_path: Path) -> None:
    report = build_report(tmp_path / "ours", include_published=shared / "data" / "results",
                          out_dir=tmp_path / "rep", plots=False)
    assert set(report.datasets) == {"UAV123_10fps", "UAVDT"}  # the datasets with shared ground truth
    bacf = report.summary("UAV123_10fps")["BACF"]
    assert bacf.n_sequences == 4
    # the summary equals the mean of the per-sequence scores computed directly
    seq_root = shared / "data" / "sequences" / "UAV123_10fps"
    dps = []
    for seq in ("building5", "car14", "car16_1", "wakeboard7"):
        gt = read_boxes_txt(seq_root / seq / "groundtruth_rect.txt") - [1, 1, 0, 0]
        res_file = shared / "data" / "results" / "UAV123_10fps" / "BACF" / f"{seq}.txt"
        pred = read_boxes_txt(res_file) - [1, 1, 0, 0]
        dps.append(metrics.distance_precision(pred, gt))
    assert bacf.dp == pytest.approx(np.mean(dps), abs=1e-12)
    with open(tmp_path / "rep" / "report.csv") as f:
        rows = list(csv.DictReader(f))
    assert any(r["tracker"] == "BACF" and r["dataset"] == "all" and r["sequences"] == "5" for r in rows)
    table = report.terminal_table()
    assert "BACF" in table and "UAVDT AUC" in table
