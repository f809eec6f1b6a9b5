"""Each phase of the attempt timeline on its own: reference cases and invariants."""

import numpy as np
import pytest

from ejecta.config import apply_overrides
from ejecta.dynamics import Outcome
from ejecta.environment.geometry import sun_direction_N
from ejecta.environment.observation import Mothership
from ejecta.guidance.closed_loop import propagate_two_body
from ejecta.mission import phases as ph
from ejecta.mission.config import MissionScenario
from ejecta.mission.context import Trajectory, get_context
from ejecta.plotting.mission import wilson_interval

MU = 4.892


@pytest.fixture(scope="module")
def scen():
    return MissionScenario()


@pytest.fixture(scope="module")
def ctx(scen):
    return get_context(scen)


def test_failure_reasons_are_the_issue_list():
    assert ph.FAILURE_REASONS == (
        "not detected",
        "filter not converged",
        "no feasible intercept",
        "dv exceeded",
        "particle landed first",
        "capture failed",
        "docking failed",
    )


def test_circular_orbit_closed_form():
    rng = np.random.default_rng(0)
    normal = rng.normal(size=3)
    t = np.linspace(0, 2e5, 50)
    x = ph.circular_orbit_state(MU, 1500.0, normal, 0.3, t)
    r, v = x[:, :3], x[:, 3:]
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), 1500.0, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), np.sqrt(MU / 1500.0), rtol=1e-12)
    np.testing.assert_allclose(np.sum(r * v, axis=1), 0.0, atol=1e-9)
    np.testing.assert_allclose(r @ (normal / np.linalg.norm(normal)), 0.0, atol=1e-9)
    period = 2 * np.pi * np.sqrt(1500.0**3 / MU)
    x0 = ph.circular_orbit_state(MU, 1500.0, normal, 0.3, np.array([0.0, period]))
    np.testing.assert_allclose(x0[0], x0[1], atol=1e-6)
    with pytest.raises(ValueError, match="radius"):
        ph.circular_orbit_state(MU, -1.0, normal, 0.0, 0.0)


def _line(r0, v, t0=0.0, span=3600.0):
    t = np.linspace(t0, t0 + span, 121)
    r = np.asarray(r0)[None, :] + (t - t0)[:, None] * np.asarray(v)[None, :]
    return Trajectory(t, np.hstack((r, np.broadcast_to(v, r.shape))), Outcome.TIMEOUT)


def test_one_mothership_detects_and_docks(ctx, scen):
    """The camera that detects is the docking target: same position at the same instant, on
    the terminator orbit of the ephemeris Sun (not the old fixed +x_N Sun)."""
    ms0 = ctx.mothership.position(0.0)
    near = _line(ms0 * 0.7 + np.array([0.0, 0.0, 50.0]), np.zeros(3))
    det = ph.detect(ctx, near, 0.05, scen.mothership)
    assert det.detected
    # the docking target of run_attempt is ctx.mothership.state; docked daughters sit on it
    dock_target = ctx.mothership.state(det.t_detect)
    np.testing.assert_allclose(det.observer_pos, dock_target[:3], atol=1e-9)
    docked = ph.make_fleet(apply_overrides(scen.fleet, {"deployment": "docked"}))[0]
    np.testing.assert_allclose(docked.state(ctx, det.t_detect), dock_target, atol=1e-12)
    # an independent build of the environment room's camera orbit gives the same point
    cam = Mothership(ctx.body, ctx.observation.orbit, ctx.sun).position_N(np.array(det.t_detect))
    np.testing.assert_allclose(det.observer_pos, cam, atol=1e-9)
    assert det.range_m == pytest.approx(np.linalg.norm(near.state_at(det.t_detect)[:3] - cam))
    # terminator orbit about the ephemeris Sun: r . s = 0, and the Sun is not +x_N
    t = np.linspace(0.0, 2e5, 40)
    r = ctx.mothership.position(t)
    s = sun_direction_N(t, ctx.body, ctx.sun)
    np.testing.assert_allclose(np.sum(r * s, axis=1), 0.0, atol=1e-6 * 1500.0)
    assert s[0, 0] < 0.0  # the Sun at the default epoch is at (-0.69, -0.72, -0.03) in N
    assert np.max(np.abs(r[:, 0])) > 500.0  # the old +x terminator orbit had x = 0
    # velocity: the derivative of the same position, circular speed
    v = ctx.mothership.state(t)[:, 3:]
    np.testing.assert_allclose(
        np.linalg.norm(v, axis=1), np.sqrt(ctx.mu / scen.mothership.orbit_radius_m), rtol=1e-3
    )


