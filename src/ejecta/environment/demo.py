"""The environment demo's launch model: a few hundred particles from the default body
(:func:`ejecta.app.environment.run_demo` propagates and writes them).

The launch model is the ``paper`` preset with one simple change: speeds uniform in
5-25 cm/s (around Bennu's ~20 cm/s escape speed, so all three outcomes appear), and all
particles launched within one day.
"""

from __future__ import annotations

from typing import Any

from ejecta.environment.distributions import Uniform
from ejecta.environment.population import resolve_launch_model

__all__ = ["demo_launch_model"]


def demo_launch_model(n: int) -> Any:
    """The demo's launch model: ``n`` particles per day on average, speeds U(5, 25) cm/s."""
    return resolve_launch_model(
        "paper",
        {
            "name": "demo",
            "event_rate_per_day": float(n),
            "speed_m_s": Uniform(low=0.05, high=0.25).model_dump(),
        },
    )
