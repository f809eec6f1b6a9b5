"""HTML report (and PNG figures) of a campaign folder: ``ejecta report DIR``.

Contents: provenance of every model (which room's code ran, with its options), success rate with
its Wilson 95 % interval, failure reasons, Delta-v per phase, success against particle speed and
size, expected samples and sample mass per week, the timeline of one representative attempt and
an interactive 3D plotly view of its trajectories (re-run from the manifest's seed: attempts are
pure functions of ``(seed, index)``). The page is self-contained (plotly.js is written next to it),
so it renders offline.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ejecta.mission.campaign import load_attempts
from ejecta.mission.phases import FAILURE_REASONS
from ejecta.results import read_manifest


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


def _table(rows: list[tuple[str, str]], css: str = "kv") -> str:
    body = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in rows)
    return f'<table class="{css}">{body}</table>'


def write_report(
    campaign_dir: str | Path,
    out_dir: str | Path | None = None,
    *,
    representative: int | None = None,
) -> Path:
    """Write ``index.html`` and PNG figures for a campaign folder; returns the HTML path.

    Parameters
    ----------
    campaign_dir : str or Path
        Folder written by ``ejecta mission run`` (``attempts.parquet`` + ``manifest.json``); a
        ``days/days_summary.parquet`` below it (``ejecta mission days --out DIR/days``) replaces
        the weekly upper bound.
    out_dir : str or Path, optional
        Report folder (default ``campaign_dir/report``).
    representative : int, optional
        Attempt shown in the timeline and 3D view (default :func:`representative_attempt`).
    """
    import matplotlib.pyplot as plt
    import plotly.offline

    from ejecta.mission.attempt import run_attempt
    from ejecta.mission.config import scenario_from_dict
    from ejecta.mission.providers import get_providers
    from ejecta.plotting import mission as pm

    campaign_dir = Path(campaign_dir)
    out = Path(out_dir) if out_dir is not None else campaign_dir / "report"
    out.mkdir(parents=True, exist_ok=True)
    manifest = read_manifest(campaign_dir)
    scen = scenario_from_dict(manifest["config"])
    df = load_attempts(campaign_dir)
    if df.empty:
        raise ValueError(f"campaign {campaign_dir} has no attempts")
    n, k = len(df), int(df["success"].sum())
    lo, hi = pm.wilson_interval(k, n)

    figs: dict[str, Any] = {
        "failure_reasons": pm.fig_failure_reasons(df, FAILURE_REASONS),
        "dv_phases": pm.fig_dv_phases(df),
        "success_vs_particle": pm.fig_success_vs(df),
    }
    days_file = campaign_dir / "days_summary.parquet"
    if not days_file.is_file():
        days_file = campaign_dir / "days" / "days_summary.parquet"
    if days_file.is_file():
        weekly = pd.read_parquet(days_file)
        note = "days-of-activity mode, shared fleet"
    else:
        weekly, note = weekly_estimate(df, scen)
    figs["per_week"] = pm.fig_per_week(weekly, note)

    rep = representative if representative is not None else representative_attempt(df)
    if rep not in set(df["attempt"]):
        raise ValueError(f"attempt {rep} is not in the campaign (0..{n - 1})")
    detail = run_attempt(scen, rep, detail=True)
    stored = df[df["attempt"] == rep].iloc[0]
    reproduced = (
        bool(detail.row["success"]) == bool(stored["success"])
        and detail.row["failure_reason"] == stored["failure_reason"]
    )
    figs["timeline"] = pm.fig_timeline(
        stored, detail.particle.t_end if detail.particle is not None else None
    )
    for name, fig in figs.items():
        fig.savefig(out / f"{name}.png", dpi=110)
        plt.close(fig)

    vertices = faces = None
    body = get_providers(scen).body
    if hasattr(body, "shape"):
        vertices = np.asarray(body.shape.vertices)
        faces = np.asarray(body.shape.faces)
    fig3d = pm.fig_trajectories_3d(detail, vertices, faces)
    (out / "plotly.min.js").write_text(plotly.offline.get_plotlyjs())
    div3d = fig3d.to_html(full_html=False, include_plotlyjs=False, div_id="trajectory-3d")

    providers = manifest.get("providers", {})
    reasons = df["failure_reason"].replace("", "success").value_counts()
    phase_rows = []
    for name, col in pm.PHASE_DV.items():
        v = df[col].to_numpy(dtype=float)
        v = v[np.isfinite(v) & (v > 0)]
        if v.size:
            phase_rows.append(
                (
                    name,
                    f"n={v.size}, median {np.median(v):.3f} m/s, "
                    f"90% {np.percentile(v, 90):.3f} m/s",
                )
            )
    status = manifest.get("status", "?")
    html_text = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>ejecta mission report: {html.escape(scen.campaign.name)}</title>
<script src="plotly.min.js"></script>
<style>
body {{ font-family: sans-serif; max-width: 1000px; margin: 1em auto; color: #222; }}
table.kv th {{ text-align: left; padding-right: 1em; vertical-align: top; }}
img {{ max-width: 100%; }}
#headline {{ font-size: 1.3em; }}
</style></head>
<body>
<h1>Capture campaign: {html.escape(scen.campaign.name)}</h1>
<p id="headline"><span id="success-rate">{100 * k / n:.1f}%</span> of {n} attempts captured a
particle and docked ({k}/{n}); Wilson 95% interval
<span id="success-ci">[{100 * lo:.1f}%, {100 * hi:.1f}%]</span>. Campaign status: {status}.</p>
<h2>Provenance</h2>
{_table([(k_, v_) for k_, v_ in providers.items()])}
{
        _table(
            [
                ("seed", str(manifest.get("seed"))),
                ("preset", scen.environment.preset),
                (
                    "fleet",
                    f"{scen.fleet.size} daughters, {scen.fleet.deployment}, "
                    f"{scen.fleet.orbit_radius_m:.0f} m",
                ),
                (
                    "mothership",
                    f"{scen.mothership.orbit} orbit, {scen.mothership.orbit_radius_m:.0f} m",
                ),
                ("guidance", f"{scen.guidance.method}, budget {scen.guidance.dv_budget_m_s} m/s"),
                ("ejecta version", str(manifest.get("ejecta_version"))),
            ]
        )
    }
<h2>Outcomes</h2>
<img src="failure_reasons.png" alt="failure reasons">
{_table([(str(r), str(c)) for r, c in reasons.items()])}
<h2>Delta-v per phase</h2>
<img src="dv_phases.png" alt="dv per phase">
{_table(phase_rows)}
<h2>Success against particle speed and size</h2>
<img src="success_vs_particle.png" alt="success vs speed and size">
<h2>Samples returned per week</h2>
<img src="per_week.png" alt="samples per week">
<p>{html.escape(note)}</p>
<h2>Representative attempt {rep}</h2>
<p>Re-run from the seed: {"reproduces" if reproduced else "DOES NOT reproduce"} the stored
outcome ({html.escape(str(stored["failure_reason"]) or "success")}).</p>
<img src="timeline.png" alt="timeline">
{div3d}
<script>
window.addEventListener("error", function (e) {{ document.body.dataset.jsError = e.message; }});
window.addEventListener("load", function () {{
  var d = document.getElementById("trajectory-3d");
  document.body.dataset.rendered = (d && d.classList.contains("js-plotly-plot")) ? "ok" : "no";
}});
</script>
</body></html>
"""
    path = out / "index.html"
    path.write_text(html_text)
    return path