def test_detect_near_and_far(ctx, scen):
    ms = ctx.mothership.position(0.0)
    s = ctx.mothership.sun_direction(0.0)
    # a 5 cm rock 450 m below the (nadir-pointing) mothership, slightly sunward: seen
    near = _line(ms * 0.7 + 50.0 * s, np.zeros(3))
    det = ph.detect(ctx, near, 0.05, scen.mothership)
    assert det.detected and det.t_detect > near.times[0]
    # a 1 cm rock behind Bennu in its shadow, low: never seen
    far = _line(-s * 300.0, np.zeros(3))
    assert not ph.detect(ctx, far, 0.01, scen.mothership).detected


def test_wilson_interval_reference():
    # Wilson (1927); values as tabulated by Newcombe (1998), Stat. Med. 17:857, method 3
    lo, hi = wilson_interval(81, 263)
    assert lo == pytest.approx(0.2553, abs=1e-4) and hi == pytest.approx(0.3662, abs=1e-4)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def _particle(ctx, seed=5):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        ev = ctx.draw_event(rng)
        tr = ctx.propagate(ev["r0_N"], ev["v0_N"], ev["t_launch_s"], 6 * 3600.0, 30.0)
        if tr.t_end - tr.times[0] > 3600.0:
            return ev, tr
    raise AssertionError("no long flight found")


def test_best_transfer_reaches_the_target(ctx, scen):
    ev, tr = _particle(ctx)
    fleet = ph.make_fleet(scen.fleet)
    t0 = tr.times[0] + 600.0
    found = 0
    for d in fleet:
        craft = d.state(ctx, t0)
        res = ph.best_transfer(ctx, craft, t0, tr, scen.guidance, tr.t_end - 300.0)
        if res["status"] not in ("ok", "dv"):
            continue
        found += 1
        r2, v2 = propagate_two_body(ctx.mu, craft[:3], res["v1"], res["t_arr"] - t0)
        target = tr.state_at(res["t_arr"])
        assert np.linalg.norm(r2 - target[:3]) < 1e-3 * np.linalg.norm(target[:3])
        np.testing.assert_allclose(v2, res["v2"], atol=1e-6)
        cost = np.linalg.norm(res["v1"] - craft[3:]) + np.linalg.norm(target[3:] - res["v2"])
        assert cost * ctx.dv_factor() == pytest.approx(res["cost"], rel=1e-9)
        assert (res["status"] == "ok") == (res["cost"] <= scen.guidance.dv_budget_m_s)
        assert res["t_arr"] <= tr.t_end - 300.0 + 1e-6
    assert found > 0
    late = ph.best_transfer(ctx, craft, t0, tr, scen.guidance, t0 + 10.0)
    assert late["status"] == "late"


def test_schedule_policies_and_busy_fleet(ctx, scen):
    ev, tr = _particle(ctx)
    t0 = tr.times[0] + 600.0
    fleet = ph.make_fleet(scen.fleet)
    a = ph.schedule(ctx, fleet, t0, tr, scen.guidance, "nearest")
    b = ph.schedule(ctx, fleet, t0, tr, scen.guidance, "first_free")
    assert a.daughter >= 0, a.reason  # this particle (seed 5) is reachable
    assert b.daughter >= 0 and b.daughter <= a.daughter
    assert a.dv_estimate_m_s <= b.dv_estimate_m_s + 1e-12
    for d in fleet:
        d.free_at = t0 + 1.0
    busy = ph.schedule(ctx, fleet, t0, tr, scen.guidance)
    assert busy.daughter == -1 and busy.reason == "no free daughter"


def test_track_converges_with_more_time(ctx, scen):
    ev, tr = _particle(ctx, seed=11)
    d = ph.make_fleet(scen.fleet)[2]  # a daughter whose geometry converges (720 s, seeded)
    t0 = tr.times[0] + 300.0
    times = np.arange(t0, t0 + 4000.0, 60.0)
    obs = Trajectory(times, d.state(ctx, times), Outcome.TIMEOUT)
    rng = np.random.default_rng(0)
    prior = ph.mothership_estimate(tr, t0, scen.tracking, rng)
    craft = ph.craft_fix(obs.states[0], scen.tracking, rng)
    res = ph.track(ctx, tr, obs, t0, scen.tracking, np.random.default_rng(0), prior, craft)
    assert res.x.shape[1] == 12 and len(res.times) == len(res.x)
    # the filter starts from the mothership's estimate, not from the truth
    np.testing.assert_allclose(res.state_at(t0).x[:6], craft[0], atol=50.0)
    assert res.converged
    assert t0 <= res.t_converged <= tr.t_end
    assert res.sigma_pos_m <= scen.tracking.converge_pos_m * 1.0001
    loose = apply_overrides(scen.tracking, {"converge_pos_m": 1e4})
    res2 = ph.track(ctx, tr, obs, t0, loose, np.random.default_rng(0), prior, craft)
    assert res2.converged and res2.t_converged <= res.t_converged


