"""Helpers shared by the subcommands: parameter overrides, tracker checks, warnings."""

from __future__ import annotations

import dataclasses
import json
import sys
from typing import Any

from ..errors import AdtrackError, ConfigError
from ..registry import make_config, spec


def parse_value(text: str) -> Any:
    """``17`` -> int, ``0.5`` -> float, ``true``/``false``/``none``, JSON lists; anything else a string."""
    lowered = text.strip().lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    if lowered in ("none", "null"):
        return None
    try:
        return json.loads(text)
    except ValueError:
        return text


def parse_overrides(items: list[str], where: str = "--set") -> dict[str, Any]:
    """``["a=1", "b.c=2"]`` -> ``{"a": 1, "b": {"c": 2}}`` (dots address nested configurations)."""
    overrides: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise AdtrackError(f"{where} {item!r} is not KEY=VALUE")
        *parents, leaf = key.split(".")
        node = overrides
        for part in parents:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise AdtrackError(f"{where} sets {part!r} both as a value and as a group")
            node = child
        node[leaf] = parse_value(value)
    return overrides


def has_parameter(tracker: str, name: str) -> bool:
    """Whether ``tracker``'s configuration has a field ``name`` (unknown trackers raise)."""
    spec(tracker)
    config = make_config(tracker)
    return (
        config is not None
        and dataclasses.is_dataclass(config)
        and any(f.name == name for f in dataclasses.fields(config))
    )


def check_trackers(names: list[str]) -> None:
    """Raise UnknownTrackerError for the first name that is not registered."""
    for name in names:
        spec(name)


def validate_overrides(tracker: str, overrides: dict[str, Any]) -> None:
    """Raise ConfigError if ``overrides`` do not fit ``tracker``'s configuration."""
    try:
        make_config(tracker, **overrides)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"bad parameter for tracker {tracker!r}: {exc}") from exc


def warn(message: str) -> None:
    """One warning line on stderr that does not break a tqdm bar."""
    from tqdm import tqdm

    tqdm.write(f"adtrack: warning: {message}", file=sys.stderr)
