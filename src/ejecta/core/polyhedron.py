"""Constant-density polyhedron gravity (Werner & Scheeres 1997) and mesh queries, in numba.

Reference: R. A. Werner and D. J. Scheeres, "Exterior gravitation of a polyhedron derived and
compared with harmonic and mascon gravitation representations of asteroid 4769 Castalia",
Celestial Mechanics and Dynamical Astronomy 65:313-344 (1997), eqs. (12)-(16):

    U      =  G rho / 2 [ sum_e r_e . E_e . r_e L_e  -  sum_f r_f . F_f . r_f w_f ]
    grad U = -G rho     [ sum_e E_e r_e L_e          -  sum_f F_f r_f w_f ]
    grad grad U = G rho [ sum_e E_e L_e              -  sum_f F_f w_f ]
    lap U  = -G rho sum_f w_f       (0 outside, -4 pi G rho inside)

with r_e, r_f vectors from the field point to a vertex of edge e / face f, F_f = n_f n_f^T,
E_e = n_A n_A,12^T + n_B n_B,21^T (face normals times the outward in-plane edge normals of the
two faces sharing the edge), L_e = ln((r_i + r_j + e_ij) / (r_i + r_j - e_ij)) and the signed
solid angle w_f = 2 atan2(r1 . r2 x r3, r1 r2 r3 + r1 (r2 . r3) + r2 (r3 . r1) + r3 (r1 . r2))
(Van Oosterom & Strackee 1983, IEEE TBME 30:125).

Kernel data (see :mod:`ejecta.core`):
``data = (G_rho, verts, faces, fnormals, edges, edyad, elen)`` with verts (V,3) [m], faces (F,3)
int64, fnormals (F,3) unit outward normals, edges (E,2) int64, edyad (E,6) the symmetric E_e as
(xx, yy, zz, xy, xz, yz) and elen (E,) the edge lengths [m]. The potential sign convention is
U > 0 with a = grad U.
"""

import numpy as np
from numba import njit, prange

from ejecta.core.surface import ray_triangle


@njit(cache=True, fastmath=True)
def _relative(r: np.ndarray, verts: np.ndarray) -> tuple:
    """Vectors (V,3) [m] from r to the vertices and their lengths (V,) [m]."""
    rel = np.empty((verts.shape[0], 3))
    rn = np.empty(verts.shape[0])
    for i in range(verts.shape[0]):
        x = verts[i, 0] - r[0]
        y = verts[i, 1] - r[1]
        z = verts[i, 2] - r[2]
        rel[i, 0] = x
        rel[i, 1] = y
        rel[i, 2] = z
        rn[i] = np.sqrt(x * x + y * y + z * z)
    return rel, rn


@njit(cache=True, fastmath=True)
def _solid_angle(rel: np.ndarray, rn: np.ndarray, i: int, j: int, k: int) -> float:
    x1, y1, z1 = rel[i, 0], rel[i, 1], rel[i, 2]
    x2, y2, z2 = rel[j, 0], rel[j, 1], rel[j, 2]
    x3, y3, z3 = rel[k, 0], rel[k, 1], rel[k, 2]
    num = x1 * (y2 * z3 - z2 * y3) + y1 * (z2 * x3 - x2 * z3) + z1 * (x2 * y3 - y2 * x3)
    r1, r2, r3 = rn[i], rn[j], rn[k]
    den = (
        r1 * r2 * r3
        + r1 * (x2 * x3 + y2 * y3 + z2 * z3)
        + r2 * (x3 * x1 + y3 * y1 + z3 * z1)
        + r3 * (x1 * x2 + y1 * y2 + z1 * z2)
    )
    return 2.0 * np.arctan2(num, den)


@njit(cache=True, fastmath=True)
def _edge_log(rn: np.ndarray, elen: np.ndarray, e: int, i: int, j: int) -> float:
    s = rn[i] + rn[j]
    return np.log((s + elen[e]) / (s - elen[e]))


