"""Cited physical constants, one module per body.

Units are SI everywhere (m, s, kg, rad) unless a name says otherwise (``_deg``, ``_km``).

Frame and naming conventions used throughout the toolkit
--------------------------------------------------------
``N``  inertial frame of the simulation: body-centred, non-rotating, coincident with ``B`` at
       t = 0 (so its z axis is the spin pole). ``J`` denotes ICRF/J2000 equatorial axes; the
       rotation between ``J`` and ``B`` follows the IAU pole and prime-meridian model below.
``B``  body-fixed frame: origin at the centre of mass, z along the spin pole (right-hand rule,
       IAU positive pole), x towards the prime meridian. It rotates about z at ``spin_rate``.
Vector names carry frame and origin: ``r_PB_N`` is the particle P relative to body B in ``N``;
``r_PB_B`` the same vector in body-fixed axes; ``v_PB_B`` a velocity *relative to the rotating
frame* expressed in ``B``.
"""

from ejecta.constants._body import BodyConstants, G
from ejecta.constants.bennu import BENNU
from ejecta.constants.kw4 import KW4_ALPHA
from ejecta.constants.ryugu import RYUGU

BODIES: dict[str, BodyConstants] = {c.name: c for c in (BENNU, RYUGU, KW4_ALPHA)}


class UnknownBodyError(KeyError, ValueError):
    """A body name that has no constants: a KeyError for lookups, a ValueError for user input."""

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0]) if self.args else ""


def get_body_constants(name: str) -> BodyConstants:
    """Return the cited constants of a body by name (case-insensitive).

    Parameters
    ----------
    name : str
        One of the keys of ``BODIES`` (``"bennu"``, ``"ryugu"``, ``"kw4_alpha"``).

    Raises
    ------
    UnknownBodyError
        (a KeyError and a ValueError) if the body is unknown; the message lists the known
        bodies.
    """
    key = name.strip().lower()
    if key not in BODIES:
        raise UnknownBodyError(f"unknown body {name!r}; known bodies: {sorted(BODIES)}")
    return BODIES[key]


__all__ = [
    "BENNU",
    "BODIES",
    "G",
    "KW4_ALPHA",
    "RYUGU",
    "BodyConstants",
    "UnknownBodyError",
    "get_body_constants",
]
