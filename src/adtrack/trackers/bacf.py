"""BACF (Kiani Galoogahi et al., ICCV 2017) as the reference ``BACF_optimized.m`` runs it.

Every step follows the MATLAB code (spec §10): fHOG (31 channels), cell 4 with the small-target
cell-size rule, a square search area of 5x the target resampled to at most 50^2 cells, a plain
``hann`` window, a Gaussian label peaked at index 0, the translation filter evaluated on 5 scaled
patches, ``resp_newton`` for the sub-cell peak and the best scale, integer-rounded translation, a
training patch re-extracted at the new position and scale, a linear model update on the features'
spectrum, and 2 ADMM iterations from zero every frame.

Internally the state is in MATLAB 1-based pixel coordinates (``pos`` = [row, col]); boxes are
converted to and from the API's 0-based (x, y, w, h) at the edges. Spectra are kept as half
(``rfft2``) spectra: every quantity is Hermitian, so this halves the work without changing results
beyond float rounding.

This module holds the state, the sizing and the per-frame body; the body calls its steps (training
sample, detection spectrum, peak, model blend, ADMM) through one object chosen in ``_init`` by
``config.fast``: :class:`~.bacf_fast.FastSteps` (fused, batched; the default) or
:class:`~.bacf_plain.PlainSteps` (plain numpy, the specification the fast steps are tested against).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import registry
from ..boxes import Box
from ..cf import admm, libm
from ..cf.fourier import frequency_grids, irfft2, rfft2
from ..cf.labels import gaussian_label_2d
from ..cf.sampling import RESIZE_BACKENDS, ResizeBackend
from ..cf.windows import hann2d
from ..errors import ConfigError
from ..rounding import matlab_round, matlab_round_int
from .bacf_fast import FastSteps
from .bacf_plain import PlainSteps
from .base import Tracker


@dataclass(frozen=True)
class BACFConfig:
    """BACF parameters; defaults are the reference settings (``run_tracker.m``, ``run_BACF.m``)."""

    cell_size: int = 4  # feature cell, pixels; smaller for small targets (run_tracker.m:22)
    cell_selection_thresh: float = 0.75**2  # below this x filter_max_area, a smaller cell (run_tracker.m:23)
    hog_orients: int = 9  # fHOG orientation bins (fhog(im, 4, 9), get_fhog.m)
    hog_clip: float = 0.2  # fHOG histogram clipping (fhog.m, gradientMex)
    search_area_scale: float = 5.0  # square search side / sqrt(target area) (run_tracker.m:27)
    filter_max_area: float = 50.0**2  # max filter area, cells^2; larger targets downscaled (run_tracker.m:28)
    learning_rate: float = 0.013  # model interpolation rate per frame (run_BACF.m:26)
    output_sigma_factor: float = 1.0 / 16.0  # label sigma / sqrt(target area in cells) (run_tracker.m:32)
    newton_iterations: int = 50  # resp_newton iterations (run_tracker.m:36)
    # ours: stop Newton once both steps are below this (radians); 0 = all iterations, as the reference
    newton_tol: float = 1e-10
    number_of_scales: int = 5  # scales the filter is evaluated at (run_tracker.m:39)
    scale_step: float = 1.01  # ratio between scales (run_tracker.m:40)
    admm_iterations: int = 2  # ADMM iterations per frame (run_tracker.m:55; BACF_optimized.m:247 forces 2)
    admm_lambda: float = 0.01  # regulariser lambda (run_tracker.m:56)
    admm_mu: float = 1.0  # initial ADMM penalty (BACF_optimized.m:240)
    admm_beta: float = 10.0  # penalty growth per iteration (BACF_optimized.m:241)
    admm_mu_max: float = 1e4  # penalty cap (BACF_optimized.m:242)
    fast: bool = True  # ours: fused/batched kernels; False = the plain numpy reference (same boxes)
    # patch resampling: "opencv24" = OpenCV 2.4.2's arithmetic, as the reference mexResize;
    # "opencv" = departure, the installed cv2
    resize: ResizeBackend = "opencv24"

    def __post_init__(self) -> None:
        if self.cell_size < 1:
            raise ConfigError(f"bacf cell_size must be >= 1, got {self.cell_size}")
        if self.number_of_scales < 1:
            raise ConfigError(f"bacf number_of_scales must be >= 1, got {self.number_of_scales}")
        if not 0.0 <= self.learning_rate <= 1.0:
            raise ConfigError(f"bacf learning_rate must be in [0, 1], got {self.learning_rate}")
        if self.admm_iterations < 1:
            raise ConfigError(f"bacf admm_iterations must be >= 1, got {self.admm_iterations}")
        if not self.search_area_scale > 0 or not self.filter_max_area > 0:
            raise ConfigError("bacf search_area_scale and filter_max_area must be > 0")
        if self.resize not in RESIZE_BACKENDS:
            raise ConfigError(f"bacf resize must be one of {', '.join(RESIZE_BACKENDS)}, got {self.resize!r}")


class BACF(Tracker):
    """Background-Aware Correlation Filter tracker (single-threaded numpy / numba fHOG)."""

    name = "bacf"

    def __init__(self, config: BACFConfig | None = None) -> None:
        super().__init__(config or BACFConfig())
        self.config: BACFConfig

    # -- set-up ----------------------------------------------------------------------------------
    def _init(self, frame: np.ndarray, box: Box) -> None:
        c = self.config
        # The reference treats a frame whose R and G planes are equal as gray and keeps plane 1.
        self._gray = bool(np.array_equal(frame[:, :, 0], frame[:, :, 1]))
        wsize = np.array([box.h, box.w], dtype=np.float64)
        init_pos = np.array([box.y + 1.0, box.x + 1.0]) + np.floor(wsize / 2)  # MATLAB 1-based
        self.pos = np.floor(init_pos)
        target_sz = np.floor(wsize)
        target_sz = np.maximum(target_sz, 1.0)

        cell = c.cell_size
        search_area = np.prod(target_sz / cell * c.search_area_scale)
        if search_area < c.cell_selection_thresh * c.filter_max_area:
            threshold = c.cell_selection_thresh * c.filter_max_area
            ratio = math.sqrt(np.prod(target_sz * c.search_area_scale) / threshold)
            cell = int(min(cell, max(1, math.ceil(ratio))))
            search_area = np.prod(target_sz / cell * c.search_area_scale)
        self.cell = cell
        self.scale = math.sqrt(search_area / c.filter_max_area) if search_area > c.filter_max_area else 1.0
        self.base_target_sz = target_sz / self.scale
        side = math.sqrt(np.prod(self.base_target_sz * c.search_area_scale))
        sz = matlab_round(np.array([side, side]) / cell) * cell
        self.sz = sz
        self.use_sz = (int(sz[0] // cell), int(sz[1] // cell))
        if min(self.use_sz) < 1:
            self.use_sz = (max(self.use_sz[0], 1), max(self.use_sz[1], 1))
            self.sz = np.array(self.use_sz, dtype=np.float64) * cell
        self.small_filter_sz = tuple(int(v) for v in np.maximum(np.floor(self.base_target_sz / cell), 1))

        sigma = math.sqrt(np.prod(np.floor(self.base_target_sz / cell))) * c.output_sigma_factor
        sigma = max(sigma, 1e-3)  # targets thinner than a cell: MATLAB would divide by zero here
        y = gaussian_label_2d(self.use_sz, sigma)
        self.yf = rfft2(y).astype(np.complex64)
        self.window = hann2d(self.use_sz)[:, :, None]
        self.ky, self.kx = frequency_grids(self.use_sz)

        n = c.number_of_scales
        exps = np.arange(-((n - 1) // 2), (n - 1) - (n - 1) // 2 + 1, dtype=np.float64)
        self.scale_factors = libm.power(c.scale_step, exps)
        step = c.scale_step
        self.min_scale = step ** math.ceil(math.log(np.max(5.0 / self.sz)) / math.log(step))
        im_hw = np.array(frame.shape[:2], dtype=np.float64)
        self.max_scale = step ** math.floor(math.log(np.min(im_hw / self.base_target_sz)) / math.log(step))

        self.admm = admm.ADMMSettings(c.admm_iterations, c.admm_lambda, c.admm_mu, c.admm_beta, c.admm_mu_max)
        # the one choice of implementation: every per-frame step goes through it
        self._steps: PlainSteps | FastSteps = FastSteps(self, frame) if c.fast else PlainSteps(self)
        self.model_xf = self._steps.train_sample(frame[:, :, :1] if self._gray else frame)
        self._train()

    def _train(self) -> None:
        self.g_f = self._steps.train(self.model_xf)

    # -- per frame -------------------------------------------------------------------------------
    def _update(self, frame: np.ndarray) -> tuple[float, float, float, float]:
        c = self.config
        image = frame[:, :, :1] if self._gray else frame
        responsef = self._steps.response_f(image)  # (H, W//2+1, S): every scale's detection spectrum
        response = irfft2(responsef, self.use_sz)
        peak = self._steps.peak(response, responsef)
        factor = float(self.scale_factors[peak.scale_index])
        # left to right, as the reference: ((row * cell) * scale) * factor
        dy = matlab_round_int(peak.row * self.cell * self.scale * factor)
        dx = matlab_round_int(peak.col * self.cell * self.scale * factor)
        translation = np.array([dy, dx], dtype=np.float64)
        self.scale = min(max(self.scale * factor, self.min_scale), self.max_scale)
        self.pos = self.pos + translation

        xf = self._steps.train_sample(image)
        self.model_xf = self._steps.blend(self.model_xf, xf, c.learning_rate)
        self._train()
        return self.current_box()

    # -- output ----------------------------------------------------------------------------------
    def current_box(self) -> tuple[float, float, float, float]:
        """The reference rect ``[pos - floor(ts/2), ts]``, ``ts = floor(base_target_sz * scale)``, 0-based."""
        ts = np.floor(self.base_target_sz * self.scale)
        tl = self.pos - np.floor(ts / 2)
        return (float(tl[1] - 1.0), float(tl[0] - 1.0), float(ts[1]), float(ts[0]))


registry.register("bacf", BACF, BACFConfig, "BACF (ICCV 2017), faithful port of BACF_optimized.m")
