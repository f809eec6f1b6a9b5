"""Near-surface correction of the fast field: windowed closed-form facet terms (numba).

The polyhedron potential splits exactly into one term per facet. By the divergence theorem
(Werner & Scheeres 1997, CMDA 65:313, eqs. 5-11, before the edge terms of neighbouring facets
are merged into the symmetric dyads E_e)

    U(x) = sum_f U_f(x),   U_f = G rho / 2 * d_f * phi_f,
    phi_f = int_f dS / |y - x| = sum_{k=0..2} (m_fk . r_k) L_k  -  d_f w_f,

with r_k the vector from x to vertex k of facet f, d_f = n_f . r_0 the signed distance to the
facet plane, m_fk the outward in-plane unit normal of edge k (vertex k -> k+1),
L_k = ln((r_k + r_k+1 + e_k) / (r_k + r_k+1 - e_k)) and w_f the signed solid angle (as in
:mod:`ejecta.core.polyhedron`). Its exact gradient is

    grad U_f = G rho / 2 * [ -n_f phi_f + d_f (w_f n_f - sum_k m_fk L_k) ].

Each U_f is analytic away from its own facet; all the non-smoothness of U at the surface
(the kink of the potential, whose Laplacian jumps from 0 to -4 pi G rho, and the logarithmic
edge and vertex terms at the facet scale) sits in the U_f of the facets there. The fast field
therefore interpolates the *smooth remainder*

    R(x) = U(x) - C(x),   C(x) = sum_f W_f(x) (U_f(x) - P_f(x)),

on its B-spline grid and adds the local correction C back at evaluation, from the closed-form
terms of the few facets near x. P_f is a smooth proxy of U_f: ``d_f / 2`` times the facet's
single layer computed with the degree-2 quadrature rule (3 points, Strang & Fix 1973) and the
kernel 1/s replaced by the potential of a unit blob of density ~(1 - s^2/r_K^2)^3 (exactly 1/s
beyond r_K by Newton's theorem, C^4 everywhere), so U_f - P_f is of quadrupole order (small)
far from the facet, and P_f is smooth at the scale r_K = kappa h that the grid resolves. W_f is
a partition-of-unity window in the distance s from the facet centroid: 1 for s <= a_f (a_f
covers the facet plus h / 2 and every blob), 0 for s >= b_f = a_f + beta h, a quintic
smoothstep in s^2 between (C^2). Then R = sum_f [(1 - W_f) U_f + W_f P_f] is smooth at the grid
scale everywhere, inside the body and out, and C is exact: this is singularity subtraction
with local near-field terms (the "precorrected" local interactions of Phillips & White 1997,
IEEE TCAD 16(10):1059; partition-of-unity windows as in Ying, Biros & Zorin 2006, J. Comput.
Phys. 219:247), applied to the closed-form polyhedron terms of Werner & Scheeres. No exact sum
over the whole mesh is made at evaluation; the surface is the mesh itself, the same one the
inside test and the impact events use.

Kernel data items (appended to :mod:`ejecta.core.field_grid`'s): ``(ns_ptr, ns_start,
ns_facets, rec, inv_rk)``: ns_ptr (nx-1, ny-1, nz-1) int32 cell -> list (-1: none), ns_start
(M+1,) int64, ns_facets (K,) int32 the facets whose window reaches the cell, rec (F, 40) the
packed per-facet records of :func:`pack_facets` (centroid, squared window radii, normal,
vertices, edge normals and lengths, quadrature points, area: one contiguous row per facet, so a
facet costs one run of memory reads), inv_rk the inverse blob radius [1/m].
"""

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, fastmath=True, inline="always")
def _blob(dx: float, dy: float, dz: float, inv_rk: float) -> tuple:
    """K(s) = potential of a unit mass of density ~(1 - s^2/rk^2)^3 within s < rk (1/s beyond:
    Newton's theorem) and K'(s)/s, at separation (dx, dy, dz) [m]; C^4 in space."""
    s2 = dx * dx + dy * dy + dz * dz
    u2 = s2 * inv_rk * inv_rk
    if u2 >= 1.0:
        inv_s = 1.0 / math.sqrt(s2)
        return inv_s, -inv_s * inv_s * inv_s
    k = inv_rk * (2.4609375 + u2 * (-3.28125 + u2 * (2.953125 + u2 * (-1.40625 + u2 * 0.2734375))))
    dk = inv_rk * inv_rk * inv_rk * (-6.5625 + u2 * (11.8125 + u2 * (-8.4375 + u2 * 2.1875)))
    return k, dk


# ----------------------------------------------------------------------------------------------
# Packed per-facet records (hot path)
# ----------------------------------------------------------------------------------------------

