"""Fast point-in-body and impact-facet queries against a closed triangle mesh (numba kernels).

Acceleration structure: a latitude/longitude grid over *directions* seen from the body origin (the
centre of mass, which must lie inside the body). Each cell lists, in CSR form, every facet whose
angular footprint can overlap the cell (the footprint is bounded by sampling the facet's edges and
padding one cell on every side, which also covers the great-circle bulge of the edges), with the
minimum and maximum radius at which a radial ray in that cell can cross one of them.

Point-in-body test (exact for any closed, consistently oriented mesh, star-shaped or not): count
the crossings of the radial ray from the point outward, i.e. the facets hit by the ray from the
origin through the point at a radius larger than the point's (Moller & Trumbore 1997, "Fast,
minimum storage ray/triangle intersection", J. Graphics Tools 2(1):21-28). An odd count means
inside. The cell's radius bounds answer most queries without any ray test: beyond ``rmax`` the
point is outside, below ``rmin`` it is inside (the origin is inside, so every radial ray crosses the
surface an odd number of times).

Rays through a shared edge or vertex could be counted twice; that set has measure zero and the
integrator's samples never aim at it on purpose.

Arrays: ``verts`` (V, 3) [m], ``faces`` (F, 3) int64, grid ``(nlat, nlon, cell_start (C+1,),
cell_facets (M,), cell_rmin (C,), cell_rmax (C,), r_bound)``, C = nlat * nlon, r_bound = largest
vertex radius [m] (the Brillouin sphere).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_EDGE_SAMPLES = 8
_DET_EPS = 1e-300


@njit(cache=True)
def cell_index(x: float, y: float, z: float, nlat: int, nlon: int) -> int:
    """Grid cell of the direction of (x, y, z) (need not be normalised; must be non-zero)."""
    r = np.sqrt(x * x + y * y + z * z)
    s = z / r
    if s > 1.0:
        s = 1.0
    elif s < -1.0:
        s = -1.0
    lat = np.arcsin(s)
    lon = np.arctan2(y, x)
    i = int((lat + 0.5 * np.pi) / np.pi * nlat)
    if i >= nlat:
        i = nlat - 1
    elif i < 0:
        i = 0
    j = int((lon + np.pi) / (2.0 * np.pi) * nlon)
    if j >= nlon:
        j = nlon - 1
    elif j < 0:
        j = 0
    return i * nlon + j


@njit(cache=True)
def ray_triangle(
    ox: float,
    oy: float,
    oz: float,
    dx: float,
    dy: float,
    dz: float,
    verts: np.ndarray,
    faces: np.ndarray,
    f: int,
    slack: float = 0.0,
) -> float:
    """Ray parameter t of the hit of o + t d with facet f (Moller-Trumbore), or NaN if none.

    Any t (also negative) is returned when the line hits the triangle; callers bound it.
    ``slack`` widens the barycentric bounds (0: exact, as the inside test's parity needs).
    """
    a = faces[f, 0]
    b = faces[f, 1]
    c = faces[f, 2]
    e1x = verts[b, 0] - verts[a, 0]
    e1y = verts[b, 1] - verts[a, 1]
    e1z = verts[b, 2] - verts[a, 2]
    e2x = verts[c, 0] - verts[a, 0]
    e2y = verts[c, 1] - verts[a, 1]
    e2z = verts[c, 2] - verts[a, 2]
    px = dy * e2z - dz * e2y
    py = dz * e2x - dx * e2z
    pz = dx * e2y - dy * e2x
    det = e1x * px + e1y * py + e1z * pz
    if abs(det) < _DET_EPS:
        return np.nan
    inv = 1.0 / det
    tx = ox - verts[a, 0]
    ty = oy - verts[a, 1]
    tz = oz - verts[a, 2]
    u = (tx * px + ty * py + tz * pz) * inv
    if u < -slack or u > 1.0 + slack:
        return np.nan
    qx = ty * e1z - tz * e1y
    qy = tz * e1x - tx * e1z
    qz = tx * e1y - ty * e1x
    v = (dx * qx + dy * qy + dz * qz) * inv
    if v < -slack or u + v > 1.0 + slack:
        return np.nan
    return (e2x * qx + e2y * qy + e2z * qz) * inv


@njit(cache=True)
def _facet_cells(
    verts: np.ndarray, faces: np.ndarray, f: int, nlat: int, nlon: int, out: np.ndarray
) -> int:
    """Write the cells overlapped by facet f into ``out``; return how many."""
    ns = _EDGE_SAMPLES
    lat_min = 1e9
    lat_max = -1e9
    lon_ref = 0.0
    dlon_min = 1e9
    dlon_max = -1e9
    first = True
    for e in range(3):
        p = faces[f, e]
        q = faces[f, (e + 1) % 3]
        for k in range(ns):
            w = k / ns
            x = (1.0 - w) * verts[p, 0] + w * verts[q, 0]
            y = (1.0 - w) * verts[p, 1] + w * verts[q, 1]
            z = (1.0 - w) * verts[p, 2] + w * verts[q, 2]
            r = np.sqrt(x * x + y * y + z * z)
            lat = np.arcsin(min(1.0, max(-1.0, z / r)))
            lon = np.arctan2(y, x)
            if first:
                lon_ref = lon
                first = False
            d = lon - lon_ref
            while d > np.pi:
                d -= 2.0 * np.pi
            while d < -np.pi:
                d += 2.0 * np.pi
            lat_min = min(lat_min, lat)
            lat_max = max(lat_max, lat)
            dlon_min = min(dlon_min, d)
            dlon_max = max(dlon_max, d)
    full_lon = False
    # A facet around a pole: its footprint holds the pole and every longitude.
    for sgn in (1.0, -1.0):
        t = ray_triangle(0.0, 0.0, 0.0, 0.0, 0.0, sgn, verts, faces, f)
        if not np.isnan(t) and t > 0.0:
            full_lon = True
            if sgn > 0:
                lat_max = 0.5 * np.pi
            else:
                lat_min = -0.5 * np.pi
    dlat = np.pi / nlat
    dlo = 2.0 * np.pi / nlon
    i0 = int((lat_min + 0.5 * np.pi) / dlat) - 1
    i1 = int((lat_max + 0.5 * np.pi) / dlat) + 1
    i0 = max(i0, 0)
    i1 = min(i1, nlat - 1)
    # Cells near a pole are narrow in longitude: a facet there spans many of them.
    if dlon_max - dlon_min > np.pi:
        full_lon = True
    if (i0 == 0) or (i1 == nlat - 1):
        # Padding in longitude is not enough inside the polar cap rows; take them whole.
        full_lon = (
            full_lon or (lat_min < -0.5 * np.pi + 2 * dlat) or (lat_max > 0.5 * np.pi - 2 * dlat)
        )
    n = 0
    if full_lon:
        for i in range(i0, i1 + 1):
            for j in range(nlon):
                out[n] = i * nlon + j
                n += 1
        return n
    j0 = int(np.floor((lon_ref + dlon_min + np.pi) / dlo)) - 1
    j1 = int(np.floor((lon_ref + dlon_max + np.pi) / dlo)) + 1
    if j1 - j0 + 1 >= nlon:
        j0 = 0
        j1 = nlon - 1
    for i in range(i0, i1 + 1):
        # Longitude padding grows towards the poles where a fixed angular margin spans more cells.
        c = np.cos(
            min(0.5 * np.pi, max(abs(i * dlat - 0.5 * np.pi), abs((i + 1) * dlat - 0.5 * np.pi)))
        )
        extra = 0
        if c > 1e-12:
            extra = int(np.ceil(dlat / (dlo * c))) - 1
            extra = min(max(extra, 0), nlon)
        jj0 = j0 - extra
        jj1 = j1 + extra
        if jj1 - jj0 + 1 >= nlon:
            jj0 = 0
            jj1 = nlon - 1
        for j in range(jj0, jj1 + 1):
            out[n] = i * nlon + (j % nlon)
            n += 1
    return n


@njit(cache=True)
def build_grid(verts: np.ndarray, faces: np.ndarray, nlat: int, nlon: int) -> tuple:
    """Build the direction grid: ``(cell_start, cell_facets, cell_rmin, cell_rmax, r_bound)``.

    Parameters
    ----------
    verts : (V, 3) float64 [m]
        Vertex positions about the origin (inside the body).
    faces : (F, 3) int64
        Vertex indices of each facet.
    nlat, nlon : int
        Cells in latitude and longitude.
    """
    nf = faces.shape[0]
    nc = nlat * nlon
    buf = np.empty(nlat * nlon, dtype=np.int64)
    counts = np.zeros(nc + 1, dtype=np.int64)
    for f in range(nf):
        n = _facet_cells(verts, faces, f, nlat, nlon, buf)
        for k in range(n):
            counts[buf[k] + 1] += 1
    cell_start = np.cumsum(counts)
    cell_facets = np.empty(cell_start[-1], dtype=np.int64)
    fill = cell_start[:-1].copy()
    cell_rmin = np.full(nc, np.inf)
    cell_rmax = np.zeros(nc)
    r_bound = 0.0
    for f in range(nf):
        # Radius bounds of the facet: the plane distance bounds |p| from below over the triangle
        # (a convex set), the largest vertex radius bounds it from above.
        a = faces[f, 0]
        b = faces[f, 1]
        c = faces[f, 2]
        e1 = verts[b] - verts[a]
        e2 = verts[c] - verts[a]
        nx = e1[1] * e2[2] - e1[2] * e2[1]
        ny = e1[2] * e2[0] - e1[0] * e2[2]
        nz = e1[0] * e2[1] - e1[1] * e2[0]
        nn = np.sqrt(nx * nx + ny * ny + nz * nz)
        rmax = 0.0
        rmin = np.inf
        for k in range(3):
            v = faces[f, k]
            rv = np.sqrt(verts[v, 0] ** 2 + verts[v, 1] ** 2 + verts[v, 2] ** 2)
            rmax = max(rmax, rv)
            rmin = min(rmin, rv)
        if nn > 0.0:
            rmin = min(rmin, abs(nx * verts[a, 0] + ny * verts[a, 1] + nz * verts[a, 2]) / nn)
        r_bound = max(r_bound, rmax)
        n = _facet_cells(verts, faces, f, nlat, nlon, buf)
        for k in range(n):
            cc = buf[k]
            cell_facets[fill[cc]] = f
            fill[cc] += 1
            cell_rmin[cc] = min(cell_rmin[cc], rmin)
            cell_rmax[cc] = max(cell_rmax[cc], rmax)
    return cell_start, cell_facets, cell_rmin, cell_rmax, r_bound


@njit(cache=True)
def neighbourhood_rmax(cell_rmax: np.ndarray, nlat: int, nlon: int, alpha: float) -> np.ndarray:
    """Largest ``cell_rmax`` over all cells within angle ``alpha`` [rad] of each cell.

    Gives a rigorous lower bound of the distance from a point p (|p| = r, in cell c) to the
    surface: ``min(r - rmax_nb[c], r sin(alpha))`` (surface points within alpha of p's direction
    lie below rmax_nb; the others are at least r sin(alpha) away), which lets the integrator
    space its surface samples by the clearance instead of a fixed length.
    """
    dlat = np.pi / nlat
    dlo = 2.0 * np.pi / nlon
    out = np.zeros(nlat * nlon)
    ki = int(np.ceil(alpha / dlat)) + 1
    for i in range(nlat):
        for j in range(nlon):
            m = 0.0
            for ii in range(max(0, i - ki), min(nlat - 1, i + ki) + 1):
                # Points within alpha of each other differ in longitude by at most
                # asin(sin(alpha) / cos(lat)); the row's edge nearest a pole bounds lat.
                lat_pole = max(abs(ii * dlat - 0.5 * np.pi), abs((ii + 1) * dlat - 0.5 * np.pi))
                if alpha >= 0.5 * np.pi - lat_pole - 1e-12:
                    kj = nlon
                else:
                    dl = np.arcsin(min(1.0, np.sin(alpha) / np.cos(lat_pole)))
                    kj = int(np.ceil(dl / dlo)) + 1
                if 2 * kj + 1 >= nlon:
                    for jj in range(nlon):
                        m = max(m, cell_rmax[ii * nlon + jj])
                else:
                    for jj in range(j - kj, j + kj + 1):
                        m = max(m, cell_rmax[ii * nlon + (jj % nlon)])
            out[i * nlon + j] = m
    return out


@njit(cache=True)
def clearance(
    x: float,
    y: float,
    z: float,
    nlat: int,
    nlon: int,
    rmax_nb: np.ndarray,
    r_bound: float,
    sin_alpha: np.ndarray,
) -> float:
    """Lower bound [m] of the distance from body-fixed (x, y, z) to the surface (0 if unknown).

    ``rmax_nb`` (L, C) and ``sin_alpha`` (L,): neighbourhood maxima for L angles (each gives a
    valid bound; the best is returned).
    """
    r = np.sqrt(x * x + y * y + z * z)
    best = r - r_bound
    if best >= r * sin_alpha[sin_alpha.shape[0] - 1]:
        return best
    c = cell_index(x, y, z, nlat, nlon)
    for k in range(sin_alpha.shape[0]):
        d = min(r - rmax_nb[k, c], r * sin_alpha[k])
        if d > best:
            best = d
    return max(best, 0.0)


@njit(cache=True)
def inside(
    x: float,
    y: float,
    z: float,
    verts: np.ndarray,
    faces: np.ndarray,
    nlat: int,
    nlon: int,
    cell_start: np.ndarray,
    cell_facets: np.ndarray,
    cell_rmin: np.ndarray,
    cell_rmax: np.ndarray,
    r_bound: float,
) -> bool:
    """True if body-fixed point (x, y, z) [m] is inside the closed mesh (ray parity)."""
    r = np.sqrt(x * x + y * y + z * z)
    if r >= r_bound:
        return False
    if r == 0.0:
        return True
    c = cell_index(x, y, z, nlat, nlon)
    if r > cell_rmax[c]:
        return False
    if r < cell_rmin[c]:
        return True
    ux = x / r
    uy = y / r
    uz = z / r
    count = 0
    for k in range(cell_start[c], cell_start[c + 1]):
        t = ray_triangle(0.0, 0.0, 0.0, ux, uy, uz, verts, faces, cell_facets[k])
        if not np.isnan(t) and t > r:
            count += 1
    return count % 2 == 1


@njit(cache=True)
def radial_surface(
    x: float,
    y: float,
    z: float,
    verts: np.ndarray,
    faces: np.ndarray,
    nlat: int,
    nlon: int,
    cell_start: np.ndarray,
    cell_facets: np.ndarray,
) -> tuple:
    """Crossing of the radial line through (x, y, z) nearest to the point.

    Returns ``(facet, rho)``: the facet and the radius [m] of its crossing with the ray from the
    origin along the point's direction whose radius is closest to |p|; ``(-1, nan)`` if none.
    """
    r = np.sqrt(x * x + y * y + z * z)
    ux = x / r
    uy = y / r
    uz = z / r
    c = cell_index(x, y, z, nlat, nlon)
    best = -1
    best_rho = np.nan
    best_d = np.inf
    for k in range(cell_start[c], cell_start[c + 1]):
        f = cell_facets[k]
        t = ray_triangle(0.0, 0.0, 0.0, ux, uy, uz, verts, faces, f)
        if not np.isnan(t) and t > 0.0 and abs(t - r) < best_d:
            best_d = abs(t - r)
            best = f
            best_rho = t
    return best, best_rho


@njit(cache=True)
def segment_hit(
    ax: float,
    ay: float,
    az: float,
    bx: float,
    by: float,
    bz: float,
    verts: np.ndarray,
    faces: np.ndarray,
    nlat: int,
    nlon: int,
    cell_start: np.ndarray,
    cell_facets: np.ndarray,
) -> tuple:
    """First facet crossed by the segment a -> b; returns ``(facet, s)`` with s in [0, 1].

    Searches the facets of the cells of both end points (facets are registered with one cell of
    padding, so a short segment cannot miss its facet). ``(-1, nan)`` when nothing is crossed.
    """
    dx = bx - ax
    dy = by - ay
    dz = bz - az
    best = -1
    best_s = np.inf
    ca = cell_index(ax, ay, az, nlat, nlon)
    cb = cell_index(bx, by, bz, nlat, nlon)
    for pass_ in range(2):
        c = ca if pass_ == 0 else cb
        if pass_ == 1 and cb == ca:
            break
        for k in range(cell_start[c], cell_start[c + 1]):
            f = cell_facets[k]
            s = ray_triangle(ax, ay, az, dx, dy, dz, verts, faces, f)
            if not np.isnan(s) and s >= -1e-9 and s <= 1.0 + 1e-9 and s < best_s:
                best_s = s
                best = f
    if best < 0:
        return -1, np.nan
    return best, min(1.0, max(0.0, best_s))


@njit(cache=True)
def inside_batch(
    points: np.ndarray,
    verts: np.ndarray,
    faces: np.ndarray,
    nlat: int,
    nlon: int,
    cell_start: np.ndarray,
    cell_facets: np.ndarray,
    cell_rmin: np.ndarray,
    cell_rmax: np.ndarray,
    r_bound: float,
) -> np.ndarray:
    """``inside`` for (N, 3) body-fixed points [m] -> (N,) bool."""
    n = points.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        out[i] = inside(
            points[i, 0],
            points[i, 1],
            points[i, 2],
            verts,
            faces,
            nlat,
            nlon,
            cell_start,
            cell_facets,
            cell_rmin,
            cell_rmax,
            r_bound,
        )
    return out


@njit(cache=True)
def inside_bruteforce(points: np.ndarray, verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Reference point-in-mesh test without the grid (ray parity along +z-ish), for tests."""
    n = points.shape[0]
    out = np.empty(n, dtype=np.bool_)
    # An irrational-looking direction keeps the test ray off edges of structured meshes.
    dx, dy, dz = 0.2718281828, 0.3141592653, 0.9100000001
    nd = np.sqrt(dx * dx + dy * dy + dz * dz)
    dx /= nd
    dy /= nd
    dz /= nd
    for i in range(n):
        count = 0
        for f in range(faces.shape[0]):
            t = ray_triangle(points[i, 0], points[i, 1], points[i, 2], dx, dy, dz, verts, faces, f)
            if not np.isnan(t) and t > 0.0:
                count += 1
        out[i] = count % 2 == 1
    return out
