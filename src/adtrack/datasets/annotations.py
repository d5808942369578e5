"""Reading and writing x,y,w,h box files (ground truth and tracker results).

The parser keeps the FILE's pixel convention: OTB/UAV123/DTB70/UAVDT/UAVDark135 files are 1-based,
VOT files 0-based. The loaders convert to the 0-based ``Sequence.ground_truth``.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from pathlib import Path

import numpy as np

from ..errors import AnnotationError

# Any run of commas, semicolons, tabs or spaces separates two values.
_SPLIT = re.compile(r"[,;\s]+")
# Only CR, LF and CRLF end a line: str.splitlines() also breaks at \f, \v, \x1c-\x1e, \x85 and
# \u2028, which would make the line numbers in error messages disagree with an editor's.
_LINES = re.compile(r"\r\n|\r|\n")
# Leading/trailing separators, any whitespace (\f, \v, NBSP, ...) and a byte-order mark.
_EDGES = re.compile(r"^[,;\s\ufeff]+|[,;\s\ufeff]+$")


def polygon_to_bbox(polygon: np.ndarray) -> np.ndarray:
    """Axis-aligned (x, y, w, h) boxes of (N, 2k) polygons given as x1,y1,x2,y2,...

    ``w = max(x) - min(x)`` (and likewise ``h``), the rule of the VOT and OTB-style converters; a row
    with any NaN gives a NaN row.
    """
    poly = np.asarray(polygon, dtype=np.float64)
    if poly.ndim == 1:
        poly = poly[None, :]
    xs, ys = poly[:, 0::2], poly[:, 1::2]
    x0, y0 = xs.min(axis=1), ys.min(axis=1)
    return np.stack([x0, y0, xs.max(axis=1) - x0, ys.max(axis=1) - y0], axis=1)


def _mask_bbox(line: str, source: str, lineno: int) -> list[float]:
    """Bounding box of a VOT 2020+ RLE mask line ``m<ox>,<oy>,<w>,<h>,<run>,<run>,...``."""
    try:
        values = [int(t) for t in _SPLIT.split(_EDGES.sub("", line[1:]))]
    except ValueError as exc:
        raise AnnotationError(f"{source}:{lineno}: malformed VOT mask region") from exc
    if len(values) < 4 or min(values) < 0:
        raise AnnotationError(f"{source}:{lineno}: malformed VOT mask region")
    ox, oy, width, height = values[:4]
    if sum(values[4:]) > width * height:  # Python ints: no overflow
        raise AnnotationError(f"{source}:{lineno}: VOT mask runs exceed its {width}x{height} size")
    if width * height >= 2**62 or max(ox, oy) >= 2**53:
        raise AnnotationError(f"{source}:{lineno}: VOT mask region is implausibly large")
    runs = np.asarray(values[4:], dtype=np.int64)
    # Runs alternate background/foreground, starting with background, row-major over width x height.
    ends = np.cumsum(runs)
    starts = ends - runs
    fg_starts, fg_ends = starts[1::2], ends[1::2]
    keep = fg_ends > fg_starts
    if not keep.any() or width == 0:
        return [np.nan] * 4
    # Bounds from the runs' end points (a mask line may hold runs of billions of pixels): a run that
    # wraps onto the next row covers every column.
    first, last = fg_starts[keep], fg_ends[keep] - 1
    row0, row1 = first // width, last // width
    wraps = row1 > row0
    col0 = int(np.where(wraps, 0, first % width).min())
    col1 = int(np.where(wraps, width - 1, last % width).max())
    return [
        float(ox + col0),
        float(oy + row0.min()),
        float(col1 - col0 + 1),
        float(row1.max() - row0.min() + 1),
    ]


def parse_boxes(text: str, source: str = "<text>") -> np.ndarray:
    """Parse box rows from ``text``: an (N, 4) float64 array in the text's own convention.

    Values may be separated by commas, tabs, spaces or semicolons; blank lines are skipped and trailing
    delimiters tolerated. NaN rows are kept (target absent). 8-value rows are VOT polygons, converted
    to their axis-aligned box; ``m...`` rows are VOT RLE masks, converted likewise. Anything else raises
    :class:`AnnotationError` naming ``source`` and the 1-based line number.
    """
    rows: list[list[float]] = []
    for lineno, raw in enumerate(_LINES.split(text), start=1):
        line = _EDGES.sub("", raw)
        if not line:
            continue
        if line[0] in "mM":
            rows.append(_mask_bbox(line, source, lineno))
            continue
        tokens = _SPLIT.split(line)
        try:
            values = [float(t) for t in tokens]
        except ValueError:
            bad = next(t for t in tokens if not _is_float(t))
            raise AnnotationError(f"{source}:{lineno}: {bad!r} is not a number") from None
        if any(math.isinf(v) for v in values):
            raise AnnotationError(f"{source}:{lineno}: infinite value in {line!r}")
        if len(values) == 4:
            rows.append(values)
        elif len(values) == 8:
            xs, ys = values[0::2], values[1::2]
            x0, y0 = min(xs), min(ys)
            box = [x0, y0, max(xs) - x0, max(ys) - y0]
            rows.append([math.nan] * 4 if any(map(math.isnan, values)) else box)
        else:
            raise AnnotationError(
                f"{source}:{lineno}: {len(values)} values; expected 4 (x,y,w,h) or 8 (polygon)"
            )
    if not rows:
        return np.zeros((0, 4), dtype=np.float64)
    return np.asarray(rows, dtype=np.float64)


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def read_boxes(path: Path | str) -> np.ndarray:
    """Read a box file (see :func:`parse_boxes`); a missing or unreadable file raises AnnotationError."""
    p = Path(path)
    if not p.is_file():
        raise AnnotationError(f"annotation file {p} does not exist")
    try:
        text = p.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        raise AnnotationError(f"{p}: not a text file ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise AnnotationError(f"{p}: cannot be read ({exc.strerror})") from None
    return parse_boxes(text, source=str(p))


def _format_value(v: float, decimals: int) -> str:
    if np.isnan(v):
        return "NaN"
    s = f"{v:.{decimals}f}"
    if "." in s:
        s = s.rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def format_boxes(boxes: np.ndarray, decimals: int = 4) -> str:
    """Comma-separated rows (NaN written as ``NaN``), trailing zeros trimmed, ending with a newline."""
    arr = np.asarray(boxes, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise AnnotationError(f"boxes have shape {arr.shape}; expected (N, 4)")
    lines = [",".join(_format_value(v, decimals) for v in row) for row in arr.tolist()]
    return "\n".join(lines) + ("\n" if lines else "")


def write_boxes(path: Path | str, boxes: np.ndarray, *, zero_based: bool = True, decimals: int = 4) -> Path:
    """Write a 1-based, comma-separated result file atomically (temp file in the same folder + rename).

    ``boxes`` are (N, 4) x, y, w, h; with ``zero_based`` (the library's convention) 1 is added to x and
    y so the file follows the MATLAB toolkit. Returns the path written.
    """
    p = Path(path)
    arr = np.array(boxes, dtype=np.float64, copy=True)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise AnnotationError(f"boxes for {p} have shape {arr.shape}; expected (N, 4)")
    if zero_based:
        arr[:, :2] += 1.0
    text = format_boxes(arr, decimals)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def read_result_file(path: Path | str) -> np.ndarray:
    """Read a 1-based result file as 0-based (N, 4) boxes (the inverse of :func:`write_boxes`)."""
    arr = read_boxes(path)
    arr[:, :2] -= 1.0
    return arr
