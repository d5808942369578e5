"""Per-attribute scores: UAV123's 12 flags, and the ADTrack paper's VC FM LR OCC IV.

Our reading of the paper's attribute table (docs/adtrack-paper.tex, tab:att):

- FM, "there exist two continuous frames where the centre locations of the tracking object change
  more than 20 pixels": some pair of consecutive frames, both with valid ground truth, whose
  centres are more than ``fm_pixels`` = 20 px apart (Euclidean). A pair with an absent frame between
  them is not consecutive and does not count.
- LR, "there exist frames where the tracking object is small, whose total resolution is fewer than
  20 pixels": read literally a 20-pixel *area* would be a 4x5 box, which no UAV benchmark annotates;
  we read "20 pixels" as the side of a square, i.e. some valid frame with ``w * h < lr_area`` = 400
  pixels, which is exactly UAV123's LR rule ("fewer than 400 pixels"). ``lr_area=20`` gives the
  literal reading.
- VC, OCC, IV need hand labels: they are used when a sequence's ``attributes`` carries them.

Ground truth must be at the dataset's native resolution (the thresholds are in pixels).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from .metrics import AggregateScore, SequenceScore, aggregate, valid_gt

UAV123_ATTRIBUTES: tuple[str, ...] = ("SV", "ARC", "LR", "FM", "FOC", "POC", "OV", "BC", "IV", "VC", "CM",
                                       "SOB")
PAPER_ATTRIBUTES: tuple[str, ...] = ("VC", "FM", "LR", "OCC", "IV")


def fast_motion(gt: np.ndarray, fm_pixels: float = 20.0) -> bool:
    """True when the GT centre moves more than ``fm_pixels`` between two consecutive valid frames."""
    g = np.asarray(gt, dtype=np.float64)
    if len(g) < 2:
        return False
    valid = valid_gt(g)
    c = g[:, :2] + (g[:, 2:] - 1.0) / 2.0
    step = np.sqrt(np.sum(np.diff(c, axis=0) ** 2, axis=1))
    both = valid[1:] & valid[:-1]
    return bool(np.any(step[both] > fm_pixels))


def low_resolution(gt: np.ndarray, lr_area: float = 400.0) -> bool:
    """True when some valid GT box covers fewer than ``lr_area`` pixels."""
    g = np.asarray(gt, dtype=np.float64)
    valid = valid_gt(g)
    return bool(np.any(g[valid, 2] * g[valid, 3] < lr_area))


def _flag(value: object) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("1", "true", "yes", "y")
    return bool(value)


def sequence_attributes(gt: np.ndarray, labels: Mapping[str, object] | None = None,
                        fm_pixels: float = 20.0, lr_area: float = 400.0,
                        computed: Iterable[str] = ("FM", "LR")) -> dict[str, bool]:
    """The attribute flags of a sequence: its labels (e.g. UAV123's 12 flags), with FM and LR
    computed from the ground truth where the labels do not give them."""
    out = {str(k).upper(): _flag(v) for k, v in (labels or {}).items()}
    wanted = {a.upper() for a in computed}
    if "FM" in wanted and "FM" not in out:
        out["FM"] = fast_motion(gt, fm_pixels)
    if "LR" in wanted and "LR" not in out:
        out["LR"] = low_resolution(gt, lr_area)
    return out


@dataclass
class AttributeScore:
    attribute: str
    score: AggregateScore


def attribute_scores(scores: Iterable[SequenceScore],
                     attributes: Iterable[str] | None = None) -> dict[str, AggregateScore]:
    """DP/AUC averaged over the sequences that have each attribute (``score.attributes``)."""
    s = list(scores)
    names = list(attributes) if attributes is not None else sorted(
        {a for x in s for a, on in x.attributes.items() if on})
    out: dict[str, AggregateScore] = {}
    for name in names:
        members = [x for x in s if x.attributes.get(name, False)]
        if members:
            out[name] = aggregate(members)
    return out


def attribute_order(present: Iterable[str]) -> list[str]:
    """Paper attributes first, then UAV123's, then anything else, each group in its own order."""
    present = set(present)
    order = [a for a in PAPER_ATTRIBUTES if a in present]
    order += [a for a in UAV123_ATTRIBUTES if a in present and a not in order]
    order += sorted(present - set(order))
    return order
