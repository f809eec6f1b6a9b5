"""The campaign report: files, numbers, and rendering in headless Chromium."""

import re
import shutil
import subprocess

import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.mission import load_scenario
from ejecta.mission.campaign import load_attempts, run_campaign
from ejecta.mission.report import representative_attempt
from ejecta.plotting.mission import wilson_interval

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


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


def test_report_renders_in_headless_chromium(report, tmp_path):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium not installed (apt-get install -y chromium): render check skipped")
    page = (report / "report" / "index.html").resolve().as_uri()
    cmd = [
        exe,
        *CHROMIUM_FLAGS,
        f"--user-data-dir={tmp_path / 'profile'}",
        "--virtual-time-budget=10000",
        "--dump-dom",
        page,
    ]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=180).stdout
    assert 'data-rendered="ok"' in dom, dom[-2000:]
    assert "data-js-error" not in dom
    assert re.search(r'class="[^"]*js-plotly-plot', dom)  # plotly drew the 3D view
    shot = tmp_path / "shot.png"
    subprocess.run(
        [
            exe,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={tmp_path / 'profile2'}",
            "--virtual-time-budget=10000",
            f"--screenshot={shot}",
            "--window-size=1000,1400",
            page,
        ],
        capture_output=True,
        timeout=180,
    )
    assert shot.is_file() and shot.stat().st_size > 10_000


def test_report_of_missing_dir_fails(tmp_path):
    res = CliRunner().invoke(app, ["report", str(tmp_path)])
    assert res.exit_code != 0
