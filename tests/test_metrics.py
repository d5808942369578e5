"""OPE metrics: hand-made cases and equality with an independent MATLAB-rule computation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from adtrack.errors import AnnotationError
from adtrack.evaluation import metrics
from adtrack.evaluation.attributes import attribute_scores, fast_motion, low_resolution, sequence_attributes
from adtrack.evaluation.published import read_boxes_txt


def _gt(n: int = 10) -> np.ndarray:
    return np.array([[10.0 + 3 * i, 20.0 + i, 30.0, 40.0] for i in range(n)])


def test_perfect_tracker_scores_one() -> None:
    gt = _gt()
    s = metrics.evaluate_sequence(gt, gt)
    assert s.dp == 1.0 and s.auc == pytest.approx(20 / 21)  # IoU = 1 is not > 1
    assert np.all(s.precision == 1.0)
    assert s.success[-1] == 0.0 and np.all(s.success[:-1] == 1.0)
    assert s.norm_dp == 1.0


def test_shifted_prediction_threshold_edges() -> None:
    gt = _gt()
    pred = gt + [20.0, 0.0, 0.0, 0.0]  # 20 px error on every frame but the first (row 0 := GT)
    curve = metrics.precision_curve(pred, gt)
    assert curve[20] == 1.0  # err <= 20 counts
    assert curve[19] == pytest.approx(0.1)  # only frame 1
    # IoU of a 30-wide box shifted by 20: overlap 10*40 / (2*1200 - 400) = 0.2 -> strict > 0.2 fails
    suc = metrics.success_curve(pred, gt)
    assert suc[3] == pytest.approx(1.0)  # t = 0.15
    assert suc[4] == pytest.approx(0.1)  # t = 0.20: strict
    assert metrics.distance_precision(pred, gt) == 1.0


def test_first_row_is_replaced_by_ground_truth() -> None:
    gt = _gt(4)
    pred = gt.copy()
    pred[0] = [500, 500, 5, 5]
    assert metrics.center_errors(pred, gt)[0] == 0.0


def test_nan_and_nonpositive_predictions_take_previous_row() -> None:
    gt = _gt(6)
    pred = gt.copy()
    pred[2] = np.nan
    pred[3] = [0, 0, 0, 10]  # w <= 0
    pred[4] = [0, 0, 10, -1]  # h <= 0
    fixed = metrics.repair_predictions(pred, gt)
    np.testing.assert_array_equal(fixed[2], gt[1])
    np.testing.assert_array_equal(fixed[3], gt[1])
    np.testing.assert_array_equal(fixed[4], gt[1])
    np.testing.assert_array_equal(fixed[5], gt[5])


def test_prediction_not_repaired_where_gt_is_nan() -> None:
    gt = _gt(4)
    gt[2] = np.nan
    pred = gt.copy()
    pred[1] = [1, 1, 5, 5]
    pred[2] = np.nan  # GT NaN: the toolkit leaves it, so frame 3 inherits NaN
    pred[3] = np.nan
    fixed = metrics.repair_predictions(pred, gt)
    assert np.isnan(fixed[2]).all() and np.isnan(fixed[3]).all()
    # frame 3 then is neither precise nor a success; frame 2 (invalid GT) is precise, failed
    errs = metrics.center_errors(pred, gt)
    assert errs[2] == -1.0 and math.isnan(errs[3])
    p = metrics.precision_curve(pred, gt)
    assert p[50] == pytest.approx(3 / 4)  # frames 0, 1 (err 44.8 px) and 2, not 3
    assert p[40] == pytest.approx(2 / 4)


def test_invalid_gt_matlab_and_exclude_rules() -> None:
    gt = _gt(10)
    gt[5:7] = np.nan
    gt[8] = [5, 5, 0, 10]  # w = 0: invalid as well
    pred = gt.copy()
    pred[5:7] = [1, 1, 5, 5]
    pred[8] = [1, 1, 5, 5]
    s = metrics.evaluate_sequence(pred, gt, invalid="matlab")
    assert s.dp == 1.0  # invalid frames are precise at every threshold
    assert s.success[0] == pytest.approx(7 / 10)  # and failed at every overlap threshold
    ex = metrics.evaluate_sequence(pred, gt, invalid="exclude")
    assert ex.dp == 1.0 and ex.success[0] == 1.0
    with pytest.raises(ValueError):
        metrics.precision_curve(pred, gt, invalid="drop")


def test_validity_uses_matlab_one_based_rule() -> None:
    # 0-based x = -0.5 is 1-based 0.5 > 0: valid; 0-based x = -1 is 1-based 0: invalid
    gt = np.array([[-0.5, 0, 10, 10], [-1.0, 0, 10, 10], [3, 4, 10, 10]])
    assert metrics.valid_gt(gt).tolist() == [True, False, True]


def test_iou_and_centres() -> None:
    a = np.array([[0.0, 0, 10, 10], [0, 0, 10, 10], [0, 0, 4, 4]])
    b = np.array([[5.0, 0, 10, 10], [20, 20, 5, 5], [1, 1, 2, 2]])
    np.testing.assert_allclose(metrics.iou(a, b), [50 / 150, 0.0, 4 / 16])
    np.testing.assert_allclose(metrics.centers(a[:1]), [[4.5, 4.5]])


def test_length_mismatch_raises() -> None:
    with pytest.raises(AnnotationError):
        metrics.evaluate_sequence(_gt(5), _gt(6))


def test_aggregate_weighs_sequences_equally_and_fps() -> None:
    gt = _gt(10)
    good = metrics.evaluate_sequence(gt, gt, seconds=0.5)  # 20 fps
    bad_pred = gt + [100.0, 0, 0, 0]
    bad = metrics.evaluate_sequence(bad_pred, gt[:], seconds=1.0)  # 10 fps
    short = metrics.evaluate_sequence(gt[:2], gt[:2], fps=30.0)
    agg = metrics.aggregate([good, bad, short])
    assert agg.dp == pytest.approx((1.0 + 0.1 + 1.0) / 3)
    assert agg.fps == pytest.approx(20.0)
    assert agg.n_sequences == 3 and agg.n_frames == 22


def test_normalized_precision() -> None:
    gt = _gt(5)
    pred = gt + [3.0, 0, 0, 0]  # 3 / 30 = 0.1 normalised error
    curve = metrics.normalized_precision_curve(pred, gt)
    assert curve[10] == 1.0 and curve[9] == pytest.approx(0.2)


def test_fast_motion_and_low_resolution() -> None:
    gt = np.array([[0.0, 0, 30, 30], [10, 0, 30, 30], [31, 0, 30, 30]])
    assert fast_motion(gt)  # 21 px step between frames 1 and 2
    assert not fast_motion(gt[:2])
    gap = gt.copy()
    gap[1] = np.nan  # the big step is across an absent frame: not consecutive
    assert not fast_motion(gap[[0, 1]]) and not fast_motion(np.vstack([gt[:1], [np.nan] * 4, gt[2:]]))
    assert not low_resolution(gt)
    small = np.array([[0.0, 0, 30, 30], [0, 0, 19, 20]])
    assert low_resolution(small)  # 380 < 400 pixels
    assert not low_resolution(small, lr_area=20)
    flags = sequence_attributes(small, {"occ": 1, "IV": "0"})
    assert flags == {"OCC": True, "IV": False, "FM": False, "LR": True}


def test_attribute_scores_average_members_only() -> None:
    gt = _gt(10)
    a = metrics.evaluate_sequence(gt, gt, name="a")
    a.attributes = {"FM": True}
    b = metrics.evaluate_sequence(gt + [100.0, 0, 0, 0], gt, name="b")
    b.attributes = {"FM": False, "LR": True}
    out = attribute_scores([a, b])
    assert out["FM"].dp == 1.0 and out["FM"].n_sequences == 1
    assert out["LR"].dp == pytest.approx(0.1)


# ---- equality with an independent computation on the published MATLAB results -------------------


def _read_rows(path: Path) -> list[list[float]]:
    rows = []
    for line in path.read_text().splitlines():
        if line.strip():
            rows.append([float(v) for v in line.replace("\t", ",").replace(" ", ",").split(",") if v])
    return rows


def _reference_dp_auc(res: list[list[float]], anno: list[list[float]]) -> tuple[float, float]:
    """calcSeqErrRobust + genPerfMat, written out with plain loops on 1-based rows."""
    n = len(anno)
    res = [list(r) for r in res]
    for i in range(1, n):
        r, a = res[i], anno[i]
        bad = any(math.isnan(v) for v in r) or r[2] <= 0 or r[3] <= 0
        if bad and not any(math.isnan(v) for v in a):
            res[i] = list(res[i - 1])
    res[0] = list(anno[0])
    err, cov = [], []
    for r, a in zip(res, anno, strict=True):
        if all(v > 0 for v in a):  # NaN > 0 is False
            cx, cy = r[0] + (r[2] - 1) / 2, r[1] + (r[3] - 1) / 2
            gx, gy = a[0] + (a[2] - 1) / 2, a[1] + (a[3] - 1) / 2
            err.append(math.sqrt((cx - gx) ** 2 + (cy - gy) ** 2))
            # calcRectInt's +1-pixel rectangles
            left, right = max(r[0], a[0]), min(r[0] + r[2] - 1, a[0] + a[2] - 1)
            bottom, top = max(r[1], a[1]), min(r[1] + r[3] - 1, a[1] + a[3] - 1)
            inter = max(0.0, right - left + 1) * max(0.0, top - bottom + 1)
            cov.append(inter / (r[2] * r[3] + a[2] * a[3] - inter))
        else:
            err.append(-1.0)
            cov.append(-1.0)
    dp = sum(1 for e in err if e <= 20) / n
    success = [sum(1 for c in cov if c > k * 0.05) / n for k in range(21)]
    return dp, sum(success) / 21


def _published_pairs(shared: Path) -> list[tuple[str, str, Path, Path]]:
    pairs = []
    results = shared / "data" / "results"
    for gt_file in sorted((shared / "data" / "sequences").glob("*/*/groundtruth_rect.txt")):
        dataset, seq = gt_file.parts[-3], gt_file.parts[-2]
        for res_file in sorted(results.glob(f"{dataset}/*/{seq}.txt")):
            pairs.append((dataset, seq, gt_file, res_file))
    return pairs


def test_published_results_equal_independent_computation(shared: Path) -> None:
    pairs = _published_pairs(shared)
    assert len(pairs) >= 100  # 4 UAV123@10fps sequences x ~21 trackers + UAVDT S0601 x 38
    trackers = set()
    for _dataset, _seq, gt_file, res_file in pairs:
        anno, res = _read_rows(gt_file), _read_rows(res_file)
        ref_dp, ref_auc = _reference_dp_auc(res, anno)
        gt0 = read_boxes_txt(gt_file) - [1.0, 1.0, 0.0, 0.0]
        pred0 = read_boxes_txt(res_file) - [1.0, 1.0, 0.0, 0.0]
        s = metrics.evaluate_sequence(pred0, gt0)
        assert s.dp == pytest.approx(ref_dp, abs=1e-9), res_file
        assert s.auc == pytest.approx(ref_auc, abs=1e-9), res_file
        trackers.add(res_file.parent.name)
    assert {"BACF", "AutoTrack", "ARCF", "STRCF", "ECO_HC", "fDSST", "KCF"} <= trackers
