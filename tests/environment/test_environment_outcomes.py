"""Outcome classification: the rule itself, and constructed trajectories on the default body."""

import math

import numpy as np
import pandas as pd
import pytest

from ejecta.dynamics import Outcome
from ejecta.environment import (
    DynamicsConfig,
    SunConfig,
    classify_outcomes,
    default_body,
    propagate_launches,
)


def test_classification_rule():
    imp, esc, tmo = Outcome.IMPACT, Outcome.ESCAPE, Outcome.TIMEOUT
    end = np.array([imp, imp, esc, esc, tmo, tmo], dtype=np.int8)
    revs = np.array([0.3, 1.5, 0.2, 3.0, 0.4, 2.0])
    assert classify_outcomes(end, revs).tolist() == [
        "reimpact",
        "orbit",
        "escape",
        "orbit",
        "orbit",
        "orbit",
    ]
    with pytest.raises(ValueError, match="end_code"):
        classify_outcomes(np.array([5]), np.array([0.0]))
    with pytest.raises(ValueError, match="shapes"):
        classify_outcomes(np.array([imp, imp]), np.array([0.0]))


def _table(r0_N, v0_N, t0=0.0):
    r0_N, v0_N = np.atleast_2d(r0_N), np.atleast_2d(v0_N)
    n = len(r0_N)
    cols = {
        "launch_time_s": np.full(n, t0),
        "diameter_m": np.full(n, 0.01),
        "density_kg_m3": np.full(n, 2000.0),
    }
    for name, arr in (("r0_B", r0_N), ("r0_N", r0_N), ("v0_N", v0_N)):
        for j, ax in enumerate("xyz"):
            cols[f"{name}_{ax}"] = arr[:, j]
    return pd.DataFrame(cols)


def test_constructed_trajectories():
    body = default_body()
    r_eq = float(body.surface_point(0.0, 0.0)[0][0, 0]) + 0.01
    mu = body.mu
    r_orb = 800.0
    v_circ = math.sqrt(mu / r_orb)
    w = body.spin_rate
    r0 = np.array(
        [
            [r_eq, 0.0, 0.0],  # radial hop at 5 cm/s relative to the surface
            [r_eq, 0.0, 0.0],  # radial 1 m/s: far above escape speed
            [r_orb, 0.0, 0.0],  # circular equatorial orbit well above the surface
            [r_orb, 0.0, 0.0],  # 1.6 x circular speed: hyperbolic
        ]
    )
    v0 = np.array(
        [
            [0.05, w * r_eq, 0.0],
            [1.0, w * r_eq, 0.0],
            [0.0, v_circ, 0.0],
            [0.0, 1.6 * v_circ, 0.0],
        ]
    )
    dyn = DynamicsConfig(gravity="polyhedron", t_max_s=4 * 86400.0, rtol=1e-9)
    res = propagate_launches(_table(r0, v0), body, dyn, SunConfig(), None)
    assert res["outcome"].tolist() == ["reimpact", "escape", "orbit", "escape"]
    assert res["end_state"].tolist() == ["impact", "escape", "timeout", "escape"]
    period = 2 * math.pi * math.sqrt(r_orb**3 / mu)
    assert res["revolutions"].iloc[2] == pytest.approx(4 * 86400.0 / period, rel=0.05)
    assert res["revolutions"].iloc[0] < 1 and res["revolutions"].iloc[3] < 1
    # the hop: ballistic flight time ~ 2 v / g on a sphere, a few tens of minutes
    g = mu / r_eq**2 - w**2 * r_eq
    assert res["flight_time_s"].iloc[0] == pytest.approx(2 * 0.05 / g, rel=0.5)
    assert abs(res["land_lat_deg"].iloc[0]) < 1.0
    assert np.isnan(res["land_lat_deg"].iloc[1]) and res["land_facet"].iloc[1] == -1
    assert res["max_altitude_m"].iloc[0] == pytest.approx(0.05**2 / (2 * g), rel=0.5)
