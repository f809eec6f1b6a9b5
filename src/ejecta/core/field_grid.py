"""Fast gravity: a cubic B-spline potential grid blended into spherical harmonics (numba).

Inside the sphere ``r <= r_in`` the potential is the tensor-product cubic B-spline

    U(x) = sum_ijk c_ijk B((x - x0)/h - i) B((y - y0)/h - j) B((z - z0)/h - k)

whose coefficients interpolate node values (Unser 1999, IEEE Signal Processing Magazine 16(6):22,
"Splines: a perfect fit for signal and image processing"); the acceleration is its exact gradient,
so the field is conservative (the Jacobi integral of the interpolated field is exact) and C^1.
Outside ``r_out`` the exterior spherical-harmonic series is used, truncated adaptively at the
degree where (R_B / r)^n < tol. Between ``r_in`` and ``r_out`` the potentials are blended with a
quintic smoothstep s(r) and the acceleration is the gradient of the blend
``a = (1 - s) a_g + s a_h + (U_h - U_g) s'(r) r / |r|`` (still conservative).

Optionally, points closer than ``exact_below`` to the surface are evaluated with the exact
polyhedron instead (:mod:`ejecta.core.polyhedron`), trading speed for exactness in the thin layer
where facet-scale structure limits the interpolation: cells near the surface carry a list of the
facets that can be that close (CSR arrays), and the point's distance d to them decides. Between
``BLEND_START * exact_below`` and ``exact_below`` the two potentials are blended with a quintic
step s(d) and the acceleration is the gradient of the blend (using grad d = (r - q)/d, q the
nearest surface point), so the field stays continuous and conservative through the hand-over.

Kernel data: ``(coef, lo, inv_h, r_in, r_out, mu, rref, C, S, r_brill, tol, cell_ptr,
cell_start, cell_facets, cell_lb, exact_below^2, *pdata, *nsdata)`` with coef (nx, ny, nz)
B-spline coefficients, lo (3,) the position of node (0, 0, 0) [m], inv_h [1/m], the radii [m],
the harmonic data of :mod:`ejecta.core.harmonics` (C, S unnormalised; the series is that
module's :func:`~ejecta.core.harmonics.sum_at`, truncated adaptively here), cell_ptr
(nx-1, ny-1, nz-1) int64 (-1: no list; shape (1, 1, 1) when unused), cell_start (M+1,),
cell_facets (K,), cell_lb (M,) a lower bound of each listed cell's distance to the surface [m],
then the seven items of the polyhedron kernel data (flattened: numba's parallel loops reject
nested tuples), then the five items of the near-surface correction of
:mod:`ejecta.core.near_surface` (ns_ptr of shape (1, 1, 1) when unused), then the three items
of the fine layer ``(fcoef, flo, finv_h)``: float32 B-spline coefficients (mx, my, mz) on a
box of spacing 1 / finv_h [m] with node (0, 0, 0) at flo [m] (shape (1, 1, 1) when unused).
With the correction, the grid holds the smooth remainder U - C and the field inside ``r_in``
is ``spline + C``: the windowed closed-form terms of the facets near the point, with no sum over
the whole mesh. With the fine layer (two-level singularity subtraction), the coarse grid holds
U - C_w for wide windows (never evaluated at run time), the fine box holds C_w - C_n, and the
field is ``spline + fine spline + C_n`` with the narrow windows C_n of the fine spacing (fewer
facets per point); the fine spline is exactly zero outside the box (its outer three layers of
coefficients are zero), so the field is C^1 everywhere.
"""

import math

import numpy as np
from numba import njit, prange

from ejecta.core import harmonics as _h
from ejecta.core import near_surface as _ns
from ejecta.core import polyhedron as _poly

#: The exact -> grid hand-over starts at this fraction of exact_below from the surface.
BLEND_START = 0.5

#: Revision of the maths this module calls in :mod:`ejecta.core.near_surface`,
#: :mod:`ejecta.core.harmonics` and :mod:`ejecta.core.polyhedron`. Bump it with any change there:
#: :mod:`ejecta.kernel_binding` keys the integrator and filter copies bound to this kernel by
#: this module's source text only, and numba's on-disk cache does not see called modules.
CALLEE_REVISION = 3  # 3: fine layer, window lists in numba (2: packed facet records)


