"""Exact polyhedron gravity (Werner & Scheeres 1997): reference cases and invariants."""

import numpy as np
import pytest

from ejecta.body import Body
from ejecta.constants import BENNU, G
from ejecta.gravity import PolyhedronGravity
from ejecta.shape import Shape

BOX_V = np.array(
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
    dtype=float,
)
BOX_F = np.array(
    [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
     [2, 3, 7], [2, 7, 6], [1, 2, 6], [1, 6, 5], [0, 4, 7], [0, 7, 3]]
)  # fmt: skip


def prism_potential(p, half, rho):
    """Potential (U > 0) of a homogeneous rectangular prism centred at the origin.

    Closed form of Nagy, Papp & Benedek (2000), J. Geodesy 74:552, eq. (8), valid inside and
    outside: U = G rho |||x y ln(z + r) + y z ln(x + r) + z x ln(y + r)
                 - x^2/2 atan(y z / (x r)) - y^2/2 atan(z x / (y r)) - z^2/2 atan(x y / (z r))|||.
    """
    out = np.zeros(len(p))
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                x = sx * half[0] - p[:, 0]
                y = sy * half[1] - p[:, 1]
                z = sz * half[2] - p[:, 2]
                r = np.sqrt(x * x + y * y + z * z)
                f = (
                    x * y * np.log(z + r)
                    + y * z * np.log(x + r)
                    + z * x * np.log(y + r)
                    - 0.5 * x * x * np.arctan(y * z / (x * r))
                    - 0.5 * y * y * np.arctan(z * x / (y * r))
                    - 0.5 * z * z * np.arctan(x * y / (z * r))
                )
                out += sx * sy * sz * f
    return G * rho * out


@pytest.fixture(scope="module")
def body():
    return Body.default("bennu")


@pytest.fixture(scope="module")
def poly(body):
    return body.gravity_model("polyhedron")


def _shell_points(rng, n, r_lo, r_hi):
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    return u * rng.uniform(r_lo, r_hi, n)[:, None]


def test_prism_matches_closed_form_inside_and_outside():
    half = np.array([150.0, 100.0, 60.0])
    rho = 2000.0
    shape = Shape(BOX_V * 2 * half - half, BOX_F, rho)
    g = PolyhedronGravity(shape)
    rng = np.random.default_rng(10)
    # Points off the symmetry planes (the closed form's atan terms need x, y, z != 0).
    p = np.vstack([rng.uniform(-0.9, 0.9, (20, 3)) * half, rng.uniform(-3, 3, (20, 3)) * half])
    u_ref = prism_potential(p, half, rho)
    np.testing.assert_allclose(g.potential(p), u_ref, rtol=1e-10)
    # a = grad U: central differences of the closed form.
    h = 1e-3
    fd = np.stack(
        [(prism_potential(p + h * e, half, rho) - prism_potential(p - h * e, half, rho)) / (2 * h)
         for e in np.eye(3)], axis=1,
    )  # fmt: skip
    np.testing.assert_allclose(g.acceleration(p), fd, rtol=1e-6, atol=1e-12)
    # The acceleration vanishes at the centre by symmetry.
    np.testing.assert_allclose(g.acceleration([0.0, 0.0, 0.0]), 0.0, atol=1e-18)


def test_laplacian_zero_outside_minus_4_pi_g_rho_inside(body, poly):
    rng = np.random.default_rng(11)
    p = _shell_points(rng, 400, 0.0, 1.3 * body.shape.max_radius)
    inside = body.is_inside(p)
    assert 50 < inside.sum() < 350
    lap = poly.laplacian(p)
    four_pi_g_rho = 4 * np.pi * G * body.density
    np.testing.assert_allclose(lap[inside], -four_pi_g_rho, rtol=1e-11)
    np.testing.assert_allclose(lap[~inside], 0.0, atol=1e-11 * four_pi_g_rho)
    # The trace of the gradient tensor is the same Laplacian.
    _, _, gg = poly.field(p)
    np.testing.assert_allclose(np.trace(gg, axis1=1, axis2=2), lap, atol=1e-9 * four_pi_g_rho)


