"""Datasets: the Sequence type and the loaders of the UAV benchmarks' on-disk layouts."""

from .sequence import Sequence, read_frame

__all__ = ["Sequence", "read_frame"]