@njit(cache=True, fastmath=True)
def field_at(r: np.ndarray, data: tuple, a_out: np.ndarray, g_out: np.ndarray) -> float:
    """Potential, acceleration and gravity-gradient tensor of the polyhedron at one point.

    Parameters
    ----------
    r : (3,) float64 [m]
        Field point, body-fixed.
    data : tuple
        Kernel data (module docstring).
    a_out : (3,) float64
        Receives the acceleration grad U [m/s^2].
    g_out : (3, 3) float64
        Receives grad grad U [1/s^2].

    Returns
    -------
    float
        U [m^2/s^2]. The Laplacian is ``trace(g_out)``.
    """
    grho, verts, faces, fnorm, edges, edyad, elen = data
    rel, rn = _relative(r, verts)
    u = 0.0
    ax = 0.0
    ay = 0.0
    az = 0.0
    gxx = 0.0
    gyy = 0.0
    gzz = 0.0
    gxy = 0.0
    gxz = 0.0
    gyz = 0.0
    for e in range(edges.shape[0]):
        i = edges[e, 0]
        j = edges[e, 1]
        le = _edge_log(rn, elen, e, i, j)
        x, y, z = rel[i, 0], rel[i, 1], rel[i, 2]
        exx, eyy, ezz, exy, exz, eyz = (
            edyad[e, 0],
            edyad[e, 1],
            edyad[e, 2],
            edyad[e, 3],
            edyad[e, 4],
            edyad[e, 5],
        )
        ex = exx * x + exy * y + exz * z
        ey = exy * x + eyy * y + eyz * z
        ez = exz * x + eyz * y + ezz * z
        u += (x * ex + y * ey + z * ez) * le
        ax += ex * le
        ay += ey * le
        az += ez * le
        gxx += exx * le
        gyy += eyy * le
        gzz += ezz * le
        gxy += exy * le
        gxz += exz * le
        gyz += eyz * le
    for f in range(faces.shape[0]):
        i = faces[f, 0]
        w = _solid_angle(rel, rn, i, faces[f, 1], faces[f, 2])
        nx, ny, nz = fnorm[f, 0], fnorm[f, 1], fnorm[f, 2]
        d = nx * rel[i, 0] + ny * rel[i, 1] + nz * rel[i, 2]
        u -= d * d * w
        ax -= nx * d * w
        ay -= ny * d * w
        az -= nz * d * w
        gxx -= nx * nx * w
        gyy -= ny * ny * w
        gzz -= nz * nz * w
        gxy -= nx * ny * w
        gxz -= nx * nz * w
        gyz -= ny * nz * w
    a_out[0] = -grho * ax
    a_out[1] = -grho * ay
    a_out[2] = -grho * az
    g_out[0, 0] = grho * gxx
    g_out[1, 1] = grho * gyy
    g_out[2, 2] = grho * gzz
    g_out[0, 1] = g_out[1, 0] = grho * gxy
    g_out[0, 2] = g_out[2, 0] = grho * gxz
    g_out[1, 2] = g_out[2, 1] = grho * gyz
    return 0.5 * grho * u


@njit(cache=True, fastmath=True)
def accel_potential_at(r: np.ndarray, data: tuple, out: np.ndarray) -> float:
    """Acceleration into ``out`` (3,) [m/s^2] and return U [m^2/s^2] (W&S 1997 eqs. 12-13)."""
    grho, verts, faces, fnorm, edges, edyad, elen = data
    rel, rn = _relative(r, verts)
    u = 0.0
    ax = 0.0
    ay = 0.0
    az = 0.0
    for e in range(edges.shape[0]):
        i = edges[e, 0]
        j = edges[e, 1]
        le = _edge_log(rn, elen, e, i, j)
        x, y, z = rel[i, 0], rel[i, 1], rel[i, 2]
        ex = edyad[e, 0] * x + edyad[e, 3] * y + edyad[e, 4] * z
        ey = edyad[e, 3] * x + edyad[e, 1] * y + edyad[e, 5] * z
        ez = edyad[e, 4] * x + edyad[e, 5] * y + edyad[e, 2] * z
        u += (x * ex + y * ey + z * ez) * le
        ax += ex * le
        ay += ey * le
        az += ez * le
    for f in range(faces.shape[0]):
        i = faces[f, 0]
        w = _solid_angle(rel, rn, i, faces[f, 1], faces[f, 2])
        nx, ny, nz = fnorm[f, 0], fnorm[f, 1], fnorm[f, 2]
        d = nx * rel[i, 0] + ny * rel[i, 1] + nz * rel[i, 2]
        dw = d * w
        u -= d * dw
        ax -= nx * dw
        ay -= ny * dw
        az -= nz * dw
    out[0] = -grho * ax
    out[1] = -grho * ay
    out[2] = -grho * az
    return 0.5 * grho * u


@njit(cache=True, fastmath=True)
def accel_into(r: np.ndarray, data: tuple, out: np.ndarray) -> None:
    """Acceleration grad U (3,) [m/s^2] at body-fixed r (3,) [m] (kernel convention)."""
    accel_potential_at(r, data, out)


@njit(cache=True, fastmath=True)
def potential_at(r: np.ndarray, data: tuple) -> float:
    """Potential U [m^2/s^2] at body-fixed r (3,) [m] (kernel convention, a = grad U)."""
    tmp = np.empty(3)
    return accel_potential_at(r, data, tmp)