#: Columns of the packed per-facet record: centroid (0-2), a^2, b^2, 1 / (b^2 - a^2) (3-5), unit
#: normal (6-8), vertices 0, 1, 2 (9-17), outward in-plane edge normals m_0, m_1, m_2 (18-26),
#: edge lengths (27-29), quadrature points (30-38), area / 3 (39).
REC_WIDTH = 40


def pack_facets(
    verts: np.ndarray,
    faces: np.ndarray,
    fnorm: np.ndarray,
    cent: np.ndarray,
    a2: np.ndarray,
    b2: np.ndarray,
    emn: np.ndarray,
    elen: np.ndarray,
    quad: np.ndarray,
    area: np.ndarray,
) -> np.ndarray:
    """One contiguous (F, :data:`REC_WIDTH`) float64 record per facet (column layout above), so
    that a facet's window test and closed-form terms read one run of memory [m, m^2, 1/m^2]."""
    nf = faces.shape[0]
    rec = np.empty((nf, REC_WIDTH))
    rec[:, 0:3] = cent
    rec[:, 3] = a2
    rec[:, 4] = b2
    rec[:, 5] = 1.0 / (b2 - a2)
    rec[:, 6:9] = fnorm
    rec[:, 9:18] = verts[faces].reshape(nf, 9)
    rec[:, 18:27] = emn.reshape(nf, 9)
    rec[:, 27:30] = elen
    rec[:, 30:39] = quad.reshape(nf, 9)
    rec[:, 39] = area / 3.0
    return np.ascontiguousarray(rec)


@njit(cache=True, fastmath=True, inline="always")
def _exact_rec(r0: float, r1: float, r2: float, fr: np.ndarray) -> tuple:
    """(U_f, grad U_f) / (G rho) from a packed record row ``fr`` [m^2, m] (module docstring)."""
    x0 = fr[9] - r0
    y0 = fr[10] - r1
    z0 = fr[11] - r2
    x1 = fr[12] - r0
    y1 = fr[13] - r1
    z1 = fr[14] - r2
    x2 = fr[15] - r0
    y2 = fr[16] - r1
    z2 = fr[17] - r2
    n0 = math.sqrt(x0 * x0 + y0 * y0 + z0 * z0)
    n1 = math.sqrt(x1 * x1 + y1 * y1 + z1 * z1)
    n2 = math.sqrt(x2 * x2 + y2 * y2 + z2 * z2)
    nx, ny, nz = fr[6], fr[7], fr[8]
    d = nx * x0 + ny * y0 + nz * z0
    # Solid angle (Van Oosterom & Strackee 1983).
    num = x0 * (y1 * z2 - z1 * y2) + y0 * (z1 * x2 - x1 * z2) + z0 * (x1 * y2 - y1 * x2)
    den = (
        n0 * n1 * n2
        + n0 * (x1 * x2 + y1 * y2 + z1 * z2)
        + n1 * (x2 * x0 + y2 * y0 + z2 * z0)
        + n2 * (x0 * x1 + y0 * y1 + z0 * z1)
    )
    w = 2.0 * math.atan2(num, den)
    e0 = fr[27]
    e1 = fr[28]
    e2 = fr[29]
    s = n0 + n1
    l0 = math.log((s + e0) / (s - e0))
    s = n1 + n2
    l1 = math.log((s + e1) / (s - e1))
    s = n2 + n0
    l2 = math.log((s + e2) / (s - e2))
    phi = (
        (fr[18] * x0 + fr[19] * y0 + fr[20] * z0) * l0
        + (fr[21] * x1 + fr[22] * y1 + fr[23] * z1) * l1
        + (fr[24] * x2 + fr[25] * y2 + fr[26] * z2) * l2
        - d * w
    )
    sx = fr[18] * l0 + fr[21] * l1 + fr[24] * l2
    sy = fr[19] * l0 + fr[22] * l1 + fr[25] * l2
    sz = fr[20] * l0 + fr[23] * l1 + fr[26] * l2
    c = d * w - phi
    return 0.5 * d * phi, 0.5 * (nx * c - d * sx), 0.5 * (ny * c - d * sy), 0.5 * (nz * c - d * sz)


