"""Thrust allocation: turn a commanded body wrench into thrusts within [0, F_max].

Two interchangeable allocators (registry :data:`ALLOCATORS`):

``"pinv_null"``
    The paper's method: minimum-norm pseudo-inverse thrusts ``x0 = T^+ w`` shifted along a
    strictly positive null vector ``v`` (``T v = 0``, found by LP) by the least amount that makes
    every thrust non-negative, ``x = x0 + alpha v``. Saturation: the result is linear in ``w``,
    so an over-limit command is scaled down along its own direction until every thrust fits.
``"lp"``
    Minimum-fuel linear programming (Bodson 2002, JGCD 25(4) 703-711), solved by a small numba
    bounded-variable simplex (:func:`ejecta.core.thrusters.lp_box`, ~100x faster than a scipy
    call on these 6-row problems) with scipy HiGHS as the fallback:
    ``min sum F_i x_i + M s  s.t.  T x = (1 - s) w, 0 <= x <= 1, 0 <= s <= 1``: the command is met
    exactly with least total thrust when attainable, otherwise scaled along its direction by the
    largest attainable factor (direction-preserving saturation, Durham 1993).

Both work in normalised units (force / F_ref, torque / (F_ref R)), take failed thrusters out of the
matrix, and return full-length thrust vectors (failed ones at 0).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linprog

from ejecta.config import UnknownNameError
from ejecta.core.thrusters import lp_box
from ejecta.thrusters.analysis import SPAN_TOL, matrix_rank, positive_null_vector
from ejecta.thrusters.geometry import ThrusterSet, _failed_indices

G0 = 9.80665  # standard gravity [m/s^2] (exact, CGPM 1901), for specific impulse


@dataclass(frozen=True)
class AllocationResult:
    """One allocation.

    Attributes
    ----------
    thrust : (N,) [N]
        Thrust of every thruster of the layout (failed ones 0).
    wrench : (6,) [N, N m]
        Force and torque the thrusts produce (from the active thrusters).
    scale : float
        Fraction of the command delivered along its direction (1 when attainable).
    feasible : bool
        The command was met exactly (within 1e-9 relative).
    """

    thrust: np.ndarray
    wrench: np.ndarray
    scale: float
    feasible: bool


class Allocator(ABC):
    """Base class: binds a layout and a set of failed (removed) thrusters.

    Parameters
    ----------
    layout : ThrusterSet
    failed : int or sequence of int, optional
        Thrusters known to have failed (removed from the allocation).
    """

    name = "base"

    def __init__(self, layout: ThrusterSet, failed: int | list[int] | None = None) -> None:
        self.layout = layout
        self.failed = _failed_indices(failed, layout.n)
        self.active = np.setdiff1d(np.arange(layout.n), self.failed)
        self._A = layout.normalized_columns()[:, self.active]
        self._T = layout.wrench_matrix()
        self._scale = np.array([layout.f_ref] * 3 + [layout.f_ref * layout.bus_radius] * 3)
        self.controllable = bool(
            matrix_rank(self._A) == 6 and positive_null_vector(self._A)[0] > SPAN_TOL
        )

    def with_failed(self, failed: int | list[int] | None) -> Allocator:
        """A new allocator of the same kind with these thrusters removed."""
        return type(self)(self.layout, failed)

    def allocate(self, wrench: np.ndarray) -> AllocationResult:
        """Thrusts for the body wrench ``[F (3) N; L (3) N m]``."""
        w = np.asarray(wrench, dtype=float)
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise ValueError(f"wrench must be a finite (6,) [N, N m] vector, got {w!r}")
        wn = w / self._scale
        x_active, scale = self._solve(wn)
        x = np.zeros(self.layout.n)
        x[self.active] = np.clip(x_active, 0.0, 1.0)
        thrust = x * self.layout.max_thrust
        achieved = self._T @ thrust
        err = np.linalg.norm(achieved / self._scale - wn)
        feasible = bool(err <= 1e-9 * max(1.0, np.linalg.norm(wn)) + 1e-12)
        return AllocationResult(thrust, achieved, float(scale), feasible)

    @abstractmethod
    def _solve(self, wn: np.ndarray) -> tuple[np.ndarray, float]:
        """Normalised command -> (active thrust fractions, delivered scale)."""


class PinvNullAllocator(Allocator):
    """Pseudo-inverse plus positive-null-vector shift (the paper's allocation)."""

    name = "pinv_null"

    def __init__(self, layout: ThrusterSet, failed: int | list[int] | None = None) -> None:
        super().__init__(layout, failed)
        self._pinv = np.linalg.pinv(self._A)
        t, v = positive_null_vector(self._A)
        self._v = v / np.max(v) if t > SPAN_TOL else None

    def _solve(self, wn: np.ndarray) -> tuple[np.ndarray, float]:
        x0 = self._pinv @ wn
        if self._v is None:
            # No positive null vector: negative thrusts cannot be shifted away; clip (best effort).
            x = np.maximum(x0, 0.0)
        else:
            alpha = max(0.0, float(np.max(-x0 / self._v)))
            x = x0 + alpha * self._v
        peak = float(np.max(x)) if x.size else 0.0
        scale = 1.0
        if peak > 1.0:
            # x is positively homogeneous in w, so scaling the command scales x.
            scale = 1.0 / peak
            x = x * scale
        return x, scale


class LPAllocator(Allocator):
    """Minimum-fuel LP allocation with direction-preserving saturation (HiGHS)."""

    name = "lp"
    penalty = 1.0e4

    def __init__(self, layout: ThrusterSet, failed: int | list[int] | None = None) -> None:
        super().__init__(layout, failed)
        na = self.active.size
        fmax = layout.max_thrust[self.active] / layout.f_ref
        self._c = np.concatenate([fmax, [self.penalty * max(na, 1)]])
        self._bounds = [(0.0, 1.0)] * na + [(0.0, 1.0)]
        self._ub = np.ones(na + 1)

    def _solve(self, wn: np.ndarray) -> tuple[np.ndarray, float]:
        na = self.active.size
        if not np.any(wn):
            return np.zeros(na), 1.0
        a_eq = np.hstack([self._A, wn[:, None]])
        x, status = lp_box(self._c, a_eq, wn, self._ub, 50 * (na + 7))
        if status == 0:
            return x[:na], 1.0 - float(x[-1])
        res = linprog(self._c, A_eq=a_eq, b_eq=wn, bounds=self._bounds, method="highs")
        if res.status != 0:  # pragma: no cover - s = 1, x = 0 is always feasible
            return np.zeros(na), 0.0
        s = float(res.x[-1])
        return res.x[:na], 1.0 - s


ALLOCATORS: dict[str, type[Allocator]] = {
    PinvNullAllocator.name: PinvNullAllocator,
    LPAllocator.name: LPAllocator,
}


def make_allocator(
    name: str, layout: ThrusterSet, failed: int | list[int] | None = None
) -> Allocator:
    """Instantiate ``ALLOCATORS[name]`` for ``layout`` with ``failed`` thrusters removed."""
    if name not in ALLOCATORS:
        raise UnknownNameError(f"unknown allocator {name!r}; known: {sorted(ALLOCATORS)}")
    return ALLOCATORS[name](layout, failed)


@dataclass(frozen=True)
class DeltaVPlan:
    """Thrust, impulse and propellant to deliver a body-frame Delta-v without net torque."""

    feasible: bool
    thrust_n: np.ndarray
    force_n: float
    burn_time_s: float
    impulse_n_s: np.ndarray
    total_impulse_n_s: float
    propellant_kg: float
    efficiency: float
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form."""
        return {
            "feasible": self.feasible,
            "thrust_n": self.thrust_n.tolist(),
            "force_n": self.force_n,
            "burn_time_s": self.burn_time_s,
            "impulse_n_s": self.impulse_n_s.tolist(),
            "total_impulse_n_s": self.total_impulse_n_s,
            "propellant_kg": self.propellant_kg,
            "efficiency": self.efficiency,
            "reason": self.reason,
        }


def delta_v_plan(
    layout: ThrusterSet,
    dv_B: np.ndarray,
    mass_kg: float,
    isp_s: float,
    allocator: str = "lp",
    failed: int | list[int] | None = None,
) -> DeltaVPlan:
    """Thrusts, burn time, impulse and propellant to deliver ``dv_B`` with zero net torque.

    The allocator's thrust pattern for a small pure force along ``dv_B`` (zero torque) is scaled
    up until the busiest thruster is at full thrust (fastest burn with that pattern; the pattern
    is fuel-optimal for ``"lp"``). With efficiency ``eta = |F_net| / sum F_i`` (thrust lost to
    opposing or off-axis components) the effective exhaust speed is ``eta Isp g0`` and the
    rocket equation gives ``m_p = m0 (1 - exp(-|dv| / (eta Isp g0)))``, burn time
    ``m_p / mdot`` with ``mdot = sum F_i / (Isp g0)`` (Tsiolkovsky; attitude held fixed).

    Parameters
    ----------
    layout : ThrusterSet
    dv_B : (3,) [m/s]
        Velocity change in the body frame.
    mass_kg : float [kg]
        Spacecraft mass at the start of the burn.
    isp_s : float [s]
        Specific impulse of every thruster.
    allocator : {"lp", "pinv_null"}
    failed : int or list of int, optional
        Failed thrusters (removed).

    Returns
    -------
    DeltaVPlan
        ``feasible`` is False (with ``reason``) when the remaining thrusters cannot produce that
        force direction without torque.
    """
    dv = np.asarray(dv_B, dtype=float)
    if dv.shape != (3,) or not np.all(np.isfinite(dv)):
        raise ValueError(f"dv_B must be a finite (3,) vector [m/s], got {dv_B!r}")
    if not (np.isfinite(mass_kg) and mass_kg > 0):
        raise ValueError(f"mass_kg must be > 0 kg, got {mass_kg}")
    if not (np.isfinite(isp_s) and isp_s > 0):
        raise ValueError(f"isp_s must be > 0 s, got {isp_s}")
    n = layout.n
    dv_mag = float(np.linalg.norm(dv))
    zeros = np.zeros(n)
    if dv_mag == 0.0:
        return DeltaVPlan(True, zeros, 0.0, 0.0, zeros, 0.0, 0.0, 1.0, "zero delta-v")
    alloc = make_allocator(allocator, layout, failed)
    probe = 1e-3 * layout.f_ref
    res = alloc.allocate(np.concatenate([probe * dv / dv_mag, np.zeros(3)]))
    peak = float(np.max(res.thrust / layout.max_thrust))
    if not res.feasible or peak <= 0.0:
        why = "command direction not attainable without torque with the remaining thrusters"
        return DeltaVPlan(False, zeros, 0.0, np.inf, zeros, np.inf, np.inf, 0.0, why)
    thrust = res.thrust / peak
    force = probe / peak
    total_thrust = float(np.sum(thrust))
    eta = force / total_thrust
    c_eff = eta * isp_s * G0
    m_p = mass_kg * (1.0 - np.exp(-dv_mag / c_eff))
    mdot = total_thrust / (isp_s * G0)
    t_b = m_p / mdot
    impulse = thrust * t_b
    return DeltaVPlan(
        True, thrust, force, t_b, impulse, float(np.sum(impulse)), float(m_p), float(eta), "ok"
    )
