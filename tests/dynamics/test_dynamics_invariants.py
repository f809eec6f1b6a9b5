"""Invariants: Jacobi integral, frame equivalence, agreement with SciPy, exact inside test."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ejecta.core import surface as S
from ejecta.dynamics import Outcome, eom, is_inside, jacobi_constant, propagate_batch, surface_grid
from ejecta.gravity import GRAVITY_MODELS

DAY = 86400.0


def _to_body(t, states_n, w):
    """Inertial states (T, 6) at times t -> body-fixed position and velocity relative to B."""
    th = w * t
    c, s = np.cos(th), np.sin(th)
    r, v = states_n[:, :3], states_n[:, 3:]
    rb = np.stack([c * r[:, 0] + s * r[:, 1], -s * r[:, 0] + c * r[:, 1], r[:, 2]], axis=1)
    vb = np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1], v[:, 2]], axis=1)
    vb[:, 0] += w * rb[:, 1]
    vb[:, 1] -= w * rb[:, 0]
    return rb, vb


def _jacobi_drift(body, gravity, r0, v0, frame, rtol=1e-12, surface=True):
    # J is a small difference of larger terms (|v_B|^2/2 ~ w^2 rho^2/2 ~ 20 |J| at 1 km), so a
    # 1e-9 relative budget on J needs rtol below 1e-10 (at 1e-10 the drift reaches ~1e-9).
    times = np.linspace(0.0, DAY, 97)
    res = propagate_batch(
        body,
        r0,
        v0,
        DAY,
        gravity=gravity,
        output_times=times,
        frame=frame,
        spin_accel=0.0,
        rtol=rtol,
        surface=surface,
    )
    assert np.all(res.outcome == Outcome.TIMEOUT)
    model = body.gravity_model(gravity) if isinstance(gravity, str) else gravity
    drift = []
    for i in range(r0.shape[0]):
        rb, vb = _to_body(times, res.states[i], body.spin_rate)
        j = jacobi_constant(model, rb, vb, body.spin_rate)
        drift.append(np.max(np.abs(j - j[0])) / abs(j[0]))
    return np.array(drift)


def _orbits(mu, radii, seed):
    """Seeded, mildly eccentric inclined orbits at the given radii (inertial states)."""
    rng = np.random.default_rng(seed)
    out_r, out_v = [], []
    for a in radii:
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        h = np.cross(u, rng.normal(size=3))
        h /= np.linalg.norm(h)
        t = np.cross(h, u)
        out_r.append(a * u)
        out_v.append(np.sqrt(mu / a) * rng.uniform(0.92, 1.02) * t)
    return np.array(out_r), np.array(out_v)


@pytest.mark.parametrize("frame", ["rotating", "inertial"])
def test_jacobi_conserved_point_mass(sphere_body, frame):
    """Scheeres 2012 Eq. 4.8: J is constant in the uniformly rotating frame (24 h, 1e-9)."""
    r0, v0 = _orbits(sphere_body.mu, [700.0, 1000.0, 1500.0], seed=11)
    drift = _jacobi_drift(sphere_body, "point_mass", r0, v0, frame)
    assert np.all(drift < 1e-9), drift


@pytest.mark.parametrize("gravity", ["polyhedron", "harmonics", "fast"])
def test_jacobi_conserved_body_models(gravity):
    """Same on the default Bennu's conservative body-fixed fields, outside the Brillouin sphere."""
    if gravity not in GRAVITY_MODELS:
        pytest.skip(f"gravity model {gravity!r} not registered yet")
    from ejecta.body import Body

    body = Body.default("bennu")
    if gravity == "fast":
        # A coarse grid (quick to precompute, the gravity room's test settings) and an orbit
        # through the grid and blend regions (1.1-1.4 R_B), ignoring the surface. The spline
        # field is only C2, so DOP853's error estimate is optimistic across knots: the drift is
        # ~3e-8 at rtol 1e-10 and ~3e-9 at 1e-12 (measured, rotating frame), hence 1e-13.
        rb = body.shape.max_radius
        model = body.gravity_model(
            "fast", spacing=rb / 16, degree=12, node_degree=16, r_in=1.3, r_out=1.4,
            poly_radius=1.2, exact_below=0.0,
        )  # fmt: skip
        a = 1.2 * rb
        r0 = np.array([[a, 0.0, 0.0]])
        v0 = np.sqrt(body.mu / a) * np.array([[0.0, 0.6, 0.8]])
        drift = _jacobi_drift(body, model, r0, v0, "rotating", rtol=1e-13, surface=False)
    else:
        r0, v0 = _orbits(body.mu, [1000.0, 1400.0], seed=5)
        drift = _jacobi_drift(body, gravity, r0, v0, "rotating")
    assert np.all(drift < 1e-9), drift


