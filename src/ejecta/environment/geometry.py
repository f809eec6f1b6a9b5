"""Sun direction, local solar time and frame helpers of the environment room.

Frames follow :mod:`ejecta.constants`: ``N`` is body-centred inertial with z along the spin
pole and coincides with the body-fixed ``B`` at t = 0; ``B`` rotates about z by
theta(t) = w t + 0.5 wdot t^2.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ejecta.core.rotation import rot_z_matrix
from ejecta.environment.config import SunConfig

__all__ = [
    "local_solar_time_h",
    "rot_z",
    "subsolar_lon_deg",
    "sun_direction_N",
    "sun_vector_N",
]


def rot_z(theta: np.ndarray) -> np.ndarray:
    """Rotation matrices about z by angles ``theta`` [rad] -> (..., 3, 3) (active: r' = R r)."""
    return rot_z_matrix(theta)


def sun_vector_N(t: np.ndarray | float, body: Any, sun: SunConfig) -> np.ndarray:
    """Body -> Sun vector [m] in frame ``N`` at times ``t`` [s] -> (..., 3), from the body's
    heliocentric orbit (:func:`ejecta.ephemeris.sun_state_n`)."""
    from ejecta import ephemeris

    t = np.asarray(t, dtype=np.float64)
    ep = ephemeris.DEFAULT_EPOCH_TDB if sun.epoch_tdb_s is None else float(sun.epoch_tdb_s)
    r, _ = ephemeris.sun_state_n(body.constants, t.reshape(-1), ep)
    return r.reshape(*t.shape, 3)


def sun_direction_N(t: np.ndarray | float, body: Any, sun: SunConfig) -> np.ndarray:
    """Unit vector from the body to the Sun in frame ``N`` at times ``t`` [s] -> (..., 3).

    Evaluated on a 1-hour table and interpolated linearly (then renormalised) when many times
    are asked for: the direction turns by < 0.04 deg per hour, so the error is < 1e-7 rad.
    """
    t = np.asarray(t, dtype=np.float64)
    flat = t.reshape(-1)
    if flat.size > 64:
        lo, hi = float(flat.min()), float(flat.max())
        nodes = np.linspace(lo, hi, max(2, int(np.ceil((hi - lo) / 3600.0)) + 2))
        r = sun_vector_N(nodes, body, sun)
        v = np.stack([np.interp(flat, nodes, r[:, j]) for j in range(3)], axis=-1)
    else:
        v = sun_vector_N(flat, body, sun)
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    return v.reshape(*t.shape, 3)


def subsolar_lon_deg(t: np.ndarray | float, body: Any, sun: SunConfig) -> np.ndarray:
    """Body-fixed longitude of the subsolar point [deg] in (-180, 180] at times ``t`` [s]."""
    s_N = sun_direction_N(t, body, sun)
    theta = np.asarray(body.rotation_angle(np.asarray(t, dtype=np.float64)))
    az = np.arctan2(s_N[..., 1], s_N[..., 0]) - theta
    return np.degrees(np.angle(np.exp(1j * az)))


def local_solar_time_h(
    lon_deg: np.ndarray | float, t: np.ndarray | float, body: Any, sun: SunConfig
) -> np.ndarray:
    """Local solar time [h] in [0, 24) of body-fixed longitude ``lon_deg`` at time ``t`` [s].

    LST = 12 h + (lon - lon_subsolar) / (15 deg/h): noon under the Sun, advancing with the
    body's (prograde about +z) rotation.
    """
    d = (np.asarray(lon_deg, dtype=np.float64) - subsolar_lon_deg(t, body, sun)) / 15.0
    return np.mod(12.0 + d, 24.0)
