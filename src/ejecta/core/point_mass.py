"""Point-mass gravity kernels (the template of the gravity-kernel calling convention)."""

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False)
def accel_into(r: np.ndarray, data: tuple, out: np.ndarray) -> None:
    """a = -mu r / |r|^3. ``data = (mu,)`` [m^3/s^2]; r [m]; out [m/s^2]."""
    mu = data[0]
    d2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    k = -mu / (d2 * np.sqrt(d2))
    out[0] = k * r[0]
    out[1] = k * r[1]
    out[2] = k * r[2]


@njit(cache=True)
def potential_at(r: np.ndarray, data: tuple) -> float:
    """U = mu / |r| [m^2/s^2] (positive; a = grad U)."""
    return data[0] / np.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
