"""Scenario-level runs: train + evaluate (+ width sweep), closed-loop study; results on disk."""

from __future__ import annotations

from typing import Any

import numpy as np

from ejecta.guidance.config import DomainConfig, TrainScenario
from ejecta.guidance.dataset import generate_dataset
from ejecta.guidance.model import Surrogate
from ejecta.guidance.train import evaluate


def make_sets(cfg: TrainScenario) -> tuple[dict[str, np.ndarray], ...]:
    """Training, validation and test sets: streams 0, 1, 2 under the scenario's seed."""
    kw = {"domain": cfg.domain, "workers": cfg.workers, "scheduler": cfg.scheduler}
    return (
        generate_dataset(cfg.n_train, cfg.seed, stream=0, **kw),
        generate_dataset(cfg.n_val, cfg.seed, stream=1, **kw),
        generate_dataset(cfg.n_test, cfg.seed, stream=2, **kw),
    )


def evaluate_model(model: Surrogate, n: int = 10000, seed: int = 7) -> dict[str, Any]:
    """Evaluate a model on a fresh test set from its own domain (stream 3 of ``seed``)."""
    dom = DomainConfig(**model.meta.get("domain", {}))
    return evaluate(model, generate_dataset(n, seed, dom, stream=3))
