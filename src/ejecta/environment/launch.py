"""Launch model: Poisson ejection events, bursts, sites on the shape, launch states.

Algorithm (one row per particle):

1. Events of day ``d`` (d = 0 .. ceil(days) - 1): a Poisson count with mean
   ``event_rate_per_day`` times the covered part of the day, times uniform in it (a homogeneous
   Poisson process). Each day draws from its own stream ``case_rng(seed, d, 0)``, so a shorter
   run is an exact prefix of a longer one.
2. Each event: a burst size ``max(1, floor(x))``, a latitude, and either a local solar time
   (the longitude follows from the Sun's body-fixed longitude at the event time) or a uniform
   longitude. The site is the shape's surface point on the ray from the centre
   (``body.surface_point``) with its facet's outward normal.
3. Each particle of event ``e``, from stream ``case_rng(seed, d, 1, e)``: a speed relative to
   the rotating surface, a direction in a cone about the facet normal, a diameter; mass =
   density pi D^3 / 6.
4. Launch state: r_B one particle radius above the surface point along the facet normal
   (the centre of a sphere resting on the facet); v_B = speed * direction (relative to
   ``B``); inertial v_N = C_NB(t) (v_B + w x r_B). Bennu's surface moves at w R cos(lat)
   ~ 10 cm/s at the equator, as fast as the launches themselves, so the frame matters.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ejecta.environment.config import LaunchModel, SunConfig
from ejecta.environment.distributions import sample
from ejecta.environment.geometry import local_solar_time_h, subsolar_lon_deg
from ejecta.environment.presets import get_preset
from ejecta.seeding import case_rng

__all__ = ["cone_directions", "default_body", "launch_states", "sample_launches"]

SECONDS_PER_DAY = 86_400.0


def default_body() -> Any:
    """The toolkit's default body: ``ejecta.body.Body.default("bennu")`` (synthetic top shape,
    cited constants, uniform spin)."""
    from ejecta.body import Body

    return Body.default("bennu")


def cone_directions(
    normals: np.ndarray, half_angle_deg: float, law: str, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Random unit vectors in a cone about each normal.

    Parameters
    ----------
    normals : (N, 3) ndarray
        Unit cone axes (facet outward normals).
    half_angle_deg : float
        Cone half-angle [deg] in [0, 90].
    law : {"uniform", "cosine"}
        ``uniform``: uniform in solid angle (cos theta uniform in [cos theta_max, 1]);
        ``cosine``: Lambertian, pdf ~ cos theta sin theta (sin^2 theta uniform in
        [0, sin^2 theta_max]).
    rng : numpy Generator

    Returns
    -------
    dirs : (N, 3) ndarray
        Unit launch directions.
    theta_deg : (N,) ndarray
        Angle from the normal [deg].
    """
    if not 0.0 <= half_angle_deg <= 90.0:
        raise ValueError(f"half_angle_deg must lie in [0, 90], got {half_angle_deg}")
    n = np.atleast_2d(np.asarray(normals, dtype=np.float64))
    m = n.shape[0]
    u, phi = rng.random(m), 2.0 * math.pi * rng.random(m)
    tmax = math.radians(half_angle_deg)
    if law == "uniform":
        cos_t = 1.0 - u * (1.0 - math.cos(tmax))
        sin_t = np.sqrt(np.clip(1.0 - cos_t**2, 0.0, None))
    elif law == "cosine":
        sin_t = np.sqrt(u) * math.sin(tmax)
        cos_t = np.sqrt(1.0 - sin_t**2)
    else:
        raise ValueError(f"law must be 'uniform' or 'cosine', got {law!r}")
    # Orthonormal basis (e1, e2, n) per normal; pick the helper axis least aligned with n.
    helper = np.where(np.abs(n[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(helper, n)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(n, e1)
    d = (
        (sin_t * np.cos(phi))[:, None] * e1
        + (sin_t * np.sin(phi))[:, None] * e2
        + cos_t[:, None] * n
    )
    return d, np.degrees(np.arccos(np.clip(cos_t, -1.0, 1.0)))


def launch_states(
    body: Any, t: np.ndarray, r_B: np.ndarray, v_rel_B: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Inertial launch states from body-fixed position and velocity relative to the surface.

    r_N = C_NB(t) r_B, v_N = C_NB(t) (v_B + w(t) z x r_B), w(t) = w0 + wdot t.

    Parameters
    ----------
    body : Body
    t : (N,) ndarray [s]
    r_B, v_rel_B : (N, 3) ndarray [m], [m/s]
    """
    t = np.asarray(t, dtype=np.float64)
    w = body.spin_rate + getattr(body, "spin_accel", 0.0) * t
    spin_B = np.zeros_like(r_B)
    spin_B[:, 0] = -w * r_B[:, 1]
    spin_B[:, 1] = w * r_B[:, 0]
    C = np.asarray(body.dcm_NB(t)).reshape(-1, 3, 3)
    r_N = np.einsum("nij,nj->ni", C, r_B)
    v_N = np.einsum("nij,nj->ni", C, v_rel_B + spin_B)
    return r_N, v_N


def _resolve(preset: LaunchModel | str) -> LaunchModel:
    return get_preset(preset) if isinstance(preset, str) else preset


def sample_launches(
    preset: LaunchModel | str,
    days: float,
    seed: int,
    body: Any = None,
    sun: SunConfig | None = None,
) -> pd.DataFrame:
    """Draw every particle launched in ``days`` days (algorithm in the module docstring).

    Parameters
    ----------
    preset : LaunchModel or str
        A launch model or a name in ``PRESETS`` (``"paper"``, ``"literature"``).
    days : float
        Length of the period [day], > 0.
    seed : int
        Root seed, >= 0.
    body : Body, optional
        The body (default :func:`default_body`).
    sun : SunConfig, optional
        Sun geometry for local solar time (default ``SunConfig()``).

    Returns
    -------
    DataFrame
        One row per particle, ordered by launch time: ``particle_id``, ``event_id``,
        ``burst_size``, ``launch_time_s``, ``lat_deg``, ``lon_deg``, ``local_solar_time_h``,
        ``facet``, ``r0_B_{x,y,z}`` [m], ``normal_B_{x,y,z}``, ``speed_rel_m_s``,
        ``cone_angle_deg``, ``v_rel_B_{x,y,z}`` [m/s], ``r0_N_{x,y,z}``, ``v0_N_{x,y,z}``,
        ``speed_inertial_m_s``, ``diameter_m``, ``mass_kg``, ``density_kg_m3``, ``preset``.
    """
    model = _resolve(preset)
    if not (isinstance(days, int | float) and math.isfinite(days) and days > 0):
        raise ValueError(f"days must be a positive finite number, got {days!r}")
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    body = default_body() if body is None else body
    sun = SunConfig() if sun is None else sun

    ev_t, ev_lat, ev_lon, ev_lst, ev_n, ev_day, ev_local = [], [], [], [], [], [], []
    for d in range(math.ceil(days)):
        span = min(1.0, days - d)
        rng = case_rng(seed, d, 0)
        k = int(rng.poisson(model.event_rate_per_day * span))
        t = np.sort(d * SECONDS_PER_DAY + span * SECONDS_PER_DAY * rng.random(k))
        n = np.maximum(1, np.floor(sample(model.burst_size, rng, k))).astype(np.int64)
        lat = sample(model.latitude_deg, rng, k)
        if model.local_solar_time_h is not None:
            lst = sample(model.local_solar_time_h, rng, k)
            lon = subsolar_lon_deg(t, body, sun) + 15.0 * (lst - 12.0)
            lon = np.degrees(np.angle(np.exp(1j * np.radians(lon))))
        else:
            lon = 360.0 * rng.random(k) - 180.0
            lst = local_solar_time_h(lon, t, body, sun)
        ev_t.append(t)
        ev_lat.append(lat)
        ev_lon.append(lon)
        ev_lst.append(lst)
        ev_n.append(n)
        ev_day.append(np.full(k, d))
        ev_local.append(np.arange(k))
    t_e = np.concatenate(ev_t)
    n_e = np.concatenate(ev_n)
    day_e = np.concatenate(ev_day)
    loc_e = np.concatenate(ev_local)
    n_events = t_e.size
    lat_e = np.concatenate(ev_lat)
    lon_e = np.concatenate(ev_lon)
    if n_events:
        r_site, facet_site, normal_site = body.surface_point(lat_e, lon_e)
        r_site = np.asarray(r_site).reshape(-1, 3)
        normal_site = np.asarray(normal_site).reshape(-1, 3)
        facet_site = np.asarray(facet_site).reshape(-1)
    else:
        r_site = normal_site = np.zeros((0, 3))
        facet_site = np.zeros(0, dtype=np.int64)

    speeds, dirs, cone, diam = [], [], [], []
    for e in range(n_events):
        rng = case_rng(seed, int(day_e[e]), 1, int(loc_e[e]))
        m = int(n_e[e])
        speeds.append(sample(model.speed_m_s, rng, m))
        dd, th = cone_directions(
            np.repeat(normal_site[e : e + 1], m, axis=0),
            model.cone_half_angle_deg,
            model.cone_law,
            rng,
        )
        dirs.append(dd)
        cone.append(th)
        diam.append(sample(model.diameter_m, rng, m))
    idx = np.repeat(np.arange(n_events), n_e)
    if n_events:
        speed = np.concatenate(speeds)
        direc = np.concatenate(dirs)
        cone_deg = np.concatenate(cone)
        dia = np.concatenate(diam)
    else:
        speed, direc, cone_deg, dia = np.zeros(0), np.zeros((0, 3)), np.zeros(0), np.zeros(0)

    t_p = t_e[idx]
    # the particle's centre starts one radius above the surface point, along the facet normal
    r_B = r_site[idx] + 0.5 * dia[:, None] * normal_site[idx]
    v_rel = speed[:, None] * direc
    r_N, v_N = launch_states(body, t_p, r_B, v_rel) if idx.size else (r_B, v_rel)
    rho = model.particle_density_kg_m3
    cols: dict[str, Any] = {
        "particle_id": np.arange(idx.size, dtype=np.int64),
        "event_id": idx.astype(np.int64),
        "burst_size": n_e[idx],
        "launch_time_s": t_p,
        "lat_deg": lat_e[idx],
        "lon_deg": lon_e[idx],
        "local_solar_time_h": np.concatenate(ev_lst)[idx] if n_events else np.zeros(0),
        "facet": facet_site[idx].astype(np.int64),
    }
    for name, arr in (("r0_B", r_B), ("normal_B", normal_site[idx])):
        for j, ax in enumerate("xyz"):
            cols[f"{name}_{ax}"] = arr[:, j]
    cols["speed_rel_m_s"] = speed
    cols["cone_angle_deg"] = cone_deg
    for name, arr in (("v_rel_B", v_rel), ("r0_N", r_N), ("v0_N", v_N)):
        for j, ax in enumerate("xyz"):
            cols[f"{name}_{ax}"] = arr[:, j]
    cols["speed_inertial_m_s"] = np.linalg.norm(v_N, axis=1) if idx.size else np.zeros(0)
    cols["diameter_m"] = dia
    cols["mass_kg"] = rho * math.pi * dia**3 / 6.0
    cols["density_kg_m3"] = np.full(idx.size, rho)
    df = pd.DataFrame(cols)
    df["preset"] = model.name
    return df


def vectors(df: pd.DataFrame, name: str) -> np.ndarray:
    """Stack the ``name_x, name_y, name_z`` columns of a launch table -> (N, 3)."""
    return np.ascontiguousarray(df[[f"{name}_x", f"{name}_y", f"{name}_z"]].to_numpy(float))
