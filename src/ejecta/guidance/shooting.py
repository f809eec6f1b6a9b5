"""Beyond Kepler: Lambert transfers corrected by shooting in the asteroid's real gravity field.

Near Bennu the field is far from a point mass (C20 ~ -0.026 at 245 m, a top shape), so a
Keplerian Lambert v1 flown in the real field misses r2. Here the Keplerian solution is the first
guess of a Newton shooting method: the arrival position r(tof; v1) from
``ejecta.dynamics.propagate_batch`` (owned by the dynamics room), its 3x3 sensitivity to v1 by
central differences (the nominal and six perturbed trajectories integrate together in one batch),
and v1 <- v1 - (dr/dv1)^-1 (r(tof) - r2) until the miss is below ``tol``. Impacts are reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ejecta.lambert import solve


@dataclass
class ShootingResult:
    """Corrected transfer: v1, v2 [m/s], the miss of each iterate [m], the Keplerian miss [m]."""

    v1: np.ndarray
    v2: np.ndarray
    v1_kepler: np.ndarray
    miss_history: list[float]
    kepler_miss_m: float
    converged: bool
    impact: bool


def shoot(
    body: Any,
    r1: np.ndarray,
    r2: np.ndarray,
    tof: float,
    gravity: str = "fast",
    tol: float = 1e-3,
    max_iter: int = 8,
    dv_fd: float = 1e-6,
    rtol: float = 1e-10,
    t0: float = 0.0,
) -> ShootingResult:
    """Solve the two-point boundary problem r(t0) = r1, r(t0 + tof) = r2 in the body's real field.

    Parameters
    ----------
    body : ejecta.body.Body
        The asteroid (gravity, spin, shape).
    r1, r2 : (3,) ndarray
        Inertial positions [m] (frame N) at t0 and t0 + tof.
    tof : float
        Time of flight [s].
    gravity : str
        Gravity model name for ``propagate_batch`` (``"fast"``, ``"polyhedron"``, ...).
    tol : float
        Arrival miss tolerance [m].
    dv_fd : float
        Central-difference step on v1 [m/s].
    """
    from ejecta.dynamics import Outcome, propagate_batch

    r1 = np.asarray(r1, float)
    r2 = np.asarray(r2, float)
    v_kep, _ = solve(body.mu, r1, r2, tof)
    v = v_kep.copy()
    hist: list[float] = []
    kepler_miss = np.nan
    impact = False
    v2 = np.full(3, np.nan)
    eye = np.eye(3)
    for it in range(max_iter + 1):
        vs = np.vstack([v, v + dv_fd * eye, v - dv_fd * eye])
        res = propagate_batch(
            body, np.tile(r1, (7, 1)), vs, t0 + tof, gravity=gravity, t0=t0, rtol=rtol
        )
        if res.outcome[0] != Outcome.TIMEOUT:
            impact = bool(res.outcome[0] == Outcome.IMPACT)
            break
        miss_vec = res.r_end_N[0] - r2
        miss = float(np.linalg.norm(miss_vec))
        hist.append(miss)
        v2 = res.v_end_N[0]
        if it == 0:
            kepler_miss = miss
        if miss < tol or it == max_iter:
            break
        jac = (res.r_end_N[1:4] - res.r_end_N[4:7]).T / (2 * dv_fd)
        v = v - np.linalg.solve(jac, miss_vec)
    return ShootingResult(
        v1=v,
        v2=v2,
        v1_kepler=v_kep,
        miss_history=hist,
        kepler_miss_m=float(kepler_miss),
        converged=bool(hist and hist[-1] < tol),
        impact=impact,
    )