def test_covariance_propagation_matches_an_ensemble(ctx):
    """Phi P Phi^T (finite-difference STM) against 400 samples propagated in the same field."""
    ev, tr = _particle(ctx, seed=5)
    t0 = tr.times[0] + 600.0
    x0 = tr.state_at(t0)
    P0 = np.diag([4.0] * 3 + [1e-6] * 3)
    mean, P1 = ph.propagate_covariance(ctx, x0, P0, t0, t0 + 900.0)
    rng = np.random.default_rng(3)
    xs = x0 + rng.standard_normal((400, 6)) * np.sqrt(np.diag(P0))
    _g, states, valid, _o = ctx.propagate_many(xs[:, :3], xs[:, 3:], t0, 900.0, 900.0)
    end = states[valid[:, -1], -1, :]
    emp = np.cov(end.T)
    sig_lin = np.sqrt(np.diag(P1)[:3])
    sig_emp = np.sqrt(np.diag(emp)[:3])
    # 400 samples: the standard deviation is known to ~ 1/sqrt(2 * 400) = 3.5 %
    np.testing.assert_allclose(sig_lin, sig_emp, rtol=0.15)
    assert np.linalg.norm(mean[:3] - end[:, :3].mean(axis=0)) < 3 * sig_lin.max() / 20.0 + 0.5


def test_mass_ledger_is_tsiolkovsky(ctx, scen):
    m = ph.CraftMassLedger(1.0, 0.01)
    assert m.burn(ctx, np.array([0.3, 0.0, 0.0]), "intercept")
    eta = ctx.best_attitude(-1)[1]
    expect = ph.tsiolkovsky_kg(1.01, 0.3 / eta, scen.terminal.isp_s)
    assert m.spent["intercept"] == pytest.approx(expect, rel=1e-6)
    assert m.propellant_kg == pytest.approx(0.01 - expect, rel=1e-9)
    # the thrusters room's own plan of the same burn along the best axis agrees
    from ejecta.thrusters import delta_v_plan

    best_dir, _ = ctx.best_attitude(-1)
    plan = delta_v_plan(ctx.layout, 0.3 * best_dir, 1.01, scen.terminal.isp_s)
    assert plan.feasible and plan.propellant_kg == pytest.approx(expect, rel=1e-6)
    assert m.impulse_n_s == pytest.approx(plan.total_impulse_n_s, rel=1e-6)
    # the same burn with a sample aboard costs more propellant
    heavy = ph.CraftMassLedger(1.0, 0.01, sample_kg=0.2)
    heavy.burn(ctx, np.array([0.3, 0.0, 0.0]), "return")
    assert heavy.spent["return"] > expect * 1.15
    # a burn beyond the load is refused, nothing booked
    poor = ph.CraftMassLedger(1.0, 1e-5)
    assert not poor.burn(ctx, np.array([5.0, 0.0, 0.0]), "intercept")
    assert poor.propellant_kg == 1e-5


def test_simulated_docking_with_the_one_mothership(ctx, scen):
    """Docking is simulated (ejecta.mission.terminal) against the mothership's state function:
    a craft 30 m out along the port axis, at rest relative to it, docks within tolerance, pays
    propellant through the rocket equation, and the sample is transferred after its time."""
    t0 = 5000.0
    ms = ctx.mothership.state(t0)
    axis = ph.docking_port_axis(ms)
    craft = ms + np.r_[30.0 * axis, 0.0, 0.0, 0.0]
    rng = np.random.default_rng(2)
    est, cov = ph.craft_fix(craft, scen.tracking, rng)
    ret = ph.Return("ok", t_handover=t0, craft_true=craft, craft_est=est, craft_cov=cov)
    mass = ph.CraftMassLedger(1.0, 0.006, sample_kg=0.02)
    d, speed = ph.dock(ctx, ret, scen.terminal, scen.return_, mass, -1, rng)
    assert d.docked, d.reason
    assert d.miss_m <= scen.terminal.dock_tol_pos_m
    assert 0.0 <= speed <= scen.terminal.dock_tol_speed_m_s
    assert d.transferred and d.t_transferred == d.t_docked + scen.return_.transfer_time_s
    assert d.propellant_kg > 0 and mass.spent["docking"] == d.propellant_kg
    assert mass.propellant_kg == pytest.approx(0.006 - d.propellant_kg)
    # the docked craft sits at the mothership's port at the docking time
    np.testing.assert_allclose(
        np.linalg.norm(ctx.mothership.position(d.t_docked) - ctx.mothership.position(t0)),
        np.linalg.norm(ctx.mothership.state(d.t_docked)[3:]) * (d.t_docked - t0),
        rtol=0.05,
    )


