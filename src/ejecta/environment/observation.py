"""Observation model: a mothership on a circular orbit with a camera, and what it detects.

A particle at position r_P (frame ``N``, body-centred) is *detected* in a frame when all hold:

- **in view**: inside the camera's rectangular field of view about its boresight;
- **illuminated**: not in the body's shadow, a cylinder of radius R_s behind the body along
  the Sun direction s (the Sun's 0.3 deg angular radius makes the penumbra a few metres wide at
  1 km, so it is neglected): shadowed when r_P . s < 0 and |r_P - (r_P . s) s| < R_s;
- **not occulted**: the segment camera -> particle does not cross the body, modelled as a
  sphere of radius R_s (the volume-equivalent radius by default);
- **bright enough**: reflected flux ~ D^2 Phi(alpha) / rho^2 (D diameter, rho range, alpha
  phase angle Sun-particle-camera, Phi the Lambert-sphere phase function
  Phi(alpha) = (sin alpha + (pi - alpha) cos alpha) / pi, Russell 1916), i.e.
  D sqrt(Phi) / rho >= D_min / rho_ref;
- optionally **against the sky** (``sky_background_only``): the line of sight extended past
  the particle does not hit the body's disc.

A particle is *observed* when it is detected in at least ``min_track_frames`` consecutive
frames (the minimum track length needed to fit a trajectory). Frames are taken every
``cadence_s``, all the time or only inside monitoring windows (``monitoring_window_s`` every
``monitoring_period_s``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ejecta.environment.config import CameraConfig, ObservationConfig, OrbitConfig, SunConfig
from ejecta.environment.geometry import sun_direction_N

__all__ = [
    "Camera",
    "Mothership",
    "eclipsed",
    "in_field_of_view",
    "lambert_phase",
    "longest_run",
    "observe",
    "occulted",
]


def lambert_phase(alpha: np.ndarray) -> np.ndarray:
    """Lambert-sphere phase function Phi(alpha), Phi(0) = 1, Phi(pi) = 0 (alpha [rad])."""
    a = np.clip(np.asarray(alpha, dtype=np.float64), 0.0, math.pi)
    return (np.sin(a) + (math.pi - a) * np.cos(a)) / math.pi


def eclipsed(r_P: np.ndarray, s_hat: np.ndarray, radius: float) -> np.ndarray:
    """True where points ``r_P`` (..., 3) [m] lie in the cylindrical shadow of a sphere of
    ``radius`` [m] at the origin, the Sun along unit ``s_hat`` (..., 3)."""
    along = np.sum(r_P * s_hat, axis=-1)
    perp2 = np.sum(r_P * r_P, axis=-1) - along**2
    return (along < 0.0) & (perp2 < radius * radius)


def _segment_sphere_hit(
    a: np.ndarray, d: np.ndarray, radius: float, t_hi: float | None
) -> np.ndarray:
    """Whether a + t d, t in (0, t_hi) (or (0, inf) if None), meets the sphere |x| <= radius."""
    dd = np.sum(d * d, axis=-1)
    ad = np.sum(a * d, axis=-1)
    aa = np.sum(a * a, axis=-1)
    disc = ad * ad - dd * (aa - radius * radius)
    ok = disc > 0.0
    sq = np.sqrt(np.where(ok, disc, 0.0))
    safe = np.where(dd > 0, dd, 1.0)
    t1 = (-ad - sq) / safe
    t2 = (-ad + sq) / safe
    hi = np.inf if t_hi is None else t_hi
    # the chord [t1, t2] overlaps the open interval (0, hi)
    return ok & (t2 > 0.0) & (t1 < hi)


def occulted(r_cam: np.ndarray, r_P: np.ndarray, radius: float) -> np.ndarray:
    """True where the segment camera -> particle crosses a sphere of ``radius`` [m] at the
    origin (the body hides the particle). Arrays (..., 3) [m] broadcast together."""
    r_cam, r_P = np.broadcast_arrays(np.asarray(r_cam, float), np.asarray(r_P, float))
    return _segment_sphere_hit(r_cam, r_P - r_cam, radius, 1.0)


def against_disc(r_cam: np.ndarray, r_P: np.ndarray, radius: float) -> np.ndarray:
    """True where the line of sight beyond the particle meets the body's disc."""
    r_cam, r_P = np.broadcast_arrays(np.asarray(r_cam, float), np.asarray(r_P, float))
    return _segment_sphere_hit(r_P, r_P - r_cam, radius, None)