@njit(cache=True, fastmath=True, inline="always")
def _bspline4(t: float) -> tuple:
    """Cubic B-spline weights of the 4 nodes around fractional position t and their derivatives."""
    s = 1.0 - t
    t2 = t * t
    w0 = s * s * s / 6.0
    w1 = (3.0 * t2 * t - 6.0 * t2 + 4.0) / 6.0
    w2 = (-3.0 * t2 * t + 3.0 * t2 + 3.0 * t + 1.0) / 6.0
    w3 = t2 * t / 6.0
    d0 = -0.5 * s * s
    d1 = 1.5 * t2 - 2.0 * t
    d2 = -1.5 * t2 + t + 0.5
    d3 = 0.5 * t2
    return (w0, w1, w2, w3), (d0, d1, d2, d3)


@njit(cache=True, fastmath=True)
def _spline_sum(r: np.ndarray, coef: np.ndarray, lo: np.ndarray, inv_h: float) -> tuple:
    """(U, dU/dx, dU/dy, dU/dz) of the cubic B-spline with coefficients ``coef`` on the grid of
    origin ``lo`` [m] and 1 / spacing ``inv_h`` [1/m] at r (3,) [m] (stencil must be in bounds)."""
    ux = (r[0] - lo[0]) * inv_h
    uy = (r[1] - lo[1]) * inv_h
    uz = (r[2] - lo[2]) * inv_h
    ix = int(math.floor(ux))
    iy = int(math.floor(uy))
    iz = int(math.floor(uz))
    wx, dx = _bspline4(ux - ix)
    wy, dy = _bspline4(uy - iy)
    wz, dz = _bspline4(uz - iz)
    u = 0.0
    gx = 0.0
    gy = 0.0
    gz = 0.0
    for a in range(4):
        for b in range(4):
            c0 = coef[ix - 1 + a, iy - 1 + b, iz - 1]
            c1 = coef[ix - 1 + a, iy - 1 + b, iz]
            c2 = coef[ix - 1 + a, iy - 1 + b, iz + 1]
            c3 = coef[ix - 1 + a, iy - 1 + b, iz + 2]
            su = c0 * wz[0] + c1 * wz[1] + c2 * wz[2] + c3 * wz[3]
            sdz = c0 * dz[0] + c1 * dz[1] + c2 * dz[2] + c3 * dz[3]
            wab = wx[a] * wy[b]
            u += wab * su
            gx += dx[a] * wy[b] * su
            gy += wx[a] * dy[b] * su
            gz += wab * sdz
    return u, gx * inv_h, gy * inv_h, gz * inv_h


@njit(cache=True, fastmath=True)
def _spline_eval(
    r: np.ndarray, coef: np.ndarray, lo: np.ndarray, inv_h: float, out: np.ndarray
) -> float:
    """The B-spline's value [m^2/s^2]; its gradient into ``out`` (3,) [m/s^2]."""
    u, out[0], out[1], out[2] = _spline_sum(r, coef, lo, inv_h)
    return u


@njit(cache=True, fastmath=True)
def _degree_for(r: float, r_brill: float, tol: float, nmax: int) -> int:
    if r <= r_brill:
        return nmax
    n = int(math.ceil(math.log(tol) / math.log(r_brill / r)))
    if n < 2:
        n = 2
    return min(n, nmax)


