"""One-pass-evaluation metrics, following the OTB/UAV123 MATLAB toolkit (calcSeqErrRobust, genPerfMat).

All boxes here are the project's 0-based (x, y, w, h). The toolkit's rules, restated in 0-based terms:

- centre = ``x + (w - 1) / 2`` (the offset cancels in errors, kept for fidelity);
- a ground-truth row is valid when all four *1-based* values are > 0, i.e. ``x > -1, y > -1, w > 0, h > 0``;
- a predicted row that has a NaN or ``w <= 0`` or ``h <= 0`` is replaced by the previous (already
  repaired) row, but only where the ground-truth row has no NaN (the toolkit's ``& ~isnan(r_anno)``);
  afterwards the first predicted row is replaced by the first ground-truth row;
- ``invalid="matlab"``: invalid-GT frames are precise at every distance threshold, failed at every
  overlap threshold, and the denominator is all frames. ``invalid="exclude"``: they are dropped
  (got10k's rule);
- precision: ``err <= t`` for t = 0..50 px, DP at 20 px; success: ``IoU > t`` (strict) for
  t = 0:0.05:1, AUC = mean of the 21 values; curves are averaged over sequences.

FPS follows the MATLAB toolkit: frames / seconds spent inside the tracker (init + updates).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..errors import AnnotationError

PRECISION_THRESHOLDS: np.ndarray = np.arange(0, 51, dtype=np.float64)
SUCCESS_THRESHOLDS: np.ndarray = np.linspace(0.0, 1.0, 21)
NORM_PRECISION_THRESHOLDS: np.ndarray = np.linspace(0.0, 0.5, 51)
DP_THRESHOLD: float = 20.0
NORM_DP_THRESHOLD: float = 0.2

InvalidRule = Literal["matlab", "exclude"]
_INVALID_RULES = ("matlab", "exclude")


def _as_boxes(a: np.ndarray | Iterable, what: str) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise AnnotationError(f"{what} must be an (N, 4) array of x,y,w,h rows, got shape {arr.shape}")
    return arr


def _check_rule(invalid: str) -> None:
    if invalid not in _INVALID_RULES:
        raise ValueError(f"invalid={invalid!r}; expected one of {', '.join(_INVALID_RULES)}")


def valid_gt(gt: np.ndarray) -> np.ndarray:
    """Boolean mask of ground-truth rows the toolkit counts (all four 1-based values > 0)."""
    g = _as_boxes(gt, "ground truth")
    one_based = g + np.array([1.0, 1.0, 0.0, 0.0])
    with np.errstate(invalid="ignore"):
        return np.all(one_based > 0, axis=1)


def repair_predictions(pred: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """Apply the toolkit's fix-ups: bad rows take the previous row; row 0 becomes the first GT row."""
    p = _as_boxes(pred, "predictions").copy()
    g = _as_boxes(gt, "ground truth")
    if len(p) != len(g):
        raise AnnotationError(f"{len(p)} predicted rows for {len(g)} ground-truth rows")
    if len(p) == 0:
        return p
    with np.errstate(invalid="ignore"):
        bad = np.isnan(p).any(axis=1) | (p[:, 2] <= 0) | (p[:, 3] <= 0)
    replace = bad & ~np.isnan(g).any(axis=1)
    replace[0] = False
    # Forward fill: each replaced row takes the nearest earlier row that was not replaced.
    source = np.where(replace, 0, np.arange(len(p)))
    np.maximum.accumulate(source, out=source)
    p = p[source]
    p[0] = g[0]
    return p


def centers(boxes: np.ndarray) -> np.ndarray:
    """(N, 2) box centres ``x + (w - 1) / 2, y + (h - 1) / 2``."""
    b = _as_boxes(boxes, "boxes")
    return b[:, :2] + (b[:, 2:] - 1.0) / 2.0


