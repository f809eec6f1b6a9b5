"""Reproducible random streams.

One root seed per run; case ``i`` always gets the stream ``SeedSequence(root, spawn_key=(i,))``,
so a result never depends on how many workers ran it or in which order.
"""

from __future__ import annotations

import numpy as np


def case_seed(root_seed: int, index: int, *stream: int) -> np.random.SeedSequence:
    """Seed sequence of Monte Carlo case ``index`` (and optional sub-stream) under ``root_seed``."""
    if root_seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {root_seed}")
    if index < 0:
        raise ValueError(f"case index must be non-negative, got {index}")
    return np.random.SeedSequence(root_seed, spawn_key=(index, *stream))


def case_rng(root_seed: int, index: int, *stream: int) -> np.random.Generator:
    """Independent generator for case ``index`` under ``root_seed`` (PCG64)."""
    return np.random.default_rng(case_seed(root_seed, index, *stream))
