"""adtrack: all-day real-time single-object tracking for UAV video on a CPU."""

import os as _os

# numba built against an SVML-enabled LLVM (conda's) would vectorise the kernels' math.log/exp with
# Intel's SVML, whose last bits depend on the CPU: off, unless numba is already imported (jit warns)
_os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")

from .boxes import Box
from .registry import available, create, make_config
from .trackers.base import Tracker

__version__ = "0.1.0"
__all__ = ["Box", "Tracker", "available", "create", "make_config", "__version__"]
