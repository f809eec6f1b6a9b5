"""Closed-loop intercept guidance: re-plan a Lambert transfer every ``replan_dt`` seconds.

The paper's orbital test case (its Figure 9): a spacecraft in orbit intercepts a particle in
flight at a fixed time t_f, re-planning every 1250 s with the networks, and again with the exact
Lambert solver. At each re-plan time t_k the required velocity v_req = Lambert(r_sc(t_k),
r_particle(t_f), t_f - t_k) replaces the current one (an impulsive burn |v_req - v_sc|); the
spacecraft coasts in the two-body field (``ejecta.core.kepler``) in between. Network errors made at
one re-plan are corrected at the next, so the miss distance is set by the last one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ejecta.constants import BENNU
from ejecta.core.kepler import propagate_kepler
from ejecta.lambert import arc_min_radius, solve
from ejecta.seeding import case_rng

Planner = Callable[[np.ndarray, np.ndarray, float], np.ndarray]


def lambert_planner(mu: float, prograde: bool = True) -> Planner:
    """Exact guidance: the zero-revolution Lambert solution's v1 (prograde branch by default;
    ``prograde=False`` flies the retrograde one, e.g. from a polar orbit)."""

    def plan(r: np.ndarray, r_target: np.ndarray, tof: float) -> np.ndarray:
        return solve(mu, r, r_target, tof, prograde=prograde)[0]

    return plan


def propagate_two_body(
    mu: float, r: np.ndarray, v: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Two-body (Kepler) coast of ``(r, v)`` [m, m/s] by ``dt`` [s] about a point mass ``mu``
    [m^3/s^2]: the coast model of :func:`simulate_intercept`, public for other rooms."""
    return propagate_kepler(mu, np.asarray(r, float), np.asarray(v, float), float(dt))


def replan_epochs(
    t0: float, t_final: float, replan_dt: float = 1250.0, min_tof: float = 1000.0
) -> np.ndarray:
    """Re-plan epochs [s] of :func:`simulate_intercept`'s loop, started at ``t0`` instead of 0:
    ``t0 + k replan_dt`` while at least ``min_tof`` remains before ``t_final``."""
    if replan_dt <= 0:
        raise ValueError(f"replan_dt must be > 0 s, got {replan_dt}")
    ks = np.arange(float(t0), float(t_final), float(replan_dt))
    return ks[float(t_final) - ks >= min_tof]


def surrogate_planner(model: Any) -> Planner:
    """Network guidance: the surrogate's predicted v1."""

    def plan(r: np.ndarray, r_target: np.ndarray, tof: float) -> np.ndarray:
        return model.predict(r[None, :], r_target[None, :], np.array([tof]))[0][0]

    return plan


@dataclass
class InterceptResult:
    """Outcome of one guided intercept.

    Attributes
    ----------
    miss_m : float
        |r_sc(t_f) - r_particle(t_f)| [m].
    dv_total_m_s : float
        Sum of the impulsive burns [m/s].
    burn_times, burns : ndarray
        Re-plan times [s] and Delta-v vectors (K, 3) [m/s].
    t, r_sc, r_particle : ndarray
        Dense time grid [s] and trajectories (T, 3) [m] for plotting.
    """

    miss_m: float
    dv_total_m_s: float
    burn_times: np.ndarray
    burns: np.ndarray
    t: np.ndarray
    r_sc: np.ndarray
    r_particle: np.ndarray
    plan_positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))


