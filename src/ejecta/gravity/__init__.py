"""Gravity models behind one interface, in a registry.

Every model takes body-fixed positions [m] and returns accelerations [m/s^2] or the potential
U [m^2/s^2] with a = grad U. Models also expose a numba kernel (see :mod:`ejecta.core`) so that
jitted propagators can call them without Python overhead.
"""

from ejecta.gravity.base import GRAVITY_MODELS, GravityModel, register_gravity_model
from ejecta.gravity.point_mass import PointMassGravity

__all__ = ["GRAVITY_MODELS", "GravityModel", "PointMassGravity", "register_gravity_model"]
