"""Simulated terminal approach and docking (ejecta.mission.terminal, issue 15 item 3)."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from ejecta.mission.terminal import (
    CraftMass,
    TerminalConfig,
    TerminalResult,
    simulate_docking,
    simulate_terminal,
    tsiolkovsky_propellant,
)
from ejecta.mission.terminal_scenario import demo_case, demo_docking_case
from ejecta.thrusters.allocation import G0

QUIET = dict(
    bearing_sigma_rad=0.0,
    range_sigma_m=0.0,
    range_sigma_frac=0.0,
    centroid_sigma_m=0.0,
    spin_axis_sigma_deg=0.0,
    thrust_sigma_frac=0.0,
)


def _perfect_knowledge(case: dict) -> dict:
    case = dict(case)
    case["craft_est"] = case["craft_true"].copy()
    case["target_est"] = case["target_true_fn"](case["t0_s"])
    case["craft_cov"] = np.eye(6) * 1e-8
    case["target_cov"] = np.eye(6) * 1e-8
    return case


def _run(seed: int, cfg: TerminalConfig, **kw) -> TerminalResult:
    return simulate_terminal(**demo_case(seed, **kw), cfg=cfg, rng=np.random.default_rng(seed))


def test_noiseless_contact_on_axis_at_commanded_speed() -> None:
    cfg = TerminalConfig(**QUIET, record_history=True)
    case = _perfect_knowledge(demo_case(1))
    res = simulate_terminal(**case, cfg=cfg, rng=np.random.default_rng(1))
    assert res.reached, res.reason
    assert res.reason == ""
    # only PWM quantisation and the attitude limit cycle are left
    assert res.contact_offset_m < 2e-3
    assert res.closing_speed_m_s == pytest.approx(cfg.closing_speed_m_s, rel=0.05)
    assert res.align_err_deg < 0.5
    # the relative spin is the particle's, less the craft's rate about the axis (~0)
    assert res.rel_spin_rad_s == pytest.approx(case["spin_rate_rad_s"], rel=0.02)
    assert res.t_end_s == pytest.approx(case["t0_s"] + res.duration_s)
    assert 0 < res.dv_m_s < 2.0
    assert res.craft_state_end.shape == (6,)
    # contact: the craft is contact_distance_m from the target, along the grappler axis
    tgt = case["target_true_fn"](res.t_end_s)
    dist = np.linalg.norm(tgt[:3] - res.craft_state_end[:3])
    assert dist == pytest.approx(cfg.contact_distance_m, abs=2e-3)
    h = res.history
    assert h is not None and h["ranged"][-1] and not h["ranged"][0]
    assert np.all(np.diff(h["mass_kg"]) <= 0)
    # with perfect sensors the estimate converges on the truth once the rangefinder sees it
    err = np.linalg.norm(h["rel_true_m"] - h["rel_est_m"], axis=1)
    assert err[-1] < 1e-3


def test_contact_statistics_scale_with_sensor_noise() -> None:
    base = TerminalConfig(centroid_sigma_m=0.0)
    noisy = TerminalConfig(
        centroid_sigma_m=0.0,
        bearing_sigma_rad=10 * base.bearing_sigma_rad,
        range_sigma_m=10 * base.range_sigma_m,
        range_sigma_frac=10 * base.range_sigma_frac,
    )
    off1, off10 = [], []
    for seed in range(6):
        r1, r10 = _run(seed, base), _run(seed, noisy)
        assert r1.reached and r10.reached, (r1.reason, r10.reason)
        off1.append(r1.contact_offset_m)
        off10.append(r10.contact_offset_m)
    assert np.mean(off10) > 2.0 * np.mean(off1)
    # the photocentre offset of an irregular particle dominates the lateral error when present
    cen = [_run(s, TerminalConfig()).contact_offset_m for s in range(6)]
    assert np.mean(cen) > np.mean(off1)


def test_alignment_follows_the_spin_axis_estimate_error() -> None:
    a0 = [_run(s, TerminalConfig(spin_axis_sigma_deg=0.0)).align_err_deg for s in range(4)]
    a10 = [_run(s, TerminalConfig(spin_axis_sigma_deg=10.0)).align_err_deg for s in range(4)]
    assert max(a0) < 1.0
    assert np.mean(a10) > 5.0


def test_failed_thruster_still_reaches_contact_at_a_propellant_cost() -> None:
    nominal = _run(2, TerminalConfig())
    assert nominal.reached
    costs = []
    for k in (0, 4, 8):
        res = _run(2, TerminalConfig(failed_thruster=k))
        assert res.reached, (k, res.reason)
        assert res.failed_thruster == k
        assert res.contact_offset_m < 0.02
        costs.append(res.propellant_kg)
    assert min(costs) > nominal.propellant_kg


def test_tsiolkovsky_with_the_mass_history() -> None:
    assert tsiolkovsky_propellant(4.5, 1.0, 60.0) == pytest.approx(
        4.5 * (1 - np.exp(-1 / (60 * G0)))
    )
    with pytest.raises(ValueError, match="dv_m_s"):
        tsiolkovsky_propellant(4.5, -1.0, 60.0)

    # free space, target drifting uniformly: every velocity change of the craft is thrust
    case = demo_case(3)
    x0 = case["target_true_fn"](case["t0_s"])
    t0 = case["t0_s"]

    def drift(t: float | np.ndarray) -> np.ndarray:
        dt = np.asarray(t, dtype=float)[..., None] - t0
        return np.concatenate(
            (x0[:3] + x0[3:] * dt, np.broadcast_to(x0[3:], dt.shape[:-1] + (3,))), -1
        )

    case.update(target_true_fn=drift, accel_fn=lambda t, r: np.zeros(3))
    cfg = TerminalConfig(isp_s=70.0, record_history=True)
    res = simulate_terminal(**case, cfg=cfg, rng=np.random.default_rng(3))
    assert res.reached, res.reason
    m0 = case["mass"].total_kg
    assert res.propellant_kg == pytest.approx(
        tsiolkovsky_propellant(m0, res.dv_m_s, 70.0), rel=1e-9
    )
    assert res.history["mass_kg"][-1] == pytest.approx(m0 - res.propellant_kg, abs=1e-4)
    dv_net = float(np.linalg.norm(res.craft_state_end[3:] - case["craft_true"][3:]))
    # the propellant pays for at least the net change (opposing / off-axis thrust, the curved
    # ZEM/ZEV path and the attitude control cost more); the 0.15 m/s closing is removed
    assert 0.1 < dv_net <= res.dv_m_s


def test_sample_mass_costs_propellant() -> None:
    light = _run(4, TerminalConfig())
    case = demo_case(4)
    case["mass"] = CraftMass(dry_kg=4.0, propellant_kg=0.5, sample_kg=2.0)
    heavy = simulate_terminal(**case, cfg=TerminalConfig(), rng=np.random.default_rng(4))
    assert heavy.reached and light.reached
    assert heavy.propellant_kg > 1.2 * light.propellant_kg


def test_guidance_uses_the_estimate_not_the_truth() -> None:
    cfg = TerminalConfig(record_history=True)
    case = demo_case(5)
    ref = simulate_terminal(**case, cfg=cfg, rng=np.random.default_rng(5))
    biased = dict(case)
    biased["target_est"] = case["target_est"] + np.array([15.0, -10.0, 5.0, 0.0, 0.0, 0.0])
    res = simulate_terminal(**biased, cfg=cfg, rng=np.random.default_rng(5))
    assert ref.reached and res.reached
    # same truth, same noise draws: only the estimate differs, and the flown path with it
    k = min(len(ref.history["t_s"]), len(res.history["t_s"])) // 2
    gap = np.linalg.norm(ref.history["rel_true_m"][k] - res.history["rel_true_m"][k])
    assert gap > 1.0
    assert abs(res.dv_m_s - ref.dv_m_s) > 1e-3
    # the filter pulls the biased estimate back onto the truth with the measurements
    err = np.linalg.norm(res.history["rel_true_m"] - res.history["rel_est_m"], axis=1)
    assert err[0] > 10.0 and err[-1] < 0.01


def test_docking_success_and_failure_against_the_tolerance() -> None:
    case = demo_docking_case(0)
    ok = simulate_docking(**case, cfg=TerminalConfig(), rng=np.random.default_rng(0))
    assert ok.reached, ok.reason
    assert ok.contact_offset_m <= 0.05
    assert ok.closing_speed_m_s == pytest.approx(0.01, rel=0.1)
    assert ok.propellant_kg > 0
    tight = simulate_docking(
        **case, cfg=TerminalConfig(dock_tol_pos_m=1e-5), rng=np.random.default_rng(0)
    )
    assert not tight.reached and tight.reason == "docking out of tolerance"
    fast = simulate_docking(
        **case,
        cfg=TerminalConfig(dock_closing_speed_m_s=0.05, dock_tol_speed_m_s=0.03),
        rng=np.random.default_rng(0),
    )
    assert not fast.reached and fast.reason == "docking out of tolerance"
    assert fast.closing_speed_m_s > 0.03


def test_failure_reasons() -> None:
    short = _run(0, TerminalConfig(max_duration_s=60.0))
    assert not short.reached and short.reason == "terminal timeout"
    assert np.isnan(short.contact_offset_m)
    case = demo_case(0)
    case["mass"] = CraftMass(dry_kg=4.0, propellant_kg=2e-4)
    dry = simulate_terminal(**case, cfg=TerminalConfig(), rng=np.random.default_rng(0))
    assert not dry.reached and dry.reason == "terminal propellant exhausted"
    assert dry.propellant_kg == pytest.approx(2e-4, rel=1e-6)
    miss = _run(0, TerminalConfig(miss_radius_m=1e-5))
    assert not miss.reached and miss.reason == "terminal miss"
    assert miss.contact_offset_m > 1e-5


def test_seeded_runs_are_reproducible() -> None:
    a, b = _run(7, TerminalConfig()), _run(7, TerminalConfig())
    assert a.contact_offset_m == b.contact_offset_m and a.dv_m_s == b.dv_m_s


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"bearing_sigma_rad": -1.0}, "bearing_sigma_rad"),
        ({"closing_speed_m_s": 0.0}, "closing_speed_m_s"),
        ({"allocator": "magic"}, "allocator"),
        ({"inertia_kg_m2": [0.01, 0.0, 0.01]}, "inertia_kg_m2"),
        ({"gravity_step_s": 25.0}, "gravity_step_s"),
        ({"no_such_key": 1}, "no_such_key"),
    ],
)
def test_bad_config_names_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ValidationError, match=field):
        TerminalConfig(**kwargs)


def test_bad_inputs_name_the_argument() -> None:
    case = demo_case(0)
    with pytest.raises(ValueError, match="failed_thruster"):
        simulate_terminal(
            **case, cfg=TerminalConfig(failed_thruster=9), rng=np.random.default_rng()
        )
    with pytest.raises(ValueError, match="dry_kg"):
        CraftMass(dry_kg=0.0, propellant_kg=1.0)
    with pytest.raises(ValueError, match="propellant_kg"):
        CraftMass(dry_kg=1.0, propellant_kg=-1.0)
    for key, bad in (
        ("craft_true", np.zeros(5)),
        ("target_cov", np.ones((6, 6)) - 2 * np.eye(6)),
        ("spin_axis_true", np.zeros(3)),
    ):
        bad_case = dict(case)
        bad_case[key] = bad
        with pytest.raises(ValueError, match=key):
            simulate_terminal(**bad_case, cfg=TerminalConfig(), rng=np.random.default_rng())
    with pytest.raises(TypeError, match="rng"):
        simulate_terminal(**case, cfg=TerminalConfig(), rng=0)
    with pytest.raises(ValueError, match="cfg.layout"):
        simulate_terminal(**case, cfg=TerminalConfig(layout="nope"), rng=np.random.default_rng())


def test_differential_gravity_models_agree_in_a_point_mass_field() -> None:
    from ejecta.mission.terminal_scenario import MU_BENNU

    calls = {"n": 0}
    results = {}
    for name, cfg in (
        ("fit", TerminalConfig()),
        ("gm", TerminalConfig(point_mass_gm_m3_s2=MU_BENNU)),
        ("field", TerminalConfig(differential_gravity="field")),
    ):
        case = demo_case(6)
        inner = case["accel_fn"]

        def counted(t: float, r: np.ndarray, inner=inner) -> np.ndarray:
            calls["n"] += 1
            return inner(t, r)

        case["accel_fn"] = counted
        calls["n"] = 0
        results[name] = (
            simulate_terminal(**case, cfg=cfg, rng=np.random.default_rng(6)),
            calls["n"],
        )
    assert results["fit"][1] == 2 and results["gm"][1] == 0 and results["field"][1] > 20
    for res, _n in results.values():
        assert res.reached, res.reason
    # the same physics three ways: same contact to well within the noise
    ref = results["fit"][0]
    for key in ("gm", "field"):
        res = results[key][0]
        assert res.propellant_kg == pytest.approx(ref.propellant_kg, rel=0.02)
        assert abs(res.contact_offset_m - ref.contact_offset_m) < 1e-3


def test_initial_attitude_error_is_slewed_out_by_the_thrusters() -> None:
    case = demo_case(2)
    att0 = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0, 0.01, -0.02, 0.005])
    cfg = TerminalConfig(record_history=True)
    res = simulate_terminal(**case, cfg=cfg, rng=np.random.default_rng(2), attitude0=att0)
    assert res.reached, res.reason
    err = res.history["att_err_rad"]
    assert err[0] > 1.0 and err[-1] < 0.01
    with pytest.raises(ValueError, match="attitude0"):
        simulate_terminal(**case, cfg=cfg, rng=np.random.default_rng(2), attitude0=np.zeros(7))


def test_cross_covariance_enters_the_relative_prior() -> None:
    case = demo_case(8)
    # correlated errors shrink the relative prior (here to target_cov); an impossible one raises
    res = simulate_terminal(
        **case,
        cfg=TerminalConfig(),
        rng=np.random.default_rng(8),
        cross_cov=0.5 * case["craft_cov"],
    )
    assert res.reached, res.reason
    with pytest.raises(ValueError, match="cross_cov"):
        simulate_terminal(
            **case, cfg=TerminalConfig(), rng=np.random.default_rng(8), cross_cov=np.eye(6) * 10.0
        )


def test_glideslope_shortens_the_final_approach_at_the_same_contact_speed() -> None:
    case = _perfect_knowledge(demo_case(9))
    flat = simulate_terminal(
        **case, cfg=TerminalConfig(**QUIET, glideslope_rate_s=0.0), rng=np.random.default_rng(9)
    )
    glide = simulate_terminal(**case, cfg=TerminalConfig(**QUIET), rng=np.random.default_rng(9))
    for res in (flat, glide):
        assert res.reached, res.reason
        assert res.closing_speed_m_s == pytest.approx(0.005, rel=0.05)
    # 1.7 m at 5 mm/s is 340 s; the glideslope flies it in ~120 s
    assert flat.duration_s - glide.duration_s > 150.0