@njit(cache=True, fastmath=True, inline="always")
def _proxy_rec(r0: float, r1: float, r2: float, fr: np.ndarray, inv_rk: float) -> tuple:
    """(P_f, grad P_f) / (G rho) from a packed record row ``fr`` [m^2, m] (module docstring)."""
    nx, ny, nz = fr[6], fr[7], fr[8]
    d = nx * (fr[9] - r0) + ny * (fr[10] - r1) + nz * (fr[11] - r2)
    kap = 0.0
    gx = 0.0
    gy = 0.0
    gz = 0.0
    for q in range(3):
        dx = r0 - fr[30 + 3 * q]
        dy = r1 - fr[31 + 3 * q]
        dz = r2 - fr[32 + 3 * q]
        k, dk = _blob(dx, dy, dz, inv_rk)
        kap += k
        gx += dk * dx
        gy += dk * dy
        gz += dk * dz
    w = fr[39]
    kap *= w
    return (
        0.5 * d * kap,
        0.5 * (-nx * kap + d * w * gx),
        0.5 * (-ny * kap + d * w * gy),
        0.5 * (-nz * kap + d * w * gz),
    )


@njit(cache=True, fastmath=True)
def correction_at(
    r: np.ndarray,
    c: int,
    grho: float,
    ns_start: np.ndarray,
    ns_facets: np.ndarray,
    rec: np.ndarray,
    inv_rk: float,
    out: np.ndarray,
) -> float:
    """Add grad C (3,) [m/s^2] of cell list c to ``out`` and return C [m^2/s^2] (module
    docstring), from the packed facet records ``rec`` of :func:`pack_facets`; the window W_f
    is 1 for s^2 <= a^2, a quintic smoothstep in s^2 to 0 at s^2 = b^2."""
    r0 = r[0]
    r1 = r[1]
    r2 = r[2]
    u = 0.0
    gx = 0.0
    gy = 0.0
    gz = 0.0
    for q in range(ns_start[c], ns_start[c + 1]):
        fr = rec[ns_facets[q]]
        dx = r0 - fr[0]
        dy = r1 - fr[1]
        dz = r2 - fr[2]
        s2 = dx * dx + dy * dy + dz * dz
        if s2 >= fr[4]:
            continue
        ue, ex, ey, ez = _exact_rec(r0, r1, r2, fr)
        up, px, py, pz = _proxy_rec(r0, r1, r2, fr, inv_rk)
        uf = ue - up
        if s2 <= fr[3]:
            u += uf
            gx += ex - px
            gy += ey - py
            gz += ez - pz
        else:
            t = (s2 - fr[3]) * fr[5]
            wf = 1.0 - t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
            k = -60.0 * t * t * (1.0 - t) * (1.0 - t) * fr[5] * uf
            u += wf * uf
            gx += wf * (ex - px) + k * dx
            gy += wf * (ey - py) + k * dy
            gz += wf * (ez - pz) + k * dz
    out[0] += grho * gx
    out[1] += grho * gy
    out[2] += grho * gz
    return grho * u


@njit(cache=True, fastmath=True)
def facet_term(r: np.ndarray, f: int, rec: np.ndarray, grad: np.ndarray) -> float:
    """Closed-form term U_f / (G rho) [m^2] of facet f at r [m] (module docstring), from the
    packed records of :func:`pack_facets`; ``grad`` receives grad U_f / (G rho) [m]."""
    u, gx, gy, gz = _exact_rec(r[0], r[1], r[2], rec[f])
    grad[0] = gx
    grad[1] = gy
    grad[2] = gz
    return u


@njit(cache=True, fastmath=True)
def proxy_term(r: np.ndarray, f: int, rec: np.ndarray, inv_rk: float, grad: np.ndarray) -> float:
    """Smooth proxy P_f / (G rho) [m^2] of facet f: d_f / 2 times the facet's single layer with
    the kernel 1/s of each of its 3 quadrature points (degree-2 rule) replaced by a C^4 blob of
    radius 1 / inv_rk [m]. Equals the far field of U_f / (G rho) to quadrupole order; gradient
    into ``grad`` [m]."""
    u, gx, gy, gz = _proxy_rec(r[0], r[1], r[2], rec[f], inv_rk)
    grad[0] = gx
    grad[1] = gy
    grad[2] = gz
    return u


@njit(cache=True, parallel=True)
def correction_nodes(
    p: np.ndarray,
    ptr: np.ndarray,
    cand: np.ndarray,
    grho: float,
    rec: np.ndarray,
    inv_rk: float,
    u: np.ndarray,
) -> None:
    """Correction C (N,) [m^2/s^2] at points p (N,3) with candidate facets cand[ptr[k]:ptr[k+1]]."""
    for k in prange(p.shape[0]):
        tmp = np.zeros(3)
        u[k] = correction_at(p[k], k, grho, ptr, cand, rec, inv_rk, tmp)


