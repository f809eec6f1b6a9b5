"""Scenarios end to end at small size: the Monte Carlo API, the CLI's summary.json, every
scenarios/nav_*.toml, determinism whatever the worker count; the long consistency check is slow."""

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.config import apply_overrides, load_toml
from ejecta.nav import DEFAULT_FILTER, NavRunConfig, NavScenario, run_tracking

REPO = Path(__file__).resolve().parents[2]
SCENARIOS = sorted((REPO / "scenarios").glob("nav_*.toml"))
REQUIRED = ("anees", "anees_band", "anis", "anis_band", "final_position_error_m", "track_hours")


def _small(cfg: NavRunConfig, runs: int = 2, hours: float = 0.5) -> NavRunConfig:
    return apply_overrides(cfg, {"scenario.duration_h": hours, "runs": runs})


def test_cli_run_writes_the_acceptance_summary(tmp_path):
    toml = tmp_path / "s.toml"
    toml.write_text("[nav]\nruns = 2\n[nav.scenario]\nduration_h = 0.5\n")
    res = CliRunner().invoke(
        app, ["nav", "run", str(toml), "--runs", "3", "--seed", "4", "--out", str(tmp_path / "o")]
    )
    assert res.exit_code == 0, res.output
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    for k in REQUIRED:
        assert k in s
    assert s["filter"] == DEFAULT_FILTER and s["runs"] == 3
    assert s["anees_band"][0] < 12 < s["anees_band"][1]
    assert set(s["final_position_error_m"]) == {"spacecraft", "particle"}
    assert s["track_hours"] == pytest.approx(0.5)
    for f in (
        "history.parquet",
        "truth.parquet",
        "manifest.json",
        "fig5_trajectories.png",
        "fig6_errors.png",
    ):
        assert (tmp_path / "o" / f).is_file()


def test_cli_rejects_unknown_filter_and_scenario(tmp_path):
    r = CliRunner().invoke(app, ["nav", "run", "--filter", "nope", "--out", str(tmp_path)])
    assert r.exit_code != 0
    r = CliRunner().invoke(app, ["nav", "run", "--scenario", "mars", "--out", str(tmp_path)])
    assert r.exit_code != 0


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_scenario_file_runs(path):
    cfg = load_toml(path, NavRunConfig, section="nav")
    out = run_tracking(_small(cfg, runs=1, hours=0.25))
    assert out["summary"]["lost_runs"] == 0
    assert np.isfinite(out["summary"]["anees"])


def test_same_seed_same_result_whatever_the_worker_count():
    cfg = _small(NavRunConfig(seed=9), runs=3, hours=0.25)
    a = run_tracking(cfg)["history"]
    b = run_tracking(apply_overrides(cfg, {"workers": 2}))["history"]
    np.testing.assert_array_equal(a.to_numpy(), b.to_numpy())
    c = run_tracking(apply_overrides(cfg, {"seed": 10}))["history"]
    assert not np.array_equal(a["err_p_rx"].to_numpy(), c["err_p_rx"].to_numpy())


def test_bad_scenario_values_are_named():
    from ejecta.config import ConfigError, validate_config

    with pytest.raises(ConfigError, match="noise_rad"):
        validate_config(NavScenario, {"noise_rad": -1})
    with pytest.raises(ConfigError, match="unknown key"):
        validate_config(NavScenario, {"noise": 1e-4})


@pytest.mark.slow
def test_default_filter_is_consistent_on_the_paper_monte_carlo():
    # 50 runs of the paper scenario: ANEES inside its 95% band; the paper's filter is not
    s = run_tracking(NavRunConfig(runs=50, seed=1))["summary"]
    assert s["anees_band"][0] < s["anees"] < s["anees_band"][1]
    assert s["anis_band"][0] < s["anis"] < s["anis_band"][1]
    assert s["anees_in_band_fraction"] > 0.5
    p = run_tracking(NavRunConfig(runs=50, seed=1, filter="ekf18_paper"))["summary"]
    assert p["anees"] > p["anees_band"][1]


@pytest.mark.slow
def test_observability_study_runs(tmp_path):
    from ejecta.app.nav import run_study

    df = run_study(tmp_path / "study", runs=3)
    assert len(df) >= 10 and (tmp_path / "study" / "study.parquet").is_file()
    base = df[df.group == "baseline"].iloc[0]
    noisy = df[df.label == "eps 1 mrad"].iloc[0]
    assert noisy.final_pos_err_p_m > base.final_pos_err_p_m
