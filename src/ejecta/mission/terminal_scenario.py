"""A self-contained terminal-approach case for tests, benchmarks and examples.

Bennu as a point mass (GM 4.892 m^3/s^2, Scheeres et al. 2019, via
:data:`ejecta.constants.bennu.BENNU`), the particle on a circular orbit of ``r_target_m`` and the
daughter ``range_m`` away on a near-collision course (closing at ``closing_m_s`` with a lateral
velocity error ``lateral_m_s``), both propagated in the same field. The hand-over estimate is the
truth plus a Gaussian draw from the stated covariances (the navigation filter's output). The
mission uses its own field (``accel_fn``) and trajectories; this case only exercises the
terminal machinery with consistent physics.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ejecta.constants.bennu import BENNU
from ejecta.mission.terminal import CraftMass

MU_BENNU = float(BENNU.gm)


def point_mass_accel(t: float, r_N: np.ndarray) -> np.ndarray:
    """Bennu point-mass gravity [m/s^2] at ``r_N`` [m] (``t`` unused)."""
    r = np.asarray(r_N, dtype=float)
    return -MU_BENNU * r / np.linalg.norm(r) ** 3


def circular_target(
    radius_m: float, normal: np.ndarray, phase0: float = 0.0
) -> Callable[[float | np.ndarray], np.ndarray]:
    """State function ``t -> (6,)`` (or ``(T,) -> (T, 6)``) on a circular point-mass orbit
    (:func:`ejecta.mission.phases.circular_state` with Bennu's GM, its plane's axes computed
    once)."""
    from ejecta.mission.phases import circular_state, orbit_plane_axes

    e1, e2 = orbit_plane_axes(normal)
    n = np.sqrt(MU_BENNU / radius_m**3)

    def fn(t: float | np.ndarray) -> np.ndarray:
        return circular_state(radius_m, n, e1, e2, phase0, t)

    return fn


def demo_case(
    seed: int = 0,
    *,
    range_m: float = 200.0,
    closing_m_s: float = 0.15,
    lateral_m_s: float = 0.01,
    r_target_m: float = 600.0,
    target_sigma_pos_m: float = 1.0,
    target_sigma_vel_m_s: float = 0.01,
    craft_sigma_pos_m: float = 0.1,
    craft_sigma_vel_m_s: float = 0.001,
    t0_s: float = 1000.0,
) -> dict[str, Any]:
    """Keyword arguments of :func:`~ejecta.mission.terminal.simulate_terminal` (without ``cfg``
    and ``rng``) for one seeded case; the direction of approach and the spin axis are drawn
    from ``seed``, the estimation errors too."""
    rng = np.random.default_rng([seed, 15])
    normal = rng.standard_normal(3)
    fn = circular_target(r_target_m, normal, float(rng.uniform(0, 2 * np.pi)))
    x_t = fn(t0_s)
    d = rng.standard_normal(3)
    d /= np.linalg.norm(d)
    lat = np.cross(d, rng.standard_normal(3))
    lat /= np.linalg.norm(lat)
    craft = x_t.copy()
    craft[:3] += range_m * d
    craft[3:] += -closing_m_s * d + lateral_m_s * lat
    tc = np.diag([target_sigma_pos_m**2] * 3 + [target_sigma_vel_m_s**2] * 3)
    cc = np.diag([craft_sigma_pos_m**2] * 3 + [craft_sigma_vel_m_s**2] * 3)
    te = x_t + np.sqrt(np.diag(tc)) * rng.standard_normal(6)
    ce = craft + np.sqrt(np.diag(cc)) * rng.standard_normal(6)
    spin = rng.standard_normal(3)
    return {
        "t0_s": t0_s,
        "craft_true": craft,
        "craft_est": ce,
        "craft_cov": cc,
        "target_true_fn": fn,
        "target_est": te,
        "target_cov": tc,
        "spin_axis_true": spin / np.linalg.norm(spin),
        "spin_rate_rad_s": float(rng.uniform(0.5, 5.0)),
        "mass": CraftMass(dry_kg=4.0, propellant_kg=0.5, sample_kg=0.0),
        "accel_fn": point_mass_accel,
    }


def demo_docking_case(seed: int = 0, *, range_m: float = 100.0, **kw: Any) -> dict[str, Any]:
    """Keyword arguments of :func:`~ejecta.mission.terminal.simulate_docking` (without ``cfg``
    and ``rng``): the port on a 1.5 km circular orbit, its axis radial outward, the craft
    arriving from a direction within 60 deg of it."""
    case = demo_case(seed, range_m=range_m, r_target_m=1500.0, closing_m_s=0.05, **kw)
    for key in ("spin_axis_true", "spin_rate_rad_s"):
        case.pop(key)
    case["port_axis"] = case["target_est"][:3] / np.linalg.norm(case["target_est"][:3])
    return case
