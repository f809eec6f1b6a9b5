"""Point-mass gravity."""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit, prange

from ejecta.core import point_mass as _k
from ejecta.gravity.base import GravityModel, as_points, register_gravity_model


@njit(cache=True, parallel=True)
def _accel_batch(p: np.ndarray, mu: float) -> np.ndarray:
    out = np.empty_like(p)
    data = (mu,)
    for i in prange(p.shape[0]):
        _k.accel_into(p[i], data, out[i])
    return out


class PointMassGravity(GravityModel):
    """Newtonian point mass, a = -mu r/|r|^3.

    Parameters
    ----------
    mu : float
        Gravitational parameter [m^3/s^2], > 0.
    """

    name = "point_mass"

    def __init__(self, mu: float) -> None:
        if not np.isfinite(mu) or mu <= 0:
            raise ValueError(f"mu must be a positive finite number [m^3/s^2], got {mu}")
        self.mu = float(mu)
        self.kernel = _k.accel_into
        self.potential_kernel = _k.potential_at
        self.kernel_data = (self.mu,)

    def acceleration(self, points: np.ndarray) -> np.ndarray:
        """Accelerations at (N, 3) positions [m] -> (N, 3) [m/s^2]."""
        p = as_points(points)
        if np.any(np.einsum("ij,ij->i", p, p) == 0.0):
            raise ValueError("point-mass gravity is undefined at the origin")
        return _accel_batch(p, self.mu)

    def potential(self, points: np.ndarray) -> np.ndarray:
        """U = mu/|r| at (N, 3) positions [m] -> (N,) [m^2/s^2]."""
        p = as_points(points)
        return self.mu / np.linalg.norm(p, axis=1)


@register_gravity_model("point_mass")
def _make_point_mass(body: Any, **options: Any) -> PointMassGravity:
    if options:
        raise TypeError(f"point_mass takes no options, got {sorted(options)}")
    return PointMassGravity(body.mu)
