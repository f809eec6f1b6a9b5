"""Observability study: how convergence time and final error depend on the camera and geometry.

Angles-only navigation is weakly observable in range (Woffinden & Geller 2009): the paper
expects noise, frame rate, orbit geometry, a line of sight to Bennu's centre and manoeuvres to
matter. Each study point is a small seeded Monte Carlo of one filter on a variation of the
paper scenario; the result is one row per point.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from ejecta.nav.config import ManeuverConfig, NavRunConfig, NavScenario
from ejecta.nav.filters import DEFAULT_FILTER
from ejecta.nav.tracking import run_tracking

#: (group, label, scenario changes) of the compact study
STUDY_POINTS: list[tuple[str, str, dict[str, Any]]] = [
    ("baseline", "paper", {}),
    ("noise", "eps 0.03 mrad", {"noise_rad": 3e-5}),
    ("noise", "eps 0.3 mrad", {"noise_rad": 3e-4}),
    ("noise", "eps 1 mrad", {"noise_rad": 1e-3}),
    ("frame rate", "every 10 s", {"frame_interval_s": 10.0}),
    ("frame rate", "every 300 s", {"frame_interval_s": 300.0}),
    ("orbit", "radius 600 m", {"sc_radius_m": 600.0}),
    ("orbit", "radius 1200 m", {"sc_radius_m": 1200.0}),
    ("orbit", "inclination 45 deg", {"sc_inclination_deg": 45.0}),
    ("orbit", "equatorial", {"sc_inclination_deg": 0.0}),
    ("bennu los", "on", {"bennu_los": True}),
    (
        "maneuver",
        "1 cm/s at 2 h",
        {"maneuver": ManeuverConfig(time_h=2.0, dv_m_s=(0.0, 0.01, 0.0))},
    ),
]


def observability_study(
    *,
    runs: int = 10,
    seed: int = 0,
    filter: str | None = None,
    points: list[tuple[str, str, dict[str, Any]]] | None = None,
) -> pd.DataFrame:
    """Run the study; one row per point with convergence and accuracy figures.

    Columns: group, label, runs, converged_fraction, median_convergence_h (particle 1-sigma
    RSS position below the scenario's threshold, 2 m), final rms position errors of spacecraft
    and particle [m], final rms particle velocity error [mm/s], anees, lost_runs.
    (:func:`ejecta.app.nav.run_study` writes it to a results folder.)
    """
    rows = []
    for group, label, changes in points or STUDY_POINTS:
        scen = NavScenario(**changes)
        cfg = NavRunConfig(scenario=scen, filter=filter or DEFAULT_FILTER, runs=runs, seed=seed)
        s = run_tracking(cfg)["summary"]
        rows.append(
            {
                "group": group,
                "label": label,
                "runs": runs,
                "converged_fraction": s["converged_runs"] / runs,
                "median_convergence_h": s["median_convergence_time_h"],
                "final_pos_err_sc_m": s["final_position_error_m"]["spacecraft"],
                "final_pos_err_p_m": s["final_position_error_m"]["particle"],
                "final_vel_err_p_mm_s": 1e3 * s["final_velocity_error_m_s"]["particle"],
                "anees": s["anees"],
                "lost_runs": s["lost_runs"],
            }
        )
    return pd.DataFrame(rows)
