"""Spherical harmonics from the shape: published Bennu values, closed forms, exterior field."""

import numpy as np
import pytest

from ejecta.body import Body
from ejecta.gravity import HarmonicsGravity
from ejecta.shape import Shape


@pytest.fixture(scope="module")
def body():
    return Body.default("bennu")


def _sphere_points(rng, n, r):
    u = rng.normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1)[:, None] * r


def test_v20_degree_two_matches_published(v20_obj_path):
    # REFERENCES.md section 1 (constant density, v20, R_ref 245 m, normalised):
    # C20 -0.0259, C22 +0.0048, S22 -0.0009.
    shape = Shape.from_obj(v20_obj_path, units="km", density=1190.0)
    h = HarmonicsGravity(shape, degree=2, r_ref=245.0)
    assert h.C_bar[2, 0] == pytest.approx(-0.0259, abs=1e-4)
    assert h.C_bar[2, 2] == pytest.approx(0.0048, abs=1e-4)
    assert h.S_bar[2, 2] == pytest.approx(-0.0009, abs=1e-4)
    np.testing.assert_allclose([h.C[1, 0], h.C[1, 1], h.S[1, 1]], 0.0, atol=1e-12)


def test_degree_two_equals_second_moments(body):
    # Closed form (MacCullagh): C20 = (Szz - (Sxx + Syy)/2)/(V R^2), C21 = Sxz/(V R^2),
    # S21 = Syz/(V R^2), C22 = (Sxx - Syy)/(4 V R^2), S22 = Sxy/(2 V R^2); S = second moment.
    rng = np.random.default_rng(20)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    shape = Shape(body.shape.vertices @ q.T, body.shape.faces, body.density)  # tilted: all terms
    h = HarmonicsGravity(shape, degree=3, r_ref=250.0)
    s = shape.second_moment
    k = shape.volume * 250.0**2
    expected = [
        (s[2, 2] - 0.5 * (s[0, 0] + s[1, 1])) / k,
        s[0, 2] / k,
        s[1, 2] / k,
        (s[0, 0] - s[1, 1]) / (4 * k),
        s[0, 1] / (2 * k),
    ]
    got = [h.C[2, 0], h.C[2, 1], h.S[2, 1], h.C[2, 2], h.S[2, 2]]
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-14)


def test_rotation_about_pole_shifts_order_m_phase(body):
    # Rotating the body by alpha about z multiplies C_nm + i S_nm by exp(i m alpha).
    alpha = 0.7
    c, s = np.cos(alpha), np.sin(alpha)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    h0 = HarmonicsGravity(body.shape, degree=6)
    rot = Shape(body.shape.vertices @ rz.T, body.shape.faces, body.density)
    h1 = HarmonicsGravity(rot, degree=6, r_ref=h0.r_ref)
    m = np.arange(7)[None, :]
    z0 = (h0.C + 1j * h0.S) * np.exp(1j * m * alpha)
    np.testing.assert_allclose(h1.C + 1j * h1.S, z0, atol=1e-12)


def test_exterior_field_converges_to_polyhedron(body):
    rng = np.random.default_rng(21)
    poly = body.gravity_model("polyhedron")
    h = body.gravity_model("harmonics", degree=12)
    p = _sphere_points(rng, 200, 2.0 * body.shape.max_radius)
    a, u = h.acceleration_potential(p)
    a0, u0 = poly.acceleration_potential(p)
    assert np.max(np.linalg.norm(a - a0, axis=1) / np.linalg.norm(a0, axis=1)) < 1e-6
    np.testing.assert_allclose(u, u0, rtol=1e-7)
    # The error falls with degree (geometric convergence outside the Brillouin sphere).
    p = _sphere_points(rng, 200, 1.3 * body.shape.max_radius)
    a0 = poly.acceleration(p)
    errs = [
        np.max(np.linalg.norm(HarmonicsGravity(body.shape, d).acceleration(p) - a0, axis=1)
               / np.linalg.norm(a0, axis=1))
        for d in (2, 6, 12)
    ]  # fmt: skip
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 3e-4  # 1.8e-4 measured: a top shape converges slowly near its ridge


def test_acceleration_is_gradient_of_potential(body):
    h = body.gravity_model("harmonics", degree=12)
    rng = np.random.default_rng(22)
    p = _sphere_points(rng, 20, 1.5 * body.shape.max_radius)
    step = 1e-2
    fd = np.stack(
        [(h.potential(p + step * e) - h.potential(p - step * e)) / (2 * step) for e in np.eye(3)],
        axis=1,
    )
    np.testing.assert_allclose(h.acceleration(p), fd, rtol=1e-6, atol=1e-13)


def test_inside_brillouin_sphere_is_rejected(body):
    h = body.gravity_model("harmonics", degree=4)
    with pytest.raises(ValueError, match="Brillouin"):
        h.acceleration([[100.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="degree"):
        HarmonicsGravity(body.shape, degree=-1)
