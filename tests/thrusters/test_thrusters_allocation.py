"""Allocation: exact when feasible, direction-preserving saturation, failed thrusters removed."""

import numpy as np
import pytest

from ejecta.thrusters import (
    ALLOCATORS,
    command_ball_radii,
    delta_v_plan,
    load_default_layout,
    make_allocator,
)
from ejecta.thrusters.allocation import G0


def _scale(lay):
    return np.array([lay.f_ref] * 3 + [lay.f_ref * lay.bus_radius] * 3)


def _random_unit(rng, k=6):
    d = rng.normal(size=k)
    return d / np.linalg.norm(d)


@pytest.mark.parametrize("name", sorted(ALLOCATORS))
def test_meets_small_commands_exactly(name):
    lay = load_default_layout()
    alloc = make_allocator(name, lay)
    rng = np.random.default_rng(1)
    r, _ = command_ball_radii(lay.normalized_columns())
    for _ in range(20):
        w = 0.05 * r * _random_unit(rng) * _scale(lay)
        res = alloc.allocate(w)
        assert res.feasible and res.scale == 1.0
        np.testing.assert_allclose(res.wrench, w, atol=1e-9)
        assert np.all(res.thrust >= 0) and np.all(res.thrust <= lay.max_thrust + 1e-12)


def test_lp_meets_every_command_inside_the_ball():
    lay = load_default_layout()
    r, r_fail = command_ball_radii(lay.normalized_columns())
    rng = np.random.default_rng(2)
    alloc = make_allocator("lp", lay)
    for _ in range(20):
        w = 0.999 * r * _random_unit(rng) * _scale(lay)
        res = alloc.allocate(w)
        assert res.feasible
        np.testing.assert_allclose(res.wrench, w, atol=1e-8)


@pytest.mark.parametrize("name", sorted(ALLOCATORS))
def test_failed_thruster_removed_and_command_met(name):
    lay = load_default_layout()
    _, r_fail = command_ball_radii(lay.normalized_columns())
    rng = np.random.default_rng(3)
    for j in range(lay.n):
        alloc = make_allocator(name, lay, failed=j)
        assert alloc.controllable
        w = 0.02 * r_fail[j] * _random_unit(rng) * _scale(lay)
        res = alloc.allocate(w)
        assert res.thrust[j] == 0.0
        assert res.feasible
        np.testing.assert_allclose(res.wrench, w, atol=1e-9)


@pytest.mark.parametrize("name", sorted(ALLOCATORS))
def test_saturation_preserves_direction(name):
    lay = load_default_layout()
    alloc = make_allocator(name, lay)
    rng = np.random.default_rng(4)
    for _ in range(10):
        w = 50.0 * _random_unit(rng) * _scale(lay)
        res = alloc.allocate(w)
        assert not res.feasible and 0.0 < res.scale < 1.0
        np.testing.assert_allclose(res.wrench, res.scale * w, rtol=1e-7, atol=1e-9)
        assert np.all(res.thrust <= lay.max_thrust + 1e-12)


def test_lp_uses_no_more_fuel_than_pinv_null():
    lay = load_default_layout()
    lp, pn = make_allocator("lp", lay), make_allocator("pinv_null", lay)
    rng = np.random.default_rng(5)
    for _ in range(20):
        w = 0.05 * _random_unit(rng) * _scale(lay)
        a, b = lp.allocate(w), pn.allocate(w)
        assert a.thrust.sum() <= b.thrust.sum() + 1e-9


def test_lp_saturation_scale_is_the_largest_attainable():
    lay = load_default_layout()
    alloc = make_allocator("lp", lay)
    w = 10.0 * _random_unit(np.random.default_rng(6)) * _scale(lay)
    res = alloc.allocate(w)
    # A slightly larger fraction is no longer attainable (LP scale is maximal).
    bigger = alloc.allocate(res.scale * 1.01 * w)
    assert not bigger.feasible


def test_bad_inputs():
    lay = load_default_layout()
    with pytest.raises(KeyError, match="unknown allocator"):
        make_allocator("magic", lay)
    with pytest.raises(ValueError, match="failed thruster indices"):
        make_allocator("lp", lay, failed=99)
    with pytest.raises(ValueError, match="wrench"):
        make_allocator("lp", lay).allocate(np.array([np.nan] * 6))


@pytest.mark.parametrize("name", sorted(ALLOCATORS))
@pytest.mark.parametrize("failed", [None, 0, 5])
def test_delta_v_plan_rocket_equation(name, failed):
    lay = load_default_layout()
    dv = np.array([0.2, -0.1, 0.05])
    m0, isp = 4.0, 60.0
    plan = delta_v_plan(lay, dv, m0, isp, name, failed)
    assert plan.feasible
    if failed is not None:
        assert plan.thrust_n[failed] == 0.0
    # Thrust pattern: pure force along dv, no torque, at least one thruster at full thrust.
    wrench = lay.wrench_matrix() @ plan.thrust_n
    np.testing.assert_allclose(wrench[3:], 0.0, atol=1e-9)
    np.testing.assert_allclose(wrench[:3], plan.force_n * dv / np.linalg.norm(dv), atol=1e-9)
    assert np.max(plan.thrust_n / lay.max_thrust) == pytest.approx(1.0)
    # Tsiolkovsky with the effective exhaust speed eta Isp g0.
    c = plan.efficiency * isp * G0
    assert np.linalg.norm(dv) == pytest.approx(c * np.log(m0 / (m0 - plan.propellant_kg)))
    assert plan.total_impulse_n_s == pytest.approx(plan.propellant_kg * isp * G0)
    assert plan.total_impulse_n_s == pytest.approx(plan.impulse_n_s.sum())


def test_delta_v_plan_errors_and_zero():
    lay = load_default_layout()
    assert delta_v_plan(lay, [0.0, 0.0, 0.0], 4.0, 60.0).propellant_kg == 0.0
    with pytest.raises(ValueError, match="mass_kg"):
        delta_v_plan(lay, [1.0, 0.0, 0.0], -1.0, 60.0)
    with pytest.raises(ValueError, match="dv_B"):
        delta_v_plan(lay, [1.0, 0.0], 4.0, 60.0)


def test_numba_lp_matches_highs_on_random_problems():
    from scipy.optimize import linprog

    from ejecta.core.thrusters import lp_box

    rng = np.random.default_rng(11)
    for _ in range(300):
        n = int(rng.integers(7, 16))
        A = rng.normal(size=(6, n))
        w = rng.normal(size=6) * rng.choice([0.01, 0.3, 3.0, 30.0])
        c = np.concatenate([rng.uniform(0.5, 1.5, n), [1e4 * n]])
        a = np.hstack([A, w[:, None]])
        ref = linprog(c, A_eq=a, b_eq=w, bounds=[(0, 1)] * (n + 1), method="highs")
        x, status = lp_box(c, a, w, np.ones(n + 1), 1000)
        assert status == 0 and ref.status == 0
        assert c @ x == pytest.approx(ref.fun, rel=1e-8, abs=1e-10)
        np.testing.assert_allclose(a @ x, w, atol=1e-9)
        assert np.all(x >= 0) and np.all(x <= 1)


def test_numba_lp_reports_infeasible():
    from ejecta.core.thrusters import lp_box

    # x1 + x2 = 3 with 0 <= x <= 1 is infeasible.
    A = np.array([[1.0, 1.0]])
    _, status = lp_box(np.ones(2), A, np.array([3.0]), np.ones(2), 100)
    assert status == 1
