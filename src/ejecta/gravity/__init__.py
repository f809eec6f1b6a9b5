"""Gravity models behind one interface, in a registry.

Every model takes body-fixed positions [m] and returns accelerations [m/s^2] or the potential
U [m^2/s^2] with a = grad U. Models also expose a numba kernel (see :mod:`ejecta.core`) so that
jitted propagators can call them without Python overhead.

Registered names: ``"point_mass"``, ``"polyhedron"`` (exact, Werner & Scheeres 1997),
``"harmonics"`` (exterior spherical harmonics from the shape) and ``"fast"`` (precomputed grid
plus harmonics, for Monte Carlo).
"""

from ejecta.gravity.base import GRAVITY_MODELS, GravityModel, register_gravity_model
from ejecta.gravity.fast import FastGravity
from ejecta.gravity.harmonics import HarmonicsGravity
from ejecta.gravity.point_mass import PointMassGravity
from ejecta.gravity.polyhedron import PolyhedronGravity

__all__ = [
    "FastGravity",
    "GRAVITY_MODELS",
    "GravityModel",
    "HarmonicsGravity",
    "PointMassGravity",
    "PolyhedronGravity",
    "register_gravity_model",
]
