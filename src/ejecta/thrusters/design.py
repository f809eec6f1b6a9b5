"""Evolutionary design of thruster layouts that maximise the worst single-failure command ball.

The paper proposes improving its 9-thruster asymmetric layouts with genetic algorithms. Here a
pymoo genetic algorithm searches positions on the spherical bus and thrust directions that satisfy
the plume constraint by construction, maximising the exact worst single-failure command-ball radius
(:mod:`ejecta.core.thrusters`).

Parameterisation (4 genes per thruster, all boxed):
``z in [-1, 1], phi in [0, 2 pi)``: position ``R (sqrt(1-z^2) cos phi, sqrt(1-z^2) sin phi, z)``
(uniform in area); ``psi in [0, 2 pi)``: azimuth of the thrust direction in the local tangent plane;
``alpha in [alpha_min, 90 deg]``: inward tilt of the thrust below the tangent plane, so the exhaust
clears the bus by ``alpha >= alpha_min`` = the plume half-angle. Tangent-ish directions give torque
authority; the plume constraint is never violated, so no penalty is needed for it.

Feasible (positively 2-spanning) layouts are rare among random ones, so the fitness is graded: a
fault-tolerant layout scores its worst single-failure radius (> 0); any other scores
``margin2 <= 0``, the smallest second-largest signed projection of the off-hyperplane columns
over all facet hyperplanes (:func:`ejecta.core.thrusters.radius_stats`), which rises
continuously to 0 exactly when the layout becomes 2-spanning. The search therefore climbs toward
feasibility instead of wandering on a flat zero.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pymoo.core.problem import Problem
from pymoo.core.termination import Termination

from ejecta.core.thrusters import failure_terms_batch, radius_stats_batch, subsets
from ejecta.thrusters.geometry import ThrusterSet

OBJECTIVES = ("worst_failure", "nominal")


def decode(
    genes: np.ndarray,
    n: int,
    radius: float,
    alpha_min_deg: float = 0.0,
    box: tuple[float, float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Genes (P, 4n) -> positions (P, n, 3) [m] and unit thrust directions (P, n, 3).

    See the module docstring for the parameterisation; ``alpha`` genes are in [0, 1] and map
    linearly onto [alpha_min, 90 deg]. With ``box`` (edge lengths [m], a CubeSat bus) the sphere
    point is projected radially onto the box surface and the thrust lies in the face's tangent
    plane tilted inward by ``alpha`` (exhaust clears the face by ``alpha``).
    """
    g = np.atleast_2d(genes).reshape(-1, n, 4)
    z = np.clip(g[..., 0], -1.0, 1.0)
    phi = g[..., 1]
    psi = g[..., 2]
    a_min = np.radians(alpha_min_deg)
    alpha = a_min + np.clip(g[..., 3], 0.0, 1.0) * (0.5 * np.pi - a_min)
    s = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    rhat = np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=-1)
    e_phi = np.stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)], axis=-1)
    e_th = np.stack([z * np.cos(phi), z * np.sin(phi), -s], axis=-1)
    t = np.cos(psi)[..., None] * e_phi + np.sin(psi)[..., None] * e_th
    if box is None:
        u = np.cos(alpha)[..., None] * t - np.sin(alpha)[..., None] * rhat
        return radius * rhat, u
    half = 0.5 * np.asarray(box, dtype=float)
    with np.errstate(divide="ignore"):
        reach = half / np.abs(rhat)
    k = np.argmin(reach, axis=-1)
    pos = rhat * np.take_along_axis(reach, k[..., None], axis=-1)
    eye = np.eye(3)
    normal = eye[k] * np.sign(np.take_along_axis(rhat, k[..., None], axis=-1))
    ea = eye[(k + 1) % 3]
    eb = eye[(k + 2) % 3]
    t = np.cos(psi)[..., None] * ea + np.sin(psi)[..., None] * eb
    u = np.cos(alpha)[..., None] * t - np.sin(alpha)[..., None] * normal
    return pos, u


def columns_batch(pos: np.ndarray, u: np.ndarray, radius: float) -> np.ndarray:
    """(P, n, 3) positions and directions -> (P, 6, n) normalised columns (equal thrusts)."""
    m = np.cross(pos, u) / radius
    return np.ascontiguousarray(np.concatenate([u, m], axis=-1).transpose(0, 2, 1))


