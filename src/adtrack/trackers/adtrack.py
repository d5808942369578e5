"""ADTrack (Li, Fu et al., IEEE TMC "All-Day Object Tracking for Unmanned Aerial Vehicle").

A BACF-based tracker with four modules (spec sections 2-7, as the authors' MATLAB code runs them):
illumination adaptation (day/night decided once on the first frame), the SSE low-light enhancer
(night mode), a target-aware mask from the enhancer's illumination change, and dual filters (context
and target-focused) trained jointly with a mutual constraint eta and fused at detection with weight
psi. Scale comes from a DSST scale filter. Every module has a switch, so the paper's ablation
variants are configuration (registered as ``adtrack_aed``, ``adtrack_ae``, ``adtrack_a``,
``adtrack_b_day`` and ``adtrack_b_dark``).

Internal state follows the MATLAB code: positions are 1-based (row, col) and sizes (h, w); only the
output box is converted to the API's 0-based (x, y, w, h).

This module holds the state, the sizing and the per-frame body; the body calls its steps (samples,
fused response, model blend, dual ADMM) through one object chosen in ``_init`` by ``config.fast``:
:class:`~.adtrack_fast.FastSteps` (fused kernels; the default) or :class:`~.adtrack_plain.PlainSteps`
(plain numpy, the specification the fast steps are tested against).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..boxes import Box
from ..cf.dual_admm import DualADMMSettings
from ..cf.fourier import frequency_grids, irfft2, rfft2
from ..cf.labels import gaussian_label_2d
from ..cf.newton import resp_newton
from ..cf.sampling import RESIZE_BACKENDS, ResizeBackend
from ..cf.scale_filter import ScaleFilter, ScaleFilterConfig
from ..cf.windows import trimmed_hann2d
from ..enhancement import enhance_uint8, sse
from ..errors import ConfigError
from ..illumination import decide_mode
from ..registry import register
from ..rounding import matlab_round
from .adtrack_fast import FastSteps
from .adtrack_plain import PlainSteps
from .base import Tracker

ModeName = Literal["auto", "day", "night"]


@dataclass(frozen=True)
class ModeParams:
    """The values ADTrack switches between day and night (``run_ADTrack_v2.m``, lines cited as
    (night, day); no field departs from the reference)."""

    eta: float  # mutual constraint between the two filters (paper mu), weight (:60, :87)
    psi: float  # weight of the target-focused response (paper psi), ratio (:61, :88)
    learning_rate: float  # translation model interpolation rate per frame (:75, :90)
    scale_learning_rate: float  # scale model interpolation rate per frame (:74, :89)
    output_sigma_factor: float  # label sigma / sqrt(support area in cells) (:35, :92)
    ratio: float  # mask statistics' centre region, fraction of the target size (:76, :91)
    scale_sigma_factor: float  # scale label sigma / sqrt(num_scales) (:67, :93)


DAY_PARAMS = ModeParams(eta=280.0, psi=0.02, learning_rate=0.032, scale_learning_rate=0.016,
                        output_sigma_factor=0.058, ratio=0.76, scale_sigma_factor=0.50)
NIGHT_PARAMS = ModeParams(eta=180.0, psi=0.01, learning_rate=0.024, scale_learning_rate=0.023,
                          output_sigma_factor=0.051, ratio=0.75, scale_sigma_factor=0.51)


@dataclass(frozen=True)
class ADTrackConfig:
    """ADTrack's parameters; defaults are the authors' code (spec section 2).

    Module switches (the ablations): ``weighted_response`` (psi in detection), ``dual_constraint``
    (eta in training), ``enhance`` (SSE in night mode), ``mode`` ("auto" = illumination adaptation).
    Departures from the reference code, all off by default: ``schedule="paper"``,
    ``fix_lm_penalty``, ``scale_reextract_update``.
    """

    mode: ModeName = "auto"  # "auto" = decided on frame 1 (illu_judge.m); "day"/"night" fix it (ablations)
    tau: float = 0.148  # night when frame 1's log-average luminance (0..1) < tau (get_illuminance.m:16)
    luminance_delta: float = 0.001  # delta of exp(mean(log(delta + L))), L in 0..1 (get_illuminance.m:15)
    day: ModeParams = DAY_PARAMS  # the seven day-mode values (run_ADTrack_v2.m:84-95)
    night: ModeParams = NIGHT_PARAMS  # the dark-mode values (run_ADTrack_v2.m:35-76)
    # modules
    enhance: bool = True  # SSE enhancer on night patches (SSE.m; run_detection.m:4-6); False = ablation
    dual_constraint: bool = True  # eta in training (run_training.m:28-57); False = ablation (eta = 0)
    weighted_response: bool = True  # psi in detection (run_detection.m:37-41); False = ablation (psi = 0)
    mask_k: float = 1.0  # mask band half-width, standard deviations (create_map.m:12; the paper says 3)
    # features and sizes
    features: tuple[str, ...] = ("gray", "fhog", "cn")  # in this order, 42 channels (run_ADTrack_v2.m:21-25)
    cn_table_path: str | None = None  # CNnorm table; None = the package's copy (get_table_feature.m:23)
    cell_size: int = 4  # feature cell, pixels (run_ADTrack_v2.m:8,14,18,27)
    search_area_scale: float = 5.0  # square search side / sqrt(target area) (run_ADTrack_v2.m:30-31)
    template_size: int = 160  # search patches resampled to template_size^2 pixels (run_ADTrack_v2.m:32)
    # training
    admm_iterations: int = 3  # context-filter ADMM iterations (run_ADTrack_v2.m:54; see schedule)
    admm_iterations_target: int = 3  # target-filter ADMM iterations (run_ADTrack_v2.m:55)
    admm_lambda: float = 0.01  # context filter's lambda1 (run_ADTrack_v2.m:56)
    admm_lambda_target: float = 0.01  # target filter's lambda2 (run_ADTrack_v2.m:57)
    admm_mu: float = 1.0  # context filter's initial penalty mu (run_ADTrack_v2.m:58)
    admm_mu_target: float = 1.0  # target filter's initial penalty mu_m (run_ADTrack_v2.m:59)
    admm_beta: float = 10.0  # penalty growth per iteration (run_training.m:11, hard-coded there)
    admm_mu_max: float = 1e4  # penalty cap (run_training.m:12, hard-coded there)
    # "reference" = the loops as coded (j never reset, run_training.m); "paper" = departure, full loops
    schedule: Literal["reference", "paper"] = "reference"
    fix_lm_penalty: bool = False  # True = departure: l_m updated with mu_m, not mu (run_training.m:57 bug)
    # detection
    newton_iterations: int = 5  # resp_newton iterations (run_ADTrack_v2.m:38)
    motion_prediction: bool = True  # search at pos + last displacement (run_detection.m:2; tracker.m:40-41)
    # scale filter
    num_scales: int = 33  # scale samples (run_ADTrack_v2.m:68)
    scale_step: float = 1.03  # ratio between scale samples (run_ADTrack_v2.m:69)
    scale_model_max_area: float = 512.0  # scale model area cap, pixels^2, 32*16 (run_ADTrack_v2.m:70)
    scale_model_factor: float = 1.0  # scale model size factor before the cap (run_ADTrack_v2.m:71)
    scale_lambda: float = 1e-4  # scale filter regulariser (run_ADTrack_v2.m:73)
    scale_reextract_update: bool = False  # True = departure: fresh update sample, not shift_sample_scale.m
    # ours: fused / batched kernels; False = the plain numpy reference of the same maths (same boxes)
    fast: bool = True
    # ours, fast path: the order of the H step's partial DFTs (rounding only); "auto" = the cheaper
    # for the support's shape (cf.admm.chain_order: columns first for supports taller than wide)
    h_step_order: Literal["auto", "rows", "columns"] = "auto"
    # patch resampling: "opencv24" = OpenCV 2.4.2's arithmetic, as the reference mexResize
    # (utils/mexResize.cpp); "opencv" = departure, the installed cv2
    resize: ResizeBackend = "opencv24"

    def __post_init__(self) -> None:
        if self.mode not in ("auto", "day", "night"):
            raise ConfigError(f"mode must be 'auto', 'day' or 'night', got {self.mode!r}")
        if self.schedule not in ("reference", "paper"):
            raise ConfigError(f"schedule must be 'reference' or 'paper', got {self.schedule!r}")
        if self.h_step_order not in ("auto", "rows", "columns"):
            raise ConfigError(f"h_step_order must be 'auto', 'rows' or 'columns', got {self.h_step_order!r}")
        for name in ("day", "night"):
            if not isinstance(getattr(self, name), ModeParams):
                raise ConfigError(f"{name} must be ModeParams (override it with a dict of fields)")
        if self.cell_size < 1 or self.template_size < 2 * self.cell_size:
            raise ConfigError(f"template_size {self.template_size} / cell_size {self.cell_size} invalid")
        if not self.search_area_scale > 0:
            raise ConfigError(f"search_area_scale must be > 0, got {self.search_area_scale}")
        if self.admm_iterations < 0 or self.admm_iterations_target < 0 or self.newton_iterations < 0:
            raise ConfigError("iteration counts must be >= 0")
        if not self.mask_k > 0:
            raise ConfigError(f"mask_k must be > 0, got {self.mask_k}")
        if self.resize not in RESIZE_BACKENDS:
            raise ConfigError(f"resize must be one of {', '.join(RESIZE_BACKENDS)}, got {self.resize!r}")

    def params_for(self, mode: str) -> ModeParams:
        return self.night if mode == "night" else self.day


class ADTrack(Tracker):
    """ADTrack; ``mode`` ("day"/"night") is set by ``init`` and stays fixed for the sequence."""

    name = "adtrack"

    def __init__(self, config: ADTrackConfig | None = None) -> None:
        super().__init__(config or ADTrackConfig())
        self.config: ADTrackConfig
        from ..features import FeatureStack

        c = self.config
        self._features = FeatureStack(names=tuple(c.features), cell_size=c.cell_size,
                                      cn_table_path=c.cn_table_path)
        self.mode: str | None = None
        self.params: ModeParams | None = None

    # -- set-up ----------------------------------------------------------------------------------
    def _init(self, frame: np.ndarray, box: Box) -> None:
        c = self.config
        self.mode = self._decide_mode(frame)
        p = self.params = c.params_for(self.mode)
        self._eta = p.eta if c.dual_constraint else 0.0
        self._psi = p.psi if c.weighted_response else 0.0
        self._use_target = self._eta != 0.0 or self._psi != 0.0
        self._enhance = self.mode == "night" and c.enhance

        wsize = np.array([box.h, box.w], dtype=np.float64)
        init_pos = np.array([box.y + 1.0, box.x + 1.0]) + np.floor(wsize / 2)  # 1-based
        self._pos = np.floor(init_pos)
        target_sz = np.maximum(np.floor(wsize), 1.0)
        search_area = float(np.prod(wsize * c.search_area_scale))
        self._csf = math.sqrt(search_area / float(c.template_size) ** 2)
        self._base_target_sz = target_sz / self._csf
        cell = c.cell_size
        side = math.sqrt(float(np.prod(self._base_target_sz * c.search_area_scale)))  # 'square'
        side = float(matlab_round(side / cell) * cell)
        self._sz = np.array([side, side])
        self._use_sz = (int(side // cell), int(side // cell))
        support = np.floor(self._base_target_sz / cell)
        self._support = (int(min(max(support[0], 1), self._use_sz[0])),
                         int(min(max(support[1], 1), self._use_sz[1])))

        sigma = math.sqrt(max(float(np.prod(support)), 1.0)) * p.output_sigma_factor
        y = gaussian_label_2d(self._use_sz, sigma)
        self._yf = rfft2(y).astype(np.complex64)
        self._window = trimmed_hann2d(self._use_sz)[:, :, None]
        self._ky, self._kx_half = frequency_grids(self._use_sz, half=True)
        self._ky_full, self._kx_full = frequency_grids(self._use_sz)
        self._admm = DualADMMSettings(
            iterations=c.admm_iterations, iterations_target=c.admm_iterations_target,
            lam=c.admm_lambda, lam_target=c.admm_lambda_target, mu=c.admm_mu, mu_target=c.admm_mu_target,
            beta=c.admm_beta, mu_max=c.admm_mu_max, eta=self._eta, schedule=c.schedule,
            fix_lm_penalty=c.fix_lm_penalty, h_step_order=c.h_step_order,
        )
        self._velocity = np.zeros(2)
        # the one choice of implementation: every per-frame step goes through it
        self._steps: PlainSteps | FastSteps = FastSteps(self) if c.fast else PlainSteps(self)

        scale_cfg = ScaleFilterConfig(
            num_scales=c.num_scales, scale_step=c.scale_step, scale_sigma_factor=p.scale_sigma_factor,
            learning_rate=p.scale_learning_rate, scale_lambda=c.scale_lambda,
            scale_model_max_area=c.scale_model_max_area, scale_model_factor=c.scale_model_factor,
            cell_size=4, update_sample="reextract" if c.scale_reextract_update else "shift", fast=c.fast,
            resize=c.resize,
        )
        self._scale = ScaleFilter(
            scale_cfg, tuple(target_sz), tuple(self._base_target_sz), tuple(self._sz), frame.shape[:2],
            preprocess=enhance_uint8 if self._enhance else None,
        )

        self._target_sz = matlab_round(self._base_target_sz * self._csf)
        xf, xf_m = self._steps.sample(frame, self._pos)
        self._model_xf, self._model_xf_m = xf, xf_m
        self._train()
        self._scale.update(frame, tuple(self._pos), self._csf)

    def _enhance_patch(self, patch: np.ndarray, region: tuple[slice, slice] | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """The search patch (enhanced in night mode) and its illumination change (a hook for
        subclasses); ``region``: the part of the change the caller reads (see :func:`sse`)."""
        return sse(patch, enhance=self._enhance, region=region)

    def _decide_mode(self, frame: np.ndarray) -> str:
        """Illumination adaptation: "day" or "night" for the sequence (a hook for subclasses)."""
        c = self.config
        return decide_mode(frame, c.tau, c.luminance_delta) if c.mode == "auto" else c.mode

    # -- per frame -------------------------------------------------------------------------------
    def _train(self) -> None:
        self._g_f, self._g_f_m = self._steps.train()

    def _update_models(self, xtf: np.ndarray, xtf_m: np.ndarray | None, shift: np.ndarray) -> None:
        """Shift the detection samples by ``shift`` (radians per frequency) and interpolate the models."""
        assert self.params is not None
        self._model_xf, self._model_xf_m = self._steps.blend(xtf, xtf_m, shift, self.params.learning_rate)

    def _detect(self, frame: np.ndarray, center: np.ndarray) -> tuple:
        """The translation step at ``center``: the samples' spectra, the fused response, its Newton
        peak and the integer translation in pixels (``xtf, xtf_m, response, peak, translation``)."""
        c = self.config
        xtf, xtf_m = self._steps.sample(frame, center)
        rf = self._steps.response(xtf, xtf_m)
        response = irfft2(rf, self._use_sz)
        # the full spectrum rebuilt inside the compiled Newton step (the values of half_to_full)
        peak = resp_newton(response, rf, c.newton_iterations, self._ky_full, self._kx_full, half=True)
        translation = matlab_round(np.array([peak.row, peak.col]) * c.cell_size * self._csf)
        return xtf, xtf_m, response, peak, translation

    def _update(self, frame: np.ndarray) -> tuple[float, float, float, float]:
        c = self.config
        pos_pre = self._pos
        center = pos_pre + self._velocity if c.motion_prediction else pos_pre
        xtf, xtf_m, _, _, translation = self._detect(frame, center)
        self._pos = center + translation
        self._velocity = self._pos - pos_pre

        self._csf, _ = self._scale.detect(frame, tuple(self._pos), self._csf)
        self._target_sz = matlab_round(self._base_target_sz * self._csf)

        self._update_models(xtf, xtf_m, 2.0 * np.pi * translation / (self._csf * self._sz))
        self._train()
        self._scale.update(frame, tuple(self._pos), self._csf)
        return self._box()

    def _box(self) -> tuple[float, float, float, float]:
        h, w = float(self._target_sz[0]), float(self._target_sz[1])
        # MATLAB rect [x - w/2, y - h/2, w, h] in 1-based pixels -> 0-based
        return (float(self._pos[1]) - w / 2 - 1.0, float(self._pos[0]) - h / 2 - 1.0, w, h)


register("adtrack", ADTrack, ADTrackConfig,
         "ADTrack (TMC): illumination adaptation, SSE enhancer, target-aware mask, dual filters")
register("adtrack_aed", ADTrack, ADTrackConfig,
         "ADTrack ablation: no weighted response sum in detection", weighted_response=False)
register("adtrack_ae", ADTrack, ADTrackConfig,
         "ADTrack ablation: no weighted response, no dual-filter constraint",
         weighted_response=False, dual_constraint=False)
register("adtrack_a", ADTrack, ADTrackConfig,
         "ADTrack ablation: illumination adaptation only (no enhancer, no dual filters)",
         weighted_response=False, dual_constraint=False, enhance=False)
register("adtrack_b_day", ADTrack, ADTrackConfig,
         "ADTrack baseline with fixed day parameters and none of the proposed modules",
         mode="day", weighted_response=False, dual_constraint=False, enhance=False)
register("adtrack_b_dark", ADTrack, ADTrackConfig,
         "ADTrack baseline with fixed night parameters and none of the proposed modules",
         mode="night", weighted_response=False, dual_constraint=False, enhance=False)
