"""Impact, escape and end-time events of propagate_batch on constructed cases."""

from __future__ import annotations

import numpy as np
import pytest

from ejecta.core import surface as S
from ejecta.dynamics import (
    Outcome,
    StartInsideBodyError,
    Status,
    propagate,
    propagate_batch,
    surface_grid,
)


def _ray_facet(verts, faces, u):
    """Brute force: the facet (and radius) where the ray from the origin along u leaves the mesh."""
    hits = []
    for k in range(faces.shape[0]):
        t = S.ray_triangle(0.0, 0.0, 0.0, u[0], u[1], u[2], verts, faces, k)
        if not np.isnan(t) and t > 0:
            hits.append((t, k))
    assert hits, "ray must hit a closed mesh around the origin"
    t, k = max(hits)
    return k, t


def _radial_fall_time(mu, r0, rho):
    """Time to fall from rest at r0 to rho under a point mass (radial Kepler orbit)."""
    x = rho / r0
    return np.sqrt(r0**3 / (2 * mu)) * (np.sqrt(x * (1 - x)) + np.arccos(np.sqrt(x)))


def test_radial_drop_time_and_facet_still_body(still_body):
    """Closed form: a particle released at rest falls radially; t from the radial Kepler orbit."""
    rng = np.random.default_rng(7)
    u = rng.normal(size=(12, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    r0 = rng.uniform(300.0, 900.0, 12)
    res = propagate_batch(still_body, u * r0[:, None], np.zeros((12, 3)), 1e6, gravity="point_mass")
    v, f = still_body.shape.vertices, still_body.shape.faces
    for i in range(12):
        k, rho = _ray_facet(v, f, u[i])
        assert res.outcome[i] == Outcome.IMPACT
        assert res.impact_facet[i] == k
        t_ref = _radial_fall_time(still_body.mu, r0[i], rho)
        assert res.t_end[i] == pytest.approx(t_ref, rel=1e-8)
        assert np.linalg.norm(res.r_end_B[i]) == pytest.approx(rho, abs=1e-6)
    assert np.all(res.status == Status.OK)


def test_radial_drop_on_spinning_body_lands_under_the_rotated_ray(sphere_body):
    """Point mass is spherical, so the fall in N is the same; the body turns underneath."""
    u = np.array([0.48, -0.31, 0.82])
    u /= np.linalg.norm(u)
    r0 = 600.0
    res = propagate_batch(sphere_body, (u * r0)[None], np.zeros((1, 3)), 1e6, gravity="point_mass")
    t = res.t_end[0]
    th = sphere_body.spin_rate * t
    c, s = np.cos(th), np.sin(th)
    u_b = np.array([c * u[0] + s * u[1], -s * u[0] + c * u[1], u[2]])
    k, rho = _ray_facet(sphere_body.shape.vertices, sphere_body.shape.faces, u_b)
    assert res.outcome[0] == Outcome.IMPACT
    assert res.impact_facet[0] == k
    assert t == pytest.approx(_radial_fall_time(sphere_body.mu, r0, rho), rel=1e-8)
    np.testing.assert_allclose(res.r_end_B[0], u_b * rho, atol=1e-6)
    lat = np.degrees(np.arcsin(u_b[2]))
    assert res.impact_lat_deg[0] == pytest.approx(lat, abs=1e-6)


def test_zero_relative_speed_on_surface_lands_immediately(sphere_body):
    """A particle at rest on the rotating surface never leaves it: impact at t0 on its facet."""
    shape = sphere_body.shape
    c = shape.facet_centers[[5, 77, 300]]
    w = np.array([0.0, 0.0, sphere_body.spin_rate])
    v = np.cross(w, c)
    res = propagate_batch(sphere_body, c, v, 3600.0, gravity="point_mass")
    # exactly on the surface or a rounding error above it: it lands at once, where it stands
    assert np.all(res.outcome == Outcome.IMPACT)
    assert np.all(res.t_end < 1e-3)
    np.testing.assert_array_equal(res.impact_facet, [5, 77, 300])
    th = sphere_body.spin_rate * res.t_end
    np.testing.assert_allclose(res.r_end_B[:, 0], c[:, 0], atol=1e-6)
    assert np.all(np.abs(th) < 1e-6)
    # pushed a micrometre below the surface (inside, within surface_tol): lands at t0 exactly
    res2 = propagate_batch(
        sphere_body, c * (1 - 4e-9), v * (1 - 4e-9), 3600.0, gravity="point_mass"
    )
    assert np.all(res2.outcome == Outcome.IMPACT)
    np.testing.assert_array_equal(res2.t_end, 0.0)
    np.testing.assert_array_equal(res2.impact_facet, [5, 77, 300])


def test_outward_launch_leaves_then_lands(sphere_body):
    """A slow launch along the facet normal leaves the surface and re-impacts later."""
    shape = sphere_body.shape
    idx = np.array([10, 200, 640])
    c = shape.facet_centers[idx]
    n = shape.facet_normals[idx]
    w = np.array([0.0, 0.0, sphere_body.spin_rate])
    v = np.cross(w, c) + 0.05 * n
    res = propagate_batch(sphere_body, c, v, 86400.0, gravity="point_mass")
    assert np.all(res.outcome == Outcome.IMPACT)
    assert np.all(res.t_end > 60.0)
    # the landing point lies on its facet's plane
    for i in range(3):
        f = shape.faces[res.impact_facet[i]]
        p0 = shape.vertices[f[0]]
        nn = shape.facet_normals[res.impact_facet[i]]
        assert abs(np.dot(res.r_end_B[i] - p0, nn)) < 1e-6


def test_random_launches_land_on_their_facet(sphere_body):
    """Invariant on seeded launches: every landing point is on (the plane and inside) its facet."""
    rng = np.random.default_rng(2024)
    shape = sphere_body.shape
    n = 60
    idx = rng.integers(0, shape.faces.shape[0], n)
    c = shape.facet_centers[idx]
    nrm = shape.facet_normals[idx]
    tang = np.cross(nrm, rng.normal(size=(n, 3)))
    d = nrm + 0.8 * tang / np.linalg.norm(tang, axis=1)[:, None]
    d /= np.linalg.norm(d, axis=1)[:, None]
    speed = rng.uniform(0.02, 0.12, n)
    v = np.cross([0, 0, sphere_body.spin_rate], c) + speed[:, None] * d
    res = propagate_batch(sphere_body, c, v, 86400.0, gravity="point_mass")
    hit = res.outcome == Outcome.IMPACT
    assert hit.sum() > n // 2
    sg = surface_grid(shape)
    for i in np.flatnonzero(hit):
        k = res.impact_facet[i]
        tri = shape.vertices[shape.faces[k]]
        p = res.r_end_B[i]
        assert abs(np.dot(p - tri[0], shape.facet_normals[k])) < 1e-6
        # barycentric coordinates within the triangle (with a tolerance for edge landings)
        m = np.column_stack([tri[1] - tri[0], tri[2] - tri[0]])
        ab, *_ = np.linalg.lstsq(m, p - tri[0], rcond=None)
        assert ab.min() > -1e-6 and ab.sum() < 1 + 1e-6
        # just before the event the particle is outside, at it the exact test agrees
        assert not S.inside(*(p * (1 + 1e-7)), *sg[:9])
    assert np.all(res.max_radius >= np.linalg.norm(c, axis=1) - 1e-9)


def test_escape_detected_at_escape_radius(sphere_body):
    """Faster than escape speed, radially: ESCAPE when |r| reaches the escape radius."""
    u = np.array([[1.0, 0.0, 0.0], [0.0, 0.6, 0.8]])
    r0 = 300.0 * u
    v_esc = np.sqrt(2 * sphere_body.mu / 300.0)
    v = 1.5 * v_esc * u + np.cross([0, 0, sphere_body.spin_rate], r0)
    res = propagate_batch(sphere_body, r0, v, 1e6, gravity="point_mass", escape_radius=3000.0)
    assert np.all(res.outcome == Outcome.ESCAPE)
    np.testing.assert_allclose(np.linalg.norm(res.r_end_N, axis=1), 3000.0, rtol=1e-6)
    energy = 0.5 * np.sum(res.v_end_N**2, axis=1) - sphere_body.mu / 3000.0
    assert np.all(energy > 0)
    assert np.all(res.impact_facet == -1)


def test_bound_orbit_times_out_with_revolutions(sphere_body):
    """A circular orbit at 800 m: TIMEOUT at t_max, revolutions = t / period."""
    a = 800.0
    vc = np.sqrt(sphere_body.mu / a)
    period = 2 * np.pi * np.sqrt(a**3 / sphere_body.mu)
    res = propagate_batch(
        sphere_body, [[a, 0, 0]], [[0, vc, 0]], 2.5 * period, gravity="point_mass"
    )
    assert res.outcome[0] == Outcome.TIMEOUT
    assert res.t_end[0] == pytest.approx(2.5 * period)
    assert res.revolutions[0] == pytest.approx(2.5, rel=1e-6)
    assert res.max_radius[0] == pytest.approx(a, rel=1e-8)
    np.testing.assert_allclose(res.r_end_N[0], [-a, 0, 0], atol=1e-4)


def test_output_times_and_valid_mask(sphere_body):
    """Stored states match propagate(); after the impact they are masked out."""
    r0 = np.array([[400.0, 0.0, 0.0], [900.0, 0.0, 0.0]])
    v0 = np.array([[0.0, 0.0, 0.0], [0.0, np.sqrt(sphere_body.mu / 900.0), 0.0]])
    times = np.linspace(0.0, 6000.0, 13)
    res = propagate_batch(sphere_body, r0, v0, 6000.0, gravity="point_mass", output_times=times)
    assert res.outcome[0] == Outcome.IMPACT
    after = times > res.t_end[0]
    np.testing.assert_array_equal(res.valid[0], ~after)
    assert res.valid[1].all()
    states = propagate(sphere_body, r0[1], v0[1], times, gravity="point_mass")
    np.testing.assert_allclose(res.states[1], states, rtol=0, atol=1e-6)
    np.testing.assert_allclose(res.trajectories[1], states[:, :3], atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(states[:, :3], axis=1), 900.0, rtol=1e-9)


def test_batch_equals_single_and_thread_count(sphere_body):
    """Particles are independent: same numbers alone or in a batch, on 1 or 2 threads."""
    rng = np.random.default_rng(3)
    n = 16
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    r0 = 260.0 * u
    v0 = np.cross([0, 0, sphere_body.spin_rate], r0) + rng.uniform(0.05, 0.25, (n, 1)) * u
    a = propagate_batch(sphere_body, r0, v0, 40000.0, gravity="point_mass", threads=1)
    b = propagate_batch(sphere_body, r0, v0, 40000.0, gravity="point_mass", threads=2)
    np.testing.assert_array_equal(a.outcome, b.outcome)
    np.testing.assert_array_equal(a.t_end, b.t_end)
    one = propagate_batch(sphere_body, r0[5:6], v0[5:6], 40000.0, gravity="point_mass")
    assert one.t_end[0] == a.t_end[5]
    np.testing.assert_array_equal(one.r_end_N[0], a.r_end_N[5])


def test_per_particle_t0_and_t_max(sphere_body):
    """t0 and t_max may differ per particle; t_max is an absolute time."""
    a = 900.0
    vc = np.sqrt(sphere_body.mu / a)
    r0 = np.array([[a, 0, 0], [a, 0, 0]])
    v0 = np.array([[0, vc, 0], [0, vc, 0]])
    res = propagate_batch(
        sphere_body, r0, v0, [1000.0, 3000.0], gravity="point_mass", t0=[0.0, 2000.0]
    )
    np.testing.assert_allclose(res.t_end, [1000.0, 3000.0])
    np.testing.assert_allclose(res.r_end_N[0], res.r_end_N[1], atol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"t_max": 0.0}, "t_max must be > t0"),
        ({"t_max": -5.0}, "t_max must be > t0"),
        ({"t_max": [1.0, 2.0, 3.0]}, "t_max must be a scalar or have shape"),
        ({"r0_N": np.zeros((2, 2))}, "r0_N must have shape"),
        ({"v0_N": np.zeros((3, 3))}, "v0_N must have the shape"),
        ({"r0_N": [[np.nan, 0, 400.0], [0, 0, 400.0]]}, "finite"),
        ({"rtol": 0.0}, "rtol must lie in"),
        ({"rtol": 0.1}, "rtol must lie in"),
        ({"frame": "ecliptic"}, "frame must be"),
        ({"escape_radius": 100.0}, "escape_radius must exceed"),
        ({"output_times": [3.0, 1.0]}, "output_times must be sorted"),
        ({"r0_N": [[0, 0, 0.0], [0, 0, 400.0]]}, "body centre"),
        ({"r0_N": [[100.0, 0, 0], [0, 0, 400.0]]}, "inside the body"),
        ({"srp": {"diameter": -1.0, "density": 1000.0}}, "srp.diameter"),
        ({"gravity": 3}, "gravity must be"),
    ],
)
def test_bad_inputs_raise(sphere_body, kwargs, match):
    args = {
        "r0_N": np.array([[0.0, 0.0, 400.0], [0.0, 400.0, 0.0]]),
        "v0_N": np.zeros((2, 3)),
        "t_max": 100.0,
        "gravity": "point_mass",
    }
    args.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=match):
        propagate_batch(sphere_body, **args)


