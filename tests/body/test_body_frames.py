"""Body rotation, frame transforms and surface queries (invariants on seeded random inputs)."""

import numpy as np
import pytest

from ejecta.body import Body
from ejecta.constants import BENNU
from ejecta.shape import _top_radius


@pytest.fixture(scope="module")
def body():
    return Body.default("bennu")


def test_rotation_period_and_dcm(body):
    period = BENNU.spin_period
    assert body.rotation_angle(period) == pytest.approx(2 * np.pi, rel=1e-14)
    c = body.dcm_NB(np.linspace(0, period, 7))
    assert c.shape == (7, 3, 3)
    np.testing.assert_allclose(
        c @ np.transpose(c, (0, 2, 1)), np.broadcast_to(np.eye(3), c.shape), atol=1e-14
    )
    np.testing.assert_allclose(np.linalg.det(c), 1.0, rtol=1e-14)
    # Positive (counter-clockwise) rotation about +z: x_B at a quarter period is +y_N.
    np.testing.assert_allclose(body.dcm_NB(period / 4) @ [1.0, 0, 0], [0, 1.0, 0], atol=1e-12)


def test_transforms_round_trip_and_transport_theorem(body):
    rng = np.random.default_rng(1)
    t = rng.uniform(0, 1e5, 50)
    r_B = rng.normal(size=(50, 3)) * 300
    v_B = rng.normal(size=(50, 3)) * 0.1
    r_N, v_N = body.to_inertial(t, r_B, v_B)
    r2, v2 = body.to_body_fixed(t, r_N, v_N)
    np.testing.assert_allclose(r2, r_B, atol=1e-10)
    np.testing.assert_allclose(v2, v_B, atol=1e-14)
    # A point fixed on the body moves with v_N = w x r_N.
    r_N0, v_N0 = body.to_inertial(t, r_B, np.zeros(3))
    np.testing.assert_allclose(v_N0, np.cross([0, 0, body.spin_rate], r_N0), atol=1e-15)
    # Finite difference of r_N(t) for a fixed body point equals v_N.
    h = 1e-2
    fd = (body.to_inertial(t + h, r_B) - body.to_inertial(t - h, r_B)) / (2 * h)
    np.testing.assert_allclose(fd, v_N0, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(body.to_inertial(0.0, r_B), r_B)


def test_spin_up_changes_the_angle():
    b = Body(Body.default("bennu").shape, BENNU, spin_accel=BENNU.spin_accel)
    t = 86400.0 * 365
    assert b.rotation_angle(t) - b.spin_rate * t == pytest.approx(0.5 * BENNU.spin_accel * t * t)


def test_surface_point_lat_lon_round_trip(body):
    rng = np.random.default_rng(2)
    lat = np.degrees(np.arcsin(rng.uniform(-1, 1, 200)))
    lon = rng.uniform(-180, 180, 200)
    r, facet, n = body.surface_point(lat, lon)
    la, lo = body.lat_lon(r)
    np.testing.assert_allclose(la, lat, atol=1e-9)
    np.testing.assert_allclose(np.mod(lo - lon + 180, 360) - 180, 0, atol=1e-9)
    assert np.all(facet >= 0) and np.all(facet < body.shape.n_faces)
    # The surface point lies on its facet's plane and the normal points outward.
    v0 = body.shape.vertices[body.shape.faces[facet, 0]]
    np.testing.assert_allclose(np.einsum("ij,ij->i", r - v0, n), 0, atol=1e-8)
    assert np.all(np.einsum("ij,ij->i", r, n) > 0)
    # Inside just below, outside just above.
    assert np.all(body.is_inside(r * 0.999)) and not np.any(body.is_inside(r * 1.001))
    with pytest.raises(ValueError, match="lat_deg"):
        body.surface_point(91.0, 0.0)


def test_is_inside_agrees_with_the_generating_surface(body):
    # The polyhedron is inscribed in the smooth convex top surface it samples: points well inside
    # (radius fraction < 0.97) or outside (> 1.0) of the smooth surface are classified exactly.
    rng = np.random.default_rng(3)
    u = rng.normal(size=(2000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    frac = rng.uniform(0.0, 1.5, 2000)
    semi = np.asarray(BENNU.dimensions) / 2
    p = body.shape.meridian_exponent
    rsurf = _top_radius(u, semi, p)
    pts = u * (frac * rsurf)[:, None]
    inside = body.is_inside(pts)
    sure = (frac < 0.97) | (frac > 1.0)
    np.testing.assert_array_equal(inside[sure], frac[sure] < 0.97)


def test_gravity_model_registry_and_cache(body):
    g = body.gravity_model("point_mass")
    assert body.gravity_model("point_mass") is g
    assert g.mu == body.mu
    with pytest.raises(KeyError, match="unknown gravity model"):
        body.gravity_model("mascons")


def test_obj_frame_choice_keeps_or_moves_the_origin(tmp_path):
    """Issue 18: ``frame="com"`` recentres on the centre of mass (a file point moves by
    ``com_offset``); ``frame="file"`` keeps the file's origin, with the centre of mass off it."""
    base = Body.default("bennu").shape
    shift = np.array([3.0, -2.0, 1.0])
    obj = tmp_path / "shifted.obj"
    lines = [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in (base.vertices + shift) / 1000.0]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in base.faces]
    obj.write_text("\n".join(lines) + "\n")
    com = Body.from_obj(obj, units="km")
    kept = Body.from_obj(obj, units="km", frame="file")
    np.testing.assert_allclose(com.shape.com_offset, shift, atol=1e-6)
    np.testing.assert_allclose(kept.shape.com_offset, 0.0)
    np.testing.assert_allclose(kept.shape.center_of_mass, shift, atol=1e-6)
    np.testing.assert_allclose(kept.shape.vertices, com.shape.vertices + shift, atol=1e-6)
    with pytest.raises(ValueError, match="frame"):
        Body.from_obj(obj, units="km", frame="spice")