def simulate_intercept(
    mu: float,
    r_sc0: np.ndarray,
    v_sc0: np.ndarray,
    r_p0: np.ndarray,
    v_p0: np.ndarray,
    t_final: float,
    planner: Planner,
    replan_dt: float = 1250.0,
    min_tof: float = 1000.0,
    n_dense: int = 400,
) -> InterceptResult:
    """Fly one intercept with a planner (exact Lambert or a surrogate).

    Parameters
    ----------
    mu : float
        GM [m^3/s^2].
    r_sc0, v_sc0, r_p0, v_p0 : (3,) ndarray
        Spacecraft and particle states at t = 0 [m, m/s], inertial.
    t_final : float
        Intercept time [s].
    planner : callable
        ``planner(r, r_target, tof) -> v_required`` (:func:`lambert_planner`,
        :func:`surrogate_planner`).
    replan_dt : float
        Re-plan interval [s] (1250 s in the paper).
    min_tof : float
        No re-plan when less than this remains (the surrogate's training domain starts at 1000 s).
    """
    r_target, _ = propagate_kepler(mu, np.asarray(r_p0, float), np.asarray(v_p0, float), t_final)
    r = np.asarray(r_sc0, float).copy()
    v = np.asarray(v_sc0, float).copy()
    t = 0.0
    times, burns, plan_pos = [], [], []
    for tk in np.arange(0.0, t_final, replan_dt):
        if t_final - tk < min_tof:
            break
        if tk > t:
            r, v = propagate_kepler(mu, r, v, tk - t)
            t = tk
        v_req = np.asarray(planner(r, r_target, t_final - tk), float)
        burns.append(v_req - v)
        times.append(tk)
        plan_pos.append(r.copy())
        v = v_req
    # Dense trajectories for plots: replay the burns on a grid.
    grid = np.linspace(0.0, t_final, n_dense)
    r_sc = np.empty((n_dense, 3))
    r_pp = np.empty((n_dense, 3))
    rr, vv, tt, kb = np.asarray(r_sc0, float), np.asarray(v_sc0, float), 0.0, 0
    for i, tg in enumerate(grid):
        while kb < len(times) and times[kb] <= tg:
            rr, vv = propagate_kepler(mu, rr, vv, times[kb] - tt)
            tt = times[kb]
            vv = vv + burns[kb]
            kb += 1
        r_sc[i] = propagate_kepler(mu, rr, vv, tg - tt)[0] if tg > tt else rr
        r_pp[i] = (
            propagate_kepler(mu, np.asarray(r_p0, float), np.asarray(v_p0, float), tg)[0]
            if tg > 0
            else r_p0
        )
    r_end, _ = propagate_kepler(mu, r, v, t_final - t)
    b = np.array(burns).reshape(-1, 3)
    return InterceptResult(
        miss_m=float(np.linalg.norm(r_end - r_target)),
        dv_total_m_s=float(np.linalg.norm(b, axis=1).sum()),
        burn_times=np.array(times),
        burns=b,
        t=grid,
        r_sc=r_sc,
        r_particle=r_pp,
        plan_positions=np.array(plan_pos).reshape(-1, 3),
    )


def paper_case(mu: float = BENNU.gm, spin_rate: float = BENNU.spin_rate) -> dict[str, Any]:
    """The orbital test case used here for the paper's Figure 9 (the paper gives no numbers).

    Spacecraft on an 800 m circular orbit inclined 30 deg; a particle launched at 14 cm/s along
    the local vertical (plus the surface's rotation, Bennu spin 4.296 h) from 20 deg latitude on a
    245 m sphere; guidance starts 600 s after launch and intercepts 5000 s later (four re-plans,
    1250 s apart) at 679 m from the centre, 50 deg from the spacecraft's start. Chosen so that the
    transfer stays in the surrogate's training domain and well above the surface.

    Defaults: ``mu`` is Bennu's published GM (``BENNU.gm`` = 4.892 m^3/s^2, Scheeres et al. 2019),
    the value the shipped Lambert surrogate was trained with (its header's ``mu``); ``spin_rate``
    is ``BENNU.spin_rate`` [rad/s] (period 4.296057 h, Hergenrother et al. 2019).
    """
    inc = math.radians(30.0)
    rc = 800.0
    vc = math.sqrt(mu / rc)
    r_sc0 = np.array([rc, 0.0, 0.0])
    # velocity perpendicular, prograde about the orbit normal
    nrm = np.array([0.0, -math.sin(inc), math.cos(inc)])
    v_sc0 = vc * np.cross(nrm, r_sc0 / rc)
    lat, lon = math.radians(20.0), math.radians(10.0)
    u = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    r_launch = 245.0 * u
    v_launch = 0.14 * u + np.cross([0.0, 0.0, spin_rate], r_launch)
    r_p0, v_p0 = propagate_kepler(mu, r_launch, v_launch, 600.0)
    return {"mu": mu, "r_sc0": r_sc0, "v_sc0": v_sc0, "r_p0": r_p0, "v_p0": v_p0, "t_final": 5000.0}