def test_start_inside_the_body_has_its_own_type(sphere_body):
    """Callers catch StartInsideBodyError (a ValueError) instead of matching the message."""
    with pytest.raises(StartInsideBodyError, match=r"particles \[0\]") as info:
        propagate_batch(
            sphere_body,
            r0_N=np.array([[100.0, 0.0, 0.0], [0.0, 0.0, 400.0]]),
            v0_N=np.zeros((2, 3)),
            t_max=100.0,
            gravity="point_mass",
        )
    assert isinstance(info.value, ValueError)


def test_propagate_with_events_raises_on_impact(sphere_body):
    """propagate() ignores the surface by default; with events=True an impact is an error."""
    times = np.linspace(0.0, 4000.0, 41)
    r0, v0 = [400.0, 0, 0], [0, 0.03, 0]  # periapsis ~40 m: deep below the surface
    states = propagate(sphere_body, r0, v0, times, gravity="point_mass")
    assert states.shape == (41, 6)
    assert np.linalg.norm(states[:, :3], axis=1).min() < 200.0  # flew through the surface
    h = np.cross(states[:, :3], states[:, 3:])
    np.testing.assert_allclose(h, np.cross(r0, v0)[None].repeat(41, 0), atol=1e-8)
    with pytest.raises(ValueError, match="IMPACT"):
        propagate(sphere_body, r0, v0, times, gravity="point_mass", events=True)
    with pytest.raises(ValueError, match="shape"):
        propagate(sphere_body, [400.0, 0], [0, 0, 0], times, gravity="point_mass")


