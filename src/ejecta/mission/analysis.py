"""Campaign analysis: the representative attempt, the failure budget and weekly estimates.

What the report (:mod:`ejecta.app.report`) shows, computed from ``attempts.parquet``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd


def representative_attempt(df: pd.DataFrame) -> int:
    """The attempt shown in detail: the successful one with median total Delta-v; without
    successes, the attempt that got furthest along the timeline (latest recorded event)."""
    ok = df[df["success"]]
    if len(ok):
        med = ok["dv_total_m_s"].median()
        return int(ok.iloc[int(np.argmin(np.abs(ok["dv_total_m_s"].to_numpy() - med)))]["attempt"])
    stages = [
        "t_docked_s",
        "t_contact_s",
        "t_arrive_s",
        "t_depart_s",
        "t_converged_s",
        "t_detect_s",
    ]
    for col in stages:
        m = np.isfinite(df[col].to_numpy(dtype=float))
        if m.any():
            return int(df[m].iloc[0]["attempt"])
    return int(df.iloc[0]["attempt"])


#: Stages of the failure budget, in order, each with its test on an attempt row.
BUDGET_STAGES: tuple[tuple[str, str], ...] = (
    ("launched", "every attempt (one ejected particle)"),
    ("detected", "seen by the mothership's camera (t_detect_s)"),
    ("tracked", "a daughter was assigned (schedule) and its filter converged (t_converged_s)"),
    ("reachable", "planned and flew the transfer to the terminal hand-over, particle in flight"),
    ("contact", "the simulated terminal approach reached contact"),
    ("captured", "the grappler held the rock"),
    ("docked", "returned, docked and transferred the sample (success)"),
)


def failure_budget(df: pd.DataFrame) -> pd.DataFrame:
    """Attempts remaining after each stage of :data:`BUDGET_STAGES`, with the fraction of the
    launched and of the previous stage."""
    f = df.copy()
    det = np.isfinite(f["t_detect_s"].to_numpy(dtype=float))
    trk = np.isfinite(f["t_converged_s"].to_numpy(dtype=float))
    reach = np.isfinite(f["arrival_miss_m"].to_numpy(dtype=float)) & ~f["failure_detail"].isin(
        ["estimate predicts the end of flight"]
    )
    detail = f["failure_detail"].astype(str)
    contact = (
        reach
        & np.isfinite(f["t_contact_s"].to_numpy(dtype=float))
        & ~detail.str.startswith("terminal:")
        & (detail != "landed during the terminal approach")
    )
    captured = contact & (f["failure_reason"] != "capture failed")
    docked = f["success"].to_numpy(dtype=bool)
    counts = [
        len(f),
        det.sum(),
        trk.sum(),
        reach.sum(),
        contact.sum(),
        captured.sum(),
        docked.sum(),
    ]
    counts = [int(c) for c in counts]
    n0 = max(counts[0], 1)
    prev = [counts[0], *counts[:-1]]
    return pd.DataFrame(
        {
            "stage": [s for s, _ in BUDGET_STAGES],
            "attempts": counts,
            "of_launched": [c / n0 for c in counts],
            "of_previous": [c / p if p else 0.0 for c, p in zip(counts, prev, strict=True)],
            "meaning": [m for _, m in BUDGET_STAGES],
        }
    )


def weekly_estimate(df: pd.DataFrame, scenario: Any) -> tuple[pd.DataFrame, str]:
    """Samples per week from independent attempts: success rate x launches per week.

    Launches per week come from the environment preset (the mean rate of ``sample_launches``
    over 7 days). This ignores fleet occupancy (every daughter is free at every event), so it is
    an upper bound; the days-of-activity mode (``ejecta mission days``) gives the real figure.
    """
    try:
        from ejecta.environment import sample_launches

        per_week = float(
            len(sample_launches(scenario.environment.preset, 7.0, scenario.campaign.seed))
        )
    except ImportError:  # pragma: no cover - environment room absent
        per_week = 26.0 * 7
    p = float(df["success"].mean()) if len(df) else 0.0
    mass = float(df.loc[df["success"], "sample_mass_kg"].mean()) if p > 0 else 0.0
    summary = pd.DataFrame(
        {
            "variant": [f"campaign (fleet {scenario.fleet.size})"],
            "samples_per_week": [p * per_week],
            "samples_per_week_std": [0.0],
            "sample_mass_per_week_kg": [p * per_week * mass],
        }
    )
    note = (
        f"upper bound: success rate x {per_week:.0f} launches/week, fleet never busy; "
        "see `ejecta mission days`"
    )
    return summary, note
