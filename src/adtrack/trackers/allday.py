"""AllDay: our all-day tracker, ADTrack extended beyond the paper (issue #16).

Faithful ADTrack (:mod:`adtrack.trackers.adtrack`) is the base: the same day/night decision, SSE
enhancer, target-aware mask, dual filters by ADMM and DSST scale filter, reused by subclassing (its
own behaviour is untouched). AllDay adds switches, each measured on its own (``benchmarks/accuracy.py``,
registry presets ``allday_no_*``):

- ``denoise``: at night, the frame region the tracker reads (the search crop and every scale crop) is
  smoothed by an integer binomial filter *before* the SSE gain can amplify the sensor noise, if the
  first frame carries white noise worth removing (``denoise_min_noise``: Immerkær's noise estimate,
  :mod:`adtrack.noise`, over the mean intensity; noise a codec or an ISP has already smoothed is left
  alone, where the filter would only blur the target);
- ``scale_guard``: the scale moves only on evidence: it stays put while the translation response has
  collapsed (its peak far below its running level) or when the scale response does not strictly
  prefer another scale to the current one (a flat response, whose first maximum is the largest scale,
  grows the box every frame in the reference), so a lost target cannot grow the box towards the whole
  frame, nor the per-frame cost;
- ``frame_guard``: the target's centre is kept inside the frame (1-based pixels 1..H, 1..W); the
  reference lets a lost target's box, carried by its motion prediction, leave the frame for good;
- ``update_skip``: AutoTrack's update skipping (its response variation ``Pi`` and ``eta >= phi`` rule,
  :func:`adtrack.cf.autotrack_admm.response_variation` / ``update_ref_mu``, reused): no model update in
  a frame whose response changed abruptly (occlusion, loss), neither translation nor scale;
- ``enhancer``: ``"altm"`` enhances the night search patch by both stages of Ahn et al. 2013 (the
  global adaptation, then the local one: a guided filter and a contrast factor,
  :func:`adtrack.enhancement.altm`) instead of the first stage alone; the mask and the scale crops
  keep the first stage;
- ``night_features``: the feature set in night mode (Color Names degrade in the dark and under a
  colour cast).

Internal state is ADTrack's (1-based (row, col) positions, (h, w) sizes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..boxes import Box
from ..cf.autotrack_admm import response_variation, update_ref_mu
from ..enhancement import altm
from ..errors import ConfigError
from ..jit import njit
from ..noise import noise_to_signal
from ..registry import register
from ..rounding import matlab_round
from .adtrack import ADTrack, ADTrackConfig


@dataclass(frozen=True)
class AllDayConfig(ADTrackConfig):
    """AllDay's parameters: every ADTrack field (same meaning and default, see :class:`ADTrackConfig`)
    plus the switches below. Only the fields below depart from ADTrack."""

    denoise: bool = True  # night: binomial smoothing of the pixels read, before the SSE gain (departs)
    denoise_min_noise: float = 0.1  # ...if frame 1's noise sigma / mean >= this, ratio; 0 = always (departs)
    denoise_passes: int = 1  # passes of the 3x3 binomial [1 2 1]^T [1 2 1] / 16 filter, count (departs)
    scale_guard: bool = True  # the scale moves only on evidence (see the two fields below) (departs)
    guard_confidence: float = 0.2  # scale frozen when the peak < this x its running level, ratio (departs)
    guard_flatness: float = 0.0  # scale frozen unless r[best] - r[now] > this x |r[best]|, ratio (departs)
    guard_rate: float = 0.05  # learning rate of the running peak level, per frame (departs)
    frame_guard: bool = True  # the target's centre stays inside the frame (departs)
    update_skip: bool = False  # AutoTrack's update skipping: no model update when eta >= skip_phi (departs)
    skip_phi: float = 0.3  # AutoTrack's phi on eta = ||Pi||_2 / skip_eta_scale, dimensionless (departs)
    skip_eta_scale: float = 1e4  # AutoTrack's eta normaliser, dimensionless (departs)
    night_features: tuple[str, ...] | None = None  # night-mode features; None = ``features`` (departs)
    enhancer: str = "sse"  # night search patch: "sse" (ADTrack's first stage) or "altm" (both stages)
    altm_radius: int = 10  # the local stage's guided-filter radius, patch pixels (Ahn et al.'s r)
    altm_eps: float = 0.01  # the guided filter's regulariser (Ahn et al.'s epsilon)

    def __post_init__(self) -> None:
        super().__post_init__()
        if isinstance(self.denoise_passes, bool) or int(self.denoise_passes) != self.denoise_passes \
                or not 1 <= self.denoise_passes <= 8:
            raise ConfigError(f"allday denoise_passes must be an integer in 1..8, "
                              f"got {self.denoise_passes!r}")
        if not self.denoise_min_noise >= 0:
            raise ConfigError(f"allday denoise_min_noise must be >= 0, got {self.denoise_min_noise}")
        if not 0 <= self.guard_confidence < 1:
            raise ConfigError(f"allday guard_confidence must be in [0, 1), got {self.guard_confidence}")
        if not 0 <= self.guard_flatness < 1:
            raise ConfigError(f"allday guard_flatness must be in [0, 1), got {self.guard_flatness}")
        if not 0 < self.guard_rate <= 1:
            raise ConfigError(f"allday guard_rate must be in (0, 1], got {self.guard_rate}")
        if not (self.skip_phi > 0 and self.skip_eta_scale > 0):
            raise ConfigError(f"allday skip_phi and skip_eta_scale must be > 0, got {self.skip_phi}, "
                              f"{self.skip_eta_scale}")
        if self.enhancer not in ("sse", "altm"):
            raise ConfigError(f"allday enhancer must be 'sse' or 'altm', got {self.enhancer!r}")
        if isinstance(self.altm_radius, bool) or int(self.altm_radius) != self.altm_radius \
                or self.altm_radius < 1 or not self.altm_eps > 0:
            raise ConfigError(f"allday altm_radius must be an integer >= 1 and altm_eps > 0, got "
                              f"{self.altm_radius!r}, {self.altm_eps!r}")
        if self.night_features is not None:
            from ..features.stack import FEATURE_CHANNELS

            nf = tuple(self.night_features)
            if not nf or any(f not in FEATURE_CHANNELS for f in nf) or len(set(nf)) != len(nf):
                raise ConfigError(f"allday night_features must be distinct names from "
                                  f"{', '.join(FEATURE_CHANNELS)}, got {self.night_features!r}")


class AllDay(ADTrack):
    """AllDay. After ``init``: ``denoising`` (whether night denoising is on for the sequence). After
    each ``update``: ``last_update_skipped``, ``last_scale_frozen``,
    ``last_confidence`` (peak / running level), ``skipped_updates`` and ``frozen_scales`` (counts)."""

    name = "allday"

    def __init__(self, config: AllDayConfig | None = None) -> None:
        super().__init__(config or AllDayConfig())
        self.config: AllDayConfig
        self._reset_counters()

    def _reset_counters(self) -> None:
        self.last_update_skipped = False
        self.last_scale_frozen = False
        self.last_confidence: float | None = None
        self.skipped_updates = 0
        self.frozen_scales = 0

    # -- set-up ----------------------------------------------------------------------------------
    def _decide_mode(self, frame: np.ndarray) -> str:
        return self._decided if self._decided is not None else super()._decide_mode(frame)

    def _init(self, frame: np.ndarray, box: Box) -> None:
        from ..features import FeatureStack

        c = self.config
        self._decided = None
        mode = self._decide_mode(frame)  # on the raw frame, as ADTrack (denoising must not move it)
        self._decided = mode
        names = c.night_features if (mode == "night" and c.night_features is not None) else c.features
        if tuple(names) != self._features.names:
            self._features = FeatureStack(names=tuple(names), cell_size=c.cell_size,
                                          cn_table_path=c.cn_table_path)
        self.denoising = c.denoise and mode == "night" and (
            c.denoise_min_noise == 0 or noise_to_signal(frame) >= c.denoise_min_noise)
        self._reset_counters()
        self._level: float | None = None  # running level of the translation peak
        self._response_pre: np.ndarray | None = None
        self._disp_pre = (0.0, 0.0)
        image = denoise_frame(frame, c.denoise_passes) if self.denoising else frame
        super()._init(image, box)

    # -- per frame -------------------------------------------------------------------------------
    def _enhance_patch(self, patch: np.ndarray, region: tuple[slice, slice] | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        c = self.config
        if self._enhance and c.enhancer == "altm":
            return altm(patch, radius=int(c.altm_radius), eps=c.altm_eps)
        return super()._enhance_patch(patch, region)

    def _region(self, frame: np.ndarray, center: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (denoised) part of ``frame`` this frame reads, and its 1-based offset (rows, cols).

        It holds the search crop around ``center``, any translation (at most half the crop) and the
        largest scale crop there, clipped to the frame: crops clamped at a frame border meet the same
        border in the region, so every crop reads the pixels it would read from the whole frame.
        """
        if not self.denoising:
            return frame, np.zeros(2)
        crop = matlab_round(self._sz * self._csf)
        scale_half = np.floor(self._base_target_sz * self._csf * float(self._scale.scale_factors.max()))
        half = crop / 2.0 + scale_half / 2.0 + 4.0
        h, w = frame.shape[:2]
        r0 = int(min(max(math.floor(center[0] - half[0]) - 1, 0), h - 1))
        r1 = int(min(max(math.ceil(center[0] + half[0]), r0 + 1), h))
        c0 = int(min(max(math.floor(center[1] - half[1]) - 1, 0), w - 1))
        c1 = int(min(max(math.ceil(center[1] + half[1]), c0 + 1), w))
        region = denoise_frame(frame[r0:r1, c0:c1], self.config.denoise_passes)
        return region, np.array([float(r0), float(c0)])

    def _update(self, frame: np.ndarray) -> tuple[float, float, float, float]:
        c = self.config
        pos_pre = self._pos
        center = pos_pre + self._velocity if c.motion_prediction else pos_pre
        image, off = self._region(frame, center)
        xtf, xtf_m, response, peak, translation = self._detect(image, center - off)
        self._pos = center + translation
        if c.frame_guard:  # a centre past the frame is no target's: a lost box would run away
            h, w = frame.shape[:2]
            self._pos = np.minimum(np.maximum(self._pos, 1.0), np.array([float(h), float(w)]))
            translation = self._pos - center
        self._velocity = self._pos - pos_pre

        # confidence: the response peak against its running level (confident frames only)
        top = float(np.max(response))
        confident = True
        if self._level is None:
            self.last_confidence = 1.0
        else:
            self.last_confidence = top / self._level if self._level > 0 else 0.0
            confident = self.last_confidence >= c.guard_confidence

        # AutoTrack's update skipping (its response variation and eta rule, reused)
        skip = False
        disp = (peak.row, peak.col)
        if c.update_skip:
            if self._response_pre is not None:
                variation = response_variation(np.asarray(response, np.float32), disp,
                                               self._response_pre, self._disp_pre)
                skip = update_ref_mu(variation, phi=c.skip_phi, eta_scale=c.skip_eta_scale).occluded
            self._response_pre = np.asarray(response, np.float32).copy()
            self._disp_pre = disp

        # scale, guarded
        pos_r = (float(self._pos[0] - off[0]), float(self._pos[1] - off[1]))
        xs = self._scale.sample(image, pos_r, self._csf)
        resp = self._scale.response(xs)
        n = c.num_scales
        index = int(np.argmax(resp))
        frozen = False
        current = math.ceil(n / 2) - 1  # the index of the current scale (shift 0)
        if c.scale_guard and index != current:
            best = float(resp[index])
            flat = best - float(resp[current]) <= c.guard_flatness * abs(best)
            frozen = (not confident) or flat
            if frozen:
                index = current
        new_csf = self._csf * float(self._scale.scale_factors[index])
        new_csf = min(max(new_csf, self._scale.min_scale_factor), self._scale.max_scale_factor)
        self._scale._last_sample, self._scale._last_index = xs, index
        self._csf = new_csf
        self._target_sz = matlab_round(self._base_target_sz * self._csf)

        self.last_update_skipped, self.last_scale_frozen = skip, frozen
        self.skipped_updates += int(skip)
        self.frozen_scales += int(frozen)
        if confident and not skip:
            rate = c.guard_rate
            self._level = top if self._level is None else (1 - rate) * self._level + rate * top
        if not skip:
            self._update_models(xtf, xtf_m, 2.0 * np.pi * translation / (self._csf * self._sz))
            self._train()
            self._scale.update(image, (float(self._pos[0] - off[0]), float(self._pos[1] - off[1])),
                               self._csf)
        return self._box()