@njit(cache=True, parallel=True)
def facet_terms_batch(p: np.ndarray, f: int, rec: np.ndarray, u: np.ndarray, g: np.ndarray) -> None:
    """U_f / (G rho) (N,) and its gradient (N,3) of one facet f at points p (N,3) (for tests)."""
    for k in prange(p.shape[0]):
        u[k] = facet_term(p[k], f, rec, g[k])


def facet_geometry(verts: np.ndarray, faces: np.ndarray, fnorm: np.ndarray) -> tuple:
    """Centroids (F,3) [m], circumradii about them (F,) [m], outward in-plane edge normals
    (F,3,3), edge lengths (F,3) [m], the degree-2 quadrature points (F,3,3) [m] (barycentric
    (2/3, 1/6, 1/6) and permutations; Strang & Fix 1973) and the areas (F,) [m^2] of a mesh
    whose facets are counter-clockwise seen from outside (edge k: vertex k -> vertex k+1)."""
    tri = verts[faces]  # (F, 3, 3)
    cent = tri.mean(axis=1)
    circ = np.linalg.norm(tri - cent[:, None, :], axis=2).max(axis=1)
    ev = np.roll(tri, -1, axis=1) - tri  # edge k: v_{k+1} - v_k
    elen = np.linalg.norm(ev, axis=2)
    m = np.cross(ev, fnorm[:, None, :])
    m /= np.linalg.norm(m, axis=2)[:, :, None]
    quad = np.ascontiguousarray((3.0 * tri + tri.sum(axis=1)[:, None, :]) / 6.0)
    area = 0.5 * np.linalg.norm(np.cross(ev[:, 0], -ev[:, 2]), axis=1)
    return (
        np.ascontiguousarray(cent),
        circ,
        np.ascontiguousarray(m),
        np.ascontiguousarray(elen),
        quad,
        np.ascontiguousarray(area),
    )


# ----------------------------------------------------------------------------------------------
# Precomputation: window lists per grid cell, corrections at grid nodes (numba, no Python lists)
# ----------------------------------------------------------------------------------------------


@njit(cache=True, parallel=True)
def _window_pass(
    q: np.ndarray,
    pad: float,
    cent: np.ndarray,
    b: np.ndarray,
    blo: np.ndarray,
    binv: float,
    nb: np.ndarray,
    bstart: np.ndarray,
    border: np.ndarray,
    start: np.ndarray,
    out: np.ndarray,
) -> None:
    """Count (``out`` empty) or fill, per query point q[k], the facets f with
    |q - cent_f| < b_f + pad, scanning the 3 x 3 x 3 buckets of side >= max(b) + pad around q."""
    fill = out.shape[0] > 0
    for k in prange(q.shape[0]):
        ix = int(math.floor((q[k, 0] - blo[0]) * binv))
        iy = int(math.floor((q[k, 1] - blo[1]) * binv))
        iz = int(math.floor((q[k, 2] - blo[2]) * binv))
        n = 0
        pos = start[k] if fill else 0
        for i in range(max(ix - 1, 0), min(ix + 2, nb[0])):
            for j in range(max(iy - 1, 0), min(iy + 2, nb[1])):
                for m in range(max(iz - 1, 0), min(iz + 2, nb[2])):
                    bk = (i * nb[1] + j) * nb[2] + m
                    for t in range(bstart[bk], bstart[bk + 1]):
                        f = border[t]
                        dx = q[k, 0] - cent[f, 0]
                        dy = q[k, 1] - cent[f, 1]
                        dz = q[k, 2] - cent[f, 2]
                        rr = b[f] + pad
                        if dx * dx + dy * dy + dz * dz < rr * rr:
                            if fill:
                                out[pos + n] = f
                            n += 1
        if fill:
            out[pos : pos + n] = np.sort(out[pos : pos + n])
        else:
            start[k + 1] = n


