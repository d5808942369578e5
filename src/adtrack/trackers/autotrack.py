"""AutoTrack (Li, Fu et al., CVPR 2020) as the authors' ``AutoTrack_optimized.m`` runs it.

One correlation filter with a spatial and a temporal regulariser, both set automatically from the
local response variation Pi between two consecutive frames (spec: ``docs/autotrack-spec.md`` of the
shared data, sections cited as "§n"; ``AT`` = ``implementation/AutoTrack_optimized.m``, ``RUN`` =
``run_AutoTrack.m``):

- features gray + fHOG + Color Names (42 channels; 32 for grey video) on a square search patch of
  5x the target, resampled to 150^2..200^2 pixels; the trimmed ``hann`` window;
- detection ``ifft2(sum conj(g) x, 'symmetric')`` and ``resp_newton`` (5 iterations), an integer
  translation, no motion prediction;
- from frame 3: Pi, the reference temporal weight ``zeta / (1 + log(nu eta + 1))`` with
  ``eta = ||Pi||_2 / 1e4``, the update skipped when ``eta >= phi`` (:attr:`AutoTrack.last_update_skipped`),
  and the inside-box spatial weights ``delta log(Pi + 1)``;
- training from zero every frame by 4 ADMM iterations (:func:`~adtrack.cf.autotrack_admm.train_autotrack`)
  on the Fourier-shifted detection sample, tied to the previous filter by the temporal term;
- the 33-scale DSST filter (:class:`~adtrack.cf.scale_filter.ScaleFilter`, ``shift_sample_scale``
  update with both branches windowed).

State follows the MATLAB code: ``pos`` is 1-based (row, col) and integer, sizes are (h, w); boxes
are converted to the API's 0-based (x, y, w, h) at the edges. Spectra are full (H, W, D) complex64,
or their rfft2 halves (H, W//2 + 1, D) with ``spectrum="half"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import get_args

import numpy as np

from ..boxes import Box
from ..cf.autotrack_admm import (
    ADMMWorkspace,
    AutoTrackADMM,
    MuNorm,
    Spectrum,
    channel_response,
    init_reg_window,
    response_variation,
    scale_rows,
    train_autotrack,
    update_ref_mu,
    variation_window,
)
from ..cf.fourier import fft2, frequency_grids, irfft2, rfft2
from ..cf.labels import gaussian_label_2d
from ..cf.newton import resp_newton
from ..cf.sampling import RESIZE_BACKENDS, ResizeBackend, extract_patch
from ..cf.scale_filter import ScaleFilter, ScaleFilterConfig
from ..cf.windows import trimmed_hann2d
from ..errors import ConfigError
from ..jit import njit
from ..registry import register
from ..rounding import matlab_round, matlab_round_int
from .base import Tracker


@dataclass(frozen=True)
class AutoTrackConfig:
    """AutoTrack's parameters; defaults are the authors' code (spec §2) but for ``spectrum="half"``
    (about 30% faster; ``"full"`` is the reference's arithmetic). ``mu_norm="spectral"`` selects the
    repository's later (HEAD) mu line, ``resize="opencv"`` the installed cv2 instead of OpenCV 2.4.2's
    arithmetic."""

    features: tuple[str, ...] = ("gray", "fhog", "cn")  # colour video; grey video drops "cn" (RUN:13-32)
    cn_table_path: str | None = None  # CNnorm table; None = the package's lookup (RUN:18)
    cell_size: int = 4  # feature cell, pixels (RUN:13,20,25,35)
    search_area_scale: float = 5.0  # square search side / sqrt(target area) (RUN:39)
    min_image_sample_size: float = 150.0**2  # min search area at scale 1, pixels^2 (RUN:40)
    max_image_sample_size: float = 200.0**2  # max search area at scale 1, pixels^2 (RUN:41)
    output_sigma_factor: float = 0.06  # label sigma / sqrt(target area in cells) (RUN:44)
    newton_iterations: int = 5  # resp_newton iterations (RUN:47)
    admm_iterations: int = 4  # ADMM iterations per frame (RUN:62)
    admm_lambda: float = 1.0  # lambda, weight of the spatial term lambda w^2 (RUN:63)
    epsilon: float = 1.0  # epsilon of the mu step z = ||dg||^2 / (2 epsilon) (RUN:64)
    zeta: float = 13.0  # zeta: reference temporal weight; mu of frame 2 and of iteration 1 (RUN:66)
    delta: float = 0.2  # delta: inside-box spatial weight delta log(Pi + 1) (RUN:67)
    nu: float = 0.2  # nu: ref_mu = zeta / (1 + log(nu eta + 1)) (RUN:68, updateRefmu.m:12)
    phi: float = 0.3  # phi: skip the filter update when eta >= phi (updateRefmu.m:7)
    eta_scale: float = 1e4  # eta = ||Pi||_2 / eta_scale (updateRefmu.m:9)
    skipped_ref_mu: float = 50.0  # ref_mu reported in skipped frames, never used (updateRefmu.m:15)
    reg_window_max: float = 1e5  # spatial weight outside the target box (RUN:69, init_regwindow.m:4)
    reg_window_min: float = 1e-3  # spatial weight inside the box until frame 3 (RUN:70, init_regwindow.m:14)
    admm_gamma: float = 1.0  # initial ADMM penalty gamma (AT:241)
    admm_beta: float = 10.0  # penalty growth per iteration (AT:242)
    admm_gamma_max: float = 1e4  # penalty cap (AT:243)
    # mu step's norm: "element" = |g_f(D) - g_pre(D)| (linear index D, the code that wrote the
    # published results, 54356ca AT:268); "spectral" = ||g_f(:,:,D) - g_pre(:,:,D)||_2 (HEAD e9b34ae)
    mu_norm: MuNorm = "element"
    # spectra: "full" = the reference's (H, W, D) complex spectra, a complex h; "half" = rfft2 halves
    # (W//2 + 1 columns) throughout, a real h: a departure (other rounding; as close to the published
    # boxes, benchmarks/fidelity.py), the default for about half the ADMM and FFT work
    spectrum: Spectrum = "half"
    num_scales: int = 33  # scale samples (RUN:74)
    scale_step: float = 1.03  # ratio between scale samples (RUN:75)
    scale_sigma_factor: float = 0.5  # scale label sigma / sqrt(num_scales) (RUN:73)
    scale_model_factor: float = 1.0  # scale model size factor before the area cap (RUN:76)
    scale_model_max_area: float = 32.0 * 16.0  # scale model area cap, pixels^2 (RUN:77)
    scale_lambda: float = 1e-4  # scale filter regulariser (RUN:79)
    scale_learning_rate: float = 0.025  # scale model learning rate (RUN:80)
    # patch resampling: "opencv24" = OpenCV 2.4.2's arithmetic, as the reference mexResize; "opencv" = cv2
    resize: ResizeBackend = "opencv24"

    def __post_init__(self) -> None:
        p = "autotrack"
        if isinstance(self.cell_size, bool) or int(self.cell_size) != self.cell_size or self.cell_size < 1:
            raise ConfigError(f"{p} cell_size must be a positive integer, got {self.cell_size!r}")
        if not self.search_area_scale > 0:
            raise ConfigError(f"{p} search_area_scale must be > 0, got {self.search_area_scale}")
        if not 0 < self.min_image_sample_size <= self.max_image_sample_size:
            raise ConfigError(f"{p} needs 0 < min_image_sample_size <= max_image_sample_size, got "
                              f"{self.min_image_sample_size} and {self.max_image_sample_size}")
        if not self.output_sigma_factor > 0:
            raise ConfigError(f"{p} output_sigma_factor must be > 0, got {self.output_sigma_factor}")
        for name in ("newton_iterations", "admm_iterations"):
            if getattr(self, name) < 0:
                raise ConfigError(f"{p} {name} must be >= 0, got {getattr(self, name)}")
        for name in ("admm_lambda", "zeta", "delta", "nu", "reg_window_min"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"{p} {name} must be >= 0, got {getattr(self, name)}")
        for name in ("epsilon", "phi", "eta_scale", "reg_window_max", "admm_gamma", "admm_gamma_max"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{p} {name} must be > 0, got {getattr(self, name)}")
        if not self.admm_beta >= 1:
            raise ConfigError(f"{p} admm_beta must be >= 1, got {self.admm_beta}")
        if self.mu_norm not in get_args(MuNorm):
            raise ConfigError(f"{p} mu_norm must be one of {', '.join(get_args(MuNorm))}, "
                              f"got {self.mu_norm!r}")
        if self.spectrum not in get_args(Spectrum):
            raise ConfigError(f"{p} spectrum must be one of {', '.join(get_args(Spectrum))}, "
                              f"got {self.spectrum!r}")
        if self.num_scales < 1 or not self.scale_step > 1:
            raise ConfigError(f"{p} needs num_scales >= 1 and scale_step > 1, got {self.num_scales}, "
                              f"{self.scale_step}")
        if not 0 <= self.scale_learning_rate <= 1:
            raise ConfigError(f"{p} scale_learning_rate must be in [0, 1], got {self.scale_learning_rate}")
        if self.resize not in RESIZE_BACKENDS:
            raise ConfigError(f"{p} resize must be one of {', '.join(RESIZE_BACKENDS)}, got {self.resize!r}")
        from ..features.stack import FEATURE_CHANNELS

        if not self.features or any(f not in FEATURE_CHANNELS for f in self.features):
            raise ConfigError(f"{p} features must be a non-empty subset of {', '.join(FEATURE_CHANNELS)}, "
                              f"got {self.features!r}")


class AutoTrack(Tracker):
    """AutoTrack. After each ``update``: ``last_update_skipped`` (the filter was frozen because
    ``eta >= phi``), ``skipped_updates`` (count over the sequence), ``last_eta`` and ``last_ref_mu``
    (None in frames 1-2, where the reference computes no variation)."""

    name = "autotrack"

    def __init__(self, config: AutoTrackConfig | None = None) -> None:
        super().__init__(config or AutoTrackConfig())
        self.config: AutoTrackConfig
        self.last_update_skipped = False
        self.skipped_updates = 0
        self.last_eta: float | None = None
        self.last_ref_mu: float | None = None

    # -- set-up ----------------------------------------------------------------------------------
    def _init(self, frame: np.ndarray, box: Box) -> None:
        c = self.config
        from ..features import FeatureStack

        # AT:83-91: grey iff R and G planes are equal on frame 1; then channel 1 only, no CN
        self._gray = bool(np.array_equal(frame[:, :, 0], frame[:, :, 1]))
        names = tuple(f for f in c.features if not (self._gray and f == "cn"))
        self._features = FeatureStack(names=names, cell_size=c.cell_size, cn_table_path=c.cn_table_path)

        wsize = np.array([box.h, box.w], dtype=np.float64)
        init_pos = np.array([box.y + 1.0, box.x + 1.0]) + np.floor(wsize / 2)  # RUN:52-53, 1-based
        self.pos = np.floor(init_pos)
        target_sz = np.maximum(np.floor(wsize), 1.0)
        search_area = float((target_sz[0] * c.search_area_scale) * (target_sz[1] * c.search_area_scale))
        if search_area > c.max_image_sample_size:  # AT:30-39
            self.csf = math.sqrt(search_area / c.max_image_sample_size)
        elif search_area < c.min_image_sample_size:
            self.csf = math.sqrt(search_area / c.min_image_sample_size)
        else:
            self.csf = 1.0
        base = target_sz / self.csf
        self.base_target_sz = base
        cell = c.cell_size
        reg_sz = (int(math.floor(base[0] / cell)), int(math.floor(base[1] / cell)))
        # 'square', computed in MATLAB's order (the 37.5-cell edge of §3 depends on it)
        side = math.sqrt((base[0] * c.search_area_scale) * (base[1] * c.search_area_scale))
        side = float(matlab_round_int(side / cell) * cell)
        self.sz = np.array([side, side])
        n = max(int(side // cell), 1)
        self.use_sz = (n, n)
        sigma = math.sqrt(reg_sz[0] * reg_sz[1]) * c.output_sigma_factor
        sigma = max(sigma, 1e-3)  # a target thinner than a cell: MATLAB divides by zero (NaN label)
        self.yf = fft2(gaussian_label_2d(self.use_sz, sigma)).astype(np.complex64)  # double fft2, then single
        self._half = c.spectrum == "half"
        if self._half:
            self.yf = np.ascontiguousarray(self.yf[:, : self.use_sz[1] // 2 + 1])
        self.window = trimmed_hann2d(self.use_sz)  # AT:72-73
        self.ky, self.kx = frequency_grids(self.use_sz)
        self.w, self._rows, self._cols = init_reg_window(self.use_sz, reg_sz, c.reg_window_max,
                                                         c.reg_window_min)
        self._admm = AutoTrackADMM(iterations=c.admm_iterations, lam=c.admm_lambda, epsilon=c.epsilon,
                                   gamma=c.admm_gamma, beta=c.admm_beta, gamma_max=c.admm_gamma_max,
                                   mu_norm=c.mu_norm, spectrum=c.spectrum)
        self._workspace = ADMMWorkspace()
        self._scale = ScaleFilter(
            ScaleFilterConfig(num_scales=c.num_scales, scale_step=c.scale_step,
                              scale_sigma_factor=c.scale_sigma_factor, learning_rate=c.scale_learning_rate,
                              scale_lambda=c.scale_lambda, scale_model_max_area=c.scale_model_max_area,
                              scale_model_factor=c.scale_model_factor, cell_size=4, update_sample="shift",
                              window_shifted_in=True, resize=c.resize),
            tuple(target_sz), tuple(base), tuple(self.sz), frame.shape[:2],
        )
        self._frame = 1
        self._response_pre: np.ndarray | None = None
        self._disp_pre = (0.0, 0.0)
        self.last_update_skipped = False
        self.skipped_updates = 0
        self.last_eta = self.last_ref_mu = None

        image = frame[:, :, :1] if self._gray else frame
        xf = self._spectrum(image)
        self.g_f = np.zeros_like(xf)  # g_pre of frame 1 (AT:231)
        self._train(xf, mu0=0.0, ref_mu=None)
        self._scale.update(image, tuple(self.pos), self.csf)

    # -- per frame -------------------------------------------------------------------------------
    def _spectrum(self, image: np.ndarray) -> np.ndarray:
        """``fft2(features(get_pixels(im, pos, round(sz csf), sz)) .* cos_window)``: (H, W, D) complex64
        (its rfft2 half, (H, W//2 + 1, D), with ``spectrum="half"``)."""
        c = self.config
        crop_sz = (matlab_round_int(self.sz[0] * self.csf), matlab_round_int(self.sz[1] * self.csf))
        patch = extract_patch(image, tuple(self.pos), crop_sz, self.sz.astype(int), fast=True,
                              backend=c.resize)
        x = self._features(patch)
        h, w = self.use_sz
        if x.shape[0] != h or x.shape[1] != w:
            x = np.ascontiguousarray(x[:h, :w])
        scale_rows(x, self.window)  # x .* window, float32 products: the same on every CPU
        return np.ascontiguousarray(rfft2(x) if self._half else fft2(x), dtype=np.complex64)

    def _train(self, xf: np.ndarray, mu0: float, ref_mu: np.float32 | None) -> None:
        g = train_autotrack(xf, self.yf, self.g_f, self.w, mu0, ref_mu, self._admm, self._workspace)
        # g_pre of the next frame (AT:281); the old g_pre becomes the workspace's next output (no copy)
        self._workspace.arrays["g"], self.g_f = self.g_f, g

    def _update(self, frame: np.ndarray) -> tuple[float, float, float, float]:
        c = self.config
        self._frame += 1
        image = frame[:, :, :1] if self._gray else frame
        xtf = self._spectrum(image)  # at the previous pos and csf
        rf = np.empty(xtf.shape[:2], dtype=np.complex64)
        channel_response(self.g_f, xtf, rf)
        h, w = self.use_sz
        if self._half:
            response = np.ascontiguousarray(irfft2(rf, (h, w)), dtype=np.float32)
        else:  # ifft2(R, 'symmetric'): a c2r transform that reads rows 0..h//2 only (§5.1 step 4)
            response = np.ascontiguousarray(irfft2(rf[: h // 2 + 1], (w, h), axes=(1, 0)), dtype=np.float32)
        peak = resp_newton(response, rf, c.newton_iterations, self.ky, self.kx, half=self._half)
        disp = (peak.row, peak.col)

        occluded = False
        ref_mu: np.float32 | None = None
        self.last_eta = self.last_ref_mu = None
        if self._frame > 2 and self._response_pre is not None:  # AT:179-187
            variation = response_variation(response, disp, self._response_pre, self._disp_pre)
            result = update_ref_mu(variation, c.zeta, c.nu, c.phi, c.eta_scale, c.skipped_ref_mu)
            ref_mu, occluded = result.ref_mu, result.occluded
            self.last_eta, self.last_ref_mu = result.eta, float(result.ref_mu)
            variation_window(self.w, variation, self._rows, self._cols, c.delta)
        self._response_pre, self._disp_pre = response, disp

        translation = (matlab_round_int((disp[0] * c.cell_size) * self.csf),
                       matlab_round_int((disp[1] * c.cell_size) * self.csf))
        self.pos = self.pos + np.array(translation, dtype=np.float64)
        self.csf, _ = self._scale.detect(image, tuple(self.pos), self.csf)  # clamped (AT:205-210)

        self.last_update_skipped = occluded
        if occluded:  # AT:237: the translation filter is frozen this frame
            self.skipped_updates += 1
        else:
            s = 2.0 * np.pi * np.array(translation, dtype=np.float64) / (self.csf * self.sz)
            ey = np.exp(1j * s[0] * self.ky).astype(np.complex64)
            ex = np.exp(1j * s[1] * self.kx[: xtf.shape[1]]).astype(np.complex64)
            xf = np.empty_like(xtf)
            _shift_full(xtf, ey, ex, xf)
            self._train(xf, mu0=c.zeta, ref_mu=ref_mu)
        self._scale.update(image, tuple(self.pos), self.csf)
        return self.current_box()

    # -- output ----------------------------------------------------------------------------------
    def current_box(self) -> tuple[float, float, float, float]:
        """The reference rect ``[pos - ts/2, ts]``, ``ts = round(base_target_sz csf)`` (AT:212-215),
        0-based."""
        ts = matlab_round(self.base_target_sz * self.csf)
        th, tw = float(ts[0]), float(ts[1])
        return (float(self.pos[1]) - tw / 2 - 1.0, float(self.pos[0]) - th / 2 - 1.0, tw, th)


@njit
def _shift_full(xtf, ey, ex, out):  # pragma: no cover - numba
    """``shift_sample``: ``out = (xtf .* ey[i]) .* ex[j]`` in complex64, the reference's order."""
    n_rows, n_cols, n_ch = xtf.shape
    for i in range(n_rows):
        er = ey[i].real
        ei = ey[i].imag
        for j in range(n_cols):
            fr = ex[j].real
            fi = ex[j].imag
            for d in range(n_ch):
                a = xtf[i, j, d].real
                b = xtf[i, j, d].imag
                pr = a * er - b * ei
                pi = a * ei + b * er
                out[i, j, d] = complex(pr * fr - pi * fi, pr * fi + pi * fr)


register("autotrack", AutoTrack, AutoTrackConfig,
         "AutoTrack (CVPR 2020): automatic spatio-temporal regularisation, port of AutoTrack_optimized.m")
