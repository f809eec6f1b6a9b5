"""One attempt end to end: reproducible, accounted, and every failure is a listed reason."""

import numpy as np
import pytest

from ejecta.config import ConfigError
from ejecta.mission import COLUMNS, FAILURE_REASONS, load_scenario, run_attempt
from ejecta.mission import phases as ph
from ejecta.mission.context import get_context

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
    # the chain runs past detection: these 12 seeded draws reach every early phase
    assert sum(np.isfinite(r["t_detect_s"]) for r in rows) >= 4
    assert sum(np.isfinite(r["t_converged_s"]) for r in rows) >= 3
    assert sum(np.isfinite(r["t_depart_s"]) for r in rows) >= 3
    assert sum(np.isfinite(r["arrival_miss_m"]) for r in rows) >= 1
    assert sum(np.isfinite(r["t_contact_s"]) for r in rows) >= 1
    load = SCEN.fleet.propellant_kg
    for r in rows:
        assert list(r) == list(COLUMNS)
        assert r["success"] == (r["failure_reason"] == "")
        assert r["failure_reason"] in ("", *FAILURE_REASONS)
        parts = sum(
            r[f"dv_{k}_m_s"]
            for k in ("separation", "intercept", "midcourse", "terminal", "return", "docking")
        )
        assert r["dv_total_m_s"] == pytest.approx(parts)
        kg = sum(
            r[f"propellant_{k}_kg"]
            for k in ("separation", "intercept", "terminal", "return", "docking")
        )
        assert r["propellant_kg"] == pytest.approx(kg)
        assert 0.0 <= r["propellant_kg"] <= load + 1e-12
        assert r["propellant_left_kg"] == pytest.approx(load - r["propellant_kg"])
        # a burn costs propellant: Delta-v and propellant are both zero or both positive
        assert (r["dv_total_m_s"] > 0) == (r["propellant_kg"] > 0)
        assert r["particle_diameter_m"] > 0 and r["particle_mass_kg"] > 0
        if np.isfinite(r["t_depart_s"]):
            assert r["est_err_particle_m"] > 0 and r["est_err_craft_m"] > 0
        if r["success"]:
            assert r["sample_mass_kg"] == r["particle_mass_kg"]
            order = [
                r[k]
                for k in (
                    "t_launch_s",
                    "t_detect_s",
                    "t_converged_s",
                    "t_depart_s",
                    "t_contact_s",
                    "t_docked_s",
                    "t_transferred_s",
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


def test_decisions_use_the_filter_not_the_truth():
    """Truth must not leak into the plan: the same attempts (same particle, same seeds) with the
    line-of-sight noise x100 give a different plan and a different arrival miss. Convergence is
    loosened in both so that the noisy filter still departs."""
    loose = {"tracking.converge_pos_m": 1e4}
    clean = load_scenario(**loose)
    noisy = load_scenario(**loose, **{"tracking.sigma_los_rad": 100 * SCEN.tracking.sigma_los_rad})
    miss_c, miss_n = [], []
    for i in (0, 14):  # seeded attempts that reach the terminal hand-over in both
        a, b = run_attempt(clean, i), run_attempt(noisy, i)
        assert a["particle_diameter_m"] == b["particle_diameter_m"]  # the same world
        assert a["t_detect_s"] == b["t_detect_s"]
        assert abs(a["dv_intercept_m_s"] - b["dv_intercept_m_s"]) > 1e-4, i
        assert np.isfinite(a["arrival_miss_m"]) and np.isfinite(b["arrival_miss_m"]), i
        assert abs(a["arrival_miss_m"] - b["arrival_miss_m"]) > 0.1, i
        miss_c.append(a["arrival_miss_m"])
        miss_n.append(b["arrival_miss_m"])
    assert sum(miss_n) > sum(miss_c)


def test_thruster_failure_costs_propellant():
    # attempt 0 of the default scenario reaches the terminal phase (seeded); rerun it with a
    # failed thruster (1: the best axis loses 10 % efficiency, 0.724 -> 0.649) flies the burns
    r = run_attempt(SCEN, 0)
    assert np.isfinite(r["t_contact_s"]), r["failure_detail"]
    failed = load_scenario(**{"terminal.failed_thruster": 1})
    rf = run_attempt(failed, 0)
    assert rf["failed_thruster"] == 1
    assert np.isfinite(rf["t_depart_s"])
    # the departure burn: same plan, flown with one thruster less
    assert rf["propellant_intercept_kg"] > r["propellant_intercept_kg"] * 1.05


def test_busy_fleet_in_days_mode():
    prov = get_context(SCEN)
    fleet = ph.make_fleet(SCEN.fleet)
    for d in fleet:
        d.free_at = np.inf
    for i in range(6):
        r = run_attempt(SCEN, i, fleet=fleet, context=prov)
        assert r["daughter"] == -1
        assert r["failure_reason"] in ("not detected", "no feasible intercept")


def test_bad_overrides_are_config_errors():
    with pytest.raises(ConfigError, match="unknown scenario key"):
        load_scenario(**{"campaign.nope": 1})
    with pytest.raises(ConfigError, match="guidance.dv_budget_m_s"):
        load_scenario(**{"guidance.dv_budget_m_s": -1.0})


def test_none_override_means_the_default_shell():
    """``campaign.fast_exact_below_m = None`` is the model's default exact shell (what the
    documentation says), not "keep the file's value"."""
    shell = load_scenario(**{"campaign.fast_exact_below_m": None})
    assert shell.campaign.fast_exact_below_m is None
    assert SCEN.campaign.fast_exact_below_m == 0.0


def test_grid_everywhere_gives_the_same_attempts(rows):
    """Truth propagation on the fast field's grid down to the surface (the default) and with
    the model's exact-polyhedron shell give the same outcomes; the continuous columns agree to
    the grid's accuracy (the trajectories differ by ~1e-4 m, so not bit for bit)."""
    shell = load_scenario(**{"campaign.fast_exact_below_m": None})
    ctx_grid = get_context(SCEN)
    ctx_shell = get_context(shell)
    assert ctx_grid.gravity is not ctx_shell.gravity
    for i in (0, 3, 7):
        b = run_attempt(shell, i)
        a = rows[i]
        for c in ("failure_reason", "daughter", "t_detect_s", "particle_fate", "n_replans"):
            assert (a[c] == b[c]) or (a[c] != a[c] and b[c] != b[c]), (i, c)
        for c in ("flight_time_s", "detect_range_m", "dv_intercept_m_s", "t_arrive_s"):
            x, y = a[c], b[c]
            assert (x != x and y != y) or abs(x - y) <= 1e-3 * max(abs(x), 1.0), (i, c, x, y)


def test_docked_daughter_separates_with_its_stated_burn_and_time():
    """A docked daughter pays the separation burn (Tsiolkovsky) and waits its clear time before
    the departure burn (seed 2026, attempt 9 departs with a 10 m/s budget)."""
    scen = load_scenario(
        **{
            "fleet.deployment": "docked",
            "guidance.dv_budget_m_s": 10.0,
            "fleet.propellant_kg": 0.03,
        }
    )
    r = run_attempt(scen, 9)
    assert np.isfinite(r["t_depart_s"]), r["failure_detail"]
    ctx = get_context(scen)
    eta = ctx.best_attitude(-1)[1]
    m0 = scen.fleet.dry_mass_kg + scen.fleet.propellant_kg
    expect = ph.tsiolkovsky_kg(m0, scen.fleet.separation_dv_m_s / eta, scen.terminal.isp_s)
    assert r["propellant_separation_kg"] == pytest.approx(expect, rel=1e-6)
    assert r["dv_separation_m_s"] == pytest.approx(scen.fleet.separation_dv_m_s / eta)
    wait = scen.guidance.latency_s + scen.fleet.separation_time_s
    assert r["t_depart_s"] - r["t_converged_s"] == pytest.approx(wait)
    # a low-orbit daughter does not separate
    assert run_attempt(SCEN, 0)["propellant_separation_kg"] == 0.0


def test_mujoco_capture_model_runs_the_grappler_on_the_simulated_contact():
    """capture.model = "mujoco": the full MuJoCo grappler decides from the same contact state
    the envelope would see (attempt 14 of the default campaign reaches contact)."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "scenarios" / "mission_default.toml"
    env_row = run_attempt(load_scenario(path), 14)
    mj_row = run_attempt(load_scenario(path, **{"capture.model": "mujoco"}), 14)
    assert np.isfinite(env_row["contact_offset_m"]) and np.isfinite(env_row["capture_p"])
    assert mj_row["contact_offset_m"] == env_row["contact_offset_m"]
    assert np.isnan(mj_row["capture_p"])  # decided by the simulation, not the envelope
    assert mj_row["success"], mj_row["failure_reason"]
