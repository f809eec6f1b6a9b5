"""Solar perturbations on a particle near a small body (numba kernels, SI units).

Both act in the body-centred inertial frame N; ``r`` is the particle relative to the body and
``rs`` the Sun relative to the body, both [m].

Solar radiation pressure on a sphere ("cannonball"; Montenbruck & Gill 2000, *Satellite Orbits*,
Sec. 3.4, Eq. 3.75, with A/m = 3 / (2 rho D) for a sphere of diameter D and density rho)::

    a_srp = k_srp * (AU / d)^2 * (r - rs) / |r - rs|,   k_srp = Cr * (Phi_1au / c) * A / m

Solar tide (differential third-body acceleration; Scheeres 2012, *Orbital Motion in Strongly
Perturbed Environments*, Sec. 3.2), in its quadrupole (Hill) form, exact to O(|r|/d) ~ 1e-9 near
Bennu. The direct difference of the two inverse squares would lose ~7 of 16 digits::

    a_tide = GM_sun / d^3 * (3 (s . r) s - r),   s = rs / d
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def sun_position(t: float, st: np.ndarray, sr: np.ndarray, sv: np.ndarray, out: np.ndarray) -> None:
    """Sun position relative to the body in N at time t [s], by cubic Hermite interpolation.

    ``st`` (M,) increasing times [s], ``sr``/``sv`` (M, 3) positions [m] and velocities [m/s] from
    the Kepler ephemeris (:mod:`ejecta.ephemeris`). Clamped to the end intervals outside the table
    (extrapolated with the end interval's cubic). Over a 1 h node spacing the interpolation error
    is ~1e-5 m at 1 au, far below anything that matters to SRP or tide.
    """
    m = st.shape[0]
    if m == 1:
        for k in range(3):
            out[k] = sr[0, k] + sv[0, k] * (t - st[0])
        return
    # Uniform table: direct index.
    dt = st[1] - st[0]
    j = int((t - st[0]) / dt)
    if j < 0:
        j = 0
    elif j > m - 2:
        j = m - 2
    h = st[j + 1] - st[j]
    s = (t - st[j]) / h
    s2 = s * s
    s3 = s2 * s
    h00 = 2.0 * s3 - 3.0 * s2 + 1.0
    h10 = s3 - 2.0 * s2 + s
    h01 = -2.0 * s3 + 3.0 * s2
    h11 = s3 - s2
    for k in range(3):
        out[k] = h00 * sr[j, k] + h10 * h * sv[j, k] + h01 * sr[j + 1, k] + h11 * h * sv[j + 1, k]


@njit(cache=True)
def add_srp(r: np.ndarray, rs: np.ndarray, k_srp_1au: float, au: float, out: np.ndarray) -> None:
    """Add the cannonball SRP acceleration [m/s^2] to ``out`` (N axes).

    ``k_srp_1au`` is Cr * P(1 au) * A/m [m/s^2]; the pressure scales as (AU/d)^2 with d = |rs|.
    The force points from the Sun through the particle.
    """
    d2 = rs[0] * rs[0] + rs[1] * rs[1] + rs[2] * rs[2]
    gx = r[0] - rs[0]
    gy = r[1] - rs[1]
    gz = r[2] - rs[2]
    g = np.sqrt(gx * gx + gy * gy + gz * gz)
    k = k_srp_1au * (au * au / d2) / g
    out[0] += k * gx
    out[1] += k * gy
    out[2] += k * gz


@njit(cache=True)
def add_tide(r: np.ndarray, rs: np.ndarray, gm_sun: float, out: np.ndarray) -> None:
    """Add the solar tidal acceleration [m/s^2] (quadrupole form, see module docstring)."""
    d2 = rs[0] * rs[0] + rs[1] * rs[1] + rs[2] * rs[2]
    d = np.sqrt(d2)
    sx = rs[0] / d
    sy = rs[1] / d
    sz = rs[2] / d
    sr = sx * r[0] + sy * r[1] + sz * r[2]
    k = gm_sun / (d2 * d)
    out[0] += k * (3.0 * sr * sx - r[0])
    out[1] += k * (3.0 * sr * sy - r[1])
    out[2] += k * (3.0 * sr * sz - r[2])
