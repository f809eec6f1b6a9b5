"""Controllability and redundancy of a thruster set: rank, positive spanning, command-ball radius.

Three independent tests of 6-DOF controllability with unilateral thrusters, which must agree:

1. LP positive-null-vector test (paper: "there must also be at least one positive definite null
   space vector"): maximise ``t`` s.t. ``A x = 0, sum x = 1, x >= t``; controllable iff rank 6 and
   ``t* > 0``.
2. The 12-direction test: each of ``+-e_k`` (k = 1..6) must be a non-negative combination of the
   columns; then the cone contains a positive basis and is all of R^6.
3. The exact radius of the largest command ball inside the attainable zonotope (facet
   enumeration, :mod:`ejecta.core.thrusters`) is > 0.

Single-failure tolerance is positive 2-spanning (every open half-space holds at least two columns),
checked by repeating the tests with each thruster removed.

Counting (Marcus 1984, Discrete Applied Mathematics 9:47-67; REFERENCES.md section 5): a positive
spanning set of R^d has at least d + 1 vectors, so 6-DOF control needs N >= 7. For 2-spanning, take
a hyperplane through 5 independent columns and tilt it slightly so all 5 fall on one chosen side;
each open side then holds only columns of the remaining N - 5, and each side needs two of them, so
N - 5 >= 4, i.e. N >= 9: 8 thrusters can never be single-failure tolerant.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import linprog

from ejecta.core.thrusters import radius_stats, subsets
from ejecta.thrusters.geometry import ThrusterSet

AXIS_LABELS = ("+Fx", "+Fy", "+Fz", "+Lx", "+Ly", "+Lz", "-Fx", "-Fy", "-Fz", "-Lx", "-Ly", "-Lz")
SPAN_TOL = 1e-9
RANK_TOL = 1e-9
MIN_CONTROLLABLE = 7
MIN_FAULT_TOLERANT = 9


def _directions12() -> np.ndarray:
    e = np.eye(6)
    return np.vstack([e, -e])


def matrix_rank(A: np.ndarray) -> int:
    """Numerical rank of ``A`` (relative tolerance 1e-9)."""
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > RANK_TOL * max(s[0], 1e-300)))


def positive_null_vector(A: np.ndarray) -> tuple[float, np.ndarray]:
    """LP test for a strictly positive null vector (paper, pseudo-inverse section).

    Solves ``max t s.t. A x = 0, sum(x) = 1, x_i >= t`` with scipy HiGHS.

    Parameters
    ----------
    A : (6, N) ndarray
        Wrench columns (any positive column scaling gives the same sign of ``t*``).

    Returns
    -------
    t : float
        The optimum ``t*`` (``-inf`` if ``A x = 0, sum x = 1`` is infeasible). ``t* > 0`` iff a
        strictly positive null vector exists.
    x : (N,) ndarray
        The maximising null vector (zeros when infeasible).
    """
    m, n = A.shape
    if n == 0:
        return -np.inf, np.zeros(0)
    c = np.zeros(n + 1)
    c[-1] = -1.0
    a_eq = np.zeros((m + 1, n + 1))
    a_eq[:m, :n] = A
    a_eq[m, :n] = 1.0
    b_eq = np.zeros(m + 1)
    b_eq[m] = 1.0
    a_ub = np.hstack([-np.eye(n), np.ones((n, 1))])
    b_ub = np.zeros(n)
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=a_eq,
        b_eq=b_eq,
        bounds=[(None, None)] * (n + 1),
        method="highs",
    )
    if res.status != 0:
        return -np.inf, np.zeros(n)
    return float(res.x[-1]), np.asarray(res.x[:n])


def is_positive_spanning_lp(A: np.ndarray) -> bool:
    """Rank 6 and a strictly positive null vector (test 1)."""
    return matrix_rank(A) == A.shape[0] and positive_null_vector(A)[0] > SPAN_TOL


def axis_authority(A: np.ndarray) -> np.ndarray:
    """Largest pure command along each of the 12 axes ``+-e_k`` with thrust fractions in [0, 1].

    ``max lam s.t. A x = lam e, 0 <= x <= 1`` (LP, HiGHS). Units: force in F_ref, torque in
    F_ref R. Order as :data:`AXIS_LABELS`. This is also the 12-direction test (test 2): the layout
    is controllable iff all 12 are > 0.
    """
    m, n = A.shape
    out = np.zeros(12)
    if n == 0:
        return out
    c = np.zeros(n + 1)
    c[-1] = -1.0
    bounds = [(0.0, 1.0)] * n + [(0.0, None)]
    for k, e in enumerate(_directions12()):
        a_eq = np.hstack([A, -e[:, None]])
        res = linprog(c, A_eq=a_eq, b_eq=np.zeros(m), bounds=bounds, method="highs")
        out[k] = float(res.x[-1]) if res.status == 0 else 0.0
    return out


def twelve_direction_test(A: np.ndarray) -> bool:
    """Test 2: each of the 12 directions ``+-e_k`` lies in the cone of the columns."""
    return bool(np.all(axis_authority(A) > SPAN_TOL))


def min_fuel(A: np.ndarray) -> np.ndarray:
    """Minimum total thrust per unit pure command along each of the 12 axes.

    ``min sum x s.t. A x = e, x >= 0`` (LP): dimensionless (thrust-time per unit force- or
    scaled-torque-impulse); ``inf`` where the axis is unreachable. 1 is ideal for a force axis.
    """
    m, n = A.shape
    out = np.full(12, np.inf)
    if n == 0:
        return out
    for k, e in enumerate(_directions12()):
        res = linprog(np.ones(n), A_eq=A, b_eq=e, bounds=[(0.0, None)] * n, method="highs")
        if res.status == 0:
            out[k] = float(res.fun)
    return out


def command_ball_radii(A: np.ndarray) -> tuple[float, np.ndarray]:
    """Exact nominal and single-failure command-ball radii (test 3; attainable-set facets).

    Returns ``(r_nominal, r_failure (N,))`` in units of F_ref (force) and F_ref R (torque).
    """
    A = np.ascontiguousarray(A, dtype=float)
    if A.shape[1] < 6:
        return 0.0, np.zeros(A.shape[1])
    r_nom, r_fail, _, _ = radius_stats(A, subsets(A.shape[1], 5))
    return float(r_nom), np.asarray(r_fail)


def ball_radius_sampled(A: np.ndarray, n_dirs: int = 20000, seed: int = 0) -> float:
    """Upper bound on the command-ball radius: min support ``h(n)`` over random unit directions.

    Used by tests to cross-check the exact facet formula (the exact radius is never larger).
    """
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n_dirs, A.shape[0]))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return float(np.min(np.maximum(d @ A, 0.0).sum(axis=1)))


def counting_explanation(n: int) -> str:
    """State what N thrusters can and cannot achieve, and why (Marcus 1984)."""
    head = (
        "6-DOF control with unilateral thrusters needs the wrench columns [u; r x u] to positively "
        "span R^6; a positive spanning set of R^d has at least d+1 = 7 vectors, so N >= 7. "
        "Single-failure tolerance needs positive 2-spanning (every open half-space holds >= 2 "
        "columns): a hyperplane through 5 independent columns, tilted so those 5 fall on one side, "
        "leaves the other N-5 columns to put 2 on each side, so N >= 9 (Marcus 1984, "
        "Discrete Appl. Math. 9:47-67); 8 can never be fault tolerant."
    )
    if n < MIN_CONTROLLABLE:
        tail = f" With N={n} < 7 the set cannot be controllable in 6 DOF."
    elif n < MIN_FAULT_TOLERANT:
        tail = f" With N={n} the set can at best be controllable, never single-failure tolerant."
    else:
        tail = f" With N={n} single-failure tolerance is possible; whether it holds is tested."
    return head + tail


def check(layout: ThrusterSet, lp_details: bool = True) -> dict[str, Any]:
    """Full controllability / redundancy report of a layout (the ``ejecta thrusters check`` output).

    Parameters
    ----------
    layout : ThrusterSet
    lp_details : bool
        Also compute per-axis authority and minimum fuel for every single failure (12 + 12 LPs per
        configuration); the LP and exact-radius verdicts are always computed.

    Returns
    -------
    dict
        ``controllable``, ``fault_tolerant``, ``nominal_radius``, ``worst_failure_radius`` (units
        of one thruster's maximum thrust, torque scaled by F_max R), ``worst_failure_index``,
        ``rank``, ``lp_t``, ``twelve_direction``, ``axis_authority``, ``min_fuel``, ``failures``
        (one entry per thruster), ``plume_ok``, ``tests_agree`` and ``explanation``.
    """
    A = layout.normalized_columns()
    n = layout.n
    r_nom, r_fail = command_ball_radii(A)
    rank = matrix_rank(A)
    t_nom, null = positive_null_vector(A)
    auth = axis_authority(A)
    ctrl_lp = rank == 6 and t_nom > SPAN_TOL
    ctrl_12 = bool(np.all(auth > SPAN_TOL))
    ctrl_r = r_nom > SPAN_TOL
    failures = []
    agree = ctrl_lp == ctrl_12 == ctrl_r
    for j in range(n):
        Aj = np.delete(A, j, axis=1)
        rk = matrix_rank(Aj)
        tj, _ = positive_null_vector(Aj)
        entry: dict[str, Any] = {
            "failed": j,
            "rank": rk,
            "lp_t": _finite(tj),
            "radius": float(r_fail[j]),
            "controllable": bool(rk == 6 and tj > SPAN_TOL),
        }
        if lp_details:
            aj = axis_authority(Aj)
            entry["twelve_direction"] = bool(np.all(aj > SPAN_TOL))
            entry["axis_authority"] = dict(zip(AXIS_LABELS, aj.round(12).tolist(), strict=True))
            entry["min_fuel_worst"] = _finite(float(np.max(min_fuel(Aj))))
            agree = agree and entry["twelve_direction"] == entry["controllable"]
        agree = agree and entry["controllable"] == (r_fail[j] > SPAN_TOL)
        failures.append(entry)
    fault_tolerant = bool(ctrl_lp and n > 0 and all(f["controllable"] for f in failures))
    worst = int(np.argmin(r_fail)) if n else -1
    fuel = min_fuel(A)
    plume = layout.plume_ok()
    return {
        "name": layout.name,
        "n_thrusters": n,
        "controllable": bool(ctrl_lp),
        "fault_tolerant": fault_tolerant,
        "nominal_radius": float(r_nom),
        "worst_failure_radius": float(r_fail[worst]) if n else 0.0,
        "worst_failure_index": worst,
        "rank": rank,
        "lp_t": _finite(t_nom),
        "positive_null_vector": null.tolist() if ctrl_lp else None,
        "twelve_direction": ctrl_12,
        "axis_authority": dict(zip(AXIS_LABELS, auth.round(12).tolist(), strict=True)),
        "min_fuel": dict(zip(AXIS_LABELS, [_finite(v) for v in fuel], strict=True)),
        "failures": failures,
        "tests_agree": bool(agree),
        "plume_ok": bool(np.all(plume)),
        "plume_violations": np.where(~plume)[0].tolist(),
        "units": "force in F_ref = max thrust of one thruster; torque in F_ref * bus_radius",
        "f_ref_n": layout.f_ref,
        "bus_radius_m": layout.bus_radius,
        "explanation": counting_explanation(n),
    }


def _finite(v: float) -> float | None:
    """JSON-safe float: None for +-inf / NaN."""
    return float(v) if np.isfinite(v) else None
