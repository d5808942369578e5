"""Embedded synthetic sequences: no files, deterministic by seed.

A photograph shipped inside scikit-image (or a generated aerial-like scene) is the background; a
textured target (a crop of another shipped photograph) moves smoothly over it and changes scale while
the camera pans slowly. :func:`low_light` renders any frame as a low-light camera sees it, and
``make_sequence(night=True)`` renders the same clip through it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from . import illumination
from .datasets.sequence import Sequence
from .errors import BadFrameError
from .jit import njit

BACKGROUNDS = ("coffee", "rocket", "astronaut", "generated")
NIGHT_LUMINANCE_THRESHOLD = illumination.DEFAULT_TAU  # ADTrack's day/night switch (log-average luminance)


def log_average_luminance(frame_rgb_uint8: np.ndarray) -> float:
    """``exp(mean(log(0.001 + L)))`` with ``L = 0.299 R + 0.587 G + 0.114 B`` on 0..1."""
    f = np.asarray(frame_rgb_uint8)
    if f.ndim != 3 or f.shape[2] != 3 or f.dtype != np.uint8:
        raise BadFrameError(f"frame must be HxWx3 uint8 RGB, got {f.dtype} {f.shape}")
    return illumination.log_average_luminance(f)


@dataclass(frozen=True)
class LowLightConfig:
    """Camera model of :func:`low_light` (signals are linear, relative to the day exposure's full scale).

    ``exposure`` scales the linear signal, ``full_well`` is the photo-electron count of a full-scale
    pixel at day exposure (sets the shot noise), ``read_noise`` the Gaussian read noise (linear units),
    ``cast`` the per-channel gain of a warm (sodium-lamp) colour cast, ``gamma`` the display gamma.
    """

    exposure: float = 0.035
    full_well: float = 6000.0
    read_noise: float = 0.0025
    cast: tuple[float, float, float] = (1.25, 1.0, 0.6)
    gamma: float = 2.2


_OUT_LEVELS = 4096


@lru_cache(maxsize=1)
def _normal_quantiles() -> np.ndarray:
    from scipy.special import ndtri

    return ndtri((np.arange(65536, dtype=np.float64) + 0.5) / 65536.0).astype(np.float32)


def _uniform16(seed: int, n: int) -> np.ndarray:
    """``n`` uniform 16-bit integers; through :func:`_normal_quantiles` they become standard normal
    samples by inverse CDF (tails cut at 4.3 sigma, which noise rendering does not miss)."""
    raw = np.random.default_rng(seed).bit_generator.random_raw((n + 3) // 4)
    return raw.view(np.uint16)[:n]


@njit
def _render_low_light(frame, to_signal, to_uint8, quantiles, u16, inv_full_well, read_var):
    h, w, _ = frame.shape
    out = np.empty_like(frame)
    top = np.float32(to_uint8.shape[0] - 1)
    k = 0
    for i in range(h):
        for j in range(w):
            for c in range(3):
                s = to_signal[c, frame[i, j, c]]
                v = s + np.sqrt(s * inv_full_well + read_var) * quantiles[u16[k]]
                k += 1
                v = min(max(v, np.float32(0.0)), np.float32(1.0))
                out[i, j, c] = to_uint8[int(v * top + np.float32(0.5))]
    return out


@lru_cache(maxsize=8)
def _luts(cfg: LowLightConfig) -> tuple[np.ndarray, np.ndarray]:
    # the C library's pow, not numpy's float power (SVML on AVX-512 CPUs: other last bits)
    levels = np.arange(256, dtype=np.float64) / 255.0
    linear = np.array([math.pow(v, cfg.gamma) for v in levels.tolist()]) * cfg.exposure
    to_signal = np.stack([linear * c for c in cfg.cast]).astype(np.float32)  # (3, 256)
    encode = np.array([math.pow(v, 1.0 / cfg.gamma) for v in np.linspace(0.0, 1.0, _OUT_LEVELS).tolist()])
    to_uint8 = np.clip(np.round(encode * 255.0), 0, 255).astype(np.uint8)
    return to_signal, to_uint8


def low_light(
    frame_rgb_uint8: np.ndarray, seed: int = 0, config: LowLightConfig | None = None, **overrides: float
) -> np.ndarray:
    """Render an HxWx3 uint8 RGB frame as a low-light camera would: exposure cut, shot and read
    noise, warm cast, re-encoded with the display gamma. Deterministic for a given ``seed``.

    Shot noise uses the normal limit of the Poisson law (variance = photon count), which is exact
    enough at these counts (tens of photo-electrons) and far cheaper than Poisson draws. With the
    defaults, a normally lit photograph (log-average luminance ~0.2-0.45) comes out at ~0.04-0.1.
    """
    cfg = config or LowLightConfig()
    if overrides:
        cfg = LowLightConfig(**{**cfg.__dict__, **overrides})
    f = np.asarray(frame_rgb_uint8)
    if f.ndim != 3 or f.shape[2] != 3 or f.dtype != np.uint8:
        raise BadFrameError(f"low_light needs an HxWx3 uint8 RGB frame, got {f.dtype} {f.shape}")
    to_signal, to_uint8 = _luts(cfg)
    u16 = _uniform16(seed, f.size)
    return _render_low_light(
        np.ascontiguousarray(f),
        to_signal,
        to_uint8,
        _normal_quantiles(),
        u16,
        np.float32(1.0 / cfg.full_well),
        np.float32(cfg.read_noise**2),
    )


# --------------------------------------------------------------------------------------- the clip


def _generated_scene(height: int, width: int, rng: np.random.Generator) -> np.ndarray:
    """A daylight aerial-like scene: multi-octave colour noise with a few roads and roofs."""
    scene = np.zeros((height, width, 3), np.float32)
    for octave, weight in ((4, 0.5), (16, 0.3), (64, 0.15), (256, 0.05)):
        small = rng.random((max(2, height * octave // 512), max(2, width * octave // 512), 3), np.float32)
        scene += weight * cv2.resize(small, (width, height), interpolation=cv2.INTER_CUBIC)
    scene = 0.25 + 0.5 * scene * np.array([0.8, 1.0, 0.7], np.float32)
    for _ in range(6):
        x, y = int(rng.integers(0, width)), int(rng.integers(0, height))
        w, h = int(rng.integers(width // 16, width // 5)), int(rng.integers(height // 16, height // 5))
        scene[y : y + h, x : x + w] = rng.uniform(0.3, 0.9, 3).astype(np.float32)
    for _ in range(2):
        y = int(rng.integers(0, height))
        scene[y : y + max(3, height // 40)] = 0.45
    return np.clip(scene * 255.0, 0, 255).astype(np.uint8)


def _background(kind: str, height: int, width: int, rng: np.random.Generator) -> np.ndarray:
    if kind == "generated":
        return _generated_scene(height, width, rng)
    import skimage.data

    image = getattr(skimage.data, kind)()
    scale = max(height / image.shape[0], width / image.shape[1])
    size = (int(np.ceil(image.shape[1] * scale)), int(np.ceil(image.shape[0] * scale)))
    image = cv2.resize(image, size, interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_CUBIC)
    y0, x0 = (image.shape[0] - height) // 2, (image.shape[1] - width) // 2
    return np.ascontiguousarray(image[y0 : y0 + height, x0 : x0 + width])


@lru_cache(maxsize=1)
def _target_texture() -> np.ndarray:
    import skimage.data

    return np.ascontiguousarray(skimage.data.chelsea()[40:230, 130:320])  # the cat's head, 190x190


def make_sequence(
    night: bool = False,
    seed: int = 0,
    n_frames: int = 60,
    size: tuple[int, int] = (480, 640),
    background: str = "coffee",
    target_fraction: float = 0.14,
    low_light_config: LowLightConfig | None = None,
) -> Sequence:
    """A deterministic synthetic clip with exact 0-based ground truth (frames held in memory).

    The target's centre follows a Lissajous path with seed-dependent phases and periods of 200-320
    frames (at most ~7 px/frame at 480x640), its scale oscillates between 0.72x and 1.28x with a
    period of 110-170 frames, and the camera pans by up to 8% of the frame's short side.
    ``night=True`` renders the same clip through :func:`low_light`.
    """
    height, width = int(size[0]), int(size[1])
    if height < 64 or width < 64:
        raise BadFrameError(f"synthetic frame size {height}x{width} is too small (minimum 64x64)")
    if n_frames < 1:
        raise ValueError(f"n_frames must be >= 1, got {n_frames}")
    if background not in BACKGROUNDS:
        raise ValueError(f"unknown background {background!r}; expected one of {', '.join(BACKGROUNDS)}")
    rng = np.random.default_rng([seed, 1])  # motion; the generated scene has its own stream
    pan = max(2, int(round(0.04 * min(height, width))))
    scene = _background(background, height + 2 * pan, width + 2 * pan, np.random.default_rng([seed, 2]))
    texture = _target_texture()

    t = np.arange(n_frames, dtype=np.float64)
    periods = rng.uniform(200.0, 320.0, size=2)
    phases = rng.uniform(0.0, 2.0 * np.pi, size=5)
    base = target_fraction * min(height, width)
    aspect = rng.uniform(0.8, 1.25)
    scale = 1.0 + 0.28 * np.sin(2.0 * np.pi * t / rng.uniform(110.0, 170.0) + phases[2])
    tw = np.maximum(np.round(base * aspect * scale), 4.0)
    th = np.maximum(np.round(base / aspect * scale), 4.0)
    # Centre amplitudes keep the largest box inside the frame with a small margin.
    ax = max(0.0, 0.5 * width - 0.5 * tw.max() - 4.0) * 0.85
    ay = max(0.0, 0.5 * height - 0.5 * th.max() - 4.0) * 0.85
    cx = 0.5 * width + ax * np.sin(2.0 * np.pi * t / periods[0] + phases[0])
    cy = 0.5 * height + ay * np.sin(2.0 * np.pi * t / periods[1] + phases[1])
    xs = np.clip(np.round(cx - 0.5 * tw), 0, width - tw)
    ys = np.clip(np.round(cy - 0.5 * th), 0, height - th)
    px = np.round(pan + pan * np.sin(2.0 * np.pi * t / 240.0 + phases[3])).astype(int)
    py = np.round(pan + pan * np.cos(2.0 * np.pi * t / 300.0 + phases[4])).astype(int)

    cfg = low_light_config or LowLightConfig()
    frames: list[np.ndarray] = []
    for i in range(n_frames):
        frame = scene[py[i] : py[i] + height, px[i] : px[i] + width].copy()
        w, h, x, y = int(tw[i]), int(th[i]), int(xs[i]), int(ys[i])
        frame[y : y + h, x : x + w] = cv2.resize(texture, (w, h), interpolation=cv2.INTER_AREA)
        if night:
            frame = low_light(frame, seed=seed * 100003 + i, config=cfg)
        frames.append(frame)
    gt = np.stack([xs, ys, tw, th], axis=1).astype(np.float64)
    mode = "night" if night else "day"
    return Sequence(
        name=f"synthetic-{mode}-{seed}",
        ground_truth=gt,
        frames_in_memory=frames,
        dataset="synthetic",
        metadata={"seed": seed, "night": night, "background": background, "size": (height, width)},
    )