@njit(cache=True, fastmath=True)
def _tri_closest_point(r: np.ndarray, verts: np.ndarray, faces: np.ndarray, f: int) -> tuple:
    """Closest point (qx, qy, qz) of facet f to r and the squared distance, with scalars only.

    Ericson 2005, "Real-Time Collision Detection", sec. 5.1.5 (Voronoi regions of a triangle).
    """
    i0 = faces[f, 0]
    i1 = faces[f, 1]
    i2 = faces[f, 2]
    ax, ay, az = verts[i0, 0], verts[i0, 1], verts[i0, 2]
    abx, aby, abz = verts[i1, 0] - ax, verts[i1, 1] - ay, verts[i1, 2] - az
    acx, acy, acz = verts[i2, 0] - ax, verts[i2, 1] - ay, verts[i2, 2] - az
    apx, apy, apz = r[0] - ax, r[1] - ay, r[2] - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    # parameters (v, w) of q = a + v ab + w ac
    if d1 <= 0.0 and d2 <= 0.0:
        v, w = 0.0, 0.0
    else:
        bpx, bpy, bpz = apx - abx, apy - aby, apz - abz
        d3 = abx * bpx + aby * bpy + abz * bpz
        d4 = acx * bpx + acy * bpy + acz * bpz
        vc = d1 * d4 - d3 * d2
        cpx, cpy, cpz = apx - acx, apy - acy, apz - acz
        d5 = abx * cpx + aby * cpy + abz * cpz
        d6 = acx * cpx + acy * cpy + acz * cpz
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0.0 and d4 <= d3:
            v, w = 1.0, 0.0
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            v, w = d1 / (d1 - d3), 0.0
        elif d6 >= 0.0 and d5 <= d6:
            v, w = 0.0, 1.0
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            v, w = 0.0, d2 / (d2 - d6)
        elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
            w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
            v = 1.0 - w
        else:
            den = 1.0 / (va + vb + vc)
            v, w = vb * den, vc * den
    qx = ax + v * abx + w * acx
    qy = ay + v * aby + w * acy
    qz = az + v * abz + w * acz
    dx, dy, dz = r[0] - qx, r[1] - qy, r[2] - qz
    return dx * dx + dy * dy + dz * dz, qx, qy, qz


@njit(cache=True, fastmath=True, inline="always")
def _smooth_eval(r: np.ndarray, data: tuple, out: np.ndarray) -> float:
    """Grid field inside r_in: the B-spline, plus the fine layer's B-spline inside its box, plus,
    where listed, the near-surface correction."""
    lo, inv_h = data[1], data[2]
    u, out[0], out[1], out[2] = _spline_sum(r, data[0], lo, inv_h)
    fcoef = data[28]
    if fcoef.shape[0] > 1:
        # Fine layer: zero outside [1, n - 3] cells per axis (its outer coefficients are 0).
        flo, finv = data[29], data[30]
        fx = int(math.floor((r[0] - flo[0]) * finv))
        fy = int(math.floor((r[1] - flo[1]) * finv))
        fz = int(math.floor((r[2] - flo[2]) * finv))
        if (
            1 <= fx <= fcoef.shape[0] - 3
            and 1 <= fy <= fcoef.shape[1] - 3
            and 1 <= fz <= fcoef.shape[2] - 3
        ):
            uf, ax, ay, az = _spline_sum(r, fcoef, flo, finv)
            u += uf
            out[0] += ax
            out[1] += ay
            out[2] += az
    ns_ptr = data[23]
    if ns_ptr.shape[0] > 1:
        ix = int(math.floor((r[0] - lo[0]) * inv_h))
        iy = int(math.floor((r[1] - lo[1]) * inv_h))
        iz = int(math.floor((r[2] - lo[2]) * inv_h))
        c = ns_ptr[ix, iy, iz]
        if c >= 0:
            u += _ns.correction_at(r, c, data[16], data[24], data[25], data[26], data[27], out)
    return u


@njit(cache=True, fastmath=True)
def _exact_shell_eval(r: np.ndarray, data: tuple, out: np.ndarray) -> tuple:
    """The validation option ``exact_below > 0``: (True, U) with the acceleration in ``out``
    where r is within exact_below of the surface (exact polyhedron, blended into the grid
    field), else (False, 0.0) with ``out`` untouched."""
    lo, inv_h = data[1], data[2]
    cell_ptr, cell_start, cell_facets, cell_lb, exact_d2 = data[11:16]
    ix = int(math.floor((r[0] - lo[0]) * inv_h))
    iy = int(math.floor((r[1] - lo[1]) * inv_h))
    iz = int(math.floor((r[2] - lo[2]) * inv_h))
    c = cell_ptr[ix, iy, iz]
    # cell_lb: lower bound of the distance from the cell to the surface.
    if c < 0 or cell_lb[c] * cell_lb[c] >= exact_d2:
        return False, 0.0
    verts = data[17]
    faces = data[18]
    best = np.inf
    qx = qy = qz = 0.0
    for q in range(cell_start[c], cell_start[c + 1]):
        d2, px, py, pz = _tri_closest_point(r, verts, faces, cell_facets[q])
        if d2 < best:
            best, qx, qy, qz = d2, px, py, pz
    if best >= exact_d2:
        return False, 0.0
    pdata = (data[16], data[17], data[18], data[19], data[20], data[21], data[22])
    d = math.sqrt(best)
    d_lo = BLEND_START * math.sqrt(exact_d2)
    if d <= d_lo:
        return True, _poly.accel_potential_at(r, pdata, out)
    # Smooth hand-over exact -> grid across [d_lo, exact_below]: blend the potentials with a
    # quintic step in the distance d to the surface and take the gradient of the blend, so the
    # field stays conservative and continuous.
    ae = np.empty(3)
    ue = _poly.accel_potential_at(r, pdata, ae)
    ug = _smooth_eval(r, data, out)
    width = math.sqrt(exact_d2) - d_lo
    x = (d - d_lo) / width
    s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
    ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / width
    k = (ug - ue) * ds / d
    out[0] = s * out[0] + (1.0 - s) * ae[0] + k * (r[0] - qx)
    out[1] = s * out[1] + (1.0 - s) * ae[1] + k * (r[1] - qy)
    out[2] = s * out[2] + (1.0 - s) * ae[2] + k * (r[2] - qz)
    return True, s * ug + (1.0 - s) * ue


