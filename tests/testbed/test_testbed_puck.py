"""Puck on the table vs the scaled orbits; energy invariant; friction, tilt and thrusters."""

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.config import load_toml
from ejecta.testbed import design_table, run_case, simulate_puck
from ejecta.testbed.config import TableScenario
from ejecta.testbed.puck import planar_columns, planar_ring_layout

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def design():
    return design_table(
        "bennu", scale=500, time_scale=1500, size_m=2.4, resolution_m=0.02, machining_m=0.0
    )


def test_energy_conserved_on_frictionless_table(design):
    t = np.linspace(0, 3.0, 61)
    y = simulate_puck(design, np.array([0.5, 0.0]), np.array([0.0, 0.3]), t, rtol=1e-10)
    h, grad, _ = design.surface(y[:, :2])
    v = y[:, 3:5]
    vz = np.einsum("ni,ni->n", grad, v)
    e = 0.5 * (np.sum(v**2, axis=1) + vz**2) + design.g * h
    assert np.ptp(e) < 1e-7 * design.g * np.ptp(design.h)


def test_orbit_and_hop_similarity(design):
    orbit = run_case(design, "orbit", n_out=100, duration_factor=0.5)
    assert orbit.metrics["rel_err_max"] < 0.02
    hop = run_case(design, "hop", n_out=100)
    assert hop.metrics["rel_err_max"] < 0.02
    assert np.all(np.isfinite(orbit.history.err_m))


def test_tilt_and_friction_degrade_similarity(design):
    base = run_case(design, "hop", n_out=60)
    tilted = run_case(design, "hop", n_out=60, tilt_rad=(2e-3, 0.0))
    rough = run_case(design, "hop", n_out=60, mu_friction=2e-3)
    assert tilted.metrics["err_max_m"] > 3 * base.metrics["err_max_m"]
    assert rough.metrics["err_max_m"] > 3 * base.metrics["err_max_m"]


def test_thrusters_track_reference_through_tilt(design):
    lay = planar_ring_layout(6, 0.1, 0.5)
    A = planar_columns(lay)
    assert np.allclose(A @ np.ones(6), 0.0)  # equal thrusts: positive null vector
    free = run_case(design, "intercept", n_out=60, tilt_rad=(2e-3, 0.0))
    ctrl = run_case(design, "intercept", n_out=60, tilt_rad=(2e-3, 0.0), thrusters=lay)
    assert ctrl.metrics["miss_m"] < 0.5 * free.metrics["miss_m"]
    assert ctrl.metrics["thrusters"]


def test_rotating_frame_reports_coriolis():
    d = design_table(
        "bennu",
        scale=500,
        time_scale=1500,
        size_m=2.4,
        resolution_m=0.03,
        include_centrifugal=True,
        machining_m=0.0,
    )
    res = run_case(d, "orbit", n_out=60, duration_factor=0.25)
    assert res.metrics["coriolis_ratio_max"] > 0.1
    # The static table cannot give Coriolis, so the body-frame orbit is not reproduced.
    assert res.metrics["rel_err_max"] > 0.05


def test_case_must_fit_the_table():
    small = design_table("bennu", scale=500, size_m=1.0, resolution_m=0.05)
    with pytest.raises(ValueError, match="does not fit the table"):
        run_case(small, "orbit", n_out=20)


def test_scenario_and_cli_end_to_end_small(tmp_path):
    scen_path = REPO / "scenarios/thrusters_table_bennu.toml"
    scen = load_toml(scen_path, TableScenario, section="table")
    assert scen.design.body == "bennu"
    runner = CliRunner()
    out = tmp_path / "table"
    res = runner.invoke(
        app,
        [
            "table",
            "design",
            str(scen_path),
            "--size",
            "1.2",
            "--resolution",
            "0.04",
            "--out",
            str(out),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["grid"] == [31, 31]
    assert (out / "table.stl").is_file() and (out / "height.csv").is_file()
    res = runner.invoke(
        app,
        [
            "table",
            "simulate",
            "--design",
            str(out),
            "--case",
            "hop",
            "--out",
            str(tmp_path / "sim"),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["hop"]["rel_err_max"] < 0.05
    assert (tmp_path / "sim" / "puck_hop.parquet").is_file()


def test_hop_ends_at_landing_and_never_enters_the_body(design):
    """Issue 18: the hop used to fly through the body (0.094 m from the centre of a 0.245 m
    body) and its error turned NaN after 1.6 of 4.7 s. It now ends when it lands."""
    hop = run_case(design, "hop", n_out=100)
    assert hop.metrics["min_radius_over_body"] >= 1.0 - 1e-6
    assert np.all(np.isfinite(hop.history.err_m))
    r_puck = np.hypot(hop.history.x_puck_m, hop.history.y_puck_m)
    r_body0 = design.params["body_radius_m"] / design.params["scale"]
    assert r_puck.min() > 0.99 * r_body0  # the puck follows it to within its similarity error
    r_end = np.hypot(hop.history.x_ref_m.iloc[-1], hop.history.y_ref_m.iloc[-1])
    r_body = design.params["body_radius_m"] / design.params["scale"]
    assert r_end == pytest.approx(r_body, rel=1e-6)
    with pytest.raises(ValueError, match="duration_factor"):
        run_case(design, "hop", duration_factor=1.5)