@njit(cache=True, fastmath=True)
def potential_omega_at(r: np.ndarray, data: tuple) -> tuple:
    """``(U [m^2/s^2], sum of facet solid angles)`` at r (3,) [m] in one pass (no acceleration).

    The solid-angle sum is 4 pi inside, 0 outside (W&S 1997 eq. 16).
    """
    grho, verts, faces, fnorm, edges, edyad, elen = data
    rel, rn = _relative(r, verts)
    u = 0.0
    for e in range(edges.shape[0]):
        i = edges[e, 0]
        le = _edge_log(rn, elen, e, i, edges[e, 1])
        x, y, z = rel[i, 0], rel[i, 1], rel[i, 2]
        ex = edyad[e, 0] * x + edyad[e, 3] * y + edyad[e, 4] * z
        ey = edyad[e, 3] * x + edyad[e, 1] * y + edyad[e, 5] * z
        ez = edyad[e, 4] * x + edyad[e, 5] * y + edyad[e, 2] * z
        u += (x * ex + y * ey + z * ez) * le
    om = 0.0
    for f in range(faces.shape[0]):
        i = faces[f, 0]
        w = _solid_angle(rel, rn, i, faces[f, 1], faces[f, 2])
        d = fnorm[f, 0] * rel[i, 0] + fnorm[f, 1] * rel[i, 1] + fnorm[f, 2] * rel[i, 2]
        u -= d * d * w
        om += w
    return 0.5 * grho * u, om


@njit(cache=True, fastmath=True)
def solid_angle_sum(r: np.ndarray, verts: np.ndarray, faces: np.ndarray) -> float:
    """Sum of signed facet solid angles seen from r: 4 pi inside, 0 outside, 2 pi on a face."""
    rel, rn = _relative(r, verts)
    s = 0.0
    for f in range(faces.shape[0]):
        s += _solid_angle(rel, rn, faces[f, 0], faces[f, 1], faces[f, 2])
    return s


# ----------------------------------------------------------------------------------------------
# Batches (parallel over points)
# ----------------------------------------------------------------------------------------------


@njit(cache=True, parallel=True)
def accel_potential_batch(p: np.ndarray, data: tuple, a: np.ndarray, u: np.ndarray) -> None:
    """Accelerations a (N,3) and potentials u (N,) at points p (N,3), parallel over points."""
    for k in prange(p.shape[0]):
        u[k] = accel_potential_at(p[k], data, a[k])


@njit(cache=True, parallel=True)
def field_batch(p: np.ndarray, data: tuple, a: np.ndarray, g: np.ndarray, u: np.ndarray) -> None:
    """U (N,), acceleration (N,3) and gradient tensor (N,3,3) at points p (N,3), in parallel."""
    for k in prange(p.shape[0]):
        u[k] = field_at(p[k], data, a[k], g[k])


@njit(cache=True, parallel=True)
def solid_angle_batch(p: np.ndarray, verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Solid-angle sums (N,) at points p (N,3), see :func:`solid_angle_sum`."""
    out = np.empty(p.shape[0])
    for k in prange(p.shape[0]):
        out[k] = solid_angle_sum(p[k], verts, faces)
    return out


@njit(cache=True)
def ray_cast_outermost(d: np.ndarray, verts: np.ndarray, faces: np.ndarray) -> tuple:
    """Outermost intersection of the ray t d (t > 0) from the origin with the mesh.

    Moller & Trumbore (1997), J. Graphics Tools 2:21. Returns ``(t, facet)``, facet -1 if none.
    """
    best_t = -1.0
    best_f = -1
    for f in range(faces.shape[0]):
        t = ray_triangle(0.0, 0.0, 0.0, d[0], d[1], d[2], verts, faces, f, 1e-12)
        if t > best_t:  # False for NaN (no hit)
            best_t = t
            best_f = f
    return best_t, best_f


@njit(cache=True, parallel=True)
def ray_cast_batch(
    dirs: np.ndarray, verts: np.ndarray, faces: np.ndarray, t: np.ndarray, facet: np.ndarray
) -> None:
    """:func:`ray_cast_outermost` for each unit direction in dirs (N,3)."""
    for k in prange(dirs.shape[0]):
        tk, fk = ray_cast_outermost(dirs[k], verts, faces)
        t[k] = tk
        facet[k] = fk


def edge_dyads(
    verts: np.ndarray,
    faces: np.ndarray,
    fnormals: np.ndarray,
    edges: np.ndarray,
    edge_faces: np.ndarray,
) -> np.ndarray:
    """Symmetric edge dyads E_e (E, 6) as (xx, yy, zz, xy, xz, yz) (W&S 1997 eq. 7).

    ``edges[e] = (i, j)`` is traversed i -> j by face ``edge_faces[e, 0]`` and j -> i by
    ``edge_faces[e, 1]``; each face's outward in-plane edge normal is (edge direction) x n.
    """
    vi = verts[edges[:, 0]]
    vj = verts[edges[:, 1]]
    d = vj - vi
    d /= np.linalg.norm(d, axis=1)[:, None]
    na = fnormals[edge_faces[:, 0]]
    nb = fnormals[edge_faces[:, 1]]
    ma = np.cross(d, na)
    mb = np.cross(-d, nb)
    e = np.einsum("ij,ik->ijk", na, ma) + np.einsum("ij,ik->ijk", nb, mb)
    e = 0.5 * (e + np.transpose(e, (0, 2, 1)))  # symmetric in exact arithmetic (W&S 1997)
    return np.ascontiguousarray(
        np.stack([e[:, 0, 0], e[:, 1, 1], e[:, 2, 2], e[:, 0, 1], e[:, 0, 2], e[:, 1, 2]], axis=1)
    )
