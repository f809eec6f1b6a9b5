"""(66391) 1999 KW4 Alpha, the primary of the binary, from radar.

Source: Ostro et al. 2006, Science 314:1276-1280, doi:10.1126/science.1133622 (Alpha: mass
2.353e12 kg, bulk density 1970 kg/m^3, volume-equivalent diameter 1317 m, extents
1532 x 1495 x 1347 m, spin period 2.7645 h). Its pole is given in the binary's orbit frame, not
as an IAU model, so the pole here is left at the default (z up).
"""

import math

from ejecta.constants._body import BodyConstants, G

_OSTRO = "Ostro et al. 2006, Science 314:1276, doi:10.1126/science.1133622"

KW4_ALPHA = BodyConstants(
    name="kw4_alpha",
    gm=2.353e12 * G,
    density=1970.0,
    volume=4.0 / 3.0 * math.pi * 658.5**3,
    radius_vol_eq=658.5,
    dimensions=(1532.0, 1495.0, 1347.0),
    spin_period=2.7645 * 3600.0,
    orbit_a_au=0.642,
    orbit_e=0.688,
    orbit_i_deg=38.9,
    sources={
        "gm": _OSTRO,
        "density": _OSTRO,
        "volume": _OSTRO,
        "dimensions": _OSTRO,
        "spin_period": _OSTRO,
        "orbit": "JPL Small-Body Database, 66391 Moshup (1999 KW4)",
    },
)
