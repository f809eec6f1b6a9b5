"""Beyond Kepler: shooting corrects a Keplerian Lambert transfer in Bennu's real field (slow:
compiles the dynamics room's gravity integrator on first use)."""

import numpy as np
import pytest

pytestmark = pytest.mark.slow


def test_shooting_reaches_r2_where_kepler_misses():
    from ejecta.body import Body
    from ejecta.dynamics import propagate_batch
    from ejecta.guidance.shooting import shoot

    body = Body.default("bennu")
    r1, r2 = np.array([800.0, 0.0, 0.0]), np.array([0.0, 600.0, 100.0])
    res = shoot(body, r1, r2, 5000.0, gravity="fast", tol=1e-3)
    assert res.converged and not res.impact
    assert res.kepler_miss_m > 0.1  # the point-mass answer misses by metres in the real field
    assert res.miss_history[-1] < 1e-3
    fly = propagate_batch(body, r1[None], res.v1[None], 5000.0, gravity="fast")
    assert np.linalg.norm(fly.r_end_N[0] - r2) < 1e-3


def test_kepler_miss_study_small():
    from ejecta.body import Body
    from ejecta.guidance.shooting import kepler_miss_study

    s = kepler_miss_study(Body.default("bennu"), 3, 1)
    assert s["kepler_miss_m"].shape == (3,)
    assert np.all(s["converged"] | s["impact"])
    assert np.all(s["dv_correction_m_s"][s["converged"]] > 0)
