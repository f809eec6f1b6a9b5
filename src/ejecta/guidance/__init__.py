"""Guidance: exact Lambert re-planning and neural-network surrogates trained by Levenberg-Marquardt.

The paper replaces the on-board Lambert solution by seven small networks (16-8 nodes) trained
with Levenberg-Marquardt. This package builds the data (the toolkit's Lambert solver as teacher),
the networks (:mod:`ejecta.core.mlp`, analytic Jacobians), the training, the closed-loop intercept
test (re-planning every 1250 s) and ships a trained default surrogate::

    from ejecta.guidance import load_default_surrogate
    v1, v2, r_min = load_default_surrogate().predict(r1, r2, tof)   # (N,3), (N,3), (N,) SI
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

from ejecta.guidance.config import DomainConfig, LMConfig, NetworkConfig, TrainScenario
from ejecta.guidance.dataset import generate_dataset, load_dataset, save_dataset
from ejecta.guidance.features import FEATURES
from ejecta.guidance.model import Network, Surrogate
from ejecta.guidance.train import evaluate, levenberg_marquardt, train_surrogate

DEFAULT_MODEL_NAME = "lambert_surrogate.npz"

__all__ = [
    "DEFAULT_MODEL_NAME",
    "FEATURES",
    "DomainConfig",
    "LMConfig",
    "Network",
    "NetworkConfig",
    "Surrogate",
    "TrainScenario",
    "default_surrogate_path",
    "evaluate",
    "generate_dataset",
    "levenberg_marquardt",
    "load_dataset",
    "load_default_surrogate",
    "save_dataset",
    "train_surrogate",
]


def default_surrogate_path() -> str:
    """Path of the shipped default model (``ejecta/data/lambert_surrogate.npz``)."""
    return str(resources.files("ejecta") / "data" / DEFAULT_MODEL_NAME)


@lru_cache(maxsize=1)
def load_default_surrogate() -> Surrogate:
    """The shipped surrogate for issue 6's benchmark domain (Bennu GM, zero-rev, prograde).

    Transfer-plane features, five separate 16-8 networks trained by Levenberg-Marquardt (its
    test metrics are in ``.meta["test_metrics"]``; regenerate with
    ``ejecta guidance train scenarios/guidance_default.toml``). ``predict(r1, r2, tof)`` takes
    (N,3), (N,3), (N,) SI arrays and returns ``(v1, v2, r_min)``.
    """
    return Surrogate.load(default_surrogate_path())
