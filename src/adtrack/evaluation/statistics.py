"""Benchmark statistics (the paper's Table II) and the illumination decider's success rate (Table I)."""

from __future__ import annotations

from collections.abc import Iterable
from collections.abc import Sequence as Seq
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..datasets.sequence import Sequence
from ..errors import DatasetError

PAPER_TAUS: tuple[float, ...] = (0.12, 0.13, 0.14, 0.15, 0.16, 0.17, 0.18, 0.19)
_IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp")


@dataclass
class BenchmarkStatistics:
    """Number of sequences, min/max/mean frames per sequence and total frames of one benchmark."""

    name: str
    sequences: int
    min_frames: int
    max_frames: int
    mean_frames: float
    total_frames: int

    def row(self) -> list[str]:
        return [self.name, str(self.sequences), str(self.min_frames), str(self.max_frames),
                f"{self.mean_frames:.0f}", str(self.total_frames)]


def benchmark_statistics(name: str, sequences: Iterable[Sequence | int]) -> BenchmarkStatistics:
    """Table II figures for ``sequences`` (Sequence objects or frame counts)."""
    counts = np.array([s if isinstance(s, int | np.integer) else len(s) for s in sequences], dtype=np.int64)
    if counts.size == 0:
        raise DatasetError(f"benchmark {name!r} has no sequences")
    return BenchmarkStatistics(name, int(counts.size), int(counts.min()), int(counts.max()),
                               float(counts.mean()), int(counts.sum()))


def dataset_statistics(root: Path | str, kind: str = "auto", name: str | None = None) -> BenchmarkStatistics:
    """Table II figures of the dataset at ``root`` (any layout adtrack.datasets.load_dataset reads)."""
    from ..datasets import load_dataset

    ds = load_dataset(root, kind=kind)
    return benchmark_statistics(name or ds.name, ds.sequences)


def statistics_table(stats: Iterable[BenchmarkStatistics]) -> str:
    """A fixed-width text table of several benchmarks' statistics."""
    header = ["benchmark", "sequences", "min", "max", "mean", "total frames"]
    rows = [s.row() for s in stats]
    return _text_table(header, rows)


def _text_table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    fmt = "  ".join(f"{{:<{w}}}" if i == 0 else f"{{:>{w}}}" for i, w in enumerate(widths))
    lines = [fmt.format(*header), "  ".join("-" * w for w in widths)]
    lines += [fmt.format(*r) for r in rows]
    return "\n".join(lines)


def _first_frames_of_root(root: Path) -> list[Path]:
    """First frame of every sequence under ``root``: through adtrack.datasets.load_dataset when the
    layout is recognised, otherwise the first image of every folder that holds images."""
    try:
        from ..datasets import load_dataset  # type: ignore[attr-defined]
    except ImportError:
        load_dataset = None
    if load_dataset is not None:
        try:
            ds = load_dataset(root)
            firsts = [s.frame_paths[0] for s in ds.sequences if s.frame_paths]
            if firsts:
                return firsts
        except Exception:  # unrecognised layout: fall back to scanning folders
            pass
    firsts = []
    for d in sorted({p.parent for p in root.rglob("*") if p.suffix.lower() in _IMAGE_SUFFIXES}):
        images = sorted(p for p in d.iterdir() if p.suffix.lower() in _IMAGE_SUFFIXES)
        firsts.append(images[0])
    return firsts


@dataclass
class IlluminationTable:
    """Success rate of the night decider for each tau over day and night first frames."""

    taus: list[float]
    success_rate: list[float]
    day_luminance: list[float] = field(default_factory=list)
    night_luminance: list[float] = field(default_factory=list)

    def best_tau(self) -> float:
        return self.taus[int(np.argmax(self.success_rate))]

    def __str__(self) -> str:
        header = ["tau", *(f"{t:.3g}" for t in self.taus)]
        row = ["success rate", *(f"{r:.3f}" for r in self.success_rate)]
        return (_text_table(header, [row])
                + f"\n({len(self.day_luminance)} day and {len(self.night_luminance)} night first frames)")


def illumination_table(day_roots: Seq[Path | str], night_roots: Seq[Path | str],
                       taus: Seq[float] = PAPER_TAUS) -> IlluminationTable:
    """Table I: fraction of first frames the decider classifies right (night iff L_avg < tau)."""
    from ..datasets.sequence import read_frame
    from ..illumination import log_average_luminance

    def luminances(roots: Seq[Path | str]) -> list[float]:
        out: list[float] = []
        for r in roots:
            root = Path(r)
            if not root.is_dir():
                raise DatasetError(f"{root} is not a folder")
            frames = _first_frames_of_root(root)
            if not frames:
                raise DatasetError(f"no image sequences found under {root}")
            out += [log_average_luminance(read_frame(f)) for f in frames]
        return out

    day = luminances(day_roots)
    night = luminances(night_roots)
    total = len(day) + len(night)
    if total == 0:
        raise DatasetError("no day or night roots given")
    d, n = np.asarray(day), np.asarray(night)
    rates = [float((np.sum(d >= t) + np.sum(n < t)) / total) for t in taus]
    return IlluminationTable([float(t) for t in taus], rates, day, night)
