"""Days-of-activity mode: a shared fleet over a period, variants compared per week."""

import numpy as np
import pandas as pd
import pytest

from ejecta.mission import load_scenario
from ejecta.mission.config import DaysVariant
from ejecta.mission.days import DAYS_NAME, SUMMARY_NAME, launches_for, run_days, summarize


@pytest.fixture(scope="module")
def scen():
    return load_scenario(
        **{
            "days.days": 0.25,
            "days.replicates": 1,
            "campaign.seed": 4,
            "days.variants": [
                DaysVariant(name="two", fleet_size=2),
                DaysVariant(name="one docked", fleet_size=1, deployment="docked"),
            ],
        }
    )


def test_days_run_and_summary(scen, tmp_path):
    summary = run_days(scen, tmp_path, workers=1)
    # the scenario as written always runs first, as "default"
    assert list(summary["variant"]) == ["default", "two", "one docked"]
    df = pd.read_parquet(tmp_path / DAYS_NAME)
    assert (tmp_path / SUMMARY_NAME).is_file() and (tmp_path / "manifest.json").is_file()
    # common random numbers: both variants saw the same launches
    a = df[df["variant"] == "two"].sort_values("attempt")
    b = df[df["variant"] == "one docked"].sort_values("attempt")
    np.testing.assert_array_equal(a["particle_diameter_m"], b["particle_diameter_m"])
    np.testing.assert_array_equal(a["t_launch_s"], b["t_launch_s"])
    assert len(a) == len(launches_for(scen, 0))
    # a docked fleet of one uses only daughter 0
    assert set(b["daughter"]) <= {-1, 0}
    # per-week figures follow from the rows
    week = scen.days.days / 7.0
    for name, g in df.groupby("variant"):
        row = summary[summary["variant"] == name].iloc[0]
        assert row["samples_per_week"] == pytest.approx(g["success"].sum() / week)
        assert row["sample_mass_per_week_kg"] == pytest.approx(g["sample_mass_kg"].sum() / week)


def test_variant_without_overrides_is_refused():
    with pytest.raises(ValueError, match="overrides nothing"):
        DaysVariant(name="same")
    with pytest.raises(ValueError, match="reserved"):
        DaysVariant(name="default", fleet_size=3)


def test_summarize_counts():
    df = pd.DataFrame(
        {
            "variant": ["a"] * 4,
            "replicate": [0, 0, 1, 1],
            "success": [True, False, True, True],
            "sample_mass_kg": [1e-3, 0.0, 2e-3, 1e-3],
            "t_detect_s": [1.0, np.nan, 2.0, 3.0],
            "t_depart_s": [1.0, np.nan, 2.0, 3.0],
        }
    )
    s = summarize(df, 14.0).iloc[0]
    assert s["samples_per_week"] == pytest.approx(0.75)  # (1 + 2) / 2 replicates / 2 weeks
    assert s["sample_mass_per_week_kg"] == pytest.approx((1e-3 + 3e-3) / 2 / 2)
    assert s["detected"] == pytest.approx(1.5)


def test_a_daughter_that_never_left_is_free_again(monkeypatch):
    """A sortie that ends before departure (here every intercept plan is refused as over the
    budget) frees its daughter at once; a NaN free_at used to take it out of the fleet for good."""
    from types import SimpleNamespace

    from ejecta.mission import phases as ph
    from ejecta.mission.attempt import run_attempt
    from ejecta.mission.status import PhaseStatus
    from ejecta.seeding import case_rng

    def refuse(*args, **kwargs):
        return SimpleNamespace(
            status=PhaseStatus.DV, t_depart=np.nan, t_arrive=np.nan, n_replans=0, path=[]
        )

    monkeypatch.setattr(ph, "plan_intercept", refuse)
    s = load_scenario(**{"days.days": 0.5, "campaign.seed": 4, "fleet.size": 1})
    fleet = ph.make_fleet(s.fleet)
    seen = 0
    for k, ev in enumerate(launches_for(s, 0)):
        row = run_attempt(s, k, fleet=fleet, event=ev, rng=case_rng(4, 0, 1, k))
        if np.isfinite(row["t_converged_s"]):
            assert row["failure_reason"] == "dv exceeded"
            assert fleet[0].free_at == pytest.approx(row["t_converged_s"])
            seen += 1
    assert seen >= 2, "no sortie reached the intercept plan: the case is not exercised"


def test_default_scenario_samples_per_week():
    """README: `ejecta mission days scenarios/mission_default.toml` returns 22.0 samples/week for
    the default fleet (7 daughters, one grappler member each; 7 days x 2 replicates; Garwood 95 %
    [16.0, 29.5]); goal of issue 16: >= 20 with <= 8 daughters. Seeded, so the count is exact;
    it may only improve. (23.5 on the grappler envelope of MuJoCo's compile-time contact
    weights, whose rock contacts were softer than the rigid-pad calibration; the envelope of
    the default ``sim.contact_model = "rigid_pad"`` costs 3 samples in two weeks.)"""
    import json
    from pathlib import Path

    from ejecta.mission.days import run_days_task, variant_scenarios

    scen = load_scenario(Path(__file__).parents[2] / "scenarios" / "mission_default.toml")
    assert scen.fleet.size <= 8 and scen.environment.preset == "paper"
    name, default = variant_scenarios(scen)[0]
    assert name == "default"
    sj = json.dumps(default.model_dump(mode="json", by_alias=True))
    per_week = [
        sum(run_days_task(sj, name, r).column("success").to_pylist()) / (scen.days.days / 7.0)
        for r in range(scen.days.replicates)
    ]
    assert float(np.mean(per_week)) >= 22.0


def test_days_command_prints_the_default_first(tmp_path):
    from typer.testing import CliRunner

    from ejecta.cli import app

    res = CliRunner().invoke(
        app,
        [
            "mission",
            "days",
            "--days",
            "0.1",
            "--replicates",
            "1",
            "--seed",
            "4",
            "--out",
            str(tmp_path / "d"),
        ],
    )
    assert res.exit_code == 0, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert lines[1].split()[0] == "default"  # first row of the table
    assert lines[-1].startswith("default: ") and "samples returned per week (95% [" in lines[-1]


def test_default_scenario_on_launches_the_search_never_saw():
    """README / closing note: the shipped design on the validation replicates 2..5 (7 days each,
    launches the design search did not score it on) returns 26.75 samples/week (107 samples,
    Garwood 95 % [21.9, 32.3]; the search's own validation figure was 27.75, 111 samples, on the
    envelope of MuJoCo's compile-time contact weights). Goal of issue 16: >= 20 with <= 8
    daughters, here on the lower bound. Seeded: the count may only improve."""
    import json
    from pathlib import Path

    from ejecta.mission.days import run_days_task, variant_scenarios
    from ejecta.stats import poisson_rate_interval

    scen = load_scenario(Path(__file__).parents[2] / "scenarios" / "mission_default.toml")
    assert scen.design.replicates == 2 and scen.days.days == 7.0  # replicates 2.. are fresh
    name, default = variant_scenarios(scen)[0]
    sj = json.dumps(default.model_dump(mode="json", by_alias=True))
    samples = sum(
        sum(run_days_task(sj, name, r).column("success").to_pylist()) for r in range(2, 6)
    )
    assert samples >= 107
    assert poisson_rate_interval(samples, 4.0)[0] >= 20.0
