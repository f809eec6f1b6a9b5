"""propagate_batch's DOP853 takes SciPy's steps (issue 20): same initial step, same step control.

``ejecta.core.integrators`` copies SciPy's ``solve_ivp(method="DOP853")`` step control so that
``rtol``/``atol`` mean the same in both. On a smooth field the accepted step times of the two
agree to rounding (amplified where the error estimate itself is at the rounding level: an error
norm of ~1e-8 after the first steps, where steps grow by the maximum factor 10, gives step times
that differ by ~5e-6 relative); before issue 20 the initial step used the exponent 1/9 where SciPy's
``select_initial_step`` uses 1/8 (the error estimator's order 7 + 1), a 31 % larger first step.
"""

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ejecta.dynamics import propagate_batch


def _scipy_steps(mu, y0, t_end, rtol, atol):
    def f(t, y):
        r = y[:3]
        return np.concatenate([y[3:], -mu * r / np.linalg.norm(r) ** 3])

    return solve_ivp(f, (0.0, t_end), y0, method="DOP853", rtol=rtol, atol=atol).t


def _our_step_ends(body, r0, v0, t_end, rtol, atol, k):
    """End time of our k-th accepted step (max_steps = k stops there, with a warning)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = propagate_batch(
            body, [r0], [v0], t_end, gravity="point_mass", rtol=rtol, atol=atol,
            surface=False, escape_radius=1e9, max_steps=k,
        )  # fmt: skip
    return float(res.t_end[0])


@pytest.mark.parametrize("rtol", [1e-10, 1e-6])
def test_accepted_steps_equal_scipys(sphere_body, rtol):
    """An eccentric orbit (periapsis 400 m, apoapsis 1.2 km): our first 6 accepted step times
    are SciPy's to 1e-4 relative (1e-9 for the first four, whose error norms are 0 or tiny:
    factor 10 each), and the step count to the end matches within 1."""
    mu = sphere_body.mu
    r0 = np.array([400.0, 0.0, 0.0])
    v0 = np.array([0.0, np.sqrt(mu * 2.0 * 1200.0 / (400.0 * 1600.0)), 0.0])
    t_end = 3.0 * 3600.0
    atol = rtol * np.array([300.0] * 3 + [0.1] * 3)
    ts = _scipy_steps(mu, np.concatenate([r0, v0]), t_end, rtol, atol)
    ours = [_our_step_ends(sphere_body, r0, v0, t_end, rtol, atol, k) for k in range(1, 7)]
    np.testing.assert_allclose(ours[:4], ts[1:5], rtol=1e-9)
    np.testing.assert_allclose(ours, ts[1:7], rtol=1e-4)
    res = propagate_batch(
        sphere_body, [r0], [v0], t_end, gravity="point_mass", rtol=rtol, atol=atol,
        surface=False, escape_radius=1e9,
    )  # fmt: skip
    assert abs(int(res.n_steps[0]) - (len(ts) - 1)) <= 1
