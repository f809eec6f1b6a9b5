"""Closed-loop intercept (the paper's Figure 9 case) with exact Lambert and the shipped networks."""

import numpy as np

from ejecta.guidance import load_default_surrogate
from ejecta.guidance.closed_loop import (
    lambert_planner,
    monte_carlo,
    paper_case,
    sample_case,
    simulate_intercept,
    summarize_monte_carlo,
    surrogate_planner,
)
from ejecta.plotting.guidance import intercept_figure


def test_exact_lambert_intercepts_and_replans_are_free():
    case = paper_case()
    res = simulate_intercept(**case, planner=lambert_planner(case["mu"]))
    assert res.miss_m < 1e-6
    assert list(res.burn_times) == [0.0, 1250.0, 2500.0, 3750.0]
    # In the two-body world the first burn is the whole manoeuvre.
    assert np.all(np.linalg.norm(res.burns[1:], axis=1) < 1e-9)
    assert res.dv_total_m_s > 0.01


def test_network_guidance_miss_is_set_by_the_last_replan():
    case = paper_case()
    model = load_default_surrogate()
    exact = simulate_intercept(**case, planner=lambert_planner(case["mu"]))
    net = simulate_intercept(**case, planner=surrogate_planner(model))
    assert net.miss_m < 5.0
    assert abs(net.dv_total_m_s - exact.dv_total_m_s) < 0.01
    # Each re-plan cancels the earlier network errors; what is left is the last one's velocity
    # error flown for the remaining time (to first order: |dv_last| * tof_last, within 2x).
    from ejecta.core.kepler import propagate_kepler
    from ejecta.lambert import solve

    r_t, _ = propagate_kepler(case["mu"], case["r_p0"], case["v_p0"], case["t_final"])
    r_last, t_last = net.plan_positions[-1], net.burn_times[-1]
    tof = case["t_final"] - t_last
    dv = np.linalg.norm(
        solve(case["mu"], r_last, r_t, tof)[0]
        - model.predict(r_last[None], r_t[None], np.array([tof]))[0][0]
    )
    assert 0.5 * dv * tof <= net.miss_m <= 2.0 * dv * tof
    fig = intercept_figure(exact, net)
    assert fig.axes


def test_monte_carlo_same_cases_for_both_laws_and_seeded():
    model = load_default_surrogate()
    planners = {"lambert": lambert_planner(4.892), "network": surrogate_planner(model)}
    a = monte_carlo(6, 3, planners)
    b = monte_carlo(6, 3, planners)
    np.testing.assert_array_equal(a["network"]["miss_m"], b["network"]["miss_m"])
    assert np.all(a["lambert"]["miss_m"] < 1e-6)
    assert np.all(a["network"]["miss_m"] > a["lambert"]["miss_m"])
    s = summarize_monte_carlo(a)
    assert s["network"]["n"] == 6 and s["network"]["miss_m_max"] >= s["network"]["miss_m_median"]
    c = sample_case(3, 0)
    assert 650.0 <= np.linalg.norm(c["r_sc0"]) <= 1100.0
