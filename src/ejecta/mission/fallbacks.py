"""Labelled stand-ins, used ONLY where another room's module is not importable.

Each function here is the simplest honest model of one room's piece; :mod:`ejecta.mission.providers`
prefers the real module and records in every manifest which one ran (``"capture":
"fallback rule"`` ...). None of these is presented as the physics of record: the report prints the
provenance on its first line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ejecta.constants import BodyConstants

#: Assumed grain density of ejected particles [kg/m^3]: a hydrated carbonaceous-chondrite grain
#: (an assumption, not from the references; Bennu's bulk 1190 kg/m^3 includes macroporosity).
GRAIN_DENSITY_FALLBACK = 2000.0


@dataclass
class SphereBody:
    """Spherical stand-in for :class:`ejecta.body.Body` (fallback: body=sphere point mass).

    The volume-equivalent sphere of ``constants`` with point-mass gravity; ``max_radius`` is half
    the largest published dimension (the Brillouin sphere of the real shape is close to it).
    """

    constants: BodyConstants

    @property
    def name(self) -> str:
        return self.constants.name

    @property
    def mu(self) -> float:
        return self.constants.gm

    @property
    def spin_rate(self) -> float:
        return self.constants.spin_rate

    @property
    def radius(self) -> float:
        return self.constants.radius_vol_eq

    @property
    def max_radius(self) -> float:
        return 0.5 * max(self.constants.dimensions)

    def rotation_angle(self, t: float | np.ndarray) -> float | np.ndarray:
        return self.spin_rate * np.asarray(t, dtype=float)


def propagate_point_mass(
    mu: float,
    r0: np.ndarray,
    v0: np.ndarray,
    t0: float,
    t_max: float,
    dt: float,
    radius: float,
    escape_radius: float,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Point-mass propagation with impact (sphere) and escape events (fallback: propagation).

    Returns ``(times, states (T,6), outcome)`` with outcome 0 timeout, 1 impact, 2 escape; the last
    sample is the event. scipy DOP853, rtol 1e-10.
    """

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        r = y[:3]
        d = np.sqrt(r @ r)
        return np.concatenate((y[3:], -mu * r / d**3))

    def hit(_t: float, y: np.ndarray) -> float:
        return float(np.sqrt(y[:3] @ y[:3]) - radius)

    def esc(_t: float, y: np.ndarray) -> float:
        return float(np.sqrt(y[:3] @ y[:3]) - escape_radius)

    hit.terminal = True
    hit.direction = -1
    esc.terminal = True
    esc.direction = 1
    n = max(2, int(np.ceil(t_max / dt)) + 1)
    t_eval = t0 + np.linspace(0.0, t_max, n)
    sol = solve_ivp(
        rhs,
        (t0, t0 + t_max),
        np.concatenate((r0, v0)),
        method="DOP853",
        rtol=1e-10,
        atol=1e-9,
        t_eval=t_eval,
        events=(hit, esc),
    )
    times = sol.t
    states = sol.y.T
    outcome = 0
    for k, code in ((0, 1), (1, 2)):
        if sol.t_events[k].size:
            times = np.append(times, sol.t_events[k][0])
            states = np.vstack((states, sol.y_events[k][0]))
            outcome = code
    return times, states, outcome


