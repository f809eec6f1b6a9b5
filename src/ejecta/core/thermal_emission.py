"""Thermal-infrared flux from a small body onto a particle near it (the body's "thermal radiation
pressure", McMahon et al. 2020, JGR Planets 125, e2019JE006229, doi 10.1029/2019JE006229).

Model (this toolkit's; stated so that it can be replaced): the body is a sphere of radius R with
zero thermal inertia, each surface element in instantaneous radiative equilibrium with the
sunlight it absorbs, so its exitance (power emitted per unit area) is::

    M(n) = (1 - A) * Phi(d) * max(0, n . s)

with A the Bond albedo, Phi(d) the solar flux at the body's distance d, n the outward normal
and s the unit vector to the Sun. Each element emits as a Lambertian surface (radiance M / pi).
The momentum flux vector at a point P outside the sphere (the quantity a particle of
cross-section A_p absorbs: force = Q_ir A_p F / c) is the radiance integrated over the solid angle
that the sphere fills as seen from P::

    F(P) = int L(omega) * (-omega) dOmega

with omega the look direction from P. By symmetry F lies in the plane of the radial unit vector
r_hat and s, and F / (M_ss x^2) with M_ss = (1 - A) Phi(d) and x = R / |P| depends only on x
and c = r_hat . s. This module tabulates that dimensionless vector G(x, c) = (G_r, G_t), G_r along
r_hat and G_t along the part of s normal to r_hat, by quadrature over the visible cap (Gauss-
Legendre in the cosine of the off-nadir angle, a fine uniform rule in azimuth). Limits that the
tests check: a uniformly emitting sphere gives exactly F = M R^2 / r^2 radially; far away
(x -> 0) G_r tends to 2/3 of the Lambert-sphere phase law [sin a + (pi - a) cos a] / pi with
the phase angle a = arccos(c) (Lambertian emission of a cos z exitance has the geometry of
Lambertian reflection); on the surface (x = 1) G_r = max(0, c) and G_t = 0 (an infinite plane).

What is left out: thermal inertia (it shifts Bennu's emission into the afternoon and keeps the
night side at ~200 K; Rozitis et al. 2020, Sci. Adv. 6, eabc3699, thermal inertia ~ 300 SI), the
real shape's relief, and reflected sunlight (Bond albedo 0.016: 1.6 % of the thermal term).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["TABLE_SHAPE", "flux_quadrature", "thermal_table"]

#: (n_x, n_c): nodes in x = R / r on [0, 1] and in c = r_hat . s on [-1, 1].
TABLE_SHAPE = (41, 121)


def flux_quadrature(
    x: float,
    c: float | np.ndarray,
    exitance: str = "cosine",
    n_mu: int = 48,
    n_phi: int = 256,
) -> tuple[np.ndarray, np.ndarray]:
    """Dimensionless thermal flux G = F / (M_ss x^2) at x = R / r, c = r_hat . s.

    Parameters
    ----------
    x : float
        R / r in [0, 1] (0: infinitely far).
    c : float or (K,) array
        Cosine(s) of the angle between the particle's direction from the centre and the Sun.
    exitance : {"cosine", "uniform"}
        ``cosine``: M = max(0, n . s) (zero thermal inertia); ``uniform``: M = 1 everywhere (the
        check case with a closed form, G = (1, 0)).
    n_mu, n_phi : int
        Quadrature points in the cosine of the off-nadir angle and in azimuth.

    Returns
    -------
    (G_r, G_t) : arrays shaped like ``c``
        Components along r_hat and along the unit vector of s - c r_hat.
    """
    cc = np.asarray(c, dtype=np.float64)
    if not 0.0 <= x <= 1.0:
        raise ValueError(f"x = R / r must lie in [0, 1], got {x}")
    if not np.all((cc >= -1.0) & (cc <= 1.0)):
        raise ValueError(f"c must lie in [-1, 1], got {c}")
    if exitance not in ("cosine", "uniform"):
        raise ValueError(f"exitance must be 'cosine' or 'uniform', got {exitance!r}")
    # far field: G has a finite limit, reached to O(x^2); x = 0 itself has no cap to integrate
    x = max(x, 1e-3)
    # Frame: r_hat = z, s = (sqrt(1 - c^2), 0, c). Distances in units of R; P = (0, 0, 1/x).
    r = 1.0 / x
    mu_min = np.sqrt(max(0.0, 1.0 - x * x))  # cos of the cap's angular radius seen from P
    nodes, weights = np.polynomial.legendre.leggauss(n_mu)
    mu = 0.5 * (1.0 - mu_min) * nodes + 0.5 * (1.0 + mu_min)  # cos(off-nadir angle)
    wmu = 0.5 * (1.0 - mu_min) * weights
    phi = (np.arange(n_phi) + 0.5) * (2.0 * np.pi / n_phi)
    wphi = 2.0 * np.pi / n_phi
    sg = np.sqrt(1.0 - mu * mu)[:, None]
    # look direction d from P towards the body, and its first hit n on the unit sphere
    dx = sg * np.cos(phi)[None, :]
    dz = -mu[:, None] * np.ones_like(phi)[None, :]
    disc = np.maximum(r * r * mu * mu - r * r + 1.0, 0.0)[:, None]
    t = r * mu[:, None] - np.sqrt(disc)
    nx, nz = t * dx, r + t * dz
    w = (wmu[:, None] * wphi / np.pi)[None]
    c1 = np.atleast_1d(cc)[:, None, None]
    if exitance == "cosine":
        m = np.maximum(0.0, nx[None] * np.sqrt(1.0 - c1 * c1) + nz[None] * c1)
    else:
        m = np.ones((c1.shape[0],) + nx.shape)
    # the flux travels along -d (from the surface to P)
    g_r = np.sum(m * w * (-dz)[None], axis=(1, 2)) / (x * x)
    g_t = np.sum(m * w * (-dx)[None], axis=(1, 2)) / (x * x)
    return g_r.reshape(cc.shape), g_t.reshape(cc.shape)


@lru_cache(maxsize=1)
def thermal_table() -> np.ndarray:
    """The table of G on the grid of ``TABLE_SHAPE`` -> (2, n_x, n_c) float64 (read-only).

    Node i, j is at x_i = i / (n_x - 1), c_j = -1 + 2 j / (n_c - 1). Built once per process
    (~1.5 s); interpolated bilinearly by :func:`ejecta.core.perturbations.add_thermal`, whose
    error against the quadrature is below 5e-3 of the subsolar value (tests; largest near
    the terminator on the surface, where G has a kink).
    """
    n_x, n_c = TABLE_SHAPE
    out = np.empty((2, n_x, n_c))
    cs = np.linspace(-1.0, 1.0, n_c)
    for i, x in enumerate(np.linspace(0.0, 1.0, n_x)):
        out[0, i], out[1, i] = flux_quadrature(float(x), cs)
    out.setflags(write=False)
    return out