def test_step_budget_exhaustion_warns(sphere_body):
    """A particle that runs out of steps is flagged (status and a warning), never silently."""
    r0 = [[900.0, 0.0, 0.0]]
    v0 = [[0.0, np.sqrt(sphere_body.mu / 900.0), 0.0]]
    with pytest.warns(RuntimeWarning, match="MAX_STEPS"):
        res = propagate_batch(sphere_body, r0, v0, 86400.0, gravity="point_mass", max_steps=3)
    assert res.status[0] == Status.MAX_STEPS
    assert res.n_steps[0] == 3
    assert res.t_end[0] < 86400.0


def test_radial_drop_on_real_v20_shape(v20_obj_path):
    """On the real 12,288-facet v20 Bennu (point-mass field, spinning): facet and time exact."""
    from ejecta.body import Body

    body = Body.from_obj(v20_obj_path, units="km", density=1190.0)
    rng = np.random.default_rng(20)
    u = rng.normal(size=(4, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    r0 = 500.0
    res = propagate_batch(body, u * r0, np.zeros((4, 3)), 1e6, gravity="point_mass")
    verts = np.asarray(body.shape.vertices, float)
    faces = np.asarray(body.shape.faces, np.int64)
    for i in range(4):
        th = body.spin_rate * res.t_end[i] + 0.5 * body.spin_accel * res.t_end[i] ** 2
        c, s = np.cos(th), np.sin(th)
        u_b = np.array([c * u[i, 0] + s * u[i, 1], -s * u[i, 0] + c * u[i, 1], u[i, 2]])
        k, rho = _ray_facet(verts, faces, u_b)
        assert res.outcome[i] == Outcome.IMPACT
        assert res.impact_facet[i] == k
        assert res.t_end[i] == pytest.approx(_radial_fall_time(body.mu, r0, rho), rel=1e-8)
