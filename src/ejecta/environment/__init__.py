"""Ejecta environment: launch model, particle populations, what a camera sees.

The concept paper's first section (characterise the particles that Bennu ejects). Public API:

- :data:`PRESETS` (``"paper"``, ``"literature"``), :class:`LaunchModel`;
- :func:`sample_launches` (Poisson events, bursts, sites, launch states);
- :func:`run_population` (propagate to reimpact / orbit / escape, observe; one row per particle);
- :class:`Camera`, :class:`Mothership`, :func:`observe` (what a camera on a mothership sees);
- :mod:`~ejecta.environment.analysis` (outcome split, observed per day, biases, double-top).
"""

from ejecta.environment.analysis import (
    landing_latitude_histogram,
    mass_redeposition,
    observation_biases,
    observed_per_day,
    summary,
)
from ejecta.environment.config import (
    CameraConfig,
    DynamicsConfig,
    EnvironmentScenario,
    LaunchModel,
    ObservationConfig,
    OrbitConfig,
    SunConfig,
)
from ejecta.environment.launch import cone_directions, default_body, launch_states, sample_launches
from ejecta.environment.observation import Camera, Mothership, observe
from ejecta.environment.population import (
    OUTCOMES,
    classify_outcomes,
    default_dynamics,
    propagate_launches,
    run_population,
    sample_trajectories,
)
from ejecta.environment.presets import PRESETS, get_preset

__all__ = [
    "OUTCOMES",
    "PRESETS",
    "Camera",
    "CameraConfig",
    "DynamicsConfig",
    "EnvironmentScenario",
    "LaunchModel",
    "Mothership",
    "ObservationConfig",
    "OrbitConfig",
    "SunConfig",
    "classify_outcomes",
    "cone_directions",
    "default_body",
    "default_dynamics",
    "get_preset",
    "landing_latitude_histogram",
    "launch_states",
    "mass_redeposition",
    "observation_biases",
    "observe",
    "observed_per_day",
    "propagate_launches",
    "run_population",
    "sample_launches",
    "sample_trajectories",
    "summary",
]