def in_field_of_view(
    d_N: np.ndarray, boresight: np.ndarray, up: np.ndarray, fov_deg: tuple[float, float]
) -> np.ndarray:
    """True where line-of-sight vectors ``d_N`` (..., 3) fall inside a rectangular field of view.

    Parameters
    ----------
    d_N : (..., 3) ndarray
        Camera -> target vectors (any length).
    boresight, up : (..., 3) ndarray
        Unit boresight and a unit vector orthogonal to it (the field's vertical axis).
    fov_deg : (float, float)
        Full horizontal and vertical field of view [deg].
    """
    right = np.cross(boresight, up)
    x = np.sum(d_N * boresight, axis=-1)
    h = np.sum(d_N * right, axis=-1)
    v = np.sum(d_N * up, axis=-1)
    th = math.tan(math.radians(0.5 * fov_deg[0]))
    tv = math.tan(math.radians(0.5 * fov_deg[1]))
    return (x > 0.0) & (np.abs(h) <= th * x) & (np.abs(v) <= tv * x)


def longest_run(mask: np.ndarray) -> np.ndarray:
    """Length of the longest run of consecutive True along the last axis of a (N, T) mask."""
    m = np.asarray(mask, dtype=bool)
    if m.ndim == 1:
        m = m[None]
    n, t = m.shape
    if t == 0:
        return np.zeros(n, dtype=np.int64)
    pad = np.zeros((n, 1), dtype=np.int8)
    x = np.diff(np.concatenate([pad, m.astype(np.int8), pad], axis=1), axis=1)
    out = np.zeros(n, dtype=np.int64)
    rows_s, cols_s = np.nonzero(x == 1)
    _, cols_e = np.nonzero(x == -1)
    if rows_s.size:
        np.maximum.at(out, rows_s, cols_e - cols_s)
    return out


class Mothership:
    """Spacecraft on a circular orbit of radius ``orbit.radius_m`` about the body centre.

    The orbit's normal h is the Sun direction s(t) rotated by ``normal_from_sun_deg`` towards
    +z (0: a terminator orbit, the plane facing the Sun); in-plane axes p = unit(h x z) (or an
    equatorial axis if h is along z) and q = h x p; r = R (cos phi p + sin phi q), phi = phi0 +
    n t with n = sqrt(mu / R^3). The plane follows the Sun's slow drift, as OSIRIS-REx's
    terminator orbits did.
    """

    def __init__(self, body: Any, orbit: OrbitConfig, sun: SunConfig) -> None:
        self.body, self.orbit, self.sun = body, orbit, sun
        self.mean_motion = math.sqrt(body.mu / orbit.radius_m**3)

    def position_N(self, t: np.ndarray) -> np.ndarray:
        """Position [m] in ``N`` at times ``t`` [s] -> (..., 3)."""
        t = np.asarray(t, dtype=np.float64)
        s = sun_direction_N(t, self.body, self.sun)
        z = np.array([0.0, 0.0, 1.0])
        beta = math.radians(self.orbit.normal_from_sun_deg)
        a = np.cross(s, z)
        a_norm = np.linalg.norm(a, axis=-1, keepdims=True)
        a = np.where(a_norm > 1e-12, a / np.where(a_norm > 0, a_norm, 1.0), [1.0, 0.0, 0.0])
        zperp = np.cross(a, s)  # unit, orthogonal to s, towards +z
        h = math.cos(beta) * s + math.sin(beta) * zperp
        p = np.cross(h, z)
        pn = np.linalg.norm(p, axis=-1, keepdims=True)
        p = np.where(pn > 1e-12, p / np.where(pn > 0, pn, 1.0), a)
        q = np.cross(h, p)
        phi = math.radians(self.orbit.phase0_deg) + self.mean_motion * t
        R = self.orbit.radius_m
        return R * (np.cos(phi)[..., None] * p + np.sin(phi)[..., None] * q)