def test_gradient_tensor_and_acceleration_match_finite_differences(body, poly):
    rng = np.random.default_rng(12)
    p = _shell_points(rng, 30, 0.3 * body.shape.max_radius, 3 * body.shape.max_radius)
    u, a, gg = poly.field(p)
    h = 1e-2
    fd_g = np.empty_like(gg)
    fd_a = np.empty_like(a)
    for k, e in enumerate(np.eye(3)):
        ap, up = poly.acceleration_potential(p + h * e)
        am, um = poly.acceleration_potential(p - h * e)
        fd_g[:, :, k] = (ap - am) / (2 * h)
        fd_a[:, k] = (up - um) / (2 * h)
    scale = np.linalg.norm(gg, axis=(1, 2))[:, None, None]
    np.testing.assert_array_less(np.abs(gg - fd_g) / scale, 1e-6)
    np.testing.assert_allclose(fd_a, a, rtol=1e-6, atol=1e-8 * np.abs(a).max())
    np.testing.assert_allclose(gg, np.transpose(gg, (0, 2, 1)), atol=1e-20)
    np.testing.assert_allclose(poly.potential(p), u)


def test_far_field_tends_to_point_mass(body, poly):
    """Point mass at 40 radii to 1e-4; point mass + degree 2 (MacCullagh) at 20 radii to 1e-5.

    At 20 Brillouin radii Bennu's oblateness alone (J2 ~ 0.06) shifts the field by ~3e-4 from the
    point mass, so the point-mass check is made further out and the 20-radius check includes
    the degree-2 term computed from the inertia tensor.
    """
    rng = np.random.default_rng(13)
    rb = body.shape.max_radius
    p40 = _shell_points(rng, 200, 40 * rb, 40 * rb)
    a = poly.acceleration(p40)
    a_pm = -body.mu * p40 / np.linalg.norm(p40, axis=1)[:, None] ** 3
    rel = np.linalg.norm(a - a_pm, axis=1) / np.linalg.norm(a_pm, axis=1)
    assert rel.max() < 1e-4
    p20 = _shell_points(rng, 200, 20 * rb, 20 * rb)
    inertia = body.shape.inertia
    r = np.linalg.norm(p20, axis=1)
    irr = np.einsum("ij,jk,ik->i", p20, inertia, p20)
    tr = np.trace(inertia)
    a2 = (
        0.5
        * G
        * (
            -3 * tr * p20 / r[:, None] ** 5
            - 6 * (p20 @ inertia) / r[:, None] ** 5
            + 15 * (irr / r**7)[:, None] * p20
        )
    )
    a_ref = -body.mu * p20 / r[:, None] ** 3 + a2
    rel = np.linalg.norm(poly.acceleration(p20) - a_ref, axis=1) / np.linalg.norm(a_ref, axis=1)
    assert rel.max() < 1e-5
    u_ref = body.mu / r + 0.5 * G * (tr / r**3 - 3 * irr / r**5)
    np.testing.assert_allclose(poly.potential(p20), u_ref, rtol=1e-6)


def test_uniform_sphere_limit():
    # A finely faceted sphere: interior a = -(4/3) pi G rho r, exterior point mass (to facet error).
    from ejecta.shape import _octasphere

    u, f = _octasphere(24)
    shape = Shape(u * 200.0, f, 1500.0)
    g = PolyhedronGravity(shape)
    rng = np.random.default_rng(14)
    pin = _shell_points(rng, 20, 10.0, 150.0)
    np.testing.assert_allclose(
        g.acceleration(pin), -4 / 3 * np.pi * G * 1500.0 * pin, rtol=2e-2, atol=1e-9
    )
    pout = _shell_points(rng, 20, 250.0, 600.0)
    a_pm = -g.mu * pout / np.linalg.norm(pout, axis=1)[:, None] ** 3
    np.testing.assert_allclose(g.acceleration(pout), a_pm, rtol=3e-3)


def test_v20_gm_from_published_density(v20_obj_path):
    # Scheeres et al. 2019: GM 4.892 +- 0.006 m^3/s^2 from density 1190 kg/m^3.
    body = Body.from_obj(v20_obj_path, units="km", density=1190.0)
    assert body.mu == pytest.approx(BENNU.gm, rel=5e-3)
    g = body.gravity_model("polyhedron")
    p = np.array([[1e5, 2e4, -3e4], [-4e4, 1e5, 5e4]])
    mu_far = g.potential(p) * np.linalg.norm(p, axis=1)
    np.testing.assert_allclose(mu_far, BENNU.gm, rtol=5e-3)
    np.testing.assert_allclose(mu_far, body.mu, rtol=1e-5)
