"""Thermal emission of the body and the SRP shadow: closed-form limits, the interpolated kernel
against the quadrature on seeded random points, and the integrator against SciPy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ejecta import ephemeris as E
from ejecta.constants import BENNU
from ejecta.constants._body import AU, GM_SUN
from ejecta.core import perturbations as P
from ejecta.core.thermal_emission import flux_quadrature, thermal_table
from ejecta.dynamics import SolarRadiationPressure, ThermalEmission, eom, propagate_batch


def _lambert_phase(a: float) -> float:
    return (math.sin(a) + (math.pi - a) * math.cos(a)) / math.pi


@pytest.mark.parametrize("x", [0.05, 0.3, 0.7, 0.95, 1.0])
def test_uniform_sphere_flux_is_inverse_square(x):
    """A uniformly emitting Lambertian sphere: F = M R^2 / r^2, radial (any c)."""
    g_r, g_t = flux_quadrature(x, np.array([-0.7, 0.0, 0.4]), exitance="uniform")
    np.testing.assert_allclose(g_r, 1.0, rtol=1e-10)
    np.testing.assert_allclose(g_t, 0.0, atol=1e-12)


@pytest.mark.parametrize("c", [1.0, 0.5, 0.0, -0.5])
def test_far_field_is_the_lambert_sphere(c):
    """Far away the cos z exitance radiates like a Lambert sphere: G_r = 2/3 Phi_L(alpha)."""
    g_r, g_t = flux_quadrature(0.0, c)
    assert float(g_r) == pytest.approx(2.0 / 3.0 * _lambert_phase(math.acos(c)), abs=1e-3)
    assert abs(float(g_t)) < 1e-3


@pytest.mark.parametrize("c", [1.0, 0.6, 0.2, -0.3])
def test_on_the_surface_it_is_the_local_plane(c):
    """At x = 1 the particle sees an infinite plane of exitance max(0, c), along the normal."""
    g_r, g_t = flux_quadrature(1.0, c)
    assert float(g_r) == pytest.approx(max(0.0, c), abs=1e-9)
    assert abs(float(g_t)) < 1e-9


def test_terminator_flux_pushes_away_from_the_sun():
    """Above the terminator (c = 0) the hot side is sunward: the push has a negative G_t."""
    g_r, g_t = flux_quadrature(0.8, 0.0)
    assert g_r > 0 and g_t < 0


def test_kernel_matches_quadrature_on_random_points():
    """Bilinear table vs the quadrature at 200 seeded random (x, c): within 5e-3 of M_ss (the
    largest errors sit at the terminator close to the surface, where G has a kink)."""
    pert = P.pert_vector(GM_SUN, 1.0, 245.0, 0.0, thermal_table())
    rng = np.random.default_rng(11)
    rs = np.array([0.0, 1.1 * AU, 0.0])
    s = rs / np.linalg.norm(rs)
    worst = 0.0
    for _ in range(200):
        x, c = rng.uniform(0.02, 1.0), rng.uniform(-1.0, 1.0)
        # a random direction with r_hat . s = c
        e = rng.normal(size=3)
        e -= (e @ s) * s
        e /= np.linalg.norm(e)
        r_hat = c * s + math.sqrt(1 - c * c) * e
        out = np.zeros(3)
        P.add_thermal(245.0 / x * r_hat, rs, 1.0, AU, pert, out)
        g_r, g_t = flux_quadrature(x, c)
        t_hat = s - c * r_hat
        t_hat /= np.linalg.norm(t_hat)
        ref = (AU / np.linalg.norm(rs)) ** 2 * x * x * (g_r * r_hat + g_t * t_hat)
        worst = max(worst, np.abs(out - ref).max() / ((AU / np.linalg.norm(rs)) ** 2 * x * x))
    assert worst < 5e-3


def test_kernel_magnitude_at_the_subsolar_point():
    """On the subsolar surface a_th = eta k (AU/d)^2, outwards (radial)."""
    eta, k = 0.984, 4e-7
    pert = P.pert_vector(GM_SUN, eta, 245.0, 0.0, thermal_table())
    rs = np.array([0.9 * AU, 0.0, 0.0])
    out = np.zeros(3)
    P.add_thermal(np.array([245.0, 0.0, 0.0]), rs, k, AU, pert, out)
    np.testing.assert_allclose(out, [eta * k / 0.81, 0.0, 0.0], rtol=1e-12, atol=1e-22)
    # below the sphere (on a real surface bump) x is held at 1: the same value
    out2 = np.zeros(3)
    P.add_thermal(np.array([230.0, 0.0, 0.0]), rs, k, AU, pert, out2)
    np.testing.assert_allclose(out2, out, rtol=1e-12)


def test_shadow_geometry():
    rs = np.array([AU, 0.0, 0.0])
    assert P.in_shadow(np.array([-300.0, 100.0, 0.0]), rs, 245.0)
    assert not P.in_shadow(np.array([-300.0, 250.0, 0.0]), rs, 245.0)  # beside the cylinder
    assert not P.in_shadow(np.array([300.0, 0.0, 0.0]), rs, 245.0)  # sunward side
    assert not P.in_shadow(np.array([-5000.0, 0.0, 240.0]), rs, 239.0)  # just outside


def test_thermal_emission_parameters():
    eta, radius = ThermalEmission().pert_terms(type("B", (), {"constants": BENNU})(), 1.0)
    assert eta == pytest.approx(1.0 - 0.016) and radius == BENNU.radius_vol_eq
    with pytest.raises(ValueError, match="bond_albedo"):
        ThermalEmission(bond_albedo=1.2).pert_terms(type("B", (), {"constants": BENNU})(), 1.0)
    with pytest.raises(ValueError, match="q_ir"):
        ThermalEmission(q_ir=-1.0).pert_terms(type("B", (), {"constants": BENNU})(), 1.0)


def test_thermal_needs_srp(sphere_body):
    with pytest.raises(ValueError, match="needs srp"):
        propagate_batch(
            sphere_body, [[300.0, 0, 0]], [[0, 0.1, 0]], 100.0, gravity="point_mass", thermal=True
        )


def test_integrator_with_thermal_and_shadow_matches_scipy(sphere_body):
    """A 2 mm particle on a low orbit through the shadow, SRP + thermal on: numba DOP853 and
    SciPy's DOP853 on the plain-Python equations agree; thermal and the shadow both matter."""
    rs = E.sun_state_n(BENNU, 0.0)[0][0]
    s = rs / np.linalg.norm(rs)
    # circular orbit at 320 m in the plane containing the Sun line
    e = np.cross(s, [0.0, 0.0, 1.0])
    e /= np.linalg.norm(e)
    r0 = 320.0 * s
    v0 = math.sqrt(sphere_body.mu / 320.0) * np.cross(e, s)
    srp = SolarRadiationPressure(diameter=0.002, density=2000.0)
    t1 = 6 * 3600.0
    # events off: the comparison is of the equations (SciPy has no surface)
    kw = {"gravity": "point_mass", "rtol": 1e-11, "srp": srp, "surface": False,
          "escape_radius": np.inf}  # fmt: skip
    a = propagate_batch(sphere_body, r0[None], v0[None], t1, thermal=True, **kw)
    f = eom(sphere_body, "point_mass", srp=srp, thermal=ThermalEmission())
    sol = solve_ivp(f, (0, t1), np.concatenate([r0, v0]), method="DOP853", rtol=1e-11,
                    atol=a.info["atol"])  # fmt: skip
    np.testing.assert_allclose(a.r_end_N[0], sol.y[:3, -1], atol=1e-3)
    no_th = propagate_batch(sphere_body, r0[None], v0[None], t1, **kw)
    no_sh = propagate_batch(
        sphere_body, r0[None], v0[None], t1, thermal=True,
        **{**kw, "srp": SolarRadiationPressure(diameter=0.002, density=2000.0, shadow=False)},
    )  # fmt: skip
    assert np.linalg.norm(a.r_end_N[0] - no_th.r_end_N[0]) > 1.0
    assert np.linalg.norm(a.r_end_N[0] - no_sh.r_end_N[0]) > 1.0
    assert a.info["thermal"] and a.info["srp_shadow"] and not no_sh.info["srp_shadow"]
