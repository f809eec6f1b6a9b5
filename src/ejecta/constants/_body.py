"""The record type that every body module fills in."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

#: Newtonian constant of gravitation [m^3 kg^-1 s^-2], CODATA 2018.
G = 6.67430e-11

#: Astronomical unit [m], IAU 2012 Resolution B2.
AU = 149_597_870_700.0

#: Sun's gravitational parameter [m^3/s^2], IAU 2015 Resolution B3 (nominal).
GM_SUN = 1.3271244e20

#: Solar flux at 1 au [W/m^2] (Kopp & Lean 2011, GRL 38, L01706).
SOLAR_FLUX_1AU = 1361.0

#: Speed of light [m/s].
C_LIGHT = 299_792_458.0

SECONDS_PER_DAY = 86_400.0


@dataclass(frozen=True)
class BodyConstants:
    """Cited physical constants of one small body.

    Attributes
    ----------
    name : str
        Registry key.
    gm : float
        Gravitational parameter G*M [m^3/s^2].
    density : float
        Bulk density [kg/m^3].
    volume : float
        Volume [m^3].
    radius_vol_eq : float
        Volume-equivalent radius [m].
    dimensions : tuple of float
        Extents along the principal axes [m].
    spin_period : float
        Sidereal rotation period [s].
    spin_accel : float
        Rate of change of the spin rate (YORP) [rad/s^2]; 0 if unknown.
    pole_ra_deg, pole_dec_deg : float
        IAU north-pole right ascension and declination (ICRF/J2000) [deg].
    w0_deg, w_dot_deg_per_day, w_ddot_deg_per_day2 : float
        Prime meridian W = w0 + w_dot d + w_ddot d^2 [deg], d in days from J2000 TDB.
    orbit_a_au, orbit_e, orbit_i_deg : float
        Heliocentric osculating semi-major axis [au], eccentricity, inclination [deg].
    bond_albedo : float
        Bolometric Bond albedo (sets the body's thermal emission); 0 if unknown.
    sources : dict
        Quantity name -> citation.
    """

    name: str
    gm: float
    density: float
    volume: float
    radius_vol_eq: float
    dimensions: tuple[float, float, float]
    spin_period: float
    spin_accel: float = 0.0
    pole_ra_deg: float = 0.0
    pole_dec_deg: float = 90.0
    w0_deg: float = 0.0
    w_dot_deg_per_day: float = 0.0
    w_ddot_deg_per_day2: float = 0.0
    orbit_a_au: float = 1.0
    orbit_e: float = 0.0
    orbit_i_deg: float = 0.0
    bond_albedo: float = 0.0
    sources: dict[str, str] = field(default_factory=dict)

    @property
    def mass(self) -> float:
        """Mass [kg] from GM and G."""
        return self.gm / G

    @property
    def spin_rate(self) -> float:
        """Sidereal spin rate about the IAU positive pole [rad/s]."""
        return 2.0 * math.pi / self.spin_period

    @property
    def escape_speed(self) -> float:
        """Point-mass escape speed at the volume-equivalent radius [m/s]."""
        return math.sqrt(2.0 * self.gm / self.radius_vol_eq)
