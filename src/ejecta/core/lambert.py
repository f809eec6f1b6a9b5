"""Lambert's problem: Izzo's algorithm with Householder iterations, numba kernels.

Reference: D. Izzo, "Revisiting Lambert's problem", Celestial Mechanics and Dynamical Astronomy
121 (2015) 1-15, doi:10.1007/s10569-014-9587-y (arXiv:1403.2705). Equation numbers below refer to
that paper. The time-of-flight expressions (Lagrange, Battin's hypergeometric series, Lancaster),
the initial guesses (eqs. 30-31), the third-order Householder update and the Halley search of the
multi-revolution minimum time follow the paper and its reference implementation in pykep.

Departures from the reference implementation, for robustness:

- lambda^2 = 1 - c/s is clamped to [0, 1]: within ~1e-6 deg of 180 deg rounding makes it slightly
  negative and the reference code returns NaN.
- The transfer-plane normal is taken from the cross product without renormalising the tangential
  unit vectors: near 180 deg the normal's rounding error lies along r1 and r2, which the tangential
  directions cross(h, r) do not see, so the velocities stay accurate to ~1e-16 relative.
- The "prograde" test uses h_z >= 0 (pykep raises when h_z == 0 exactly; here a transfer plane that
  contains the z axis counts its short way as prograde).
- Every Householder result is checked (finite, converged, on the requested multi-revolution branch,
  i.e. on the correct side of the minimum-time point x_M); failures fall back to bisection on the
  branch's monotonic interval, so a solution that exists is always returned.
- The only undefined geometry, r1 x r2 == 0 exactly (0 or 180 deg: the transfer plane is not
  defined), is reported with a status code, never a NaN velocity.

Branch convention (multi-revolution, ``revs >= 1``): for a given revolution count two solutions
exist when tof > t_min(revs). In Izzo's variable x (x in (-1, 1) for elliptic transfers, T(x) has a
single minimum at x_M), the *left* solution has x < x_M and the *right* solution x > x_M.
``low_path=True`` selects the RIGHT branch (larger x), the same convention as lamberthub's
``izzo2015(..., low_path=True)``; with this convention the Der (2011) "low path" test case is the
low_path=True result (see ``ejecta.lambert`` for the worked case). For zero revolutions there is a
single solution and ``low_path`` is ignored.

Status codes (per problem): see the ``STATUS_*`` constants.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ejecta.core.kepler import propagate_kepler_into

STATUS_OK = 0
#: No solution with the requested number of revolutions (tof below that count's minimum time).
STATUS_NO_SOLUTION = 1
#: r1 and r2 exactly collinear (0 or 180 deg): the transfer plane is undefined.
STATUS_COLLINEAR = 2
#: Invalid row: non-finite or zero position vector, or tof not a positive finite number.
STATUS_BAD_INPUT = 3
#: The iteration failed (should not happen; reported rather than returning garbage).
STATUS_NOT_CONVERGED = 4

STATUS_NAMES = {
    STATUS_OK: "ok",
    STATUS_NO_SOLUTION: "no solution for this number of revolutions",
    STATUS_COLLINEAR: "r1 and r2 collinear: transfer plane undefined",
    STATUS_BAD_INPUT: "invalid input",
    STATUS_NOT_CONVERGED: "not converged",
}

_PI = math.pi
_LN2 = 0.69314718055994529
_NAN = math.nan
# Fast-math without nnan/ninf: finiteness checks must survive; reassociation and contraction
# only perturb the last bits of an iteration that converges to its own tolerance anyway.
_FM = {"nsz", "arcp", "contract", "afn", "reassoc"}
# Division by zero must give inf/NaN (caught by the status checks), never a Python exception.
_EM = "numpy"


@njit(cache=True, fastmath=_FM, error_model=_EM)
def _hyp2f1b(z: float) -> float:
    """Battin's hypergeometric series 2F1(3, 1; 5/2; z) (Izzo 2015, eq. 20), |z| small."""
    sj = 1.0
    cj = 1.0
    j = 0
    while True:
        cj = cj * (3.0 + j) * (1.0 + j) / (2.5 + j) * z / (j + 1)
        sj += cj
        j += 1
        if abs(cj) < 1e-15 or j > 200:
            return sj