def fitness(
    genes: np.ndarray,
    n: int,
    radius: float,
    alpha_min_deg: float = 0.0,
    objective: str = "worst_failure",
    box: tuple[float, float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Graded fitness (higher is better) and the exact radius for each row of ``genes``.

    ``objective="worst_failure"``: the worst single-failure radius if positively 2-spanning, else
    ``margin2``; ``"nominal"``: the nominal radius if positively spanning, else ``margin1``.
    """
    pos, u = decode(genes, n, radius, alpha_min_deg, box)
    A = columns_batch(pos, u, radius)
    r_nom, r_fail, m1, m2 = radius_stats_batch(A, subsets(n, 5))
    if objective == "worst_failure":
        r = r_fail.min(axis=1)
        f = np.where(m2 > 0.0, r, np.minimum(m2, 0.0))
    else:
        r = r_nom
        f = np.where(m1 > 0.0, r, np.minimum(m1, 0.0))
    return f, r


class _LayoutProblem(Problem):
    def __init__(
        self,
        n: int,
        radius: float,
        alpha_min_deg: float,
        objective: str,
        box: tuple[float, float, float] | None = None,
    ) -> None:
        xl = np.tile([-1.0, 0.0, 0.0, 0.0], n)
        xu = np.tile([1.0, 2 * np.pi, 2 * np.pi, 1.0], n)
        super().__init__(n_var=4 * n, n_obj=1, xl=xl, xu=xu)
        self.n = n
        self.radius = radius
        self.alpha_min_deg = alpha_min_deg
        self.box = box
        self.objective = objective

    def _evaluate(self, x: np.ndarray, out: dict, *args: Any, **kwargs: Any) -> None:
        f, _ = fitness(x, self.n, self.radius, self.alpha_min_deg, self.objective, self.box)
        out["F"] = -f[:, None]


class _GenOrFeasible(Termination):
    """Stop after ``n_gen`` generations, ``extra`` generations after the first feasible one, or
    at the wall-clock deadline (deterministic unless the deadline bites)."""

    def __init__(self, n_gen: int, extra: int, deadline: float) -> None:
        super().__init__()
        self.n_gen = n_gen
        self.extra = extra
        self.deadline = deadline
        self.first_feasible_gen: int | None = None

    def _update(self, algorithm: Any) -> float:
        if algorithm.opt is not None and self.first_feasible_gen is None:
            if -float(algorithm.opt.get("F").min()) > 0.0:
                self.first_feasible_gen = algorithm.n_gen
        if time.perf_counter() > self.deadline:
            return 1.0
        if self.first_feasible_gen is not None:
            return (algorithm.n_gen - self.first_feasible_gen) / max(self.extra, 1)
        return algorithm.n_gen / self.n_gen


@dataclass
class DesignResult:
    """Outcome of :func:`design_layout`."""

    layout: ThrusterSet
    radius: float
    objective: str
    feasible: bool
    n_evals: int
    elapsed_s: float
    first_feasible_s: float | None
    history: list[dict[str, Any]] = field(default_factory=list)

    def metrics(self) -> dict[str, Any]:
        """JSON-able summary stored next to the layout."""
        return {
            "objective": self.objective,
            "radius": self.radius,
            "feasible": self.feasible,
            "n_evals": self.n_evals,
            "elapsed_s": round(self.elapsed_s, 3),
            "first_feasible_s": None
            if self.first_feasible_s is None
            else round(self.first_feasible_s, 3),
        }


def design_layout(
    n: int,
    seed: int = 0,
    *,
    radius: float = 0.1,
    max_thrust: float = 1.0,
    plume_half_angle_deg: float = 0.0,
    objective: str = "worst_failure",
    restarts: int = 3,
    candidates: int = 2,
    pop_size: int = 100,
    max_gen: int = 400,
    extra_gen: int = 20,
    slp_iter: int = 300,
    time_s: float | None = None,
    box_size: tuple[float, float, float] | None = None,
) -> DesignResult:
    """Search a layout of ``n`` thrusters on a sphere maximising the command-ball radius.

    Each restart runs a pymoo genetic algorithm from an unseeded random population on the graded
    fitness (:func:`fitness`) until a feasible layout appears (plus ``extra_gen`` generations),
    then polishes the ``candidates`` best distinct individuals by minimax sequential linear
    programming (:func:`slp_polish`) on the exact radius. The best over restarts is returned.

    Parameters
    ----------
    n : int
        Number of thrusters (>= 7; >= 9 for ``objective="worst_failure"`` to be attainable).
    seed : int
        Root seed; restart k uses the stream ``SeedSequence(seed, spawn_key=(k,))``. With
        ``time_s=None`` the result depends only on the seed and the budgets.
    radius : float [m]
        Sphere radius; with ``box_size``, only the torque scale ``R``.
    max_thrust : float [N]
        Thrust of every thruster.
    plume_half_angle_deg : float [deg]
        Exhaust cone half-angle that must clear the bus.
    objective : {"worst_failure", "nominal"}
    restarts, candidates, pop_size, max_gen, extra_gen, slp_iter : int
        Search budgets (see above).
    time_s : float, optional
        Wall-clock cap [s] over the whole search (makes the result timing-dependent).
    box_size : (3,) [m], optional
        Design on a box (CubeSat) bus of these edge lengths instead of the sphere.

    Returns
    -------
    DesignResult
    """
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.optimize import minimize

    if n < 7:
        raise ValueError(f"n must be >= 7 thrusters for 6-DOF control, got {n}")
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if restarts < 1 or candidates < 1 or pop_size < 4 or max_gen < 1 or slp_iter < 0:
        raise ValueError(
            "restarts >= 1, candidates >= 1, pop_size >= 4, max_gen >= 1, slp_iter >= 0 required"
        )
    if time_s is not None and time_s <= 0:
        raise ValueError(f"time_s must be > 0 s, got {time_s}")
    t0 = time.perf_counter()
    deadline = t0 + (time_s if time_s is not None else np.inf)
    if box_size is not None and (len(box_size) != 3 or min(box_size) <= 0):
        raise ValueError(f"box_size must be three edge lengths > 0 m, got {box_size}")
    box = None if box_size is None else tuple(float(b) for b in box_size)
    problem = _LayoutProblem(n, radius, plume_half_angle_deg, objective, box)
    best_x: np.ndarray | None = None
    best_f = -np.inf
    n_evals = 0
    first_feasible_s: float | None = None
    history: list[dict[str, Any]] = []
    for k in range(restarts):
        if best_x is not None and time.perf_counter() > deadline:
            break
        ss = np.random.SeedSequence(seed, spawn_key=(k,))
        algorithm = GA(
            pop_size=pop_size,
            crossover=SBX(prob=0.9, eta=10),
            mutation=PM(eta=15),
            eliminate_duplicates=True,
        )
        term = _GenOrFeasible(max_gen, extra_gen, deadline)
        res = minimize(
            problem, algorithm, termination=term, seed=int(ss.generate_state(1)[0]), verbose=False
        )
        n_evals += int(res.algorithm.evaluator.n_eval)
        term = res.algorithm.termination  # pymoo works on a copy of the termination object
        if term.first_feasible_gen is not None and first_feasible_s is None:
            first_feasible_s = time.perf_counter() - t0
        pop_x = res.algorithm.pop.get("X")
        pop_f = -res.algorithm.pop.get("F")[:, 0]
        picked: list[np.ndarray] = []
        for i in np.argsort(-pop_f, kind="stable"):
            if len(picked) >= candidates:
                break
            if all(np.max(np.abs(pop_x[i] - q)) > 1e-6 for q in picked):
                picked.append(pop_x[i])
        for x in picked:
            f_ga = float(fitness(x[None], n, radius, plume_half_angle_deg, objective, box)[0][0])
            x_pol, f_pol = x, f_ga
            if f_ga > 0.0 and slp_iter > 0:
                budget = max(deadline - time.perf_counter(), 0.0)
                x_pol, f_pol, ev = slp_polish(x, problem, budget_s=budget, max_iter=slp_iter)
                n_evals += ev
            history.append(
                {
                    "restart": k,
                    "ga_fitness": f_ga,
                    "polished": f_pol,
                    "elapsed_s": round(time.perf_counter() - t0, 3),
                }
            )
            if f_pol > best_f:
                best_f, best_x = f_pol, x_pol
    if best_x is None:  # pragma: no cover - restarts >= 1 always yields a candidate
        raise RuntimeError("design search produced no candidate")
    f, r = fitness(best_x[None, :], n, radius, plume_half_angle_deg, objective, box)
    pos, u = decode(best_x, n, radius, plume_half_angle_deg, box)
    layout = ThrusterSet(
        pos[0],
        u[0],
        max_thrust,
        radius,
        plume_half_angle_deg=plume_half_angle_deg,
        bus="sphere" if box is None else "box",
        box_size=box,
        name=f"ga_n{n}_seed{seed}",
    )
    return DesignResult(
        layout=layout,
        radius=float(r[0]),
        objective=objective,
        feasible=bool(f[0] > 0),
        n_evals=n_evals,
        elapsed_s=time.perf_counter() - t0,
        first_feasible_s=first_feasible_s,
        history=history,
    )


def _terms_batch(xs: np.ndarray, problem: _LayoutProblem) -> np.ndarray:
    """All minimax terms (P, K) for gene rows ``xs`` (P, 4n)."""
    pos, u = decode(xs, problem.n, problem.radius, problem.alpha_min_deg, problem.box)
    A = columns_batch(pos, u, problem.radius)
    obj = 0 if problem.objective == "worst_failure" else 1
    return failure_terms_batch(A, subsets(problem.n, 5), obj)


def slp_polish(
    x: np.ndarray,
    problem: _LayoutProblem,
    budget_s: float = 10.0,
    max_iter: int = 300,
    n_active: int = 400,
) -> tuple[np.ndarray, float, int]:
    """Sequential linear programming on the minimax radius (trust region, HiGHS).

    The radius is the minimum of many piecewise-smooth terms
    (:func:`ejecta.core.thrusters.failure_terms`); each iteration linearises the ``n_active``
    smallest by forward differences and solves ``max t s.t. T_m + G_m dx >= t, |dx_k| <= Delta_k``,
    the classical trust-region minimax SLP (e.g. Madsen & Schjaer-Jacobsen 1978), accepting a step
    when it realises at least 10 % of the predicted gain. Returns the polished genes, the radius
    reached and the number of layout evaluations.
    """
    from scipy.optimize import linprog

    periodic = np.tile([False, True, True, False], problem.n)
    lo, hi = problem.xl, problem.xu
    span = hi - lo
    nv = x.size
    x = np.asarray(x, dtype=float).copy()
    t_all = _terms_batch(x[None, :], problem)[0]
    f0 = float(np.min(t_all))
    delta = 0.02 * span
    evals = 1
    t_start = time.perf_counter()
    h = 1e-7
    for _ in range(max_iter):
        if time.perf_counter() - t_start > budget_s or np.max(delta / span) < 1e-9:
            break
        idx = np.flatnonzero(np.isfinite(t_all))
        if idx.size == 0:
            break
        idx = idx[np.argsort(t_all[idx], kind="stable")[:n_active]]
        T0 = t_all[idx]
        # Forward differences, stepping inward at an upper bound.
        steps = np.where(periodic | (x + h <= hi), h, -h)
        xs = x[None, :] + np.diag(steps)
        G = ((_terms_batch(xs, problem)[:, idx] - T0[None, :]) / steps[:, None]).T
        evals += nv
        lb = np.where(periodic, -delta, np.maximum(-delta, lo - x))
        ub = np.where(periodic, delta, np.minimum(delta, hi - x))
        c = np.zeros(nv + 1)
        c[-1] = -1.0
        a_ub = np.hstack([-G, np.ones((idx.size, 1))])
        res = linprog(
            c,
            A_ub=a_ub,
            b_ub=T0,
            bounds=list(zip(lb, ub, strict=True)) + [(None, None)],
            method="highs",
        )
        if res.status != 0:
            delta = delta * 0.5
            continue
        pred = res.x[-1] - f0
        x_new = x + res.x[:nv]
        t_new = _terms_batch(x_new[None, :], problem)[0]
        evals += 1
        f_new = float(np.min(t_new))
        if pred > 0 and f_new - f0 > 0.1 * pred:
            grow = f_new - f0 > 0.75 * pred
            x, t_all, f0 = x_new, t_new, f_new
            if grow:
                delta = np.minimum(delta * 2.0, 0.2 * span)
        else:
            delta = delta * 0.5
    x = np.where(periodic, np.mod(x, 2 * np.pi), x)
    return x, f0, evals
