"""Solar perturbations on a particle near a small body (numba kernels, SI units).

Both act in the body-centred inertial frame N; ``r`` is the particle relative to the body and
``rs`` the Sun relative to the body, both [m].

Solar radiation pressure on a sphere ("cannonball"; Montenbruck & Gill 2000, *Satellite Orbits*,
Sec. 3.4, Eq. 3.75, with A/m = 3 / (2 rho D) for a sphere of diameter D and density rho)::

    a_srp = k_srp * (AU / d)^2 * (r - rs) / |r - rs|,   k_srp = Cr * (Phi_1au / c) * A / m

switched off in the body's shadow, a cylinder of radius R_sh behind the body (Montenbruck &
Gill 2000, Sec. 3.4.2; the penumbra, 0.5 deg of Sun at ~1 au, is ~2 m wide behind a 250 m body).

Thermal emission of the body (:mod:`ejecta.core.thermal_emission`): with eta = (Q_ir / Cr) *
(1 - A_bond) and the tabulated dimensionless flux G(x, c), x = R / |r|, c = r_hat . s::

    a_th = eta * k_srp * (AU / d)^2 * x^2 * (G_r r_hat + G_t t_hat),   t_hat ~ s - c r_hat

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


#: Layout of the ``pert`` parameter vector of the integrator's right-hand side.
PERT_GM_SUN = 0  # Sun's GM [m^3/s^2]
PERT_THERMAL_ETA = 1  # (Q_ir / Cr) (1 - A_bond); 0: no thermal emission
PERT_THERMAL_RADIUS = 2  # emitting sphere's radius [m]
PERT_SHADOW_RADIUS = 3  # shadow cylinder's radius [m]; 0: no shadow
PERT_TABLE_NX = 4
PERT_TABLE_NC = 5
PERT_TABLE = 6  # start of the (2, n_x, n_c) table, C order


def pert_vector(
    gm_sun: float,
    thermal_eta: float = 0.0,
    thermal_radius: float = 0.0,
    shadow_radius: float = 0.0,
    table: np.ndarray | None = None,
) -> np.ndarray:
    """Pack the perturbation constants for the integrator (layout: ``PERT_*``)."""
    tab = np.zeros((2, 2, 2)) if table is None else np.asarray(table, dtype=np.float64)
    if tab.ndim != 3 or tab.shape[0] != 2 or tab.shape[1] < 2 or tab.shape[2] < 2:
        raise ValueError(f"thermal table must have shape (2, n_x >= 2, n_c >= 2), got {tab.shape}")
    head = [gm_sun, thermal_eta, thermal_radius, shadow_radius, tab.shape[1], tab.shape[2]]
    return np.ascontiguousarray(np.concatenate([np.asarray(head, float), tab.ravel()]))


@njit(cache=True)
def in_shadow(r: np.ndarray, rs: np.ndarray, radius: float) -> bool:
    """True when r lies in the cylindrical shadow of radius ``radius`` behind the body."""
    d = np.sqrt(rs[0] * rs[0] + rs[1] * rs[1] + rs[2] * rs[2])
    a = (r[0] * rs[0] + r[1] * rs[1] + r[2] * rs[2]) / d
    if a >= 0.0:
        return False
    p2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] - a * a
    return p2 < radius * radius


@njit(cache=True)
def add_srp(r: np.ndarray, rs: np.ndarray, k_srp_1au: float, au: float, out: np.ndarray) -> None:
    """Add the cannonball SRP acceleration [m/s^2] to ``out`` (N axes).

    ``k_srp_1au`` is Cr * P(1 au) * A/m [m/s^2]; the pressure scales as (AU/d)^2 with d = |rs|.
    The force points from the Sun through the particle. Shadowing is the caller's
    (:func:`in_shadow`).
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


@njit(cache=True)
def add_thermal(
    r: np.ndarray, rs: np.ndarray, k_srp_1au: float, au: float, pert: np.ndarray, out: np.ndarray
) -> None:
    """Add the pressure of the body's thermal emission [m/s^2] to ``out`` (module docstring).

    ``pert`` holds eta, the emitting radius and the table (``PERT_*``); G is interpolated
    bilinearly in (x, c). Inside the sphere (below its radius, above the real surface) x is
    held at 1, the infinite-plane value.
    """
    eta = pert[PERT_THERMAL_ETA]
    radius = pert[PERT_THERMAL_RADIUS]
    nx = int(pert[PERT_TABLE_NX])
    nc = int(pert[PERT_TABLE_NC])
    rr = np.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    d2 = rs[0] * rs[0] + rs[1] * rs[1] + rs[2] * rs[2]
    d = np.sqrt(d2)
    ux, uy, uz = r[0] / rr, r[1] / rr, r[2] / rr
    sx, sy, sz = rs[0] / d, rs[1] / d, rs[2] / d
    c = ux * sx + uy * sy + uz * sz
    x = min(radius / rr, 1.0)
    fx = x * (nx - 1)
    i = min(int(fx), nx - 2)
    wx = fx - i
    fc = 0.5 * (min(max(c, -1.0), 1.0) + 1.0) * (nc - 1)
    j = min(int(fc), nc - 2)
    wc = fc - j
    b0 = PERT_TABLE + i * nc + j
    b1 = b0 + nc
    plane = nx * nc
    g_r = (1.0 - wx) * ((1.0 - wc) * pert[b0] + wc * pert[b0 + 1]) + wx * (
        (1.0 - wc) * pert[b1] + wc * pert[b1 + 1]
    )
    g_t = (1.0 - wx) * ((1.0 - wc) * pert[plane + b0] + wc * pert[plane + b0 + 1]) + wx * (
        (1.0 - wc) * pert[plane + b1] + wc * pert[plane + b1 + 1]
    )
    k = eta * k_srp_1au * (au * au / d2) * x * x
    tx, ty, tz = sx - c * ux, sy - c * uy, sz - c * uz
    tn = np.sqrt(tx * tx + ty * ty + tz * tz)
    if tn > 1e-12:
        g_t /= tn
    else:
        g_t = 0.0
    out[0] += k * (g_r * ux + g_t * tx)
    out[1] += k * (g_r * uy + g_t * ty)
    out[2] += k * (g_r * uz + g_t * tz)