@njit(cache=True, fastmath=_FM, error_model=_EM, inline="always")
def _lancaster_d(x: float, y: float, z: float, e: float, lam: float, n_revs: int) -> float:
    """The angle term d of Lancaster's time of flight (Izzo 2015, eq. 18): n pi + acos(g) on an
    ellipse (e = x^2 - 1 < 0), log(y (z - lambda x) + g) on a hyperbola, g = x z - lambda e,
    y = sqrt(|e|), z = sqrt(1 + lambda^2 e)."""
    g = x * z - lam * e
    if e < 0.0:
        g = min(1.0, max(-1.0, g))
        return n_revs * _PI + math.acos(g)
    return math.log(y * (z - lam * x) + g)


@njit(cache=True, fastmath=_FM, error_model=_EM, inline="always")
def terminal_speeds(
    mu: float, s: float, c: float, r1n: float, r2n: float, lam: float, lam2: float, x: float
) -> tuple[float, float, float, float]:
    """Radial and transverse speeds at both ends from the solution x (Izzo 2015, Algorithm 1,
    lines 21-25): ``(vr1, vr2, vt1, vt2)`` [m/s] for semi-perimeter s, chord c, radii r1n, r2n
    [m] and lambda (signed), lambda^2."""
    gamma = math.sqrt(mu * s / 2.0)
    rho = (r1n - r2n) / c
    sigma = math.sqrt(max(0.0, 1.0 - rho * rho))
    y = math.sqrt(1.0 - lam2 + lam2 * x * x)
    ly = lam * y
    vr1 = gamma * ((ly - x) - rho * (ly + x)) / r1n
    vr2 = -gamma * ((ly - x) + rho * (ly + x)) / r2n
    vt = gamma * sigma * (y + lam * x)
    return vr1, vr2, vt / r1n, vt / r2n


@njit(cache=True, fastmath=_FM, error_model=_EM)
def x2tof(x: float, n_revs: int, lam: float) -> float:
    """Non-dimensional time of flight T(x) (Izzo 2015, eqs. 9, 18, 20).

    Lagrange's expression away from x = 1, Battin's series very near the parabola (|x - 1| < 0.01)
    and Lancaster's expression elsewhere, as in the reference implementation.
    """
    dist = abs(x - 1.0)
    if 0.01 < dist < 0.2:
        # Lagrange (eq. 9)
        a = 1.0 / (1.0 - x * x)
        if a > 0.0:
            alfa = 2.0 * math.acos(x)
            beta = 2.0 * math.asin(math.sqrt(lam * lam / a))
            if lam < 0.0:
                beta = -beta
            return (
                a
                * math.sqrt(a)
                * ((alfa - math.sin(alfa)) - (beta - math.sin(beta)) + 2.0 * _PI * n_revs)
            ) / 2.0
        alfa = 2.0 * math.acosh(x)
        beta = 2.0 * math.asinh(math.sqrt(-lam * lam / a))
        if lam < 0.0:
            beta = -beta
        return -a * math.sqrt(-a) * ((beta - math.sinh(beta)) - (alfa - math.sinh(alfa))) / 2.0
    k = lam * lam
    e = x * x - 1.0
    rho = abs(e)
    z = math.sqrt(1.0 + k * e)
    if dist < 0.01:
        # Battin (eq. 20)
        eta = z - lam * x
        s1 = 0.5 * (1.0 - lam - x * eta)
        q = 4.0 / 3.0 * _hyp2f1b(s1)
        t = (eta * eta * eta * q + 4.0 * lam * eta) / 2.0
        if n_revs > 0:
            t += n_revs * _PI / (rho * math.sqrt(rho))
        return t
    # Lancaster (eq. 18)
    y = math.sqrt(rho)
    d = _lancaster_d(x, y, z, e, lam, n_revs)
    return (x - lam * z - d / y) / e


