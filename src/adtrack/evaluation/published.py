"""Result files on disk: MATLAB toolkit ``.mat`` files and plain text, ours and published ones.

Layout: ``<results>/<dataset>/<tracker>/<seq>.txt`` (or ``<seq>.mat`` / ``<seq>_<tracker>.mat``), boxes
1-based; our runner adds ``<seq>_time.txt`` (per-frame tracker seconds). An optional
``<results>/index.tsv`` (columns dataset, tracker, sequence, frames, matlab_fps, ...) gives the FPS
of published text results.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import AnnotationError

_SPLIT = re.compile(r"[,\s;]+")


def read_boxes_txt(path: Path | str) -> np.ndarray:
    """Read an x,y,w,h text file (comma, tab or space separated) as an (N, 4) float array, as stored."""
    p = Path(path)
    rows: list[list[float]] = []
    try:
        text = p.read_text()
    except OSError as exc:
        raise AnnotationError(f"cannot read {p}: {exc.strerror}") from None
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line:
            continue
        parts = [t for t in _SPLIT.split(line) if t]
        if len(parts) != 4:
            raise AnnotationError(f"{p}:{number}: expected 4 values x,y,w,h, got {len(parts)}")
        try:
            rows.append([float(t) for t in parts])
        except ValueError:
            raise AnnotationError(f"{p}:{number}: non-numeric value in {line!r}") from None
    return np.asarray(rows, dtype=np.float64).reshape(-1, 4)


def read_times_txt(path: Path | str) -> np.ndarray:
    """Read a per-frame seconds file (one number a line)."""
    p = Path(path)
    try:
        values = [float(t) for t in p.read_text().split()]
    except OSError as exc:
        raise AnnotationError(f"cannot read {p}: {exc.strerror}") from None
    except ValueError:
        raise AnnotationError(f"{p}: non-numeric time value") from None
    return np.asarray(values, dtype=np.float64)


def _field(obj: object, name: str) -> object:
    if isinstance(obj, dict):
        return obj.get(name)
    if isinstance(obj, np.ndarray) and obj.dtype.names and name in obj.dtype.names:
        return obj[name]
    return getattr(obj, name, None)


def read_mat_result(path: Path | str) -> tuple[np.ndarray, float | None]:
    """Read a MATLAB toolkit result: ``results{1}.res`` (1-based N x 4) and ``results{1}.fps``."""
    import scipy.io

    p = Path(path)
    try:
        mat = scipy.io.loadmat(str(p), squeeze_me=True, struct_as_record=False)
    except Exception as exc:  # scipy raises several unrelated types for corrupt files
        raise AnnotationError(f"cannot read MATLAB file {p}: {exc}") from None
    results = mat.get("results")
    if results is None:
        raise AnnotationError(f"{p} has no variable 'results'")
    entry = results
    while isinstance(entry, np.ndarray) and entry.dtype == object:
        if entry.size == 0:
            raise AnnotationError(f"{p}: 'results' is empty")
        entry = entry.flat[0]
    res = _field(entry, "res")
    if res is None:
        raise AnnotationError(f"{p}: results{{1}} has no field 'res'")
    boxes = np.asarray(res, dtype=np.float64)
    if boxes.ndim == 1 and boxes.size == 4:
        boxes = boxes.reshape(1, 4)
    if boxes.ndim != 2 or boxes.shape[1] != 4:
        raise AnnotationError(f"{p}: results{{1}}.res has shape {boxes.shape}, expected N x 4")
    fps_raw = _field(entry, "fps")
    fps = None
    if fps_raw is not None and np.size(fps_raw) == 1:
        fps = float(np.asarray(fps_raw, dtype=np.float64).reshape(-1)[0])
    return boxes, fps


def read_index_tsv(path: Path | str) -> dict[tuple[str, str, str], float]:
    """``(dataset, tracker, sequence) -> matlab fps`` from an index.tsv."""
    out: dict[tuple[str, str, str], float] = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f, delimiter="\t"):
            try:
                out[(row["dataset"], row["tracker"], row["sequence"])] = float(row["matlab_fps"])
            except (KeyError, TypeError, ValueError):
                continue
    return out


@dataclass
class ResultEntry:
    """One tracker's result on one sequence: 0-based boxes plus its timing, however it was recorded."""

    dataset: str
    tracker: str
    sequence: str
    path: Path
    boxes: np.ndarray  # 0-based
    seconds: float | None = None
    fps: float | None = None
    published: bool = False


def _sequence_name(path: Path, tracker: str) -> str | None:
    stem = path.stem
    if path.suffix == ".txt" and stem.endswith("_time"):
        return None
    if path.suffix == ".mat" and stem.endswith("_" + tracker):
        stem = stem[: -len(tracker) - 1]
    return stem


def load_results(results_dir: Path | str, published: bool = False) -> list[ResultEntry]:
    """Every result under ``<results_dir>/<dataset>/<tracker>/``; boxes converted to 0-based."""
    root = Path(results_dir)
    if not root.is_dir():
        raise AnnotationError(f"results folder {root} does not exist")
    index_path = root / "index.tsv"
    index = read_index_tsv(index_path) if index_path.is_file() else {}
    entries: list[ResultEntry] = []
    for dataset_dir in sorted(d for d in root.iterdir() if d.is_dir()):
        for tracker_dir in sorted(d for d in dataset_dir.iterdir() if d.is_dir()):
            tracker = tracker_dir.name
            seen: set[str] = set()
            for f in sorted(tracker_dir.iterdir()):
                if f.suffix not in (".txt", ".mat") or f.name.startswith("."):
                    continue
                seq = _sequence_name(f, tracker)
                if seq is None or seq in seen:
                    continue
                fps: float | None = None
                seconds: float | None = None
                if f.suffix == ".mat":
                    boxes, fps = read_mat_result(f)
                else:
                    boxes = read_boxes_txt(f)
                    times = tracker_dir / f"{seq}_time.txt"
                    if times.is_file():
                        seconds = float(read_times_txt(times).sum())
                if fps is None:
                    fps = index.get((dataset_dir.name, tracker, seq))
                seen.add(seq)
                entries.append(ResultEntry(dataset_dir.name, tracker, seq, f, boxes - [1.0, 1.0, 0.0, 0.0],
                                           seconds, fps, published))
    return entries