@njit(cache=True, fastmath=True, inline="always")
def accel_potential_at(r: np.ndarray, data: tuple, out: np.ndarray) -> float:
    """Acceleration (3,) [m/s^2] into ``out``; returns U [m^2/s^2] (module docstring).

    Inlined (numba IR) into its callers, and the kernel-data items are read one by one: a call
    boundary or a tuple slice copies and reference-counts the whole tuple, which cost more than
    the B-spline itself (measured ~0.4 us per boundary).
    """
    rr = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    r_in = data[3]
    if rr <= r_in:
        if data[15] > 0.0:
            done, u = _exact_shell_eval(r, data, out)
            if done:
                return u
        return _smooth_eval(r, data, out)
    r_out, mu, rref, cc, ss = data[4], data[5], data[6], data[7], data[8]
    nmax = _degree_for(rr, data[9], data[10], cc.shape[0] - 1)
    if rr >= r_out:
        return _h.sum_at(r, mu, rref, cc, ss, nmax, out)
    ug = _smooth_eval(r, data, out)
    gx, gy, gz = out[0], out[1], out[2]
    uh = _h.sum_at(r, mu, rref, cc, ss, nmax, out)
    x = (rr - r_in) / (r_out - r_in)
    s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
    ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / (r_out - r_in)
    k = (uh - ug) * ds / rr
    out[0] = (1.0 - s) * gx + s * out[0] + k * r[0]
    out[1] = (1.0 - s) * gy + s * out[1] + k * r[1]
    out[2] = (1.0 - s) * gz + s * out[2] + k * r[2]
    return (1.0 - s) * ug + s * uh


@njit(cache=True, fastmath=True)
def accel_into(r: np.ndarray, data: tuple, out: np.ndarray) -> None:
    """Acceleration (3,) [m/s^2] at body-fixed r (3,) [m] (kernel convention)."""
    accel_potential_at(r, data, out)


@njit(cache=True, fastmath=True)
def potential_at(r: np.ndarray, data: tuple) -> float:
    """Potential U [m^2/s^2] at body-fixed r (3,) [m] (kernel convention)."""
    tmp = np.empty(3)
    return accel_potential_at(r, data, tmp)


@njit(cache=True, parallel=True)
def accel_potential_batch(p: np.ndarray, data: tuple, a: np.ndarray, u: np.ndarray) -> None:
    """Accelerations (N,3) and potentials (N,) at p (N,3), parallel over points."""
    for k in prange(p.shape[0]):
        u[k] = accel_potential_at(p[k], data, a[k])


#: Digit width [bits] of the radix sort in :func:`locality_order` (4,096 counters a pass).
_RADIX_BITS = 12


