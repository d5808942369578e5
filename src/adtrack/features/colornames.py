"""Color Names feature (the 10-d ``CNnorm`` table of ECO/STRCF/ADTrack), averaged over cells.

The table ships inside the package (``adtrack/data/CNnorm_32768x10_float32.npy``; provenance and terms
in ``adtrack/data/COLORNAMES.md``) and is checked by sha256 when first read. :func:`load_cn_table`
reads, in this order, the explicit ``path`` argument, the file named by the environment variable
``ADTRACK_CN_TABLE`` (a ``.npy``, or a ``.mat`` with variable ``CNnorm``), else the packaged table.
Nothing is downloaded. Loaded tables are kept in-process.
"""

from __future__ import annotations

import hashlib
import io
import os
import threading
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import BadFrameError, MissingResourceError
from ..jit import njit, prefetch

__all__ = [
    "CN_TABLE_NPY_SHA256", "CN_TABLE_SHAPE", "PACKAGED_CN_TABLE", "colornames_feature", "load_cn_table",
]

PACKAGED_CN_TABLE = "CNnorm_32768x10_float32.npy"
# sha256 of the packaged .npy file (the values of ECO's CNnorm.mat, sha256 12c641a9...28926)
CN_TABLE_NPY_SHA256 = "e056387d4bc872167cfb2519693d7dce9a25d07dc3a867c5b22e86d2caf5689c"
CN_TABLE_SHAPE = (32768, 10)
_HOW_TO = (
    "pass cn_table_path=..., set ADTRACK_CN_TABLE to a CNnorm .npy/.mat file, or choose features without 'cn'"
)

_tables: dict[str, np.ndarray] = {}
_lock = threading.Lock()


def _read_table(path: Path) -> np.ndarray:
    """Read a (32768, 10) table from .npy or .mat (variable ``CNnorm``) as contiguous float32."""
    try:
        if path.suffix.lower() == ".mat":
            import scipy.io

            data = scipy.io.loadmat(str(path), variable_names=["CNnorm"])
            if "CNnorm" not in data:
                raise MissingResourceError(f"Color Names file {path} has no variable 'CNnorm'; {_HOW_TO}")
            table = data["CNnorm"]
        else:
            table = np.load(path, allow_pickle=False)
    except MissingResourceError:
        raise
    except (OSError, ValueError) as exc:
        raise MissingResourceError(f"cannot read Color Names table {path} ({exc}); {_HOW_TO}") from None
    table = np.asarray(table)
    if table.shape != CN_TABLE_SHAPE:
        raise MissingResourceError(
            f"Color Names table {path} has shape {table.shape}, expected {CN_TABLE_SHAPE}; {_HOW_TO}"
        )
    return np.ascontiguousarray(table, dtype=np.float32)


def _remember(key: str, read) -> np.ndarray:
    with _lock:
        table = _tables.get(key)
        if table is None:
            table = read()
            table.setflags(write=False)
            _tables[key] = table
    return table


def _read_packaged() -> np.ndarray:
    ref = resources.files("adtrack") / "data" / PACKAGED_CN_TABLE
    try:
        payload = ref.read_bytes()
    except OSError as exc:
        raise MissingResourceError(f"the packaged Color Names table is missing ({exc}): reinstall adtrack; "
                                   f"or {_HOW_TO}") from None
    digest = hashlib.sha256(payload).hexdigest()
    if digest != CN_TABLE_NPY_SHA256:
        raise MissingResourceError(f"the packaged Color Names table has sha256 {digest}, expected "
                                   f"{CN_TABLE_NPY_SHA256} (a damaged install): reinstall adtrack")
    return np.ascontiguousarray(np.load(io.BytesIO(payload), allow_pickle=False), dtype=np.float32)


def find_cn_table(path: str | os.PathLike[str] | None = None) -> Path | None:
    """The file :func:`load_cn_table` would read, or None for the packaged table."""
    explicit = path if path is not None else os.environ.get("ADTRACK_CN_TABLE") or None
    if explicit is None:
        return None
    candidate = Path(explicit).expanduser()
    if not candidate.is_file():
        raise MissingResourceError(f"Color Names table {candidate} does not exist; {_HOW_TO}")
    return candidate


def load_cn_table(path: str | os.PathLike[str] | None = None) -> np.ndarray:
    """The (32768, 10) float32 Color Names table (read-only), found as described in the module doc."""
    found = find_cn_table(path)
    if found is None:
        return _remember("<packaged>", _read_packaged)
    return _remember(str(found.resolve()), lambda: _read_table(found))


