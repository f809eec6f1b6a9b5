"""Two-body (Kepler) propagation in universal variables, numba kernels.

Independent of the Lambert solver (different formulation: universal anomaly chi with Stumpff
functions, solved by Laguerre-Conway iterations), so it can serve as the oracle that checks Lambert
solutions, and as the fast coast propagator of guidance and the mission.

References
----------
- Vallado, D. A., *Fundamentals of Astrodynamics and Applications*, 4th ed., 2013, Algorithm 8
  (KEPLER, universal variables) and eqs. 2-100...2-103 (Stumpff functions c2, c3).
- Curtis, H. D., *Orbital Mechanics for Engineering Students*, 3rd ed., Algorithm 3.3/3.4
  (universal Kepler equation, Lagrange f and g in terms of chi).
- Conway, B. A., "An improved algorithm due to Laguerre for the solution of Kepler's equation",
  Celestial Mechanics 39 (1986) 199-211 (the Laguerre iteration, n = 5, robust for any guess).

All quantities SI: mu [m^3/s^2], r [m], v [m/s], dt [s]. Negative dt propagates backwards.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def stumpff_cs(z: float) -> tuple[float, float]:
    """Stumpff functions C(z) = c2 and S(z) = c3 (Vallado eq. 2-100/2-101).

    Uses the Maclaurin series for |z| < 0.1, where the closed forms lose digits to cancellation.
    """
    if abs(z) < 0.1:
        # C = sum (-z)^k / (2k+2)!, S = sum (-z)^k / (2k+3)!; 7 terms give < 1e-17 at |z| = 0.1.
        c = 1.0 / 2.0
        s = 1.0 / 6.0
        tc = c
        ts = s
        for k in range(1, 8):
            tc *= -z / ((2 * k + 1) * (2 * k + 2))
            ts *= -z / ((2 * k + 2) * (2 * k + 3))
            c += tc
            s += ts
        return c, s
    if z > 0.0:
        sz = math.sqrt(z)
        return (1.0 - math.cos(sz)) / z, (sz - math.sin(sz)) / (sz * z)
    sz = math.sqrt(-z)
    return (math.cosh(sz) - 1.0) / (-z), (math.sinh(sz) - sz) / (sz * -z)


@njit(cache=True, error_model="numpy")
def _at_chi(chi: float, r0n: float, sigma0: float, alpha: float) -> tuple[float, float, float]:
    """Stumpff C, S and the radius r [m] at universal anomaly chi."""
    chi2 = chi * chi
    z = alpha * chi2
    c, s = stumpff_cs(z)
    return c, s, chi2 * c + sigma0 * chi * (1.0 - z * s) + r0n * (1.0 - z * c)


@njit(cache=True, error_model="numpy")
def _kepler_chi(
    mu: float, r0n: float, sigma0: float, alpha: float, dt: float
) -> tuple[float, float, float, float, int]:
    """Solve the universal Kepler equation for chi [m^0.5].

    F(chi) = sigma0 chi^2 C + (1 - alpha r0) chi^3 S + r0 chi - sqrt(mu) dt = 0 with
    sigma0 = r0 . v0 / sqrt(mu), z = alpha chi^2 (Curtis eq. 3.46). Returns chi, C, S, r and the
    iteration count (negative if the iteration did not converge).

    F is strictly increasing (dF/dchi = r > 0) with F(0) = -sqrt(mu) dt, so the root is
    bracketed by 0 on one side; the iteration keeps the bracket [lo, hi] and bisects whenever a
    Laguerre step leaves it (a bad guess on a near-rectilinear hyperbola otherwise runs away).
    """
    smu = math.sqrt(mu)
    # Initial guess (Vallado Algorithm 8).
    if alpha * r0n > 1e-9:
        chi = smu * dt * alpha
    elif alpha * r0n < -1e-9:
        a = 1.0 / alpha
        sgn = 1.0 if dt >= 0.0 else -1.0
        den = sigma0 * smu + sgn * math.sqrt(-mu * a) * (1.0 - r0n * alpha)
        arg = -2.0 * mu * alpha * dt / den if den != 0.0 else 0.0
        if arg > 0.0:
            chi = sgn * math.sqrt(-a) * math.log(arg)
        else:
            chi = smu * dt / r0n
    else:
        chi = smu * dt / r0n
    n = 5.0
    one_m_ar0 = 1.0 - alpha * r0n
    if dt >= 0.0:
        lo, hi = 0.0, math.inf
    else:
        lo, hi = -math.inf, 0.0
    if not (lo < chi < hi):
        chi = 0.5 * smu * dt / r0n if dt != 0.0 else 0.0
    for it in range(200):
        chi2 = chi * chi
        z = alpha * chi2
        c, s = stumpff_cs(z)
        t1 = sigma0 * chi2 * c
        t2 = one_m_ar0 * chi2 * chi * s
        t3 = r0n * chi
        f = t1 + t2 + t3 - smu * dt
        # On long hyperbolic arcs t1 and t2 cancel at ~1e9 scale: F is only known to rounding of
        # its largest term, so a residual at that level is converged whatever the step says.
        f_noise = 1e-14 * (abs(t1) + abs(t2) + abs(t3) + abs(smu * dt))
        fp = chi2 * c + sigma0 * chi * (1.0 - z * s) + r0n * (1.0 - z * c)  # = r(chi)
        fpp = sigma0 * (1.0 - z * c) + one_m_ar0 * chi * (1.0 - z * s)
        disc = abs((n - 1.0) ** 2 * fp * fp - n * (n - 1.0) * f * fpp)
        den = fp + math.sqrt(disc) if fp >= 0.0 else fp - math.sqrt(disc)
        if den == 0.0:
            den = fp if fp != 0.0 else 1.0
        dchi = n * f / den
        # Cubic convergence: once the step is 1e-12 relative the error is at rounding level (the
        # residual of F itself is only known to ~1e-16 of its largest term, so demand no more).
        if math.isfinite(f) and (abs(dchi) <= 1e-12 * max(1.0, abs(chi)) or abs(f) <= f_noise):
            chi -= dchi
            c, s, r = _at_chi(chi, r0n, sigma0, alpha)
            return chi, c, s, r, it + 1
        # F increasing: the root lies below chi where F > 0, above where F < 0; an overflowed F
        # means chi overshot in the direction of dt.
        if f > 0.0 or (math.isnan(f) and dt > 0.0):
            hi = chi
        elif f < 0.0 or math.isnan(f):
            lo = chi
        nxt = chi - dchi
        if not (lo < nxt < hi) or not math.isfinite(nxt):
            if math.isinf(hi):
                nxt = 2.0 * chi if chi > 0.0 else 1.0
            elif math.isinf(lo):
                nxt = 2.0 * chi if chi < 0.0 else -1.0
            else:
                nxt = 0.5 * (lo + hi)
                if hi - lo <= 1e-15 * max(1.0, abs(nxt)):  # bracket at rounding level
                    c, s, r = _at_chi(nxt, r0n, sigma0, alpha)
                    return nxt, c, s, r, it + 1
        chi = nxt
    c, s, r = _at_chi(chi, r0n, sigma0, alpha)
    return chi, c, s, r, -200


@njit(cache=True, error_model="numpy")
def propagate_kepler_into(
    mu: float, r0: np.ndarray, v0: np.ndarray, dt: float, r_out: np.ndarray, v_out: np.ndarray
) -> int:
    """Propagate one two-body state by ``dt`` into ``r_out``, ``v_out``; returns 0 if converged.

    Parameters
    ----------
    mu : float
        Gravitational parameter [m^3/s^2], > 0.
    r0, v0 : (3,) ndarray
        Initial position [m] (non-zero) and velocity [m/s].
    dt : float
        Time of flight [s]; any sign.
    r_out, v_out : (3,) ndarray
        Outputs [m], [m/s].

    Returns
    -------
    int
        0 on success, 1 if the universal Kepler iteration did not converge.
    """
    r0n = math.sqrt(r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2])
    v02 = v0[0] * v0[0] + v0[1] * v0[1] + v0[2] * v0[2]
    rv = r0[0] * v0[0] + r0[1] * v0[1] + r0[2] * v0[2]
    smu = math.sqrt(mu)
    sigma0 = rv / smu
    alpha = 2.0 / r0n - v02 / mu  # 1/a
    dtr = dt
    if alpha * r0n > 1e-9:
        # Whole periods change nothing: reduce dt so chi stays O(1 period) for long arcs.
        period = _TWO_PI / (smu * alpha * math.sqrt(alpha))
        if abs(dt) > period:
            dtr = dt - period * math.trunc(dt / period)
    chi, c, s, r, it = _kepler_chi(mu, r0n, sigma0, alpha, dtr)
    chi2 = chi * chi
    z = alpha * chi2
    f = 1.0 - chi2 / r0n * c
    g = dtr - chi2 * chi / smu * s
    fdot = smu / (r * r0n) * chi * (z * s - 1.0)
    gdot = 1.0 - chi2 / r * c
    for k in range(3):
        r_out[k] = f * r0[k] + g * v0[k]
        v_out[k] = fdot * r0[k] + gdot * v0[k]
    return 0 if it > 0 else 1


@njit(cache=True, error_model="numpy")
def propagate_kepler(
    mu: float, r0: np.ndarray, v0: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Two-body state after ``dt`` seconds (universal variables, Laguerre-Conway iterations).

    Parameters
    ----------
    mu : float
        Gravitational parameter [m^3/s^2], > 0.
    r0 : (3,) ndarray
        Initial position [m], non-zero.
    v0 : (3,) ndarray
        Initial velocity [m/s].
    dt : float
        Time of flight [s]; negative propagates backwards.

    Returns
    -------
    r, v : (3,) ndarray
        Position [m] and velocity [m/s] at t0 + dt.

    Raises
    ------
    ValueError
        If mu <= 0, r0 is zero, an input is not finite, or the iteration fails to converge.
    """
    if not (mu > 0.0) or not math.isfinite(mu):
        raise ValueError("propagate_kepler: mu must be a positive finite number [m^3/s^2]")
    if not math.isfinite(dt):
        raise ValueError("propagate_kepler: dt must be finite [s]")
    for k in range(3):
        if not (math.isfinite(r0[k]) and math.isfinite(v0[k])):
            raise ValueError("propagate_kepler: r0 and v0 must be finite")
    if r0[0] == 0.0 and r0[1] == 0.0 and r0[2] == 0.0:
        raise ValueError("propagate_kepler: r0 must be non-zero [m]")
    r = np.empty(3)
    v = np.empty(3)
    if propagate_kepler_into(mu, r0, v0, dt, r, v) != 0:
        raise ValueError("propagate_kepler: universal Kepler iteration did not converge")
    return r, v


@njit(cache=True, error_model="numpy")
def propagate_kepler_batch(
    mu: float, r0: np.ndarray, v0: np.ndarray, dt: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised :func:`propagate_kepler` over rows: (N,3), (N,3), (N,) -> r, v (N,3), status (N,).

    ``status`` is 0 where the iteration converged, 1 where it did not, 2 for invalid rows
    (non-finite input or zero position); such rows hold NaN in ``r`` and ``v``.
    """
    n = r0.shape[0]
    r = np.empty((n, 3))
    v = np.empty((n, 3))
    st = np.zeros(n, dtype=np.int8)
    for i in range(n):
        ok = math.isfinite(dt[i])
        for k in range(3):
            ok = ok and math.isfinite(r0[i, k]) and math.isfinite(v0[i, k])
        if ok and (r0[i, 0] != 0.0 or r0[i, 1] != 0.0 or r0[i, 2] != 0.0):
            st[i] = propagate_kepler_into(mu, r0[i], v0[i], dt[i], r[i], v[i])
        else:
            st[i] = 2
            for k in range(3):
                r[i, k] = np.nan
                v[i, k] = np.nan
    return r, v, st