@njit(cache=True, fastmath=_FM, error_model=_EM)
def dtdx(x: float, t: float, lam: float) -> tuple[float, float, float]:
    """First three derivatives of T(x) (Izzo 2015, eq. 22)."""
    l2 = lam * lam
    l3 = l2 * lam
    umx2 = 1.0 - x * x
    y = math.sqrt(1.0 - l2 * umx2)
    y2 = y * y
    y3 = y2 * y
    d1 = (3.0 * t * x - 2.0 + 2.0 * l3 * x / y) / umx2
    d2 = (3.0 * t + 5.0 * x * d1 + 2.0 * (1.0 - l2) * l3 / y3) / umx2
    d3 = (7.0 * x * d2 + 8.0 * d1 - 6.0 * (1.0 - l2) * l2 * l3 * x / (y3 * y2)) / umx2
    return d1, d2, d3


@njit(cache=True, fastmath=_FM, error_model=_EM)
def tof_derivs(x: float, n_revs: int, lam: float) -> tuple[float, float, float, float]:
    """T(x) and its first three derivatives in one pass (Izzo 2015, eqs. 18 and 22).

    In the Lancaster region the square root y = sqrt(1 - lambda^2 (1 - x^2)) of eq. 22 is the z of
    eq. 18, and 1/(1 - x^2) is shared, so one pass saves a square root and three divisions per
    Householder iteration; elsewhere it defers to :func:`x2tof` and :func:`dtdx`.
    """
    dist = abs(x - 1.0)
    if dist < 0.2:
        t = x2tof(x, n_revs, lam)
        d1, d2, d3 = dtdx(x, t, lam)
        return t, d1, d2, d3
    l2 = lam * lam
    l3 = l2 * lam
    e = x * x - 1.0
    rho = abs(e)
    z = math.sqrt(1.0 + l2 * e)
    y = math.sqrt(rho)
    d = _lancaster_d(x, y, z, e, lam, n_revs)
    inv_umx2 = -1.0 / e
    t = -(x - lam * z - d / y) * inv_umx2
    inv_z = 1.0 / z
    inv_z3 = inv_z * inv_z * inv_z
    d1 = (3.0 * t * x - 2.0 + 2.0 * l3 * x * inv_z) * inv_umx2
    d2 = (3.0 * t + 5.0 * x * d1 + 2.0 * (1.0 - l2) * l3 * inv_z3) * inv_umx2
    d3 = (
        7.0 * x * d2 + 8.0 * d1 - 6.0 * (1.0 - l2) * l2 * l3 * x * inv_z3 * inv_z * inv_z
    ) * inv_umx2
    return t, d1, d2, d3


@njit(cache=True, fastmath=_FM, error_model=_EM)
def householder(
    t_target: float, x0: float, n_revs: int, lam: float, eps: float, max_iter: int
) -> tuple[float, int]:
    """Third-order Householder iterations on T(x) = T (Izzo 2015, eq. 23).

    Stops when the step falls below ``eps`` (the next error is then ~eps^4: the update is
    fourth-order) or when the time residual is at rounding level. Returns (x, iterations);
    iterations is negative if ``max_iter`` was reached unconverged.
    """
    x = x0
    tol_t = 1e-13 * t_target
    for it in range(max_iter):
        tof, d1, d2, d3 = tof_derivs(x, n_revs, lam)
        delta = tof - t_target
        if abs(delta) <= tol_t:
            return x, it + 1
        d12 = d1 * d1
        xnew = x - delta * (d12 - delta * d2 / 2.0) / (
            d1 * (d12 - delta * d2) + d3 * delta * delta / 6.0
        )
        err = abs(x - xnew)
        x = xnew
        if err < eps:
            return x, it + 1
        if not math.isfinite(x):
            return x, -(it + 1)
    return x, -max_iter


