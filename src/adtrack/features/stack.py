"""A configured list of features concatenated along the channel axis (ADTrack: gray + fHOG + CN = 42)."""

from __future__ import annotations

import os
from collections.abc import Iterable

import numpy as np

from ..errors import BadFrameError, ConfigError
from .colornames import _as_rgb_uint8, colornames_planar, load_cn_table
from .fhog import as_planar_float32, fhog_planar, fhog_stack
from .gray import gray_planar

__all__ = ["FEATURE_CHANNELS", "FeatureStack"]

FEATURE_CHANNELS: dict[str, int] = {"gray": 1, "fhog": 31, "cn": 10}


class FeatureStack:
    """Callable computing ``(H // cell, W // cell, C)`` float32 features of an HxWx3 patch.

    ``names`` are taken in order from ``FEATURE_CHANNELS``; the Color Names table is loaded once at
    construction (see :func:`load_cn_table`; ``cn_table_path`` overrides the lookup).
    ``approx_rsqrt`` is passed to :func:`fhog`. Float patches are used as-is for gray/fHOG and
    converted like MATLAB ``uint8()`` for CN; ADTrack feeds ``im2uint8`` patches, so pass uint8.
    """

    def __init__(
        self,
        names: Iterable[str] | str = ("gray", "fhog", "cn"),
        cell_size: int = 4,
        cn_table_path: str | os.PathLike[str] | None = None,
        *,
        approx_rsqrt: bool | None = None,
    ) -> None:
        seq = (names,) if isinstance(names, str) else tuple(names)
        if not seq:
            raise ConfigError("feature list is empty; choose from " + ", ".join(FEATURE_CHANNELS))
        for name in seq:
            if name not in FEATURE_CHANNELS:
                raise ConfigError(f"unknown feature {name!r}; choose from " + ", ".join(FEATURE_CHANNELS))
        if len(set(seq)) != len(seq):
            raise ConfigError(f"feature list {seq} names a feature twice")
        if isinstance(cell_size, bool) or int(cell_size) != cell_size or cell_size < 1:
            raise ConfigError(f"cell_size must be a positive integer, got {cell_size!r}")
        self.names: tuple[str, ...] = seq
        self.cell_size: int = int(cell_size)
        self.approx_rsqrt = approx_rsqrt
        self._cn_table = load_cn_table(cn_table_path) if "cn" in seq else None
        slices: dict[str, slice] = {}
        start = 0
        for name in seq:
            slices[name] = slice(start, start + FEATURE_CHANNELS[name])
            start += FEATURE_CHANNELS[name]
        self.channel_slices: dict[str, slice] = slices
        self.num_channels: int = start

    def __repr__(self) -> str:
        return f"FeatureStack(names={self.names!r}, cell_size={self.cell_size})"

    def output_shape(self, height: int, width: int) -> tuple[int, int, int]:
        """Shape of the features of a ``height`` x ``width`` patch."""
        return height // self.cell_size, width // self.cell_size, self.num_channels

    def __call__(self, patch_rgb_uint8: np.ndarray) -> np.ndarray:
        """Features of an HxWx3 RGB patch (uint8, or float in 0..255); HxW gray works without 'cn'."""
        arr = np.asarray(patch_rgb_uint8)
        cell = self.cell_size
        needs_float = "gray" in self.names or "fhog" in self.names
        planar = as_planar_float32(arr) if needs_float else None
        if planar is not None and planar.shape[0] not in (1, 3):
            raise BadFrameError(f"features need an HxW or HxWx3 patch, got shape {arr.shape}")
        out = np.empty(self.output_shape(arr.shape[0], arr.shape[1]), dtype=np.float32)
        for name in self.names:
            sl = self.channel_slices[name]
            if name == "fhog" and arr.dtype == np.uint8 and arr.ndim == 3:
                # as a stack of one: the same kernel (and compiled signature) as the scale filter's
                # fHOG, the same bits as fhog_planar, one kernel fewer to compile on a first run
                out[:, :, sl] = fhog_stack(np.ascontiguousarray(arr)[None], cell,
                                           approx_rsqrt=self.approx_rsqrt)[0]
            elif name == "fhog":
                out[:, :, sl] = fhog_planar(planar, cell, approx_rsqrt=self.approx_rsqrt)
            elif name == "gray":
                out[:, :, sl] = gray_planar(planar, cell)
            else:
                out[:, :, sl] = colornames_planar(_as_rgb_uint8(arr), self._cn_table, cell)
        return out
