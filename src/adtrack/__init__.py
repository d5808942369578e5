"""adtrack: all-day real-time single-object tracking for UAV video on a CPU."""

from .boxes import Box
from .registry import available, create, make_config
from .trackers.base import Tracker

__version__ = "0.1.0"
__all__ = ["Box", "Tracker", "available", "create", "make_config", "__version__"]
