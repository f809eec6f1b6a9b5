"""One attempt end to end: reproducible, accounted, and every failure is a listed reason."""

import numpy as np
import pytest

from ejecta.config import ConfigError
from ejecta.mission import COLUMNS, FAILURE_REASONS, load_scenario, run_attempt
from ejecta.mission import phases as ph
from ejecta.mission.providers import get_providers

SCEN = load_scenario()


@pytest.fixture(scope="module")
def rows():
    return [run_attempt(SCEN, i) for i in range(12)]


def test_same_index_same_row(rows):
    again = run_attempt(SCEN, 3)
    for c in COLUMNS:
        if c.startswith("wall_"):
            continue
        a, b = rows[3][c], again[c]
        assert (a == b) or (a != a and b != b), c


def test_rows_are_accounted(rows):
    assert len({r["particle_diameter_m"] for r in rows}) == len(rows)  # different draws
    for r in rows:
        assert list(r) == list(COLUMNS)
        assert r["success"] == (r["failure_reason"] == "")
        assert r["failure_reason"] in ("", *FAILURE_REASONS)
        parts = (
            r["dv_intercept_m_s"]
            + r["dv_midcourse_m_s"]
            + r["dv_terminal_m_s"]
            + r["dv_return_m_s"]
        )
        assert r["dv_total_m_s"] == pytest.approx(parts)
        assert r["particle_diameter_m"] > 0 and r["particle_mass_kg"] > 0
        if r["success"]:
            assert r["sample_mass_kg"] == r["particle_mass_kg"]
            assert r["dv_total_m_s"] <= SCEN.guidance.dv_budget_m_s + 1e-9
            assert r["dock_miss_m"] <= SCEN.return_.docking_tolerance_m
            order = [
                r[k]
                for k in (
                    "t_launch_s",
                    "t_detect_s",
                    "t_converged_s",
                    "t_depart_s",
                    "t_arrive_s",
                    "t_contact_s",
                    "t_docked_s",
                )
            ]
            assert all(np.diff(order) >= 0)
        else:
            assert r["sample_mass_kg"] == 0.0
        if r["failure_reason"] == "not detected":
            assert r["daughter"] == -1 and r["dv_total_m_s"] == 0.0


def test_negative_index_rejected():
    with pytest.raises(ValueError, match="index"):
        run_attempt(SCEN, -1)


def test_thruster_failure_costs_propellant():
    # an attempt that reached the terminal phase, rerun with a failed thruster
    base = None
    for i in range(40):
        r = run_attempt(SCEN, i)
        if np.isfinite(r["t_contact_s"]):
            base = (i, r)
            break
    if base is None:
        pytest.skip("no attempt reached the terminal phase in 40 draws")
    i, r = base
    failed = load_scenario(**{"terminal.failed_thruster": 0})
    rf = run_attempt(failed, i)
    assert rf["failed_thruster"] == 0
    if np.isfinite(rf["t_contact_s"]):
        assert rf["propellant_kg"] >= r["propellant_kg"] - 1e-12
        assert rf["dv_terminal_m_s"] >= r["dv_terminal_m_s"] - 1e-12


def test_busy_fleet_in_days_mode():
    prov = get_providers(SCEN)
    fleet = ph.make_fleet(SCEN.fleet)
    for d in fleet:
        d.free_at = np.inf
    for i in range(6):
        r = run_attempt(SCEN, i, fleet=fleet, providers=prov)
        assert r["daughter"] == -1
        assert r["failure_reason"] in ("not detected", "no feasible intercept")


def test_bad_overrides_are_config_errors():
    with pytest.raises(ConfigError, match="unknown scenario key"):
        load_scenario(**{"campaign.nope": 1})
    with pytest.raises(ConfigError, match="guidance.dv_budget_m_s"):
        load_scenario(**{"guidance.dv_budget_m_s": -1.0})


def test_grid_everywhere_gives_the_same_attempts(rows):
    """Truth propagation on the fast field's grid down to the surface (the default) and with
    the model's exact-polyhedron shell give the same attempts (only wall times differ)."""
    shell = load_scenario(**{"campaign.fast_exact_below_m": None})
    for i in (0, 5, 9):
        b = run_attempt(shell, i)
        for c in COLUMNS:
            if not c.startswith("wall_"):
                x, y = rows[i][c], b[c]
                assert (x == y) or (x != x and y != y), (i, c)