def stumpff(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stumpff functions C(z), S(z), vectorised, with series near z = 0."""
    z = np.asarray(z, dtype=float)
    c = np.empty_like(z)
    s = np.empty_like(z)
    pos = z > 1e-6
    neg = z < -1e-6
    mid = ~(pos | neg)
    sp = np.sqrt(z[pos])
    c[pos] = (1 - np.cos(sp)) / z[pos]
    s[pos] = (sp - np.sin(sp)) / sp**3
    sn = np.sqrt(-z[neg])
    c[neg] = (np.cosh(sn) - 1) / (-z[neg])
    s[neg] = (np.sinh(sn) - sn) / sn**3
    zm = z[mid]
    c[mid] = 0.5 - zm / 24 + zm**2 / 720
    s[mid] = 1 / 6 - zm / 120 + zm**2 / 5040
    return c, s


def lambert_universal(
    mu: float, r1: np.ndarray, r2: np.ndarray, tof: np.ndarray, prograde: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-revolution Lambert by universal variables and bisection (fallback: lambert).

    Bate, Mueller & White (1971) / Curtis (2013) Algorithm 5.2, bisection on z in
    (-4000, 4 pi^2) so it cannot diverge. Vectorised over rows of ``r1``, ``r2`` (N,3), ``tof``.
    Returns ``v1, v2 (N,3)`` and ``status (N,)`` (0 ok, 1 no solution).
    """
    r1 = np.atleast_2d(np.asarray(r1, dtype=float))
    r2 = np.atleast_2d(np.asarray(r2, dtype=float))
    tof = np.atleast_1d(np.asarray(tof, dtype=float))
    n = max(len(r1), len(r2), len(tof))
    r1 = np.broadcast_to(r1, (n, 3))
    r2 = np.broadcast_to(r2, (n, 3))
    tof = np.broadcast_to(tof, (n,))
    n1 = np.linalg.norm(r1, axis=1)
    n2 = np.linalg.norm(r2, axis=1)
    cosd = np.clip(np.sum(r1 * r2, axis=1) / (n1 * n2), -1.0, 1.0)
    cz = np.cross(r1, r2)[:, 2]
    dtheta = np.arccos(cosd)
    flip = (cz < 0) if prograde else (cz >= 0)
    dtheta = np.where(flip, 2 * np.pi - dtheta, dtheta)
    a_c = np.sin(dtheta) * np.sqrt(n1 * n2 / (1 - np.cos(dtheta) + 1e-300))

    def y_of(z: np.ndarray) -> np.ndarray:
        c, s = stumpff(z)
        return n1 + n2 + a_c * (z * s - 1) / np.sqrt(c)

    def t_of(z: np.ndarray) -> np.ndarray:
        c, s = stumpff(z)
        y = np.maximum(y_of(z), 0.0)
        return ((y / c) ** 1.5 * s + a_c * np.sqrt(y)) / np.sqrt(mu)

    lo = np.full(n, -4000.0)  # deep hyperbolic: fast transfers over short times
    hi = np.full(n, 4 * np.pi**2 * (1 - 1e-9))
    # y(z) must be positive: where y(lo) < 0, bisect for the root of y and start just above it.
    bad = y_of(lo) < 0
    if bad.any():
        a, b = lo.copy(), hi.copy()
        for _ in range(80):
            m = 0.5 * (a + b)
            neg = y_of(m) < 0
            a = np.where(neg, m, a)
            b = np.where(neg, b, m)
        lo = np.where(bad, b, lo)
    for _ in range(110):
        mid = 0.5 * (lo + hi)
        too_long = t_of(mid) > tof
        hi = np.where(too_long, mid, hi)
        lo = np.where(too_long, lo, mid)
    z = 0.5 * (lo + hi)
    c, s = stumpff(z)
    y = y_of(z)
    f = 1 - y / n1
    g = a_c * np.sqrt(np.maximum(y, 0.0) / mu)
    gdot = 1 - y / n2
    with np.errstate(divide="ignore", invalid="ignore"):
        v1 = (r2 - f[:, None] * r1) / g[:, None]
        v2 = (gdot[:, None] * r2 - r1) / g[:, None]
    err = np.abs(t_of(z) - tof) / tof
    status = ((err > 1e-6) | ~np.isfinite(v1).all(axis=1) | (y <= 0)).astype(np.int64)
    v1 = np.where(status[:, None] == 0, v1, 0.0)
    v2 = np.where(status[:, None] == 0, v2, 0.0)
    return v1, v2, status


def arc_min_radius_kepler(mu: float, r1: np.ndarray, v1: np.ndarray, r2: np.ndarray) -> np.ndarray:
    """Smallest radius along the two-body arc r1 -> r2 starting with velocity v1 (N rows).

    The periapsis counts only if it lies between the two points (radial velocity changes sign
    from negative to positive along the arc); otherwise the smaller end radius.
    """
    r1 = np.atleast_2d(r1)
    v1 = np.atleast_2d(v1)
    r2 = np.atleast_2d(r2)
    n1 = np.linalg.norm(r1, axis=1)
    n2 = np.linalg.norm(r2, axis=1)
    h = np.cross(r1, v1)
    hn = np.linalg.norm(h, axis=1)
    ev = np.cross(v1, h) / mu - r1 / n1[:, None]
    e = np.linalg.norm(ev, axis=1)
    energy = 0.5 * np.sum(v1 * v1, axis=1) - mu / n1
    rp = hn**2 / mu / (1 + e)
    # true anomalies of r1 and r2 on the conic, measured in the direction of motion
    with np.errstate(invalid="ignore", divide="ignore"):
        ehat = ev / np.maximum(e, 1e-300)[:, None]
        nu1 = np.arctan2(np.sum(np.cross(ehat, r1) * h, axis=1) / hn, np.sum(ehat * r1, axis=1))
        nu2 = np.arctan2(np.sum(np.cross(ehat, r2) * h, axis=1) / hn, np.sum(ehat * r2, axis=1))
    span = np.mod(nu2 - nu1, 2 * np.pi)
    to_peri = np.mod(-nu1, 2 * np.pi)
    passes = (to_peri < span) & (e > 1e-9)
    out = np.minimum(n1, n2)
    out = np.where(passes & np.isfinite(rp), np.minimum(out, rp), out)
    del energy
    return out


def capture_rule(
    offset_m: np.ndarray, rel_speed_m_s: np.ndarray, spin_rad_s: np.ndarray, diameter_m: np.ndarray
) -> np.ndarray:
    """Capture envelope stand-in (fallback: capture envelope=fallback rule).

    From the quick MuJoCo model in REFERENCES.md section 7 (3 arms x 6 links, 5 cm rock): captured
    at 0-10 mm offset and 0.5-5 rad/s spin, lost at 15 mm. The offset limit is taken as 12.5 mm
    scaled by diameter / 5 cm (the arms close on a rock of that size), the spin limit 5 rad/s, and
    the closing-speed limit 2 cm/s (an assumption: the arms close in ~0.5 s over ~1 cm).
    """
    d = np.asarray(diameter_m, dtype=float)
    lim = 0.0125 * np.clip(d / 0.05, 0.2, 2.0)
    return (
        (np.asarray(offset_m) <= lim)
        & (np.asarray(rel_speed_m_s) <= 0.02)
        & (np.asarray(spin_rad_s) <= 5.0)
    )


def propellant_ideal(dv_m_s: float, mass_kg: float, isp_s: float, efficiency: float = 1.0) -> float:
    """Propellant [kg] for a Delta-v by the rocket equation (fallback: thrusters=ideal rocket).

    ``efficiency`` < 1 stands for the cosine losses of a layout with a failed thruster.
    """
    g0 = 9.80665
    return float(mass_kg * (1.0 - np.exp(-dv_m_s / (efficiency * isp_s * g0))))


def sample_launch_fallback(preset: str, rng: np.random.Generator, constants: BodyConstants) -> dict:
    """One ejection event (fallback: environment=fallback sampler).

    Paper preset: speed 6 cm/s + exponential of mean 3.5 cm/s (mean 9.5 cm/s, capped at 3.3 m/s),
    diameter 1-10 cm with cumulative N(>d) ~ d^-2. Literature preset: diameter log-normal with
    median 0.74 cm clipped to 0.22-6.1 cm (Chesley et al. 2020), speed log-normal median 13 cm/s
    clipped to 7 cm/s-3.3 m/s (Pelgrift et al. 2020; ~15 % escape, REFERENCES.md section 7).
    Both: latitude +-20-75 deg (Pelgrift: >80 % mid-latitudes), local solar time 12:44-18:52
    (Pelgrift), direction within 30 deg of the local vertical, spin log-uniform 0.05-5 rad/s
    (assumption), time of day uniform. Returns the site (latitude, local solar time) and the launch
    speed, cone angle and azimuth relative to the surface.
    """
    if preset == "paper":
        speed = min(0.06 + rng.exponential(0.035), 3.3)
        u = rng.random()
        dmin, dmax = 0.01, 0.10
        diameter = 1.0 / np.sqrt(1.0 / dmin**2 - u * (1.0 / dmin**2 - 1.0 / dmax**2))
    elif preset == "literature":
        speed = float(np.clip(np.exp(np.log(0.13) + 0.8 * rng.standard_normal()), 0.07, 3.3))
        diameter = float(
            np.clip(np.exp(np.log(0.0074) + 0.7 * rng.standard_normal()), 0.0022, 0.061)
        )
    else:
        raise ValueError(f"preset must be 'paper' or 'literature', got {preset!r}")
    lat = np.radians(rng.uniform(20.0, 75.0)) * rng.choice((-1.0, 1.0))
    lst_h = rng.uniform(12.0 + 44 / 60, 18.0 + 52 / 60)
    t_launch = rng.uniform(0.0, 86_400.0)
    spin = float(np.exp(rng.uniform(np.log(0.05), np.log(5.0))))
    cone = np.radians(30.0) * np.sqrt(rng.random())
    az = rng.uniform(0, 2 * np.pi)
    return {
        "t_launch_s": float(t_launch),
        "lat_rad": float(lat),
        "lst_h": float(lst_h),
        "speed_m_s": float(speed),
        "cone_rad": float(cone),
        "azimuth_rad": float(az),
        "diameter_m": float(diameter),
        "mass_kg": float(GRAIN_DENSITY_FALLBACK * np.pi / 6 * diameter**3),
        "spin_rad_s": spin,
    }
