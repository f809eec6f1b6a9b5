"""Line-of-sight navigation of a spacecraft and an ejected particle with one filter.

The paper's claim (section 2): a single passive camera's line-of-sight history between a
nanospacecraft and a particle, both falling in Bennu's known gravity, is enough to estimate both
trajectories. This package makes it testable:

- :mod:`ejecta.nav.measurements`: the unit LOS (paper's R_los form, corrected frame) and the
  tangent-plane form; optional LOS to Bennu's centre.
- :mod:`ejecta.nav.filters`: the :data:`FILTERS` registry (paper's 18-state EKF, 12-state EKF
  and iterated EKF with variational STM, constant-gain schedules) behind :class:`NavFilter`.
- :mod:`ejecta.nav.batch`: batch least-squares initial orbit determination (to start a filter).
- :mod:`ejecta.nav.consistency`: NEES/NIS against chi-square bands.
- :mod:`ejecta.nav.tracking`: :func:`track` (one run; what the mission calls) and
  :func:`run_tracking` (seeded Monte Carlo behind ``ejecta nav run``).

Example
-------
>>> from ejecta.nav import NavScenario, make_truth, track
>>> truth = make_truth(NavScenario(duration_h=2.0))
>>> r = track(truth.x_s, truth.x_p, truth.times, mu=truth.mu, seed=1)
>>> r.converged, r.x_particle, r.P_particle          # doctest: +SKIP
"""

from ejecta.nav.batch import BatchResult, batch_least_squares
from ejecta.nav.config import ManeuverConfig, NavRunConfig, NavScenario
from ejecta.nav.consistency import chi2_band, nees, summarize
from ejecta.nav.filters import (
    DEFAULT_FILTER,
    FILTERS,
    FilterResult,
    FilterSpec,
    NavFilter,
    get_filter,
    register_filter,
)
from ejecta.nav.measurements import FORMS, los_frame, measurement_model, paper_t_los, simulate_los
from ejecta.nav.scenario import Truth, make_truth
from ejecta.nav.tracking import TrackResult, run_tracking, track

#: the name the contracts use for the Monte Carlo entry point
run_monte_carlo = run_tracking

__all__ = [
    "BatchResult",
    "batch_least_squares",
    "DEFAULT_FILTER",
    "FILTERS",
    "FORMS",
    "FilterResult",
    "FilterSpec",
    "ManeuverConfig",
    "NavFilter",
    "NavRunConfig",
    "NavScenario",
    "TrackResult",
    "Truth",
    "chi2_band",
    "get_filter",
    "los_frame",
    "make_truth",
    "measurement_model",
    "nees",
    "paper_t_los",
    "register_filter",
    "run_monte_carlo",
    "run_tracking",
    "simulate_los",
    "summarize",
    "track",
]