def test_return_transfer_from_near_the_mothership(ctx, scen):
    t0 = 1000.0
    craft = ctx.mothership.state(t0)
    craft[:3] *= 0.8  # 300 m below the mothership
    mass = ph.CraftMassLedger(1.0, 0.01, sample_kg=0.01)
    ret = ph.return_transfer(
        ctx, craft, t0, scen.return_, scen.guidance, scen.tracking, mass,
        np.random.default_rng(1), 300.0,
    )  # fmt: skip
    assert ret.status == "ok"
    assert 0 < ret.dv < 1.0 and mass.spent["return"] > 0
    assert ret.t_arrive > t0 + scen.return_.tof_min_s
    # at the docking hand-over the craft is near the one mothership, closing on it
    ms = ctx.mothership.state(ret.t_handover)
    rel = ms[:3] - ret.craft_true[:3]
    assert np.linalg.norm(rel) < 200.0
    broke = ph.return_transfer(
        ctx, craft, t0, scen.return_, apply_overrides(scen.guidance, {"dv_budget_m_s": 1e-6}),
        scen.tracking, ph.CraftMassLedger(1.0, 0.01), np.random.default_rng(1), 300.0,
    )  # fmt: skip
    assert broke.status == "dv"


def test_return_from_the_far_side_climbs_to_a_waypoint_first(ctx, scen):
    """From 300 m on the far side of the body from the mothership every direct arc crosses the
    body; the two-leg return (climb to the mothership's radius, then transfer) gets home."""
    t0 = 1000.0
    ms = ctx.mothership.state(t0)
    craft = np.r_[-300.0 * ms[:3] / np.linalg.norm(ms[:3]), 0.0, 0.0, 0.0]
    args = (ctx, craft, t0, scen.return_, scen.guidance, scen.tracking)
    direct = ph.return_transfer(
        *args, ph.CraftMassLedger(1.0, 0.006, 0.002), np.random.default_rng(1), 300.0,
        via_waypoint=False,
    )  # fmt: skip
    assert direct.status == "infeasible"
    mass = ph.CraftMassLedger(1.0, 0.006, 0.002)
    ret = ph.return_transfer(*args, mass, np.random.default_rng(1), 300.0)
    assert ret.status == "ok" and len(ret.path) == 3  # climb, then the two halves home
    assert ret.dv == pytest.approx(mass.dv["return"]) and ret.dv > 0
    assert np.linalg.norm(ctx.mothership.state(ret.t_handover)[:3] - ret.craft_true[:3]) < 300.0


def test_the_mission_replans_on_guidance_s_schedule():
    """One planner: the mission's re-plan epochs are guidance.closed_loop's (the paper's
    1250 s loop of simulate_intercept), shifted to the departure time."""
    from ejecta.guidance import closed_loop as cl

    case = cl.paper_case()
    res = cl.simulate_intercept(
        case["mu"], case["r_sc0"], case["v_sc0"], case["r_p0"], case["v_p0"], case["t_final"],
        cl.lambert_planner(case["mu"]),
    )  # fmt: skip
    np.testing.assert_allclose(res.burn_times, cl.replan_epochs(0.0, case["t_final"]))
    np.testing.assert_allclose(
        cl.replan_epochs(500.0, 500.0 + case["t_final"]) - 500.0, res.burn_times
    )


def test_a_start_below_the_surface_is_an_impact_at_once(ctx):
    """The terminal phase models no surface: a craft it leaves under the ground has crashed,
    and the return transfer sees an impact at its first instant (not an exception)."""
    traj = ctx.propagate(np.array([10.0, 0.0, 0.0]), np.zeros(3), 500.0, 600.0, 30.0)
    assert traj.outcome == Outcome.IMPACT
    assert traj.t_end == 500.0 and traj.states.shape == (2, 6)
