"""Built-in trackers. Importing this package registers them by name."""

from .base import Tracker

__all__ = ["Tracker"]