@njit(cache=True, fastmath=_FM, error_model=_EM)
def tmin_multirev(lam: float, n_revs: int) -> tuple[float, float]:
    """x_M and the minimum non-dimensional time T_min of an ``n_revs`` transfer (Halley, sec. 3)."""
    x = 0.0
    t = math.acos(lam) + lam * math.sqrt(1.0 - lam * lam) + n_revs * _PI
    for _ in range(30):
        d1, d2, d3 = dtdx(x, t, lam)
        if d1 == 0.0:
            break
        xnew = x - d1 * d2 / (d2 * d2 - d1 * d3 / 2.0)
        if not (-1.0 < xnew < 1.0):
            # Halley left the ellipse: damp towards the boundary it overshot.
            xnew = 0.5 * (x + (1.0 if xnew >= 1.0 else -1.0))
        err = abs(x - xnew)
        x = xnew
        t = x2tof(x, n_revs, lam)
        if err < 1e-13:
            break
    return x, t


@njit(cache=True, fastmath=_FM, error_model=_EM)
def _bisect(
    t_target: float, lo: float, hi: float, n_revs: int, lam: float, decreasing: bool
) -> float:
    """Bisection on a monotonic branch of T(x): the fallback when Householder misbehaves."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid == lo or mid == hi:
            break
        tm = x2tof(mid, n_revs, lam)
        if (tm > t_target) == decreasing:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit(cache=True, fastmath=_FM, error_model=_EM)
def find_x(t: float, lam: float, n_revs: int, low_path: bool) -> tuple[float, int, int]:
    """Izzo's x for non-dimensional time ``t``: (x, iterations, status).

    Zero revolutions: initial guess eq. 30, Householder. ``n_revs >= 1``: existence check against
    T_min, initial guess eq. 31 of the requested branch (``low_path`` = right branch, x > x_M),
    Householder, branch check; bisection fallback on the branch's monotonic interval.
    """
    lam2 = lam * lam
    lam3 = lam2 * lam
    t00 = math.acos(lam) + lam * math.sqrt(1.0 - lam2)
    if n_revs == 0:
        t1 = 2.0 / 3.0 * (1.0 - lam3)
        if t >= t00:
            x0 = -(t - t00) / (t - t00 + 4.0)
        elif t <= t1:
            x0 = t1 * (t1 - t) / (0.4 * (1.0 - lam2 * lam3) * t) + 1.0
        else:
            x0 = (t / t00) ** (_LN2 / math.log(t1 / t00)) - 1.0
        x, it = householder(t, x0, 0, lam, 1e-5, 15)
        if it > 0 and x > -1.0:
            return x, it, STATUS_OK
        # Fallback: T(x) decreases monotonically on (-1, inf) for zero revolutions.
        hi = 1.0
        while x2tof(hi, 0, lam) > t and hi < 1e300:
            hi *= 4.0
        x = _bisect(t, -1.0, hi, 0, lam, True)
        return x, 200, STATUS_OK if math.isfinite(x) else STATUS_NOT_CONVERGED
    if n_revs > int(t / _PI):
        return _NAN, 0, STATUS_NO_SOLUTION
    xm, tm = tmin_multirev(lam, n_revs)
    if tm > t:
        return _NAN, 0, STATUS_NO_SOLUTION
    if low_path:
        tmp = (8.0 * t / (n_revs * _PI)) ** (2.0 / 3.0)
    else:
        tmp = ((n_revs * _PI + _PI) / (8.0 * t)) ** (2.0 / 3.0)
    x0 = (tmp - 1.0) / (tmp + 1.0)
    x, it = householder(t, x0, n_revs, lam, 1e-10, 15)
    if low_path:
        good = it > 0 and xm <= x < 1.0
    else:
        good = it > 0 and -1.0 < x <= xm
    if good:
        return x, it, STATUS_OK
    if low_path:
        x = _bisect(t, xm, 1.0, n_revs, lam, False)
    else:
        x = _bisect(t, -1.0, xm, n_revs, lam, True)
    return x, 200, STATUS_OK if math.isfinite(x) else STATUS_NOT_CONVERGED


@njit(cache=True, fastmath=_FM, error_model=_EM)
def solve_row(
    mu: float,
    x1: float,
    y1: float,
    z1: float,
    x2: float,
    y2: float,
    z2: float,
    tof: float,
    n_revs: int,
    prograde: bool,
    low_path: bool,
) -> tuple[float, float, float, float, float, float, int, int]:
    """One Lambert problem on scalars (Izzo 2015, algorithm 1): v1, v2 components, status, iters.

    ``mu`` must be positive (the caller checks it once); every other input is checked here and an
    invalid row returns ``STATUS_BAD_INPUT`` with NaN velocities.
    """
    nan = _NAN
    if not (
        math.isfinite(x1)
        and math.isfinite(y1)
        and math.isfinite(z1)
        and math.isfinite(x2)
        and math.isfinite(y2)
        and math.isfinite(z2)
        and math.isfinite(tof)
        and tof > 0.0
    ):
        return nan, nan, nan, nan, nan, nan, STATUS_BAD_INPUT, 0
    r1n = math.sqrt(x1 * x1 + y1 * y1 + z1 * z1)
    r2n = math.sqrt(x2 * x2 + y2 * y2 + z2 * z2)
    if r1n == 0.0 or r2n == 0.0:
        return nan, nan, nan, nan, nan, nan, STATUS_BAD_INPUT, 0
    cx = x2 - x1
    cy = y2 - y1
    cz = z2 - z1
    c = math.sqrt(cx * cx + cy * cy + cz * cz)
    s = 0.5 * (r1n + r2n + c)
    a1x = x1 / r1n
    a1y = y1 / r1n
    a1z = z1 / r1n
    a2x = x2 / r2n
    a2y = y2 / r2n
    a2z = z2 / r2n
    hx = a1y * a2z - a1z * a2y
    hy = a1z * a2x - a1x * a2z
    hz = a1x * a2y - a1y * a2x
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    if hn == 0.0:
        return nan, nan, nan, nan, nan, nan, STATUS_COLLINEAR, 0
    hx /= hn
    hy /= hn
    hz /= hn
    lam2 = 1.0 - c / s
    if lam2 < 0.0:
        lam2 = 0.0  # near 180 deg rounding can make 1 - c/s slightly negative
    lam = math.sqrt(lam2)
    # Tangential unit vectors: cross(h, r) for the short way, cross(r, h) for the long way.
    sgn = 1.0
    if hz < 0.0:
        lam = -lam
        sgn = -1.0
    if not prograde:
        lam = -lam
        sgn = -sgn
    t1x = sgn * (hy * a1z - hz * a1y)
    t1y = sgn * (hz * a1x - hx * a1z)
    t1z = sgn * (hx * a1y - hy * a1x)
    t2x = sgn * (hy * a2z - hz * a2y)
    t2y = sgn * (hz * a2x - hx * a2z)
    t2z = sgn * (hx * a2y - hy * a2x)
    t = math.sqrt(2.0 * mu / (s * s * s)) * tof
    x, iters, status = find_x(t, lam, n_revs, low_path)
    if status != STATUS_OK:
        return nan, nan, nan, nan, nan, nan, status, iters
    # Terminal velocities (Izzo 2015, algorithm 1, lines 21-25).
    vr1, vr2, vt1, vt2 = terminal_speeds(mu, s, c, r1n, r2n, lam, lam2, x)
    return (
        vr1 * a1x + vt1 * t1x,
        vr1 * a1y + vt1 * t1y,
        vr1 * a1z + vt1 * t1z,
        vr2 * a2x + vt2 * t2x,
        vr2 * a2y + vt2 * t2y,
        vr2 * a2z + vt2 * t2z,
        status,
        iters,
    )


@njit(cache=True, error_model=_EM)
def solve_one(
    mu: float,
    r1: np.ndarray,
    r2: np.ndarray,
    tof: float,
    n_revs: int,
    prograde: bool,
    low_path: bool,
) -> tuple[np.ndarray, np.ndarray, int]:
    """One problem on (3,) arrays -> (v1, v2, status)."""
    a, b, c, d, e, f, st, _ = solve_row(
        mu, r1[0], r1[1], r1[2], r2[0], r2[1], r2[2], tof, n_revs, prograde, low_path
    )
    v1 = np.empty(3)
    v2 = np.empty(3)
    v1[0] = a
    v1[1] = b
    v1[2] = c
    v2[0] = d
    v2[1] = e
    v2[2] = f
    return v1, v2, st


@njit(cache=True, fastmath=_FM, error_model=_EM)
def solve_into(
    mu: float, r1: np.ndarray, r2: np.ndarray, tof: float, code: int, out: np.ndarray
) -> int:
    """One problem, packed for a cheap call from Python: returns the status, writes v1, v2 to out.

    ``code = 4 * revs + 2 * low_path + prograde`` keeps the argument count (numba's dispatch cost
    grows with it) at six; ``out`` is a (6,) array receiving v1 then v2. ``mu <= 0`` or a
    negative revolution count return ``STATUS_BAD_INPUT``.
    """
    n_revs = code >> 2
    if not (mu > 0.0 and math.isfinite(mu)) or n_revs < 0:
        for k in range(6):
            out[k] = _NAN
        return STATUS_BAD_INPUT
    a, b, c, d, e, f, st, _ = solve_row(
        mu, r1[0], r1[1], r1[2], r2[0], r2[1], r2[2], tof, n_revs, (code & 1) != 0, (code & 2) != 0
    )
    out[0] = a
    out[1] = b
    out[2] = c
    out[3] = d
    out[4] = e
    out[5] = f
    return st


@njit(cache=True, fastmath=_FM, error_model=_EM)
def solve_batch_into(
    mu: float,
    r1: np.ndarray,
    r2: np.ndarray,
    tof: np.ndarray,
    n_revs: int,
    prograde: bool,
    low_path: bool,
    v1: np.ndarray,
    v2: np.ndarray,
    status: np.ndarray,
) -> None:
    """Batch kernel: rows of (N,3) r1, r2 and (N,) tof into v1, v2 (N,3), status (N,).

    The one loop over rows: ``ejecta.lambert``'s threaded variant runs it on chunks.
    """
    for i in range(r1.shape[0]):
        a, b, c, d, e, f, st, _ = solve_row(
            mu,
            r1[i, 0],
            r1[i, 1],
            r1[i, 2],
            r2[i, 0],
            r2[i, 1],
            r2[i, 2],
            tof[i],
            n_revs,
            prograde,
            low_path,
        )
        v1[i, 0] = a
        v1[i, 1] = b
        v1[i, 2] = c
        v2[i, 0] = d
        v2[i, 1] = e
        v2[i, 2] = f
        status[i] = st


@njit(cache=True, error_model=_EM)
def max_revs_row(
    mu: float, r1: np.ndarray, r2: np.ndarray, tof: float, prograde: bool
) -> tuple[int, int]:
    """Largest revolution count with a solution -> (n_max, status); n_max = -1 on bad input."""
    r1n = math.sqrt(r1[0] ** 2 + r1[1] ** 2 + r1[2] ** 2)
    r2n = math.sqrt(r2[0] ** 2 + r2[1] ** 2 + r2[2] ** 2)
    c = math.sqrt((r2[0] - r1[0]) ** 2 + (r2[1] - r1[1]) ** 2 + (r2[2] - r1[2]) ** 2)
    hx = r1[1] * r2[2] - r1[2] * r2[1]
    hy = r1[2] * r2[0] - r1[0] * r2[2]
    hz = r1[0] * r2[1] - r1[1] * r2[0]
    if hx == 0.0 and hy == 0.0 and hz == 0.0:
        return -1, STATUS_COLLINEAR
    s = 0.5 * (r1n + r2n + c)
    lam = math.sqrt(max(0.0, 1.0 - c / s))
    if hz < 0.0:
        lam = -lam
    if not prograde:
        lam = -lam
    t = math.sqrt(2.0 * mu / (s * s * s)) * tof
    n_max = int(t / _PI)
    if n_max > 0:
        xm, tm = tmin_multirev(lam, n_max)
        if tm > t:
            n_max -= 1
    return n_max, STATUS_OK


@njit(cache=True, error_model=_EM)
def arc_min_radius_row(
    mu: float, r1: np.ndarray, v1: np.ndarray, tof: float, r2n: float
) -> tuple[float, float, bool]:
    """Minimum radius on the Kepler arc from (r1, v1) over ``tof`` -> (r_min, t_min, peri_in_arc).

    The periapsis radius p / (1 + e) is the minimum when the periapsis passage happens within
    (0, tof]; otherwise the radius has no interior minimum and r_min = min(|r1|, |r2|). The time to
    the next periapsis comes from Kepler's equation (elliptic, hyperbolic) or Barker's equation
    (|1 - e| < 1e-6). ``r2n`` is |r2| [m] (negative: propagate to get it). Vallado (2013) sec. 2.2.
    """
    r1n = math.sqrt(r1[0] ** 2 + r1[1] ** 2 + r1[2] ** 2)
    if r2n < 0.0:
        rr = np.empty(3)
        vv = np.empty(3)
        propagate_kepler_into(mu, r1, v1, tof, rr, vv)
        r2n = math.sqrt(rr[0] ** 2 + rr[1] ** 2 + rr[2] ** 2)
    rv = r1[0] * v1[0] + r1[1] * v1[1] + r1[2] * v1[2]
    v2_ = v1[0] ** 2 + v1[1] ** 2 + v1[2] ** 2
    hx = r1[1] * v1[2] - r1[2] * v1[1]
    hy = r1[2] * v1[0] - r1[0] * v1[2]
    hz = r1[0] * v1[1] - r1[1] * v1[0]
    h2 = hx * hx + hy * hy + hz * hz
    p = h2 / mu
    alpha = 2.0 / r1n - v2_ / mu  # 1/a
    # e^2 = 1 - p alpha (exact identity; clamp rounding below zero for circular orbits)
    e = math.sqrt(max(0.0, 1.0 - p * alpha))
    rp = p / (1.0 + e)
    if abs(1.0 - e) < 1e-6:
        # Barker: t - t_p = 0.5 sqrt(p^3/mu) (D + D^3/3), D = tan(nu/2) = r.v / sqrt(mu p)
        d = rv / math.sqrt(mu * p) if p > 0.0 else 0.0
        t_since = 0.5 * math.sqrt(p * p * p / mu) * (d + d * d * d / 3.0)
        tp = -t_since
    elif alpha > 0.0:
        a = 1.0 / alpha
        sma = math.sqrt(mu * a)
        ecc_e = math.atan2(rv / sma, 1.0 - r1n * alpha)
        m1 = ecc_e - rv / sma
        n = math.sqrt(mu * alpha * alpha * alpha)
        tp = -m1 / n if m1 <= 0.0 else (2.0 * _PI - m1) / n
    else:
        a = 1.0 / alpha
        sma = math.sqrt(-mu * a)
        hh = math.asinh(rv / (e * sma))
        m1 = e * math.sinh(hh) - hh
        n = math.sqrt(-mu * alpha * alpha * alpha)
        tp = -m1 / n
    if 0.0 <= tp <= tof:
        return rp, tp, True
    if r1n <= r2n:
        return r1n, 0.0, False
    return r2n, tof, False