def window_lists(
    q: np.ndarray, pad: float, cent: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """For query points q (N,3) [m], the facets whose window (radius b (F,) [m] about the
    centroids cent (F,3)) reaches within ``pad`` [m] of the point, in CSR form: ``start``
    (N+1,) int64 and ``facets`` (K,) int32, each list ascending (one run of records)."""
    q = np.ascontiguousarray(q, dtype=np.float64)
    cent = np.ascontiguousarray(cent, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    side = float(b.max()) + float(pad)
    blo = cent.min(axis=0) - 1e-6 * side
    nb = (np.floor((cent.max(axis=0) - blo) / side).astype(np.int64) + 1).astype(np.int64)
    ijk = np.floor((cent - blo) / side).astype(np.int64)
    lin = (ijk[:, 0] * nb[1] + ijk[:, 1]) * nb[2] + ijk[:, 2]
    border = np.argsort(lin, kind="stable").astype(np.int64)
    bstart = np.zeros(int(np.prod(nb)) + 1, dtype=np.int64)
    np.add.at(bstart, lin + 1, 1)
    bstart = np.cumsum(bstart)
    start = np.zeros(len(q) + 1, dtype=np.int64)
    empty = np.zeros(0, dtype=np.int32)
    _window_pass(q, float(pad), cent, b, blo, 1.0 / side, nb, bstart, border, start, empty)
    start = np.cumsum(start)
    facets = np.empty(int(start[-1]), dtype=np.int32)
    if len(facets):
        _window_pass(q, float(pad), cent, b, blo, 1.0 / side, nb, bstart, border, start, facets)
    return start, facets


@njit(cache=True, parallel=True)
def correction_cells(
    p: np.ndarray,
    lo: np.ndarray,
    inv_h: float,
    ptr: np.ndarray,
    start: np.ndarray,
    facets: np.ndarray,
    grho: float,
    rec: np.ndarray,
    inv_rk: float,
    u: np.ndarray,
) -> None:
    """Correction C (N,) [m^2/s^2] at points p (N,3) from the cell lists of the grid cell each
    lies in (cell map ``ptr``, origin ``lo`` [m], 1 / spacing ``inv_h`` [1/m]; 0 where none)."""
    n0, n1, n2 = ptr.shape
    for k in prange(p.shape[0]):
        ix = min(max(int(math.floor((p[k, 0] - lo[0]) * inv_h)), 0), n0 - 1)
        iy = min(max(int(math.floor((p[k, 1] - lo[1]) * inv_h)), 0), n1 - 1)
        iz = min(max(int(math.floor((p[k, 2] - lo[2]) * inv_h)), 0), n2 - 1)
        c = ptr[ix, iy, iz]
        u[k] = 0.0
        if c >= 0:
            tmp = np.zeros(3)
            u[k] = correction_at(p[k], c, grho, start, facets, rec, inv_rk, tmp)


@njit(cache=True, parallel=True)
def difference_nodes(
    flo: np.ndarray,
    fh: float,
    lo: np.ndarray,
    inv_h: float,
    win_a: tuple,
    win_b: tuple,
    grho: float,
    out: np.ndarray,
) -> None:
    """C_a - C_b [m^2/s^2] at the nodes flo + fh (i, j, k) of the 3-D array ``out``: two
    corrections with their own windows, both from cell lists on the grid (lo, inv_h). A window
    ``win_*`` is the tuple (ptr, start, facets, rec, inv_rk) of :func:`correction_at`'s lists."""
    ptr_a, start_a, facets_a, rec_a, inv_rk_a = win_a
    ptr_b, start_b, facets_b, rec_b, inv_rk_b = win_b
    n0, n1, n2 = ptr_a.shape
    for i in prange(out.shape[0]):
        r = np.empty(3)
        tmp = np.zeros(3)
        r[0] = flo[0] + fh * i
        ix = int(math.floor((r[0] - lo[0]) * inv_h))
        for j in range(out.shape[1]):
            r[1] = flo[1] + fh * j
            iy = int(math.floor((r[1] - lo[1]) * inv_h))
            for m in range(out.shape[2]):
                r[2] = flo[2] + fh * m
                iz = int(math.floor((r[2] - lo[2]) * inv_h))
                v = 0.0
                if 0 <= ix < n0 and 0 <= iy < n1 and 0 <= iz < n2:
                    c = ptr_a[ix, iy, iz]
                    if c >= 0:
                        v += correction_at(r, c, grho, start_a, facets_a, rec_a, inv_rk_a, tmp)
                    c = ptr_b[ix, iy, iz]
                    if c >= 0:
                        v -= correction_at(r, c, grho, start_b, facets_b, rec_b, inv_rk_b, tmp)
                out[i, j, m] = v


def morton_order(points: np.ndarray, bits: int = 10) -> np.ndarray:
    """Permutation (N,) sorting points (N,3) [m] along the Morton (Z-order) curve of their
    bounding box (``bits`` per axis; Morton 1966, IBM technical report): nearby points get
    nearby indices, so records stored in this order are read in few contiguous runs."""
    p = np.asarray(points, dtype=np.float64)
    lo = p.min(axis=0)
    span = max(float((p.max(axis=0) - lo).max()), 1e-300)
    q = np.minimum(((p - lo) / span * (1 << bits)).astype(np.int64), (1 << bits) - 1)
    code = np.zeros(len(p), dtype=np.int64)
    for bit in range(bits):
        for axis in range(3):
            code |= ((q[:, axis] >> bit) & 1) << (3 * bit + axis)
    return np.argsort(code, kind="stable")
