"""(101955) Bennu. Sources: ../shared/REFERENCES.md section 1.

The spin is retrograde with respect to the ecliptic (obliquity 177.6 deg); the IAU pole used here
is the positive (right-hand) pole, so the spin rate is positive about body +z.
"""

import math

from ejecta.constants._body import BodyConstants

_SCHEERES = "Scheeres et al. 2019, Nature Astronomy, doi:10.1038/s41550-019-0721-3"
_BARNOUIN = "Barnouin et al. 2019, Nature Geoscience, doi:10.1038/s41561-019-0330-x"
_HERGENROTHER = "Hergenrother et al. 2019, Nature Comms, doi:10.1038/s41467-019-09213-x"
_PCK = "NAIF PCK bennu_draft_v12.tpc"

#: YORP spin-up 3.63e-6 deg/day^2 (Hergenrother et al. 2019) in rad/s^2.
_YORP = math.radians(3.63e-6) / 86_400.0**2

BENNU = BodyConstants(
    name="bennu",
    gm=4.892,  # +- 0.006 m^3/s^2
    density=1190.0,  # +- 13 kg/m^3
    volume=0.0615e9,  # +- 0.0001 km^3
    radius_vol_eq=245.03,  # +- 0.08 m
    dimensions=(565.0, 535.0, 508.0),
    spin_period=4.296057 * 3600.0,  # +- 0.000002 h
    spin_accel=_YORP,
    pole_ra_deg=85.34,
    pole_dec_deg=-60.16,
    w0_deg=146.8404,
    w_dot_deg_per_day=2011.146953279,
    w_ddot_deg_per_day2=1.5e-6,
    orbit_a_au=1.1264,
    orbit_e=0.20375,
    orbit_i_deg=6.035,
    bond_albedo=0.016,  # +- 0.002
    sources={
        "gm": _SCHEERES,
        "density": _SCHEERES,
        "volume": _BARNOUIN,
        "radius_vol_eq": _BARNOUIN,
        "dimensions": _BARNOUIN,
        "spin_period": _HERGENROTHER,
        "spin_accel": _HERGENROTHER,
        "pole": _PCK,
        "prime_meridian": _PCK,
        "orbit": "JPL Small-Body Database, 101955 Bennu",
        "bond_albedo": "DellaGiustina et al. 2019, Nature Astronomy, doi:10.1038/s41550-019-0731-1",
    },
)

#: Published uncertainty of GM [m^3/s^2] (Scheeres et al. 2019).
GM_SIGMA = 0.006

#: Published mass [kg] (Scheeres et al. 2019), for cross-checks against GM / G.
MASS_PUBLISHED = 7.329e10