@njit(cache=True)
def locality_order(p: np.ndarray, lo: np.ndarray, inv_h: float, n: int) -> np.ndarray:
    """The order (N,) of points p (N,3) by grid cell, row-major: an LSD radix sort, O(N).

    Cells of the grid with origin ``lo`` [m], 1 / spacing ``inv_h`` [1/m] and ``n`` nodes a side;
    points beyond the grid go to the edge cells. The sort is stable (within a cell the caller's
    order is kept), so the order equals ``numpy.argsort(key, kind="stable")``; two passes of
    :data:`_RADIX_BITS` bits cover grids of up to 256 nodes a side, three up to 4,096.
    """
    m = p.shape[0]
    key = np.empty(m, dtype=np.int64)
    for k in range(m):
        c = 0
        for d in range(3):
            i = int(math.floor((p[k, d] - lo[d]) * inv_h))
            c = c * n + min(max(i, 0), n - 1)
        key[k] = c
    order = np.arange(m)
    tmp = np.empty(m, dtype=np.int64)
    radix = 1 << _RADIX_BITS
    count = np.empty(radix + 1, dtype=np.int64)
    shift = 0
    top = n * n * n
    while (top >> shift) > 0:
        count[:] = 0
        for k in range(m):  # the histogram does not depend on the order
            count[((key[k] >> shift) & (radix - 1)) + 1] += 1
        for r in range(radix):
            count[r + 1] += count[r]
        for k in range(m):
            i = order[k]
            dgt = (key[i] >> shift) & (radix - 1)
            tmp[count[dgt]] = i
            count[dgt] += 1
        order, tmp = tmp, order
        shift += _RADIX_BITS
    return order


# ----------------------------------------------------------------------------------------------
# Precomputation helpers
# ----------------------------------------------------------------------------------------------


@njit(cache=True, parallel=True)
def polyhedron_nodes(p: np.ndarray, data: tuple, u: np.ndarray, omega: np.ndarray) -> None:
    """Polyhedron potential u (N,) and solid-angle sum omega (N,) at nodes p (N,3)."""
    for k in prange(p.shape[0]):
        u[k], omega[k] = _poly.potential_omega_at(p[k], data)


@njit(cache=True, parallel=True)
def harmonics_nodes(
    p: np.ndarray, mu: float, rref: float, cc: np.ndarray, ss: np.ndarray, u: np.ndarray
) -> None:
    """Harmonic potential u (N,) at nodes p (N,3) outside the Brillouin sphere."""
    nmax = cc.shape[0] - 1
    for k in prange(p.shape[0]):
        tmp = np.empty(3)
        u[k] = _h.sum_at(p[k], mu, rref, cc, ss, nmax, tmp)


@njit(cache=True, parallel=True)
def cell_lower_bounds(
    centres: np.ndarray,
    cell_start: np.ndarray,
    cell_facets: np.ndarray,
    verts: np.ndarray,
    faces: np.ndarray,
    half_diag: float,
) -> np.ndarray:
    """Lower bound (M,) of each listed cell's distance to its facets: d(centre) - sqrt(3) h / 2."""
    m = cell_start.shape[0] - 1
    out = np.empty(m)
    for c in prange(m):
        best = np.inf
        for q in range(cell_start[c], cell_start[c + 1]):
            d2 = _tri_closest_point(centres[c], verts, faces, cell_facets[q])[0]
            if d2 < best:
                best = d2
        out[c] = max(0.0, math.sqrt(best) - half_diag)
    return out


@njit(cache=True, parallel=True)
def nearest_facets(
    p: np.ndarray, cand: np.ndarray, verts: np.ndarray, faces: np.ndarray, dist: np.ndarray
) -> None:
    """Distances dist (N, K) from points p (N,3) to candidate facets cand (N, K)."""
    for k in prange(p.shape[0]):
        for j in range(cand.shape[1]):
            f = cand[k, j]
            dist[k, j] = math.sqrt(_tri_closest_point(p[k], verts, faces, f)[0])


@njit(cache=True)
def laplace_fill(u: np.ndarray, fixed: np.ndarray, iters: int, omega: float) -> None:
    """Fill the free nodes of u (3D) with the discrete harmonic (7-point Laplace) interpolant
    of the fixed nodes by successive over-relaxation (in place)."""
    nx, ny, nz = u.shape
    idx = np.argwhere(~fixed)
    for _ in range(iters):
        for q in range(idx.shape[0]):
            i, j, k = idx[q, 0], idx[q, 1], idx[q, 2]
            if i == 0 or j == 0 or k == 0 or i == nx - 1 or j == ny - 1 or k == nz - 1:
                continue
            avg = (
                u[i - 1, j, k]
                + u[i + 1, j, k]
                + u[i, j - 1, k]
                + u[i, j + 1, k]
                + u[i, j, k - 1]
                + u[i, j, k + 1]
            ) / 6.0
            u[i, j, k] += omega * (avg - u[i, j, k])
