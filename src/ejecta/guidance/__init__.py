"""Guidance: exact Lambert re-planning and neural-network surrogates trained by Levenberg-Marquardt.

The paper replaces the on-board Lambert solution by seven small networks (16-8 nodes) trained
with Levenberg-Marquardt. This package builds the data (the toolkit's Lambert solver as teacher),
the networks (:mod:`ejecta.core.mlp`, analytic Jacobians), the training (:mod:`.train`), feature
sets (:mod:`.features`: the paper's raw inputs, a transfer-plane frame, Izzo's reduced variables),
the closed-loop intercept test (:mod:`.closed_loop`, re-planning every 1250 s), a real-field
shooting correction (:mod:`.shooting`) and ships a trained default surrogate::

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

    One 16-8 network (193 weights) trained by Levenberg-Marquardt on Izzo's reduced problem,
    (lambda, log T) -> log(1 + x), with exact reconstruction of v1, v2 and r_min
    (:class:`ejecta.guidance.features.IzzoFeatures`): 0.0064 cm/s rms per velocity component on
    the test set (the paper's seven networks: 0.9 cm/s claimed). Test metrics are in
    ``.meta["test_metrics"]``; regenerate with ``ejecta guidance train
    scenarios/guidance_default.toml``. ``predict(r1, r2, tof)`` takes (N,3), (N,3), (N,) SI
    arrays and returns ``(v1, v2, r_min)``.
    """
    return Surrogate.load(default_surrogate_path())
