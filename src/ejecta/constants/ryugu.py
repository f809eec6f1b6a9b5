"""(162173) Ryugu, from Hayabusa2 arrival results.

Source: Watanabe et al. 2019, Science 364:268-272, doi:10.1126/science.aav8032 (mass 4.50e11 kg,
density 1190 kg/m^3, volume 0.377 km^3, equatorial radius 502 m, period 7.63262 h, pole RA 96.4,
Dec -66.4 deg; its oblate shape spans ~1004 x 1004 x 876 m).
"""

from ejecta.constants._body import BodyConstants, G

_WATANABE = "Watanabe et al. 2019, Science 364:268, doi:10.1126/science.aav8032"

RYUGU = BodyConstants(
    name="ryugu",
    gm=4.50e11 * G,
    density=1190.0,
    volume=0.377e9,
    radius_vol_eq=(3.0 * 0.377e9 / (4.0 * 3.141592653589793)) ** (1.0 / 3.0),
    dimensions=(1004.0, 1004.0, 876.0),
    spin_period=7.63262 * 3600.0,
    pole_ra_deg=96.4,
    pole_dec_deg=-66.4,
    orbit_a_au=1.1896,
    orbit_e=0.1902,
    orbit_i_deg=5.884,
    sources={
        "gm": _WATANABE,
        "density": _WATANABE,
        "volume": _WATANABE,
        "dimensions": _WATANABE,
        "spin_period": _WATANABE,
        "pole": _WATANABE,
        "orbit": "JPL Small-Body Database, 162173 Ryugu",
    },
)
