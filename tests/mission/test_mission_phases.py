"""Each phase of the attempt timeline on its own: reference cases and invariants."""

import numpy as np
import pytest

from ejecta.mission import phases as ph
from ejecta.mission.config import MissionScenario
from ejecta.mission.providers import Trajectory, get_providers
from ejecta.plotting.mission import wilson_interval

MU = 4.892


@pytest.fixture(scope="module")
def scen():
    return MissionScenario()


@pytest.fixture(scope="module")
def prov(scen):
    return get_providers(scen)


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
    # the period is 2 pi sqrt(a^3 / mu)
    period = 2 * np.pi * np.sqrt(1500.0**3 / MU)
    x0 = ph.circular_orbit_state(MU, 1500.0, normal, 0.3, np.array([0.0, period]))
    np.testing.assert_allclose(x0[0], x0[1], atol=1e-6)
    with pytest.raises(ValueError, match="radius"):
        ph.circular_orbit_state(MU, -1.0, normal, 0.0, 0.0)


def test_terminator_orbit_faces_the_sun(scen):
    x = ph.mothership_state(MU, scen.mothership, np.linspace(0, 1e5, 20))
    np.testing.assert_allclose(x[:, 0], 0.0, atol=1e-9)  # Sun along +x_N


def _line(r0, v, t0=0.0, span=3600.0):
    t = np.linspace(t0, t0 + span, 121)
    r = np.asarray(r0)[None, :] + (t - t0)[:, None] * np.asarray(v)[None, :]
    return Trajectory(t, np.hstack((r, np.broadcast_to(v, r.shape))), 0)


def test_detect_near_and_far(prov, scen):
    ms = ph.mothership_state(prov.mu, scen.mothership, 0.0)
    # a 5 cm rock 450 m below the (nadir-pointing) mothership, slightly sunward: seen
    near = _line(ms[:3] * 0.7 + np.array([50.0, 0, 0]), np.zeros(3))
    det = ph.detect(prov, near, 0.05, scen.mothership)
    assert det.detected and det.t_detect > near.times[0]
    # a 1 cm rock on the far side of Bennu, low, in its shadow: never seen
    far = _line(-ms[:3] / np.linalg.norm(ms[:3]) * 260.0 - np.array([100.0, 0, 0]), np.zeros(3))
    assert not ph.detect(prov, far, 0.01, scen.mothership).detected


def test_wilson_interval_reference():
    # Wilson (1927); values as tabulated by Newcombe (1998), Stat. Med. 17:857, method 3
    lo, hi = wilson_interval(81, 263)
    assert lo == pytest.approx(0.2553, abs=1e-4) and hi == pytest.approx(0.3662, abs=1e-4)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def _particle(prov, seed=5):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        ev = prov.draw_event(rng)
        tr = prov.propagate(ev["r0_N"], ev["v0_N"], ev["t_launch_s"], 6 * 3600.0, 30.0)
        if tr.t_end - tr.times[0] > 3600.0:
            return ev, tr
    raise AssertionError("no long flight found")


def test_best_transfer_reaches_the_target(prov, scen):
    from ejecta.core.kepler import propagate_kepler

    ev, tr = _particle(prov)
    fleet = ph.make_fleet(scen.fleet)
    t0 = tr.times[0] + 600.0
    found = 0
    for d in fleet:
        craft = d.state(prov.mu, scen.mothership, t0)
        res = ph.best_transfer(prov, craft, t0, tr, scen.guidance, tr.t_end - 300.0)
        if res["status"] not in ("ok", "dv"):
            continue
        found += 1
        r2, v2 = propagate_kepler(prov.mu, craft[:3], res["v1"], res["t_arr"] - t0)
        target = tr.state_at(res["t_arr"])
        assert np.linalg.norm(r2 - target[:3]) < 1e-3 * np.linalg.norm(target[:3])
        np.testing.assert_allclose(v2, res["v2"], atol=1e-6)
        cost = np.linalg.norm(res["v1"] - craft[3:]) + np.linalg.norm(target[3:] - res["v2"])
        # the cost is propellant-equivalent: physical Delta-v / the layout's best efficiency
        assert cost * prov.dv_factor() == pytest.approx(res["cost"], rel=1e-9)
        cost = res["cost"]
        assert (res["status"] == "ok") == (cost <= scen.guidance.dv_budget_m_s)
        assert res["t_arr"] <= tr.t_end - 300.0 + 1e-6
    assert found > 0
    # nothing can arrive before the earliest time of flight
    late = ph.best_transfer(prov, craft, t0, tr, scen.guidance, t0 + 10.0)
    assert late["status"] == "late"


