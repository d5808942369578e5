"""Trackers by name: ``adtrack.create(name, **overrides)``.

Each tracker class has one typed configuration (a dataclass). A registered name is a tracker class
plus a preset of configuration values, so variants (the ablations, OpenCV's trackers) are
configuration, not code.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from .errors import ConfigError, UnknownTrackerError

if TYPE_CHECKING:  # a runtime import would be circular: tracker modules import register()
    from .trackers.base import Tracker


@dataclass(frozen=True)
class TrackerSpec:
    name: str
    factory: type[Tracker]
    config_class: type | None
    preset: dict[str, Any] = field(default_factory=dict)
    description: str = ""


_REGISTRY: dict[str, TrackerSpec] = {}

# what `adtrack track` runs unless told otherwise: our all-day tracker, never behind the faithful
# ADTrack on our benchmarks (tied by day, ahead at night); `--tracker adtrack` is the paper's
DEFAULT_TRACKER = "allday"


def register(
    name: str,
    factory: type[Tracker],
    config_class: type | None = None,
    description: str = "",
    **preset: Any,
) -> None:
    """Register ``factory`` under ``name`` with a configuration preset (field -> value)."""
    _REGISTRY[name] = TrackerSpec(name, factory, config_class, dict(preset), description)


def tracker(name: str, config_class: type | None = None, description: str = "") -> Callable:
    """Class decorator form of :func:`register` (no preset)."""

    def decorate(cls: type[Tracker]) -> type[Tracker]:
        register(name, cls, config_class, description)
        return cls

    return decorate


def _ensure_loaded() -> None:
    from . import trackers  # noqa: F401  (importing the package registers the built-in trackers)


def available() -> list[str]:
    """The registered tracker names, sorted."""
    _ensure_loaded()
    return sorted(_REGISTRY)


def spec(name: str) -> TrackerSpec:
    _ensure_loaded()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UnknownTrackerError(
            f"unknown tracker {name!r}; available: {', '.join(sorted(_REGISTRY))}"
        ) from None


def apply_overrides(config: Any, overrides: dict[str, Any], where: str) -> Any:
    """Return a copy of dataclass ``config`` with ``overrides``; nested dataclasses take dicts."""
    if not overrides:
        return config
    known = {f.name: f for f in dataclasses.fields(config)}
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        if key not in known:
            raise ConfigError(f"{where} has no parameter {key!r}; parameters: {', '.join(known)}")
        current = getattr(config, key)
        if dataclasses.is_dataclass(current) and isinstance(value, dict):
            value = apply_overrides(current, value, f"{where}.{key}")
        changes[key] = value
    return dataclasses.replace(config, **changes)


def make_config(name: str, **overrides: Any) -> Any:
    """The configuration ``create(name, **overrides)`` would use."""
    s = spec(name)
    if s.config_class is None:
        if overrides:
            raise ConfigError(f"tracker {name!r} takes no parameters")
        return None
    config = apply_overrides(s.config_class(), s.preset, name)
    return apply_overrides(config, overrides, name)


def create(name: str, **overrides: Any) -> Tracker:
    """Create the tracker registered as ``name``; ``overrides`` replace configuration fields."""
    s = spec(name)
    return s.factory(make_config(name, **overrides))
