"""Line-of-sight frame and measurement models: the paper's T_los sign error, Jacobians vs finite
differences, the R_los form and the noise model."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ejecta.nav import los_frame, measurement_model, paper_t_los, simulate_los

unit = (
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
    .map(np.array)
    .filter(lambda v: np.linalg.norm(v) > 0.1)
)


@settings(max_examples=50, deadline=None)
@given(unit)
def test_los_frame_first_row_is_the_line_of_sight(v):
    u = v / np.linalg.norm(v)
    T = los_frame(u)
    np.testing.assert_allclose(T[0], u, atol=1e-12)
    np.testing.assert_allclose(T @ T.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(T) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(T @ u, [1.0, 0.0, 0.0], atol=1e-12)


def test_paper_t_los_has_the_sign_error_documented_in_references():
    # REFERENCES.md section 4: eq. 15's first row has -sin(theta) where the LOS has +sin(theta)
    psi, theta = 0.3, 0.4
    u = np.array([np.cos(psi) * np.cos(theta), np.sin(psi) * np.cos(theta), np.sin(theta)])
    Tp = paper_t_los(psi, theta)
    assert Tp[0] @ u < 1.0 - 1e-3  # the paper's first axis is not the line of sight
    T = los_frame(u)
    # ours differs from the paper's exactly in the sign of sin(theta) (rows 1 and 3)
    np.testing.assert_allclose(T[0], Tp[0] * [1, 1, -1], atol=1e-14)
    np.testing.assert_allclose(T[2], -Tp[2] * [1, 1, -1], atol=1e-14)
    np.testing.assert_allclose(T[1], Tp[1], atol=1e-14)


@pytest.mark.parametrize("form", ["los3", "tangent"])
@pytest.mark.parametrize("use_bennu", [False, True])
def test_jacobian_matches_finite_differences(form, use_bennu):
    rng = np.random.default_rng(5)
    for _ in range(5):
        r_s = rng.normal(size=3) * 500 + [800, 0, 0]
        r_p = rng.normal(size=3) * 300
        # the tangent axes are held fixed, as in the filter's update
        _, H, _ = measurement_model(r_s, r_p, form=form, use_bennu=use_bennu)
        E = np.zeros((4, 3))
        E[0:2] = los_frame(r_p - r_s)[1:]
        E[2:4] = los_frame(-r_s)[1:]
        x = np.zeros(12)
        x[0:3], x[6:9] = r_s, r_p
        Hn = np.zeros_like(H)
        d = 1e-3
        for j in range(12):
            xp, xm = x.copy(), x.copy()
            xp[j] += d
            xm[j] -= d
            hp = measurement_model(xp[0:3], xp[6:9], form=form, use_bennu=use_bennu, axes=E)[0]
            hm = measurement_model(xm[0:3], xm[6:9], form=form, use_bennu=use_bennu, axes=E)[0]
            Hn[:, j] = (hp - hm) / (2 * d)
        np.testing.assert_allclose(H, Hn, rtol=1e-6, atol=1e-11)


def test_paper_r_form_is_one_along_the_los_and_eps2_across():
    eps = 2e-4
    r_s, r_p = np.array([800.0, 10.0, -30.0]), np.array([100.0, 200.0, 170.0])
    h, _, R = measurement_model(r_s, r_p, form="los3", eps=eps)
    u = (r_p - r_s) / np.linalg.norm(r_p - r_s)
    np.testing.assert_allclose(h, u, atol=1e-15)
    np.testing.assert_allclose(R @ u, u, atol=1e-15)
    T = los_frame(u)
    for t in T[1:]:
        np.testing.assert_allclose(R @ t, eps**2 * t, atol=1e-15)
    np.testing.assert_allclose(np.linalg.eigvalsh(R), [eps**2, eps**2, 1.0], atol=1e-15)


def test_simulated_noise_has_the_requested_angular_spread():
    rng = np.random.default_rng(11)
    T = 20000
    r_s = np.tile([800.0, 0.0, 0.0], (T, 1))
    r_p = np.tile([0.0, 300.0, 200.0], (T, 1))
    eps = 1e-4
    z_p, z_b = simulate_los(r_s, r_p, eps, rng)
    assert np.allclose(np.linalg.norm(z_p, axis=1), 1.0)
    Tm = los_frame(r_p[0] - r_s[0])
    tang = z_p @ Tm[1:].T
    assert np.std(tang[:, 0]) == pytest.approx(eps, rel=0.03)
    assert np.std(tang[:, 1]) == pytest.approx(eps, rel=0.03)
    assert abs(np.mean(tang[:, 0])) < 5 * eps / np.sqrt(T)
    np.testing.assert_allclose(z_b.mean(0), [-1, 0, 0], atol=1e-5)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="form"):
        measurement_model(np.ones(3), np.zeros(3), form="angles")
    with pytest.raises(ValueError, match="non-zero"):
        los_frame(np.zeros(3))
    with pytest.raises(ValueError, match="eps"):
        simulate_los(np.ones((2, 3)), np.zeros((2, 3)), -1.0, np.random.default_rng(0))
