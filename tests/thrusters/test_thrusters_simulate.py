"""6-DOF time histories: PWM, failure detection, allocators, reaction wheels (small runs)."""

import numpy as np
import pytest

from ejecta.thrusters import load_default_layout, load_layout, simulate
from ejecta.thrusters.config import SimulationConfig
from ejecta.thrusters.simulate import pwm_quantize


def _cfg(**kw):
    base = {
        "duration_s": 14.0,
        "control_period_s": 0.2,
        "manoeuvre": {
            "translation_m": [0.1, 0.05, 0.0],
            "slew_deg": 10.0,
            "start_s": 1.0,
            "duration_s": 8.0,
        },
    }
    base.update(kw)
    return SimulationConfig(**base)


def test_pwm_keeps_average_impulse_and_min_pulse():
    rng = np.random.default_rng(0)
    dt, t_min = 0.1, np.full(4, 0.004)
    want = rng.uniform(0, 0.01, size=(2000, 4))
    carry = np.zeros(4)
    total = np.zeros(4)
    for row in want:
        on, carry = pwm_quantize(row, carry, t_min, dt)
        assert np.all((on == 0) | (on >= t_min - 1e-15))
        assert np.all(on <= dt)
        total += on
    # Sigma-delta: the delivered on-time differs from the wanted one by at most one pulse.
    assert np.all(np.abs(total - want.sum(axis=0)) <= t_min + 1e-12)


@pytest.mark.parametrize("alloc", ["pinv_null", "lp"])
def test_tracks_manoeuvre_without_failure(alloc):
    res = simulate(load_default_layout(), _cfg(), alloc)
    m = res.metrics
    # Position errors are PWM/MIB-limited: a few mm for a 0.11 m move with 0.05 N thrusters.
    assert m["pos_err_max_m"] < 0.01
    assert m["att_err_max_deg"] < 1.0
    assert m["total_impulse_n_s"] > 0 and m["firings"] > 0
    assert np.all(np.isfinite(res.history.to_numpy()))
    assert res.on_time.shape == (70, 9)


def test_fault_tolerant_layout_recovers_from_failure():
    cfg = _cfg(failure={"thruster": "busiest", "time_s": 4.0, "detection_delay_s": 1.0})
    res = simulate(load_default_layout(), cfg, "lp")
    m = res.metrics
    j = m["failed_thruster"]
    assert m["controllable_after_failure"] is True
    assert np.all(res.on_time[int(4.0 / 0.2) :, j] == 0.0)
    assert "transient_pos_err_max_m" in m
    assert m["final_pos_err_m"] < 0.01 and m["final_att_err_deg"] < 1.0


def test_pure_couple_loses_tracking_after_failure():
    """The loss is observed in the time history, not read off the allocator's LP flag: the same
    layout, allocator and manoeuvre track within the no-failure tolerances (1 cm, 1 deg) without a
    failure, and drift far outside them once thruster 0 fails (measured: 2.5 cm, 8.6 deg)."""
    lay = load_layout("pure_couple_12")
    nominal = simulate(lay, _cfg(), "pinv_null").metrics
    assert nominal["pos_err_max_m"] < 0.01 and nominal["att_err_max_deg"] < 1.0
    cfg = _cfg(failure={"thruster": 0, "time_s": 2.0, "detection_delay_s": 0.5})
    res = simulate(lay, cfg, "pinv_null")
    m = res.metrics
    h = res.history
    after = h["t_s"].to_numpy() > cfg.failure.time_s + cfg.failure.detection_delay_s
    # Observed: the attitude error grows to several times the tracking tolerance after the
    # failure and is still there at the end (no recovery).
    assert h["att_err_deg"].to_numpy()[after].max() > 5.0
    assert m["final_att_err_deg"] > 5.0 and m["final_pos_err_m"] > 0.015
    assert m["transient_att_err_excess_deg"] > 5.0
    assert m["controllable_after_failure"] is False


def test_reaction_wheels_run_and_are_deterministic():
    cfg = _cfg(wheels={"enabled": True})
    a = simulate(load_default_layout(), cfg, "pinv_null")
    b = simulate(load_default_layout(), cfg, "pinv_null")
    assert a.metrics == b.metrics
    assert a.metrics["att_err_max_deg"] < 1.0


def test_bad_failure_index():
    with pytest.raises(ValueError, match="failure.thruster"):
        simulate(load_default_layout(), _cfg(failure={"thruster": 42}), "lp")