def sample_case(
    seed: int, index: int, mu: float = BENNU.gm, spin_rate: float = BENNU.spin_rate
) -> dict[str, Any]:
    """One random intercept: a circular spacecraft orbit and a particle in flight.

    Spacecraft radius U[650, 1100] m, inclination U[0, 60] deg, random node and phase; particle
    launched from a 245 m sphere at latitude U[-60, 60] deg with 14-20 cm/s along the local
    normal plus up to 30 deg of tilt, plus surface rotation; guidance starts 300-1500 s after launch
    and intercepts 5000 s later. Cases where the particle re-impacts (its arc dips below 245 m)
    or ends outside [260, 800] m, where the first transfer angle is outside [40, 150] deg (later
    re-plans would leave the training domain's 10 deg margin), or where the first Lambert arc
    passes below 300 m, are redrawn from the same case stream.
    """
    rng = case_rng(seed, index)
    for _ in range(1000):
        rc = rng.uniform(650.0, 1100.0)
        inc = math.radians(rng.uniform(0.0, 60.0))
        node = rng.uniform(0, 2 * math.pi)
        ph = rng.uniform(0, 2 * math.pi)
        nrm = np.array(
            [math.sin(inc) * math.sin(node), -math.sin(inc) * math.cos(node), math.cos(inc)]
        )
        a = np.array([math.cos(node), math.sin(node), 0.0])
        b = np.cross(nrm, a)
        r_sc0 = rc * (math.cos(ph) * a + math.sin(ph) * b)
        v_sc0 = math.sqrt(mu / rc) * np.cross(nrm, r_sc0 / rc)
        lat = math.radians(rng.uniform(-60, 60))
        lon = rng.uniform(0, 2 * math.pi)
        u = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
        tilt = rng.normal(size=3)
        tilt -= tilt.dot(u) * u
        tilt *= math.tan(math.radians(rng.uniform(0, 30))) / max(np.linalg.norm(tilt), 1e-12)
        d = (u + tilt) / np.linalg.norm(u + tilt)
        r_l = 245.0 * u
        v_l = rng.uniform(0.14, 0.20) * d + np.cross([0.0, 0.0, spin_rate], r_l)
        t0 = rng.uniform(300.0, 1500.0)
        t_final = 5000.0
        am = arc_min_radius(mu, r_l, v_l, t0 + t_final)
        if am.r_min < 244.0:
            continue
        r_p0, v_p0 = propagate_kepler(mu, r_l, v_l, t0)
        r_t, _ = propagate_kepler(mu, r_p0, v_p0, t_final)
        if not 260.0 <= np.linalg.norm(r_t) <= 800.0:
            continue
        ang = math.degrees(math.acos(np.clip(r_sc0.dot(r_t) / (rc * np.linalg.norm(r_t)), -1, 1)))
        if not 40.0 <= ang <= 150.0:
            continue
        v1, _ = solve(mu, r_sc0, r_t, t_final)
        if arc_min_radius(mu, r_sc0, v1, t_final, r2=r_t).r_min < 300.0:
            continue
        return {
            "mu": mu,
            "r_sc0": r_sc0,
            "v_sc0": v_sc0,
            "r_p0": r_p0,
            "v_p0": v_p0,
            "t_final": t_final,
        }
    raise RuntimeError("could not draw an intercept case")


def monte_carlo(
    n: int,
    seed: int,
    planners: dict[str, Planner],
    replan_dt: float = 1250.0,
    mu: float = BENNU.gm,
) -> dict[str, dict[str, np.ndarray]]:
    """Miss distance and total Delta-v per case for each planner (same cases for all)."""
    out: dict[str, dict[str, list[float]]] = {
        k: {"miss_m": [], "dv_total_m_s": []} for k in planners
    }
    for i in range(n):
        case = sample_case(seed, i, mu)
        for name, plan in planners.items():
            res = simulate_intercept(
                case["mu"],
                case["r_sc0"],
                case["v_sc0"],
                case["r_p0"],
                case["v_p0"],
                case["t_final"],
                plan,
                replan_dt,
                n_dense=2,
            )
            out[name]["miss_m"].append(res.miss_m)
            out[name]["dv_total_m_s"].append(res.dv_total_m_s)
    return {k: {m: np.array(v) for m, v in d.items()} for k, d in out.items()}


def summarize_monte_carlo(stats: dict[str, dict[str, np.ndarray]]) -> dict[str, dict[str, float]]:
    """Median, 95th percentile and maximum of miss distance [m] and total Delta-v [m/s]."""
    out = {}
    for name, d in stats.items():
        miss, dv = d["miss_m"], d["dv_total_m_s"]
        out[name] = {
            "n": int(miss.size),
            "miss_m_median": float(np.median(miss)),
            "miss_m_p95": float(np.quantile(miss, 0.95)),
            "miss_m_max": float(miss.max()),
            "dv_m_s_median": float(np.median(dv)),
            "dv_m_s_p95": float(np.quantile(dv, 0.95)),
        }
    return out
