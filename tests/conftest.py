"""Shared fixtures: the developers' shared data folder (tests that need it skip without it)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from adtrack.errors import MissingResourceError
from adtrack.features import load_cn_table
from adtrack.paths import shared_dir


@pytest.fixture(scope="session")
def shared() -> Path:
    root = shared_dir()
    if root is None:
        pytest.skip("shared data folder not found (set ADTRACK_SHARED)")
    return root


@pytest.fixture(scope="session")
def shared_sequences(shared: Path) -> Path:
    return shared / "data" / "sequences"


def _stand_in_cn_table() -> np.ndarray:
    """A deterministic 32768x10 table of soft colour-name memberships (NOT the real CNnorm).

    Used only when the real table is unavailable (no shared folder, no cache, offline), so that the
    tests of everything that merely needs *a* Color Names table (tracker plumbing, robustness, CLI)
    still run; the tests that check real CN values read the shared table and skip without it.
    """
    index = np.arange(32768)
    rgb = np.stack([index % 32, (index // 32) % 32, index // 1024], axis=1) * 8.0 + 4.0
    prototypes = np.array([[0, 0, 0], [0, 0, 255], [128, 64, 0], [128, 128, 128], [0, 255, 0],
                           [255, 128, 0], [255, 128, 192], [128, 0, 128], [255, 0, 0], [255, 255, 0]],
                          dtype=np.float64)
    d2 = ((rgb[:, None, :] - prototypes[None, :, :]) ** 2).sum(axis=2)
    w = np.exp(-(d2 - d2.min(axis=1, keepdims=True)) / (2 * 60.0**2))
    p = w / w.sum(axis=1, keepdims=True)
    return (p - p.mean(axis=1, keepdims=True)).astype(np.float32)


@pytest.fixture(scope="session", autouse=True)
def colornames_table_or_stand_in(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Point ADTRACK_CN_TABLE at a stand-in table when the real one cannot be found offline."""
    try:
        load_cn_table(download=False)
    except MissingResourceError:
        path = tmp_path_factory.mktemp("colornames") / "CNnorm_stand_in.npy"
        np.save(path, _stand_in_cn_table())
        patch = pytest.MonkeyPatch()
        patch.setenv("ADTRACK_CN_TABLE", str(path))
        yield
        patch.undo()
        return
    yield
