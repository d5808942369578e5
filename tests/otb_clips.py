"""Tiny OTB-layout datasets of synthetic clips, for tests of the commands that read datasets."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from adtrack.synthetic import make_sequence


def write_otb(root: Path, night: bool, seeds: tuple[int, ...] = (0, 1), n: int = 10,
              names: tuple[str, ...] | None = None) -> Path:
    """One ``<name>/img/0001.jpg...`` + ``groundtruth_rect.txt`` (1-based) folder per seed under ``root``;
    names default to ``n<seed>`` / ``d<seed>``."""
    for k, seed in enumerate(seeds):
        seq = make_sequence(night=night, seed=seed, n_frames=n, size=(120, 160))
        folder = root / (names[k] if names else f"{'n' if night else 'd'}{seed}")
        (folder / "img").mkdir(parents=True)
        for i in range(len(seq)):
            image = cv2.cvtColor(seq.frame(i), cv2.COLOR_RGB2BGR)
            cv2.imwrite(str(folder / "img" / f"{i + 1:04d}.jpg"), image)
        np.savetxt(folder / "groundtruth_rect.txt", seq.ground_truth + [1.0, 1.0, 0.0, 0.0], fmt="%.4f",
                   delimiter=",")
    return root