def test_inertial_and_rotating_frames_agree():
    """The two equation sets give the same trajectory (polyhedron, 24 h)."""
    from ejecta.body import Body

    body = Body.default("bennu")
    r0, v0 = _orbits(body.mu, [900.0, 1300.0], seed=8)
    kw = {"gravity": "polyhedron", "rtol": 1e-11, "spin_accel": 0.0}
    a = propagate_batch(body, r0, v0, DAY, frame="inertial", **kw)
    b = propagate_batch(body, r0, v0, DAY, frame="rotating", **kw)
    np.testing.assert_array_equal(a.outcome, b.outcome)
    np.testing.assert_allclose(a.r_end_N, b.r_end_N, rtol=0, atol=1e-5)
    np.testing.assert_allclose(a.v_end_N, b.v_end_N, rtol=0, atol=1e-9)


def test_agrees_with_scipy_dop853(sphere_body):
    """Same field, same tolerance: numba DOP853 and SciPy's DOP853 agree (both frames)."""
    r0, v0 = _orbits(sphere_body.mu, [800.0, 1200.0], seed=2)
    t_end = 0.25 * DAY
    for frame in ("inertial", "rotating"):
        res = propagate_batch(sphere_body, r0, v0, t_end, gravity="point_mass", frame=frame)
        f = eom(sphere_body, "point_mass", frame=frame, spin_accel=0.0)
        atol = res.info["atol"]
        for i in range(2):
            y0 = np.concatenate([r0[i], v0[i]])
            if frame == "rotating":
                y0[3] += sphere_body.spin_rate * y0[1]
                y0[4] -= sphere_body.spin_rate * y0[0]
            sol = solve_ivp(f, (0, t_end), y0, method="DOP853", rtol=1e-10, atol=atol)
            if frame == "rotating":
                rb = sol.y[:3, -1]
                th = sphere_body.spin_rate * t_end
                c, s = np.cos(th), np.sin(th)
                rn = np.array([c * rb[0] - s * rb[1], s * rb[0] + c * rb[1], rb[2]])
            else:
                rn = sol.y[:3, -1]
            np.testing.assert_allclose(res.r_end_N[i], rn, atol=1e-4)


def test_energy_conserved_inertial_point_mass(sphere_body):
    """Kepler energy is conserved over 24 h in the inertial frame (invariant)."""
    r0, v0 = _orbits(sphere_body.mu, [600.0, 2000.0], seed=4)
    res = propagate_batch(sphere_body, r0, v0, DAY, gravity="point_mass")
    e0 = 0.5 * np.sum(v0**2, 1) - sphere_body.mu / np.linalg.norm(r0, axis=1)
    e1 = 0.5 * np.sum(res.v_end_N**2, 1) - sphere_body.mu / np.linalg.norm(res.r_end_N, axis=1)
    np.testing.assert_allclose(e1, e0, rtol=1e-10)


@pytest.mark.parametrize("which", ["icosphere", "default_bennu", "v20"])
def test_grid_inside_test_matches_brute_force(sphere_body, which, request):
    """The grid-accelerated parity test equals a brute-force parity test on random points."""
    from ejecta.body import Body

    if which == "icosphere":
        shape = sphere_body.shape
    elif which == "default_bennu":
        shape = Body.default("bennu").shape
    else:
        path = request.getfixturevalue("v20_obj_path")
        shape = Body.from_obj(path, units="km", density=1190.0).shape
    rng = np.random.default_rng(99)
    u = rng.normal(size=(3000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    rmax = float(np.linalg.norm(shape.vertices, axis=1).max())
    p = u * rng.uniform(0.6, 1.05, (3000, 1)) * rmax
    fast = is_inside(shape, p)
    ref = S.inside_bruteforce(
        p, np.asarray(shape.vertices, float), np.asarray(shape.faces, np.int64)
    )
    np.testing.assert_array_equal(fast, ref)
    assert 0.1 < fast.mean() < 0.9
    # the clearance bound never exceeds the true distance to a vertex of the mesh
    sg = surface_grid(shape)
    out = p[~fast]
    d_vert = np.min(np.linalg.norm(out[:200, None, :] - shape.vertices[None], axis=2), axis=1)
    lb = np.array([S.clearance(*q, sg[2], sg[3], sg[9], sg[8], sg[10]) for q in out[:200]])
    assert np.all(lb <= d_vert + 1e-9)