def denoise_frame(frame: np.ndarray, passes: int = 1) -> np.ndarray:
    """``passes`` of the separable 3x3 binomial filter ``[1 2 1]^T [1 2 1] / 16`` on an HxWxC uint8
    image (replicate borders, integer arithmetic rounded half up: the same bits on every CPU)."""
    f = np.ascontiguousarray(frame)
    if f.dtype != np.uint8 or f.ndim != 3:
        raise ValueError(f"denoise_frame needs an HxWxC uint8 image, got {f.dtype} {f.shape}")
    vertical = np.empty(f.shape[1] * f.shape[2], np.int32)
    out = np.empty_like(f)
    spare = None
    src = f
    for k in range(int(passes)):
        if k % 2 == 0:
            dst = out
        else:
            spare = np.empty_like(f) if spare is None else spare
            dst = spare
        _binomial3(src, vertical, dst)
        src = dst
    return src


@njit
def _binomial3(src, vertical, out):  # pragma: no cover - numba
    # row by row (out must not be src): the vertical [1 2 1] sums of a row into ``vertical`` (0..1020,
    # kept in L1), then its horizontal [1 2 1] / 16 rounded half up into out. On (H, W * C) rows:
    # neighbours along a row are C elements apart, so the inner loops run over contiguous elements
    # with fixed offsets (vectorised); the borders replicate the edge pixel. Integer arithmetic: the
    # order of the sums changes nothing
    h, w, ch = src.shape
    n = w * ch
    s2 = src.reshape(h, n)
    o2 = out.reshape(h, n)
    for i in range(h):
        up = s2[i - 1 if i > 0 else 0]
        mid = s2[i]
        dn = s2[i + 1 if i < h - 1 else h - 1]
        for e in range(n):
            vertical[e] = np.int32(up[e]) + 2 * np.int32(mid[e]) + np.int32(dn[e])
        dst = o2[i]
        for e in range(min(ch, n)):  # the first pixel: its left neighbour is itself
            right = vertical[e + ch] if w > 1 else vertical[e]
            dst[e] = np.uint8((vertical[e] * 3 + right + 8) >> 4)
        if n > 2 * ch:  # the inner pixels, on views that start at 0 (no negative index: vectorised)
            left = vertical[: n - 2 * ch]
            centre = vertical[ch: n - ch]
            right = vertical[2 * ch:]
            inner = dst[ch: n - ch]
            for e in range(n - 2 * ch):
                inner[e] = np.uint8((left[e] + 2 * centre[e] + right[e] + 8) >> 4)
        if w > 1:
            for e in range(n - ch, n):  # the last pixel: its right neighbour is itself
                dst[e] = np.uint8((vertical[e - ch] + vertical[e] * 3 + 8) >> 4)


