"""The campaign report: files, numbers, and rendering in headless Chromium."""

import subprocess

import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.mission import load_scenario
from ejecta.mission.analysis import representative_attempt
from ejecta.mission.campaign import load_attempts, run_campaign
from ejecta.stats import wilson_interval


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("camp")
    scen = load_scenario(**{"campaign.events": 6, "campaign.seed": 11, "campaign.batch_size": 3})
    run_campaign(scen, out, workers=1)
    res = CliRunner().invoke(app, ["report", str(out)])
    assert res.exit_code == 0, res.output
    return out


def test_report_files_and_numbers(report):
    rep = report / "report"
    for name in (
        "index.html",
        "plotly.min.js",
        "failure_budget.png",
        "failure_reasons.png",
        "dv_phases.png",
        "success_vs_particle.png",
        "per_week.png",
        "timeline.png",
    ):
        assert (rep / name).is_file() and (rep / name).stat().st_size > 0, name
    html = (rep / "index.html").read_text()
    df = load_attempts(report)
    k, n = int(df["success"].sum()), len(df)
    lo, hi = wilson_interval(k, n)
    assert f"{100 * k / n:.1f}%" in html
    assert f"[{100 * lo:.1f}%, {100 * hi:.1f}%]" in html
    assert f"Representative attempt {representative_attempt(df)}" in html
    assert "reproduces" in html and "DOES NOT" not in html
    assert 'id="trajectory-3d"' in html


def test_report_renders_in_headless_chromium(
    report, tmp_path, require_chromium, chromium_probe, chromium_flags
):
    exe = require_chromium  # fails in CI when chromium is missing, skips (and says so) elsewhere
    probe = chromium_probe(exe, report / "report" / "index.html", tmp_path)
    # the page's own marks: rendered, no JS error; every figure decoded; plotly drew the 3D view
    assert probe["rendered"] == "ok", probe
    assert not probe["js_error"], probe
    assert len(probe["images"]) >= 5 and not probe["broken"], probe
    plots = [p for p in probe["plots"] if p["traces"] > 0 and (p["svg"] or p["canvas"])]
    assert plots, probe
    shot = tmp_path / "shot.png"
    subprocess.run(
        [
            exe,
            *chromium_flags,
            f"--user-data-dir={tmp_path / 'profile2'}",
            "--virtual-time-budget=10000",
            f"--screenshot={shot}",
            "--window-size=1000,1400",
            (report / "report" / "index.html").resolve().as_uri(),
        ],
        capture_output=True,
        timeout=180,
    )
    assert shot.is_file() and shot.stat().st_size > 10_000


def test_report_of_missing_dir_fails(tmp_path):
    res = CliRunner().invoke(app, ["report", str(tmp_path)])
    assert res.exit_code != 0


def test_report_has_the_budget_and_the_physics(report):
    from ejecta.mission.analysis import failure_budget
    from ejecta.mission.attempt import PHASE_PHYSICS
    from ejecta.mission.campaign import load_attempts

    html = (report / "report" / "index.html").read_text()
    budget = failure_budget(load_attempts(report))
    assert 'id="failure-budget"' in html
    for r in budget.itertuples():
        assert f"<td>{r.stage}</td><td>{r.attempts}</td>" in html
    for phase, _text in PHASE_PHYSICS:
        assert f"<th>{phase}</th>" in html


def test_failure_budget_counts_each_stage():
    import numpy as np
    import pandas as pd

    from ejecta.mission.analysis import failure_budget

    nan = np.nan
    rows = [  # one attempt lost at each stage, and one success
        dict(success=False, failure_reason="not detected", failure_detail="not detected",
             t_detect_s=nan, t_converged_s=nan, arrival_miss_m=nan, t_contact_s=nan),
        dict(success=False, failure_reason="filter not converged", failure_detail="x",
             t_detect_s=1.0, t_converged_s=nan, arrival_miss_m=nan, t_contact_s=nan),
        dict(success=False, failure_reason="particle landed first", failure_detail="x",
             t_detect_s=1.0, t_converged_s=2.0, arrival_miss_m=nan, t_contact_s=nan),
        dict(success=False, failure_reason="capture failed", failure_detail="terminal: miss",
             t_detect_s=1.0, t_converged_s=2.0, arrival_miss_m=3.0, t_contact_s=9.0),
        dict(success=False, failure_reason="capture failed",
             failure_detail="outside capture envelope",
             t_detect_s=1.0, t_converged_s=2.0, arrival_miss_m=3.0, t_contact_s=9.0),
        dict(success=False, failure_reason="docking failed", failure_detail="docking miss",
             t_detect_s=1.0, t_converged_s=2.0, arrival_miss_m=3.0, t_contact_s=9.0),
        dict(success=True, failure_reason="", failure_detail="",
             t_detect_s=1.0, t_converged_s=2.0, arrival_miss_m=3.0, t_contact_s=9.0),
    ]  # fmt: skip
    b = failure_budget(pd.DataFrame(rows))
    assert list(b["stage"]) == [
        "launched", "detected", "tracked", "reachable", "contact", "captured", "docked"
    ]  # fmt: skip
    assert list(b["attempts"]) == [7, 6, 5, 4, 3, 2, 1]
    assert b["of_launched"].iloc[-1] == pytest.approx(1 / 7)
    assert b["of_previous"].iloc[4] == pytest.approx(3 / 4)
