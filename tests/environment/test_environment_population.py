"""Population runs: the table's columns and invariants, and the same table for any worker count."""

import numpy as np
import pandas as pd
import pytest

from ejecta.environment import (
    OUTCOMES,
    DynamicsConfig,
    default_body,
    mass_redeposition,
    observed_per_day,
    run_population,
    summary,
)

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


@pytest.fixture(scope="module")
def small():
    dyn = DynamicsConfig(gravity="polyhedron", t_max_s=12 * 3600.0)
    return run_population("paper", 1.0, 5, body=default_body(), dynamics=dyn, chunk_size=8)


def test_columns_and_invariants(small):
    t = small
    assert set(REQUIRED) <= set(t.columns)
    assert set(t["outcome"]) <= set(OUTCOMES)
    assert t["observed"].dtype == bool
    assert (t["flight_time_s"] > 0).all() and (t["flight_time_s"] <= 12 * 3600.0 + 1e-6).all()
    landed = t["end_state"] == "impact"
    assert t.loc[landed, "land_lat_deg"].between(-90, 90).all()
    assert t.loc[~landed, "land_lat_deg"].isna().all()
    assert (t["max_altitude_m"] >= -1e-6).all()
    # observed particles were detected in at least the minimum number of frames
    assert (t.loc[t["observed"], "longest_track_frames"] >= 3).all()
    assert (t["particle_id"].to_numpy() == np.arange(len(t))).all()


def test_summaries(small):
    s = summary(small)
    assert sum(s[f"fraction_{o}"] for o in OUTCOMES) == pytest.approx(1.0)
    d = observed_per_day(small)
    assert d["launched"].sum() == len(small) and d["observed"].sum() == small["observed"].sum()
    m = mass_redeposition(small)
    landed = small["land_lat_deg"].notna()
    assert m["mass_landed_kg"].sum() == pytest.approx(small.loc[landed, "mass_kg"].sum())
    assert m["net_kg"].sum() == pytest.approx(0.0, abs=1e-12)


def test_same_table_for_one_and_two_workers():
    dyn = DynamicsConfig(gravity="polyhedron", t_max_s=6 * 3600.0)
    kw = dict(body=None, dynamics=dyn, chunk_size=5)
    one = run_population("literature", 0.5, 7, workers=1, **kw)
    two = run_population("literature", 0.5, 7, workers=2, use_dask=True, **kw)
    assert len(one) > 5
    pd.testing.assert_frame_equal(one, two)


def test_fast_grid_to_the_surface_matches_the_exact_shell():
    # The population default (grid down to the surface) against the fast model's exact 9 m shell:
    # same outcomes and landing facets, flight times within 1e-3 relative.
    body = default_body()
    kw = dict(body=body, chunk_size=64, observation=None)
    grid = run_population("paper", 0.5, 3, dynamics=DynamicsConfig(t_max_s=86400.0), **kw)
    shell = run_population(
        "paper", 0.5, 3, dynamics=DynamicsConfig(t_max_s=86400.0, fast_exact_below_m=None), **kw
    )
    assert len(grid) >= 8
    assert (grid["outcome"] == shell["outcome"]).all()
    assert (grid["land_facet"] == shell["land_facet"]).all()
    rel = np.abs(grid["flight_time_s"] / shell["flight_time_s"] - 1.0)
    assert rel.max() < 1e-3


def test_negative_exact_shell_is_named():
    with pytest.raises(ValueError, match="fast_exact_below_m"):
        DynamicsConfig(fast_exact_below_m=-1.0)