register("allday", AllDay, AllDayConfig,
         "AllDay (ours, beyond the paper): ADTrack + noise-gated night denoising and a scale guard")
register("allday_no_denoise", AllDay, AllDayConfig, "AllDay ablation: no night denoising", denoise=False)
register("allday_no_guard", AllDay, AllDayConfig, "AllDay ablation: no scale guard", scale_guard=False)
register("allday_no_frame_guard", AllDay, AllDayConfig, "AllDay ablation: the centre may leave the frame",
         frame_guard=False)
register("allday_skip", AllDay, AllDayConfig, "AllDay ablation: with AutoTrack's update skipping",
         update_skip=True)
register("allday_night_nocn", AllDay, AllDayConfig, "AllDay ablation: no Color Names at night",
         night_features=("gray", "fhog"))
register("allday_denoise2", AllDay, AllDayConfig, "AllDay ablation: two denoising passes", denoise_passes=2)
register("allday_denoise_always", AllDay, AllDayConfig,
         "AllDay ablation: night denoising whatever the noise estimate", denoise_min_noise=0.0)
register("allday_altm", AllDay, AllDayConfig,
         "AllDay ablation: both stages of Ahn et al.'s enhancer on the night search patch", enhancer="altm")
register("allday_none", AllDay, AllDayConfig, "AllDay with every switch off (= ADTrack's behaviour)",
         denoise=False, scale_guard=False, frame_guard=False, update_skip=False)
