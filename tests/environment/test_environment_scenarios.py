"""Every environment scenario and both CLI commands, end to end at small size."""

from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from ejecta.app.environment import load_scenario, run_and_write
from ejecta.cli import app
from ejecta.config import ConfigError, apply_overrides
from ejecta.results import read_manifest

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = sorted((REPO / "scenarios").glob("environment_*.toml"))
REQUIRED = [
    "launch_time_s",
    "lat_deg",
    "lon_deg",
    "local_solar_time_h",
    "speed_rel_m_s",
    "diameter_m",
    "outcome",
    "flight_time_s",
    "land_lat_deg",
    "observed",
]


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_runs_small(path, tmp_path):
    sc = load_scenario(path)
    dyn = sc.dynamics or None
    given = {"days": 0.25, "workers": 1}
    if dyn is not None:
        given["dynamics.t_max_s"] = 6 * 3600.0
    small = apply_overrides(sc, given)
    s = run_and_write(small, tmp_path, figures=False)
    t = pd.read_parquet(tmp_path / "particles.parquet")
    assert set(REQUIRED) <= set(t.columns)
    assert s["n"] == len(t)
    assert read_manifest(tmp_path)["preset"] == sc.preset


def test_bad_scenario_key_is_named(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[environment]\npreset = 'paper'\n[environment.dynamics]\nsrpp = true\n")
    with pytest.raises(ConfigError, match="dynamics.srpp"):
        load_scenario(p)


def test_run_scenario_overrides_are_validated():
    """Overrides of run_scenario go through apply_overrides: a bad value or key is refused
    (naming it) before anything runs."""
    from ejecta.environment.population import run_scenario

    sc = load_scenario(SCENARIOS[0])
    with pytest.raises(ConfigError, match="days"):
        run_scenario(sc, days=-1.0)
    with pytest.raises(ConfigError, match="dynamics.t_max"):
        run_scenario(sc, **{"dynamics.t_max": 10.0})


def test_partial_tables_keep_the_preset_defaults(tmp_path):
    """A scenario that sets one dynamics or camera key keeps the preset's other defaults; a
    merge that breaks a cross-field rule is refused with the rule's message."""
    from ejecta.environment.population import scenario_dynamics, scenario_observation

    p = tmp_path / "partial.toml"
    p.write_text(
        "[environment]\npreset = 'literature'\n[environment.dynamics]\nt_max_s = 3600.0\n"
        "[environment.observation.camera]\nfov_deg = [20.0, 15.0]\n"
    )
    sc = load_scenario(p)
    dyn = scenario_dynamics(sc)
    assert dyn.t_max_s == 3600.0 and dyn.srp and dyn.thermal_emission
    obs = scenario_observation(sc)
    cam = obs.camera
    assert obs.orbit.radius_m == 1400.0
    assert cam.fov_deg == (20.0, 15.0)
    assert cam.monitoring_window_s == 2 * 3600.0 and cam.min_track_frames == 9
    bad = tmp_path / "bad.toml"
    bad.write_text("[environment]\npreset = 'literature'\n[environment.dynamics]\nsrp = false\n")
    with pytest.raises(ValueError, match="thermal_emission needs srp"):
        scenario_dynamics(load_scenario(bad))


def test_cli_run_acceptance_interface(tmp_path):
    out = tmp_path / "run"
    r = CliRunner().invoke(
        app,
        [
            "environment",
            "run",
            "--preset",
            "paper",
            "--days",
            "0.3",
            "--seed",
            "2",
            "--out",
            str(out),
        ],
    )
    assert r.exit_code == 0, r.output
    t = pd.read_parquet(out / "particles.parquet")
    assert set(REQUIRED) <= set(t.columns)
    assert set(t["outcome"]) <= {"reimpact", "orbit", "escape"}
    assert t["observed"].dtype == bool
    m = read_manifest(out)
    assert m["seed"] == 2 and m["preset"] == "paper"
    for f in (
        "launch_statistics.png",
        "outcomes.png",
        "landing_latitudes.png",
        "trajectories.html",
    ):
        assert (out / f).is_file()


def test_cli_demo(tmp_path):
    out = tmp_path / "demo"
    r = CliRunner().invoke(
        app, ["environment", "demo", "--out", str(out), "--n", "15", "--hours", "3"]
    )
    assert r.exit_code == 0, r.output
    t = pd.read_parquet(out / "particles.parquet")
    assert len(t) > 0 and (out / "demo.png").is_file() and (out / "manifest.json").is_file()