@njit
def _cn_cells_kernel(rgb, table, cell):
    """Table rows of index R//8 + 32*(G//8) + 1024*(B//8), cell-averaged exactly like ``cell_average``.

    Returns (H//cell, W//cell, K) float32. A first pass computes every pixel's index and prefetches its
    table row: a dark, enhanced patch is noisy, reads thousands of rows scattered over the 1.3 MB
    table, and otherwise waits for each miss in turn (measured: twice the time of a day patch). Each
    pixel row is then gathered into a contiguous (W, K) buffer, so that the running column sums, the
    integral row and the block sums are contiguous passes over all channels; each channel sees the
    same additions in the same order as ``cell_average`` (a float32 integral image), so the values
    are identical.
    """
    h, w, _ = rgb.shape
    d = table.shape[1]
    hb = h // cell
    wb = w // cell
    n = wb * cell * d
    out = np.empty((hb, wb, d), dtype=np.float32)
    row_values = np.empty(n, dtype=np.float32)
    colsum = np.zeros(n, dtype=np.float32)  # column sums of the rows so far, (x, channel) order
    prev = np.zeros(n + d, dtype=np.float32)  # integral row k*cell (row 0: the zero padding)
    cur = np.zeros(n + d, dtype=np.float32)
    area = np.float32(cell * cell)
    flat = table.reshape(-1)
    rows = np.empty((hb * cell, wb * cell), dtype=np.int64)
    for y in range(hb * cell):
        for x in range(wb * cell):
            i = (np.int64(rgb[y, x, 0]) >> 3) + 32 * (np.int64(rgb[y, x, 1]) >> 3) + \
                1024 * (np.int64(rgb[y, x, 2]) >> 3)
            rows[y, x] = i
            prefetch(flat, i * d)  # a row may straddle two cache lines
            prefetch(flat, i * d + d - 1)
    for k in range(hb):
        for y in range(k * cell, (k + 1) * cell):
            for x in range(wb * cell):
                i = rows[y, x]
                o = x * d
                for c in range(d):
                    row_values[o + c] = table[i, c]
            for m in range(n):
                colsum[m] += row_values[m]
        for m in range(n):
            cur[m + d] = cur[m] + colsum[m]
        for j in range(wb):
            b = (j + 1) * cell * d
            a = j * cell * d
            for c in range(d):
                out[k, j, c] = (((cur[b + c] - cur[a + c]) - prev[b + c]) + prev[a + c]) / area
        for m in range(n + d):
            prev[m] = cur[m]
    return out


def _as_rgb_uint8(patch: np.ndarray) -> np.ndarray:
    arr = np.asarray(patch)
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise BadFrameError(f"Color Names need an HxWx3 RGB patch, got shape {arr.shape}")
    if arr.dtype == np.uint8:
        return np.ascontiguousarray(arr)
    if np.issubdtype(arr.dtype, np.floating):
        if not np.all(np.isfinite(arr)):
            raise BadFrameError("Color Names input contains NaN or inf values")
        # MATLAB uint8(): round half away from zero, saturate
        return np.ascontiguousarray(np.clip(np.floor(arr + 0.5), 0, 255).astype(np.uint8))
    raise BadFrameError(f"Color Names input has unsupported dtype {arr.dtype}; expected uint8 or float")


def colornames_planar(rgb: np.ndarray, table: np.ndarray, cell_size: int = 4) -> np.ndarray:
    """:func:`colornames_feature` on a validated contiguous HxWx3 uint8 patch and float32 table."""
    return _cn_cells_kernel(rgb, table, cell_size)


def colornames_feature(
    patch_rgb_uint8: np.ndarray, cell_size: int = 4, table: np.ndarray | None = None
) -> np.ndarray:
    """Color Names of an HxWx3 RGB patch averaged over cells: ``(H//cell, W//cell, 10)`` float32.

    ``table`` defaults to :func:`load_cn_table`. Float input (0..255) is converted like MATLAB's
    ``uint8()`` first.
    """
    if int(cell_size) != cell_size or cell_size < 1:
        raise BadFrameError(f"Color Names cell_size must be a positive integer, got {cell_size!r}")
    rgb = _as_rgb_uint8(patch_rgb_uint8)
    if table is None:
        table = load_cn_table()
    else:
        table = np.ascontiguousarray(table, dtype=np.float32)
        if table.ndim != 2 or table.shape[0] != CN_TABLE_SHAPE[0]:
            raise MissingResourceError(f"Color Names table has shape {table.shape}, expected (32768, K)")
    return colornames_planar(rgb, table, int(cell_size))
