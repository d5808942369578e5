"""Where adtrack finds shared data and keeps its cache."""

from __future__ import annotations

import os
from pathlib import Path

import platformdirs


def shared_dir() -> Path | None:
    """The developers' shared folder (env ``ADTRACK_SHARED``, default ``../shared``), if it exists."""
    candidate = Path(os.environ.get("ADTRACK_SHARED", "../shared")).expanduser()
    return candidate.resolve() if candidate.is_dir() else None


def cache_dir() -> Path:
    """The per-user cache directory (env ``ADTRACK_CACHE`` overrides it)."""
    override = os.environ.get("ADTRACK_CACHE")
    return Path(override).expanduser() if override else Path(platformdirs.user_cache_dir("adtrack"))
