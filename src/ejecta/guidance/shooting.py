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


def kepler_miss_study(
    body: Any,
    n: int,
    seed: int,
    gravity: str = "fast",
    domain: Any = None,
    tol: float = 1e-3,
) -> dict[str, np.ndarray]:
    """How far Keplerian Lambert misses when flown in the real field, and what fixes it.

    Draws ``n`` problems of the benchmark domain (``ejecta.guidance.dataset``) whose Keplerian arc
    stays above the Brillouin sphere, flies the Keplerian v1 with ``propagate_batch`` and corrects
    it by :func:`shoot`.

    Returns
    -------
    dict of (n,) arrays
        ``kepler_miss_m``, ``dv_correction_m_s`` (|v1_real - v1_kepler|), ``iterations``,
        ``converged``, ``impact``, ``tof``, ``r1n``, ``r2n``.
    """
    from ejecta.guidance.config import DomainConfig
    from ejecta.guidance.dataset import sample_problems
    from ejecta.lambert import arc_min_radius, solve_batch
    from ejecta.seeding import case_rng

    dom = domain or DomainConfig(mu=body.mu)
    # Keep transfers whose Keplerian arc clears the Brillouin sphere: the others would hit the
    # surface whatever the field (guidance rejects them with r_min).
    r1, r2, tof = sample_problems(dom, 20 * n, case_rng(seed, 0))
    v1, _, _ = solve_batch(body.mu, r1, r2, tof)
    keep = np.flatnonzero(arc_min_radius(body.mu, r1, v1, tof, r2=r2).r_min > body.shape.max_radius)
    keep = keep[:n]
    r1, r2, tof = r1[keep], r2[keep], tof[keep]
    n = len(keep)
    out: dict[str, list[Any]] = {
        k: [] for k in ("kepler_miss_m", "dv_correction_m_s", "iterations", "converged", "impact")
    }
    for i in range(n):
        res = shoot(body, r1[i], r2[i], float(tof[i]), gravity=gravity, tol=tol)
        out["kepler_miss_m"].append(res.kepler_miss_m)
        out["dv_correction_m_s"].append(float(np.linalg.norm(res.v1 - res.v1_kepler)))
        out["iterations"].append(len(res.miss_history) - 1)
        out["converged"].append(res.converged)
        out["impact"].append(res.impact)
    arrays = {k: np.array(v) for k, v in out.items()}
    arrays.update(
        {"tof": tof, "r1n": np.linalg.norm(r1, axis=1), "r2n": np.linalg.norm(r2, axis=1)}
    )
    return arrays


def real_field_dataset(
    body: Any, n: int, seed: int, gravity: str = "fast", tol: float = 1e-3
) -> dict[str, np.ndarray]:
    """Labelled transfers solved in the real field (t0 = 0, so N = B at departure).

    Same sampling as :func:`kepler_miss_study`; returns ``r1, r2, tof, v1`` (corrected),
    ``v1_kepler`` and ``converged`` for training a correction surrogate.
    """
    from ejecta.guidance.config import DomainConfig
    from ejecta.guidance.dataset import sample_problems
    from ejecta.lambert import arc_min_radius, solve_batch
    from ejecta.seeding import case_rng

    dom = DomainConfig(mu=body.mu)
    r1, r2, tof = sample_problems(dom, 20 * n, case_rng(seed, 0))
    v1k, _, _ = solve_batch(body.mu, r1, r2, tof)
    rmin = arc_min_radius(body.mu, r1, v1k, tof, r2=r2).r_min
    keep = np.flatnonzero(rmin > body.shape.max_radius)[:n]
    r1, r2, tof = r1[keep], r2[keep], tof[keep]
    v1 = np.empty((len(keep), 3))
    conv = np.zeros(len(keep), dtype=bool)
    for i in range(len(keep)):
        res = shoot(body, r1[i], r2[i], float(tof[i]), gravity=gravity, tol=tol)
        v1[i] = res.v1
        conv[i] = res.converged
    return {"r1": r1, "r2": r2, "tof": tof, "v1": v1, "v1_kepler": v1k[keep], "converged": conv}


@dataclass
class CorrectedSurrogate:
    """Keplerian surrogate plus a network for the real-field correction of v1.

    v1 = base.predict(r1, r2, tof)[0] + dv(r1, r2, tof), where dv is learned from shooting
    solutions (:func:`real_field_dataset`). The field is not rotation invariant, so dv takes the
    raw departure-frame inputs (r1, r2 in N = B at t0 = 0, tof), one 16-8 network per component.
    """

    base: Any
    nets: list[Any]
    x_center: np.ndarray
    x_scale: np.ndarray
    y_mean: np.ndarray
    y_std: np.ndarray

    def correction(self, r1: np.ndarray, r2: np.ndarray, tof: np.ndarray) -> np.ndarray:
        """Predicted v1_real - v1_kepler [m/s], (N, 3)."""
        from ejecta.core import mlp

        xs = (np.column_stack([r1, r2, tof]) - self.x_center) / self.x_scale
        ys = np.column_stack([mlp.forward(nt.params, nt.sizes, xs)[:, 0] for nt in self.nets])
        return self.y_mean + self.y_std * ys

    def predict_v1(self, r1: np.ndarray, r2: np.ndarray, tof: np.ndarray) -> np.ndarray:
        """Real-field departure velocity [m/s], (N, 3)."""
        return self.base.predict(r1, r2, tof)[0] + self.correction(r1, r2, tof)


def train_correction(
    data: dict[str, np.ndarray],
    base: Any,
    hidden: tuple[int, ...] = (16, 8),
    epochs: int = 200,
    seed: int = 0,
    n_val: int = 300,
) -> CorrectedSurrogate:
    """Fit the v1 correction networks by Levenberg-Marquardt on real-field shooting data."""
    from ejecta.core import mlp
    from ejecta.guidance.config import LMConfig
    from ejecta.guidance.model import Network
    from ejecta.guidance.train import levenberg_marquardt
    from ejecta.seeding import case_rng

    ok = data["converged"]
    r1, r2, tof = data["r1"][ok], data["r2"][ok], data["tof"][ok]
    v1b = base.predict(r1, r2, tof)[0]
    y = data["v1"][ok] - v1b
    x = np.column_stack([r1, r2, tof])
    lo, hi = x.min(axis=0), x.max(axis=0)
    xc, xsc = 0.5 * (lo + hi), 0.5 * (hi - lo)
    ym, ys = y.mean(axis=0), y.std(axis=0)
    xs = (x - xc) / xsc
    yn = (y - ym) / ys
    tr, va = slice(n_val, None), slice(0, n_val)
    nets = []
    sizes = (7, *hidden, 1)
    for k in range(3):
        p0 = mlp.init_params(sizes, case_rng(seed, k))
        p, _ = levenberg_marquardt(
            p0,
            sizes,
            xs[tr],
            yn[tr, k : k + 1],
            LMConfig(epochs=epochs, patience=30),
            xs[va],
            yn[va, k : k + 1],
        )
        nets.append(Network(sizes, p, (k,)))
    return CorrectedSurrogate(base, nets, xc, xsc, ym, ys)
