"""Target-aware mask (spec section 5)."""

from __future__ import annotations

import numpy as np

from adtrack.enhancement import sse
from adtrack.mask import (
    centre_region,
    mask_region,
    mask_to_cells,
    target_aware_cells,
    target_aware_mask,
    target_box,
)


def test_regions_follow_matlab_indexing() -> None:
    rows, cols = centre_region((160, 160), (40, 20), 0.75)
    # MATLAB round(80-15):round(80+15) = 65:95 (1-based) -> 64:95 0-based
    assert (rows.start, rows.stop) == (64, 95)
    assert (cols.start, cols.stop) == (72, 88)  # round(72.5):round(87.5) = 73:88
    rows, cols = target_box((160, 160), (40, 21))
    assert (rows.start, rows.stop) == (59, 100)  # 60:100
    assert (cols.start, cols.stop) == (69, 91)  # round(69.5):round(90.5) = 70:91


def _bright_object_patch() -> np.ndarray:
    rng = np.random.default_rng(1)
    patch = rng.integers(2, 8, (160, 160, 3), dtype=np.uint8)
    patch[60:100, 70:90] = rng.integers(120, 130, (40, 20, 3), dtype=np.uint8)
    return patch


def test_mask_of_bright_object_covers_the_object() -> None:
    patch = _bright_object_patch()
    _, delta = sse(patch)
    mask = target_aware_mask(delta, (40, 20), ratio=0.75, k=1.0)
    assert set(np.unique(mask)) <= {0.0, 1.0}
    obj = np.zeros(mask.shape, bool)
    obj[60:100, 70:90] = True
    assert mask[obj].mean() > 0.6
    assert mask[~obj].sum() <= 0.05 * mask.sum() + 42  # at most the border row/col of the box P
    wide = target_aware_mask(delta, (40, 20), ratio=0.75, k=3.0)
    assert wide[obj].mean() >= mask[obj].mean()


def test_mask_is_zero_outside_box_and_handles_constant_delta() -> None:
    delta = np.random.default_rng(2).normal(size=(160, 160)).astype(np.float32)
    mask = target_aware_mask(delta, (30, 30), ratio=0.76)
    rows, cols = target_box((160, 160), (30, 30))
    outside = mask.copy()
    outside[rows, cols] = 0
    assert outside.sum() == 0
    assert 0.4 < mask[rows, cols].mean() < 0.9  # about 68% of a normal lies within 1 sigma
    flat = target_aware_mask(np.zeros((160, 160), np.float32), (30, 30))
    assert np.all(np.isfinite(flat)) and flat.sum() == 0
    big = target_aware_mask(delta, (400, 400))  # target larger than the patch: clipped, no error
    assert big.shape == (160, 160)


def test_mask_to_cells_is_block_mean() -> None:
    mask = np.zeros((160, 160), np.float32)
    mask[0:2, 0:4] = 1
    cells = mask_to_cells(mask, (40, 40))
    assert cells.shape == (40, 40)
    assert cells[0, 0] == 0.5 and cells.sum() == 0.5


def test_the_mask_reads_delta_only_in_mask_region() -> None:
    delta = np.random.default_rng(4).normal(size=(160, 160)).astype(np.float32)
    for target_hw, ratio in (((40, 20), 0.75), ((30, 52), 0.76), ((20, 20), 1.4), ((400, 9), 0.75)):
        rows, cols = mask_region(delta.shape, target_hw, ratio)
        for inner in (centre_region(delta.shape, target_hw, ratio), target_box(delta.shape, target_hw)):
            assert rows.start <= inner[0].start and inner[0].stop <= rows.stop
            assert cols.start <= inner[1].start and inner[1].stop <= cols.stop
        blanked = np.full_like(delta, np.nan)  # any read outside the region would show
        blanked[rows, cols] = delta[rows, cols]
        for mask_of in (lambda d: target_aware_mask(d, target_hw, ratio),  # noqa: B023
                        lambda d: target_aware_cells(d, target_hw, ratio, 1.0, (40, 40))):  # noqa: B023
            assert mask_of(blanked).tobytes() == mask_of(delta).tobytes()