def center_errors(pred: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """Euclidean centre distance per frame (after :func:`repair_predictions`); -1 on invalid GT rows."""
    p = repair_predictions(pred, gt)
    err = np.sqrt(np.sum((centers(p) - centers(gt)) ** 2, axis=1))
    err[~valid_gt(gt)] = -1.0
    return err


def normalized_center_errors(pred: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """Centre distance with x and y divided by the GT width and height; -1 on invalid GT rows."""
    p = repair_predictions(pred, gt)
    g = np.asarray(gt, dtype=np.float64)
    valid = valid_gt(g)
    err = np.full(len(g), -1.0)
    d = (centers(p[valid]) - centers(g[valid])) / g[valid, 2:]
    err[valid] = np.sqrt(np.sum(d**2, axis=1))
    return err


def iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise IoU of (x, y, w, h) boxes (equal to the toolkit's +1-pixel rectangle form)."""
    a = _as_boxes(a, "boxes")
    b = _as_boxes(b, "boxes")
    iw = np.maximum(0.0, np.minimum(a[:, 0] + a[:, 2], b[:, 0] + b[:, 2]) - np.maximum(a[:, 0], b[:, 0]))
    ih = np.maximum(0.0, np.minimum(a[:, 1] + a[:, 3], b[:, 1] + b[:, 3]) - np.maximum(a[:, 1], b[:, 1]))
    inter = iw * ih
    union = a[:, 2] * a[:, 3] + b[:, 2] * b[:, 3] - inter
    with np.errstate(invalid="ignore", divide="ignore"):
        return inter / union


def overlaps(pred: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """IoU per frame (after :func:`repair_predictions`); -1 on invalid GT rows."""
    p = repair_predictions(pred, gt)
    g = np.asarray(gt, dtype=np.float64)
    valid = valid_gt(g)
    out = np.full(len(g), -1.0)
    out[valid] = iou(p[valid], g[valid])
    return out


def _curve(values: np.ndarray, valid: np.ndarray, thresholds: np.ndarray, strict: bool,
           invalid: str) -> np.ndarray:
    _check_rule(invalid)
    if invalid == "exclude":
        values = values[valid]
    if len(values) == 0:
        return np.zeros(len(thresholds))
    # NaN (a prediction that stayed NaN) compares False: neither precise nor a success.
    with np.errstate(invalid="ignore"):
        hits = values[:, None] > thresholds[None, :] if strict else values[:, None] <= thresholds[None, :]
    return hits.sum(axis=0) / len(values)


def precision_curve(pred: np.ndarray, gt: np.ndarray, thresholds: np.ndarray = PRECISION_THRESHOLDS,
                    invalid: InvalidRule = "matlab") -> np.ndarray:
    """Fraction of frames whose centre error is <= each threshold (pixels)."""
    return _curve(center_errors(pred, gt), valid_gt(gt), np.asarray(thresholds, float), False, invalid)


def normalized_precision_curve(pred: np.ndarray, gt: np.ndarray,
                               thresholds: np.ndarray = NORM_PRECISION_THRESHOLDS,
                               invalid: InvalidRule = "matlab") -> np.ndarray:
    """Precision on GT-size-normalised centre errors (thresholds 0..0.5, LaSOT/TrackingNet style)."""
    return _curve(normalized_center_errors(pred, gt), valid_gt(gt), np.asarray(thresholds, float), False,
                  invalid)


def success_curve(pred: np.ndarray, gt: np.ndarray, thresholds: np.ndarray = SUCCESS_THRESHOLDS,
                  invalid: InvalidRule = "matlab") -> np.ndarray:
    """Fraction of frames whose IoU is strictly greater than each threshold."""
    return _curve(overlaps(pred, gt), valid_gt(gt), np.asarray(thresholds, float), True, invalid)


def _at(curve: np.ndarray, thresholds: np.ndarray, t: float) -> float:
    return float(curve[int(np.argmin(np.abs(thresholds - t)))])


class _CurveScores:
    """DP, AUC and normalised DP read off the precision, success and normalised-precision curves."""

    precision: np.ndarray
    success: np.ndarray
    norm_precision: np.ndarray

    @property
    def dp(self) -> float:
        """Distance precision at 20 px."""
        return _at(self.precision, PRECISION_THRESHOLDS, DP_THRESHOLD)

    @property
    def auc(self) -> float:
        """Mean of the 21-point success curve."""
        return float(np.mean(self.success))

    @property
    def norm_dp(self) -> float:
        """Normalised precision at 0.2."""
        return _at(self.norm_precision, NORM_PRECISION_THRESHOLDS, NORM_DP_THRESHOLD)


@dataclass
class SequenceScore(_CurveScores):
    """The curves and scores of one tracker on one sequence."""

    sequence: str
    precision: np.ndarray
    success: np.ndarray
    norm_precision: np.ndarray
    n_frames: int
    seconds: float | None = None
    fps_override: float | None = None
    attributes: dict[str, bool] = field(default_factory=dict)

    @property
    def fps(self) -> float | None:
        """Frames per tracker-second (or the published FPS when given)."""
        if self.fps_override is not None:
            return float(self.fps_override)
        if self.seconds is None or self.seconds <= 0:
            return None
        return self.n_frames / self.seconds


def evaluate_sequence(pred: np.ndarray, gt: np.ndarray, name: str = "", seconds: float | None = None,
                      fps: float | None = None, invalid: InvalidRule = "matlab") -> SequenceScore:
    """Score 0-based predictions against 0-based ground truth of the same length."""
    g = _as_boxes(gt, "ground truth")
    return SequenceScore(
        sequence=name,
        precision=precision_curve(pred, g, invalid=invalid),
        success=success_curve(pred, g, invalid=invalid),
        norm_precision=normalized_precision_curve(pred, g, invalid=invalid),
        n_frames=len(g),
        seconds=seconds,
        fps_override=fps,
    )


@dataclass
class AggregateScore(_CurveScores):
    """Curves averaged over sequences (each sequence weighs the same)."""

    precision: np.ndarray
    success: np.ndarray
    norm_precision: np.ndarray
    n_sequences: int
    n_frames: int
    fps: float | None


def aggregate(scores: Iterable[SequenceScore]) -> AggregateScore:
    """Average per-sequence curves over sequences; FPS is the mean of the per-sequence FPS values
    (as the UAV toolkits print it), over the sequences that have one."""
    s = list(scores)
    if not s:
        z = np.zeros
        return AggregateScore(z(len(PRECISION_THRESHOLDS)), z(len(SUCCESS_THRESHOLDS)),
                              z(len(NORM_PRECISION_THRESHOLDS)), 0, 0, None)
    fps_values = [x.fps for x in s if x.fps is not None]
    return AggregateScore(
        precision=np.mean([x.precision for x in s], axis=0),
        success=np.mean([x.success for x in s], axis=0),
        norm_precision=np.mean([x.norm_precision for x in s], axis=0),
        n_sequences=len(s),
        n_frames=sum(x.n_frames for x in s),
        fps=float(np.mean(fps_values)) if fps_values else None,
    )


def distance_precision(pred: np.ndarray, gt: np.ndarray, invalid: InvalidRule = "matlab") -> float:
    """DP at 20 px of one sequence."""
    return _at(precision_curve(pred, gt, invalid=invalid), PRECISION_THRESHOLDS, DP_THRESHOLD)


def success_auc(pred: np.ndarray, gt: np.ndarray, invalid: InvalidRule = "matlab") -> float:
    """AUC (mean of the 21-point success curve) of one sequence."""
    return float(np.mean(success_curve(pred, gt, invalid=invalid)))