def test_schedule_policies_and_busy_fleet(prov, scen):
    ev, tr = _particle(prov)
    t0 = tr.times[0] + 600.0
    fleet = ph.make_fleet(scen.fleet)
    a = ph.schedule(prov, fleet, t0, tr, scen.mothership, scen.guidance, "nearest")
    b = ph.schedule(prov, fleet, t0, tr, scen.mothership, scen.guidance, "first_free")
    if a.daughter >= 0:
        assert b.daughter >= 0 and b.daughter <= a.daughter
        assert a.dv_estimate_m_s <= b.dv_estimate_m_s + 1e-12
    for d in fleet:
        d.free_at = t0 + 1.0
    busy = ph.schedule(prov, fleet, t0, tr, scen.mothership, scen.guidance)
    assert busy.daughter == -1 and busy.reason == "no free daughter"


def test_track_converges_with_more_time(prov, scen):
    ev, tr = _particle(prov, seed=11)
    d = ph.make_fleet(scen.fleet)[0]
    t0 = tr.times[0] + 300.0
    times = np.arange(t0, t0 + 4000.0, 60.0)
    obs = Trajectory(times, d.state(prov.mu, scen.mothership, times), 0)
    rng = np.random.default_rng(0)
    res = ph.track(prov, tr, obs, t0, scen.tracking, rng)
    assert res.err.shape[1] == 6 and len(res.times) == len(res.err)
    if res.converged:
        assert t0 <= res.t_converged <= tr.t_end
        assert res.sigma_pos_m <= scen.tracking.converge_pos_m * 1.0001
    # a looser threshold can only converge earlier (or at all)
    loose = scen.tracking.model_copy(update={"converge_pos_m": 1e4})
    res2 = ph.track(prov, tr, obs, t0, loose, np.random.default_rng(0))
    assert res2.converged
    if res.converged:
        assert res2.t_converged <= res.t_converged


def test_terminal_ideal_accounting(prov, scen):
    cfg = scen.terminal.model_copy(
        update={"sigma_pos_m": 0.0, "sigma_vel_m_s": 0.0, "align_sigma_deg": 0.0}
    )
    arrival = np.array([300.0, 0, 0, 0.0, 0.1, 0.0])
    particle = np.array([301.0, 0, 0, 0.0, 0.12, 0.01])
    term = ph.terminal(
        prov,
        arrival,
        particle,
        100.0,
        np.array([0, 0, 1.0]),
        1.0,
        0.02,
        cfg,
        1.0,
        np.random.default_rng(0),
    )
    assert term.offset_m == 0.0
    assert term.t_contact == pytest.approx(220.0)
    # burns: relative velocity + 1 m / 120 s, then the stop burn 1 m / 120 s
    dv_rel = particle[3:] - arrival[3:]
    pair = (particle[:3] - arrival[:3]) / 120.0
    expect = np.linalg.norm(dv_rel + pair) + np.linalg.norm(pair)
    assert term.dv >= expect - 1e-12  # allocation losses only add
    assert term.propellant_kg > 0
    # with the matching burn along the best axis, its cost is |dv| / best efficiency
    _, eta = prov.best_attitude(-1)
    assert 0 < eta <= 1
    assert term.dv >= np.linalg.norm(dv_rel + pair) / eta - 1e-9


def test_return_and_dock_from_near_the_mothership(prov, scen):
    t0 = 1000.0
    ms = ph.mothership_state(prov.mu, scen.mothership, t0)
    craft = ms.copy()
    craft[:3] *= 0.8  # 300 m below the mothership
    ret = ph.return_and_dock(
        prov, craft, t0, scen.mothership, scen.return_, scen.guidance, 5.0, np.random.default_rng(1)
    )
    assert ret.status == "ok"
    assert 0 < ret.dv < 1.0
    assert ret.t_docked > t0 + scen.return_.tof_min_s
    assert ret.docked == (ret.miss_m <= scen.return_.docking_tolerance_m)
    broke = ph.return_and_dock(
        prov,
        craft,
        t0,
        scen.mothership,
        scen.return_,
        scen.guidance,
        1e-6,
        np.random.default_rng(1),
    )
    assert broke.status == "dv"
