"""Precision and success plots in the style of the paper's Fig. 7 (scores in the legend)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .metrics import PRECISION_THRESHOLDS, SUCCESS_THRESHOLDS, AggregateScore

_STYLES = ["-", "--", "-.", ":"]


def _figure(curves: Mapping[str, tuple[np.ndarray, float]], x: np.ndarray, title: str, xlabel: str,
            ylabel: str, out_base: Path, formats: tuple[str, ...]) -> list[Path]:
    # Figure + Agg canvas directly: no pyplot global state, works headless.
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.0, 4.0), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    cmap = matplotlib.colormaps["tab10"]
    ranked = sorted(curves.items(), key=lambda kv: -kv[1][1])
    for i, (name, (y, score)) in enumerate(ranked):
        ax.plot(x, y, _STYLES[(i // 10) % len(_STYLES)], color=cmap(i % 10),
                linewidth=2.0 if i == 0 else 1.3, label=f"{name} [{score:.3f}]")
    ax.set_xlim(float(x[0]), float(x[-1]))
    ax.set_ylim(0.0, 1.0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if len(ranked) <= 12:
        ax.legend(loc="lower right" if "Precision" in title else "lower left", fontsize=7)
    else:  # too many entries to fit inside the axes
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=6, ncol=1 + len(ranked) // 30)
    out_base.parent.mkdir(parents=True, exist_ok=True)
    written = []
    for fmt in formats:
        path = out_base.with_suffix(f".{fmt}")
        fig.savefig(path, bbox_inches="tight")
        written.append(path)
    return written


def precision_plot(scores: Mapping[str, AggregateScore], out_base: Path, title: str = "",
                   formats: tuple[str, ...] = ("png", "pdf")) -> list[Path]:
    """Precision plot (legend: DP at 20 px); writes ``out_base.png`` / ``.pdf``."""
    curves = {k: (v.precision, v.dp) for k, v in scores.items()}
    return _figure(curves, PRECISION_THRESHOLDS, f"Precision plots of OPE {title}".strip(),
                   "Location error threshold", "Precision", Path(out_base), formats)


def success_plot(scores: Mapping[str, AggregateScore], out_base: Path, title: str = "",
                 formats: tuple[str, ...] = ("png", "pdf")) -> list[Path]:
    """Success plot (legend: AUC); writes ``out_base.png`` / ``.pdf``."""
    curves = {k: (v.success, v.auc) for k, v in scores.items()}
    return _figure(curves, SUCCESS_THRESHOLDS, f"Success plots of OPE {title}".strip(),
                   "Overlap threshold", "Success rate", Path(out_base), formats)