class Camera:
    """The mothership's camera: pointing, field of view and detection limit.

    Parameters
    ----------
    config : CameraConfig
    """

    def __init__(self, config: CameraConfig) -> None:
        self.config = config

    def attitude(self, r_cam_N: np.ndarray, s_N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unit boresight and 'up' axes (..., 3) for camera positions and Sun directions."""
        if self.config.pointing == "nadir":
            b = -r_cam_N / np.linalg.norm(r_cam_N, axis=-1, keepdims=True)
        else:
            b = -np.asarray(s_N, dtype=float)
        z = np.array([0.0, 0.0, 1.0])
        up = z - np.sum(b * z, axis=-1, keepdims=True) * b
        un = np.linalg.norm(up, axis=-1, keepdims=True)
        alt = np.cross(b, [1.0, 0.0, 0.0])
        up = np.where(un > 1e-9, up / np.where(un > 0, un, 1.0), alt)
        return b, up / np.linalg.norm(up, axis=-1, keepdims=True)

    def bright_enough(
        self, diameter_m: np.ndarray, range_m: np.ndarray, phase_rad: np.ndarray
    ) -> np.ndarray:
        """Detection limit D sqrt(Phi(alpha)) / rho >= D_min / rho_ref (module docstring)."""
        c = self.config
        lhs = np.asarray(diameter_m) * np.sqrt(lambert_phase(phase_rad)) * c.ref_range_m
        return lhs >= c.min_diameter_at_ref_m * np.asarray(range_m)


def observe(
    r_P_N: np.ndarray,
    t_s: np.ndarray,
    valid: np.ndarray,
    diameter_m: np.ndarray,
    body: Any,
    config: ObservationConfig,
    sun: SunConfig,
) -> dict[str, np.ndarray]:
    """Apply the observation model to sampled trajectories.

    Parameters
    ----------
    r_P_N : (N, T, 3) ndarray
        Particle positions [m] in ``N`` at the frame times.
    t_s : (N, T) or (T,) ndarray
        Absolute frame times [s].
    valid : (N, T) bool ndarray
        Whether the particle is still in flight at that frame.
    diameter_m : (N,) ndarray
        Particle diameters [m].
    body : Body
        Gives ``mu`` (mothership orbit) and the default shadow radius.
    config : ObservationConfig
    sun : SunConfig

    Returns
    -------
    dict
        ``detected`` (N, T) bool; ``frames_detected`` (N,); ``longest_track`` (N,) frames;
        ``observed`` (N,) bool; ``first_detection_s`` (N,) (NaN if never);
        ``in_view``, ``lit``, ``visible`` (N, T) bool for diagnostics.
    """
    r_P_N = np.asarray(r_P_N, dtype=np.float64)
    if r_P_N.ndim != 3 or r_P_N.shape[2] != 3:
        raise ValueError(f"r_P_N must have shape (N, T, 3), got {r_P_N.shape}")
    n, t_count, _ = r_P_N.shape
    t_s = np.broadcast_to(np.asarray(t_s, dtype=np.float64), (n, t_count))
    valid = np.broadcast_to(np.asarray(valid, dtype=bool), (n, t_count))
    radius = config.shadow_radius_m or float(body.constants.radius_vol_eq)
    cam = Camera(config.camera)
    ship = Mothership(body, config.orbit, sun)
    s = sun_direction_N(t_s, body, sun)
    r_c = ship.position_N(t_s)
    b, up = cam.attitude(r_c, s)
    d = r_P_N - r_c
    rng = np.linalg.norm(d, axis=-1)
    in_view = in_field_of_view(d, b, up, config.camera.fov_deg)
    lit = ~eclipsed(r_P_N, s, radius)
    vis = ~occulted(r_c, r_P_N, radius)
    if config.camera.sky_background_only:
        vis &= ~against_disc(r_c, r_P_N, radius)
    to_cam = -d / np.where(rng > 0, rng, 1.0)[..., None]
    phase = np.arccos(np.clip(np.sum(to_cam * s, axis=-1), -1.0, 1.0))
    bright = cam.bright_enough(np.asarray(diameter_m)[:, None], rng, phase)
    det = valid & in_view & lit & vis & bright & config.camera.imaging(t_s)
    run = longest_run(det)
    any_det = det.any(axis=1)
    first = np.where(any_det, t_s[np.arange(n), np.argmax(det, axis=1)], np.nan)
    return {
        "detected": det,
        "frames_detected": det.sum(axis=1),
        "longest_track": run,
        "observed": run >= config.camera.min_track_frames,
        "first_detection_s": first,
        "in_view": in_view & valid,
        "lit": lit & valid,
        "visible": vis & valid,
    }
