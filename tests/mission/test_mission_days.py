"""Days-of-activity mode: a shared fleet over a period, variants compared per week."""

import numpy as np
import pandas as pd
import pytest

from ejecta.mission import load_scenario
from ejecta.mission.config import DaysVariant
from ejecta.mission.days import DAYS_NAME, SUMMARY_NAME, launches_for, run_days, summarize


@pytest.fixture(scope="module")
def scen():
    s = load_scenario(**{"days.days": 0.25, "days.replicates": 1, "campaign.seed": 4})
    s.days.variants = [
        DaysVariant(name="two", fleet_size=2),
        DaysVariant(name="one docked", fleet_size=1, deployment="docked"),
    ]
    return s


def test_days_run_and_summary(scen, tmp_path):
    summary = run_days(scen, tmp_path, workers=1)
    assert set(summary["variant"]) == {"two", "one docked"}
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
