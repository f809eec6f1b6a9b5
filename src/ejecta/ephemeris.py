"""Sun direction and distance seen from a small body, from its heliocentric Kepler orbit.

The body's heliocentric orbit is a fixed osculating two-body (Kepler) ellipse about the Sun, which
is adequate for solar radiation pressure and the solar tide over particle flights of hours to days
(planetary perturbations move Bennu's orbit by far less than the 1e-3 relative level that SRP and
tide need). The Sun's position in the simulation's inertial frame N follows from:

1. heliocentric ecliptic J2000 position of the body from the elements (Kepler's equation solved by
   Newton iteration; Vallado 2013, *Fundamentals of Astrodynamics*, 4th ed., Alg. 2 and 10);
2. rotation to the ICRF/J2000 equator by the IAU 1976 obliquity 84381.448" (same source, Sec. 3.7);
3. rotation to the body-fixed frame B at the epoch of t = 0, with the IAU pole and prime meridian
   of the body's constants (Archinal et al. 2018, CMDA 130:22, Eq. 1:
   C_BJ = R3(W) R1(90 deg - dec) R3(90 deg + ra)); N coincides with B at t = 0.

The Sun relative to the body is minus the body's heliocentric position.

Time: ``t`` is simulation time [s] since the epoch ``epoch_tdb`` given in TDB seconds past J2000.0
(JD 2451545.0 TDB).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ejecta.config import UnknownNameError
from ejecta.constants._body import AU, GM_SUN, SECONDS_PER_DAY, BodyConstants
from ejecta.core.rotation import rot_z_matrix

#: Julian date of J2000.0 (TDB).
JD_J2000 = 2451545.0

#: IAU 1976 obliquity of the ecliptic at J2000 [rad] (84381.448 arcsec).
OBLIQUITY_J2000 = math.radians(84381.448 / 3600.0)

#: Default epoch of t = 0: 2019-01-06 00:00 TDB [s past J2000], the day of the first large
#: particle-ejection event seen by OSIRIS-REx (Lauretta et al. 2019, Science 366, eaay3544).
DEFAULT_EPOCH_TDB = (2458489.5 - JD_J2000) * SECONDS_PER_DAY


@dataclass(frozen=True)
class HeliocentricOrbit:
    """Osculating heliocentric elements, ecliptic and mean equinox of J2000.

    Attributes
    ----------
    a_au : float
        Semi-major axis [au].
    e : float
        Eccentricity.
    i_deg, node_deg, peri_deg : float
        Inclination, longitude of the ascending node, argument of perihelion [deg].
    mean_anomaly_deg : float
        Mean anomaly at the element epoch [deg].
    epoch_jd_tdb : float
        Element epoch [Julian date, TDB].
    source : str
        Citation.
    """

    a_au: float
    e: float
    i_deg: float
    node_deg: float
    peri_deg: float
    mean_anomaly_deg: float
    epoch_jd_tdb: float
    source: str

    @property
    def mean_motion(self) -> float:
        """Mean motion [rad/s] from GM_sun and a."""
        a = self.a_au * AU
        return math.sqrt(GM_SUN / a**3)


#: (101955) Bennu: JPL solution of Farnocchia et al. 2021 (Icarus 369, 114594), as served by JPL
#: Horizons / SBDB ("IAU76/J2000 helio. ecliptic osc. elements", epoch 2011-Jan-01.0 TDB).
#: a, e, i agree with ejecta.constants.bennu (rounded there).
BENNU_ORBIT = HeliocentricOrbit(
    a_au=1.1263910258948120,
    e=0.2037450762416414,
    i_deg=6.0349437702479403,
    node_deg=2.060866195696420,
    peri_deg=66.22306084084298,
    mean_anomaly_deg=101.7039520024729,
    epoch_jd_tdb=2455562.5,
    source="JPL Horizons/SBDB, 101955 Bennu, Farnocchia et al. 2021, Icarus 369:114594",
)

#: body name -> heliocentric orbit; bodies without full cited elements are absent.
ORBITS: dict[str, HeliocentricOrbit] = {"bennu": BENNU_ORBIT}


def get_orbit(name: str) -> HeliocentricOrbit:
    """Heliocentric orbit of a body by name; KeyError lists the bodies that have one."""
    key = name.strip().lower()
    if key not in ORBITS:
        raise UnknownNameError(
            f"no heliocentric orbit elements for body {name!r}; known: {sorted(ORBITS)}. "
            "Pass orbit=HeliocentricOrbit(...) explicitly."
        )
    return ORBITS[key]


def _rot1(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def _rot3(a: float) -> np.ndarray:
    """Passive (frame) rotation about z by ``a`` [rad]: the active rotation by ``-a``."""
    return rot_z_matrix(-a)


def heliocentric_state(
    orbit: HeliocentricOrbit, t_tdb: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray]:
    """Heliocentric position and velocity, ecliptic J2000 axes.

    Parameters
    ----------
    orbit : HeliocentricOrbit
    t_tdb : float or (T,) array
        TDB seconds past J2000.

    Returns
    -------
    r, v : (T, 3) arrays [m], [m/s]
    """
    t = np.atleast_1d(np.asarray(t_tdb, dtype=np.float64))
    if not np.all(np.isfinite(t)):
        raise ValueError("t_tdb must be finite")
    a = orbit.a_au * AU
    e = orbit.e
    n = orbit.mean_motion
    t_epoch = (orbit.epoch_jd_tdb - JD_J2000) * SECONDS_PER_DAY
    m = math.radians(orbit.mean_anomaly_deg) + n * (t - t_epoch)
    m = np.mod(m, 2.0 * np.pi)
    ea = m + e * np.sin(m) if e < 0.8 else np.full_like(m, np.pi)
    for _ in range(50):
        d = (ea - e * np.sin(ea) - m) / (1.0 - e * np.cos(ea))
        ea -= d
        if d.size == 0 or np.max(np.abs(d)) < 1e-14:  # an empty epoch list is valid
            break
    ce, se = np.cos(ea), np.sin(ea)
    b = a * math.sqrt(1.0 - e * e)
    x = a * (ce - e)
    y = b * se
    edot = n / (1.0 - e * ce)
    vx = -a * se * edot
    vy = b * ce * edot
    # perifocal -> ecliptic: R3(-node) R1(-i) R3(-peri)
    q = (
        _rot3(-math.radians(orbit.node_deg))
        @ _rot1(-math.radians(orbit.i_deg))
        @ _rot3(-math.radians(orbit.peri_deg))
    )
    pf_r = np.stack([x, y, np.zeros_like(x)], axis=1)
    pf_v = np.stack([vx, vy, np.zeros_like(x)], axis=1)
    return pf_r @ q.T, pf_v @ q.T


def dcm_body_from_icrf(constants: BodyConstants, t_tdb: float) -> np.ndarray:
    """C_BJ (3, 3): ICRF/J2000 equatorial -> body-fixed axes at TDB seconds past J2000.

    IAU rotation model (Archinal et al. 2018, Eq. 1) with the constants' pole and prime meridian.
    """
    d = t_tdb / SECONDS_PER_DAY
    w = constants.w0_deg + constants.w_dot_deg_per_day * d + constants.w_ddot_deg_per_day2 * d * d
    return (
        _rot3(math.radians(w))
        @ _rot1(math.radians(90.0 - constants.pole_dec_deg))
        @ _rot3(math.radians(90.0 + constants.pole_ra_deg))
    )


def sun_state_n(
    constants: BodyConstants,
    t: np.ndarray | float,
    epoch_tdb: float = DEFAULT_EPOCH_TDB,
    orbit: HeliocentricOrbit | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Sun position and velocity relative to the body in the simulation frame N.

    Parameters
    ----------
    constants : BodyConstants
        The body (its pole and prime meridian orient N, which equals B at t = 0).
    t : float or (T,) array
        Simulation time [s] since ``epoch_tdb``.
    epoch_tdb : float
        TDB seconds past J2000 of t = 0 (default :data:`DEFAULT_EPOCH_TDB`).
    orbit : HeliocentricOrbit, optional
        Heliocentric orbit of the body (default: ``get_orbit(constants.name)``).

    Returns
    -------
    r_SB_N, v_SB_N : (T, 3) arrays [m], [m/s]
    """
    if orbit is None:
        orbit = get_orbit(constants.name)
    if not math.isfinite(epoch_tdb):
        raise ValueError(f"epoch_tdb must be finite, got {epoch_tdb}")
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    r_ecl, v_ecl = heliocentric_state(orbit, epoch_tdb + t)
    c_je = _rot1(-OBLIQUITY_J2000)  # ecliptic -> equatorial
    c_nj = dcm_body_from_icrf(constants, epoch_tdb)
    c = c_nj @ c_je
    return -(r_ecl @ c.T), -(v_ecl @ c.T)


def sun_table(
    constants: BodyConstants,
    t_start: float,
    t_stop: float,
    epoch_tdb: float = DEFAULT_EPOCH_TDB,
    orbit: HeliocentricOrbit | None = None,
    step: float = 3600.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Uniform table ``(times, r_SB_N, v_SB_N)`` covering [t_start, t_stop] for the integrator.

    Node spacing ``step`` [s] (1 h default; the cubic Hermite interpolation error is then ~1e-5 m).
    """
    if not (math.isfinite(t_start) and math.isfinite(t_stop)) or t_stop < t_start:
        raise ValueError(f"need finite t_start <= t_stop, got {t_start}, {t_stop}")
    n = max(2, int(math.ceil((t_stop - t_start) / step)) + 2)
    times = t_start + step * np.arange(n)
    r, v = sun_state_n(constants, times, epoch_tdb, orbit)
    return times, np.ascontiguousarray(r), np.ascontiguousarray(v)
