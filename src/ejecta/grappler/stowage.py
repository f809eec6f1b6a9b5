"""Stowage of the grappler for launch and cruise, and the front-face constraint (issue 14).

Stowage and face constraint
---------------------------
The capture simulation starts from the *open* pose: every joint at 0, each arm lying flat and
radially outward on the face (:mod:`ejecta.grappler.model`); the xl member's open arms reach
``4 + 6 x 2.5 = 19 cm`` from the axis, far outside the 10 cm face. For launch and cruise the arms
instead stow *folded*: every arm takes the same joint angles ``q`` (proximal joint first) within
the drive's travel ``[arms.q_min, arms.q_max]``, curled forward ahead of the face in its own
radial plane, and the drives open them to the capture pose before the terminal approach. This
module finds that pose from the geometry and measures it on the MuJoCo model of
:func:`ejecta.grappler.model.build_model` itself.

The stowed pose (:func:`stowed_pose`) is the most compact fold ahead of the face: the joint
angles on a :data:`GRID_STEP_RAD` grid of the travel that minimise the stowed height with the
footprint inside the face, found by a depth-first branch-and-bound over the joints (at most
:data:`NODE_BUDGET` trial links; the result says whether the search was exhaustive). Every link
keeps a clearance ``c = max(0.1 arms.link_width, 0.2 mm)`` (an assumption: the gap that launch
vibration and link tolerances need) from

* every earlier link of its own arm (same radial plane; neighbours share a hinge),
* the neighbouring arms: all arms stay at least ``(w + c) / (2 sin(pi / n_arms))`` from the axis,
  so capsules in radial planes ``2 pi / n_arms`` apart never come closer than ``c``,
* the face: capsule axes stay at or above the open pose's height ``w / 2 + 1 mm``.

If no pose fits the face, the fold with the smallest footprint is reported instead (and fails
the face). :func:`stowage_report` then sets the joints of the compiled MuJoCo model to the
pose, runs :func:`mujoco.mj_forward` (whose ``mj_collision`` gives the interpenetration depth:
the deepest link-link or link-bus contact, rock excluded) and :func:`mujoco.mj_geomDistance`
over every link-link pair that is not a hinge and every link-bus pair (the smallest clearance;
the base links' 1 mm hinge standoff above the face included), and reads
the footprint radius (largest distance of a capsule surface from the approach axis) and the
stowed height (highest capsule surface above the face) from the geoms' world frames.

Limits (stated; the search of :mod:`ejecta.grappler.search` uses the same constants):

* **Face**: footprint radius <= half the bus face, ``min(bus.size x, y) / 2`` = 0.05 m for the
  10 cm face of :class:`ejecta.grappler.config.BusConfig` (the inscribed circle of the square
  face: arms stand at every azimuth).
* **Height**: stowed height ahead of the face <= :data:`HEIGHT_ALLOWANCE_M` = 0.10 m, one 1U
  slot ahead of the 10 cm bus cube (the CubeSat unit: 100 x 100 mm section, 113.5 mm long with
  its rails and standoffs, Cal Poly CubeSat Design Specification rev. 14): the daughter is a
  2U-class stack whose front unit holds the folded grappler.
* **Mass**: grappler <= :data:`MASS_FRACTION` x the bus it flies on; the bus is the mission
  room's daughter, :data:`BUS_MASS_KG` = 1.0 kg dry without grappler
  (``ejecta.mission.design.BUS_MASS_KG``, the mass ledger that sets the daughter's Delta-v),
  so the limit is 0.25 kg. Justification: a quarter of the bus is a payload share a
  nanospacecraft can carry without the grappler dominating the ledger; a 0.25 kg grappler
  already costs a fifth of the Delta-v of a given propellant load (rocket equation on 1.25 kg
  against 1.0 kg). The 4 kg of ``bus.mass`` in :mod:`ejecta.grappler.config` is only the
  reaction mass of the capture simulation (how far the bus recoils) and is not the reference
  of this limit; neither value is changed here.
* **Deploy time**: stowed -> open at ``drive.speed`` (each joint a trapezoid with spin-up and
  stop at ``drive.accel``) <= :data:`DEPLOY_LIMIT_S` = 10 s, one thirtieth of the mission's
  300 s terminal phase (``mission.terminal.handover_s``): the arms are open in the phase's
  first seconds, long before the contact. The deployment is followed in joint space along the
  first of four schedules whose path keeps the clearances (capsules ``c`` apart and ``c``
  above the face; sampled so that no point moves more than ``c / 2`` between samples, and
  :data:`DEPLOY_SAMPLES` of them checked on MuJoCo): all joints synchronised (arriving
  together), all at full speed at once, the distal joint first, the proximal joint first.
  The open pose is the capture pose, so the stowage changes none of the capture parameters.

The shipped family (``tests/grappler/test_grappler_stowage.py``; the flat open pose is the
old flat-stow rule ``base_radius + n_links * link_length``):

====  =====  =========  =======  ======  ===========  ======  =============================
name  scale  footprint  height   mass    deploy       flat    fits
====  =====  =========  =======  ======  ===========  ======  =============================
xs    0.095  18.3 mm    1.6 mm   11.0 g  0 s          18 mm   yes (stows flat)
s     0.188  36.2 mm    2.1 mm   12.3 g  0 s          36 mm   yes (stows flat)
m     0.375  49.8 mm    13.5 mm  21.7 g  0.38 s sync  72 mm   yes
l     0.75   49.5 mm    31.8 mm  120 g   3.39 s prox  145 mm  yes
xl    1.0    49.7 mm    59.6 mm  280 g   4.52 s prox  193 mm  no: 0.280 kg > 0.25 kg
====  =====  =========  =======  ======  ===========  ======  =============================

(sync: synchronised, prox: proximal joint first.) Every joint at its closing travel is *not* a
stowed pose for six links: 6 x 1.4 rad wraps the chain more than a turn onto itself (MuJoCo
finds 6 mm of interpenetration on xl). The xl member meets the face and the height but not the
mass: it needs a bus of at least 1.12 kg. Carrying the whole family on one daughter
(``GRAPPLER_SETS["all"]`` of the mission room) puts 0.445 kg of grappler on the 1 kg bus and
five grapplers on one face, which these limits do not allow.

A member that violates a limit is reported with the number and the parameter to change
(:attr:`StowageReport.reasons`); nothing is relaxed to make a member pass. The mass limit
scales with the bus it flies on (``bus_mass_kg`` of :func:`stowage_report`), the face with
``bus.size``: a member too heavy for the 1 kg daughter flies only on a bus of at least
``mass / MASS_FRACTION`` (the rule :attr:`StowageReport.min_bus_mass_kg`), which the mission's
ledger must then carry.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import mujoco
import numpy as np

from ejecta.grappler.config import GrappleScenario
from ejecta.grappler.designs import Design, design_mass

#: Stowed height allowance ahead of the face [m]: one 1U slot (10 cm) ahead of the bus.
HEIGHT_ALLOWANCE_M = 0.10
#: The mission room's daughter bus, dry and without grappler [kg]
#: (``ejecta.mission.design.BUS_MASS_KG``; held equal by a test).
BUS_MASS_KG = 1.0
#: Largest grappler mass as a fraction of the bus mass it flies on [-].
MASS_FRACTION = 0.25
#: Grappler mass limit on the mission's 1 kg daughter [kg].
MASS_LIMIT_KG = MASS_FRACTION * BUS_MASS_KG
#: The mission's terminal phase length [s] (``mission.terminal.handover_s``; held by a test).
TERMINAL_PHASE_S = 300.0
#: Longest allowed stowed -> open deployment [s] (1/30 of the terminal phase).
DEPLOY_LIMIT_S = TERMINAL_PHASE_S / 30.0
#: Joint-angle grid of the stowed-pose search [rad].
GRID_STEP_RAD = 0.1
#: Most trial links one stowed-pose search places (bounds its cost; ~1 s of CPU).
NODE_BUDGET = 400_000
#: Standoff of the capsule axes above the face at the hinge [m] (as in the MJCF builder).
HINGE_STANDOFF_M = 0.001
#: Samples of a deployment path that MuJoCo checks (the planar check takes every sample).
DEPLOY_SAMPLES = 24


@dataclass(frozen=True)
class StowedPose:
    """The stowed joint angles of every arm and the planar estimate of their extent.

    Attributes
    ----------
    q : tuple of float
        Joint angles [rad], proximal joint first (the same for every arm).
    footprint_radius_m, height_m : float
        Planar (radial-plane) estimate of the footprint radius and stowed height [m]; the
        report's figures are MuJoCo's.
    within_face : bool
        Whether the pose keeps the footprint inside the face (else it is the smallest fold).
    exhaustive : bool
        Whether the grid search finished within :data:`NODE_BUDGET` (else the best pose found).
    """

    q: tuple[float, ...]
    footprint_radius_m: float
    height_m: float
    within_face: bool
    exhaustive: bool


@dataclass(frozen=True)
class StowageReport:
    """Stowage figures of one design and whether each limit is met (with the reasons)."""

    design: str
    q_stowed_rad: tuple[float, ...]
    footprint_radius_m: float
    height_m: float
    interpenetration_m: float
    min_clearance_m: float
    deploy_time_s: float
    deploy_schedule: str
    deploy_min_clearance_m: float
    mass_kg: float
    bus_mass_kg: float
    face_half_m: float
    height_allowance_m: float
    mass_limit_kg: float
    deploy_limit_s: float
    fits_face: bool
    fits_height: bool
    fits_mass: bool
    fits_deploy: bool
    collision_free: bool
    search_exhaustive: bool
    reasons: tuple[str, ...]

    @property
    def fits(self) -> bool:
        """All limits met and the stowed pose and its deployment collision-free."""
        return (
            self.fits_face
            and self.fits_height
            and self.fits_mass
            and self.fits_deploy
            and self.collision_free
        )

    @property
    def min_bus_mass_kg(self) -> float:
        """Smallest bus [kg] whose mass limit (``MASS_FRACTION`` of it) this grappler meets."""
        return self.mass_kg / MASS_FRACTION

    def as_dict(self) -> dict[str, Any]:
        """All fields plus ``fits`` and ``min_bus_mass_kg`` (JSON-ready)."""
        out = asdict(self)
        out["q_stowed_rad"] = list(self.q_stowed_rad)
        out["reasons"] = list(self.reasons)
        out["fits"] = self.fits
        out["min_bus_mass_kg"] = self.min_bus_mass_kg
        return out


# ----------------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class _Plane:
    """One arm in its radial plane (rho outward from the axis, z ahead of the face)."""

    base_r: float
    length: float
    radius: float
    n_links: int
    clearance: float
    rho_min: float
    z_min: float
    face_half: float
    q_min: float
    q_max: float


def _plane(sc: GrappleScenario) -> _Plane:
    a = sc.arms
    r = 0.5 * a.link_width
    c = max(0.1 * a.link_width, 2.0e-4)
    rho_min = (a.link_width + c) / (2.0 * math.sin(math.pi / a.n_arms))
    # The validator of ArmConfig rules on the ring spacing itself; never ask more than the ring.
    rho_min = min(rho_min, a.base_radius)
    face = 0.5 * min(sc.bus.size[0], sc.bus.size[1])
    return _Plane(
        a.base_radius, a.link_length, r, a.n_links, c, rho_min, r + HINGE_STANDOFF_M, face,
        a.q_min, a.q_max,
    )  # fmt: skip


def _seg_dist(ax: float, az: float, bx: float, bz: float,
              cx: float, cz: float, dx: float, dz: float) -> float:  # fmt: skip
    """Distance between segments AB and CD in the plane [m] (0 if they cross)."""

    def pt(px: float, pz: float, ux: float, uz: float, vx: float, vz: float) -> float:
        ex, ez = vx - ux, vz - uz
        t = ((px - ux) * ex + (pz - uz) * ez) / (ex * ex + ez * ez)
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        return math.hypot(px - ux - t * ex, pz - uz - t * ez)

    d1 = (dx - cx) * (az - cz) - (dz - cz) * (ax - cx)
    d2 = (dx - cx) * (bz - cz) - (dz - cz) * (bx - cx)
    d3 = (bx - ax) * (cz - az) - (bz - az) * (cx - ax)
    d4 = (bx - ax) * (dz - az) - (bz - az) * (dx - ax)
    if d1 * d2 < 0.0 and d3 * d4 < 0.0:
        return 0.0
    return min(
        pt(ax, az, cx, cz, dx, dz),
        pt(bx, bz, cx, cz, dx, dz),
        pt(cx, cz, ax, az, bx, bz),
        pt(dx, dz, ax, az, bx, bz),
    )


def _chain(pl: _Plane, q: tuple[float, ...] | list[float]) -> tuple[list[float], list[float]]:
    """Joint points (rho, z) of one arm at joint angles ``q`` (planar forward kinematics)."""
    xs, zs = [pl.base_r], [pl.z_min]
    ph = 0.0
    for qk in q:
        ph += qk
        xs.append(xs[-1] + pl.length * math.cos(ph))
        zs.append(zs[-1] + pl.length * math.sin(ph))
    return xs, zs


def _planar_clear(pl: _Plane, q: Any, z_floor: float | None = None) -> bool:
    """Whether the arm at ``q`` keeps every clearance (own links, axis, and capsule axes at or
    above ``z_floor``, default the hinge height)."""
    xs, zs = _chain(pl, q)
    tol = 1e-9
    zf = pl.z_min if z_floor is None else z_floor
    for k in range(len(q)):
        if xs[k + 1] < pl.rho_min - tol or zs[k + 1] < zf - tol:
            return False
        for j in range(k - 1):
            d = _seg_dist(xs[k], zs[k], xs[k + 1], zs[k + 1], xs[j], zs[j], xs[j + 1], zs[j + 1])
            if d < 2.0 * pl.radius + pl.clearance - tol:
                return False
    return True


def _search(pl: _Plane, objective: str) -> tuple[list[float] | None, float, bool]:
    """Branch-and-bound over the joint grid: ``objective`` "height" (footprint inside the face)
    or "footprint" (no face bound). Returns (q, objective value, exhaustive)."""
    n_grid = int(math.floor((pl.q_max - pl.q_min) / GRID_STEP_RAD + 1e-9))
    cands = [pl.q_max - i * GRID_STEP_RAD for i in range(n_grid + 1)]
    r, c2 = pl.radius, 2.0 * pl.radius + pl.clearance
    face = pl.face_half if objective == "height" else math.inf
    xs, zs = [pl.base_r], [pl.z_min]
    best: list[Any] = [None, math.inf]
    nodes = [0]
    qs: list[float] = []
    start = pl.z_min + r if objective == "height" else pl.base_r + r

    def rec(ph: float, value: float) -> None:
        k = len(qs)
        if k == pl.n_links:
            best[0], best[1] = list(qs), value
            return
        ax, az = xs[-1], zs[-1]
        for q in cands:
            if nodes[0] >= NODE_BUDGET:
                return
            nodes[0] += 1
            phn = ph + q
            bx = ax + pl.length * math.cos(phn)
            bz = az + pl.length * math.sin(phn)
            if bx < pl.rho_min or bz < pl.z_min - 1e-12 or bx + r > face:
                continue
            ext = bz + r if objective == "height" else bx + r
            v = value if value > ext else ext
            if v >= best[1] - 1e-12:
                continue
            if any(
                _seg_dist(ax, az, bx, bz, xs[j], zs[j], xs[j + 1], zs[j + 1]) < c2
                for j in range(k - 1)
            ):
                continue
            xs.append(bx)
            zs.append(bz)
            qs.append(q)
            rec(phn, v)
            qs.pop()
            xs.pop()
            zs.pop()

    rec(0.0, start)
    return best[0], best[1], nodes[0] < NODE_BUDGET


def _scenario(design: Any, argname: str = "design") -> tuple[GrappleScenario, str, float]:
    """(scenario, name, mass) of a Design, a GrappleScenario or a dict of dotted overrides."""
    from ejecta.grappler.capture import scenario_with

    if isinstance(design, Design):
        return scenario_with(**design.overrides()), design.name, design.mass_kg()
    if isinstance(design, GrappleScenario):
        sc = design
        ov = {
            "arms.n_arms": sc.arms.n_arms,
            "arms.n_links": sc.arms.n_links,
            "arms.link_mass": sc.arms.link_mass,
            "arms.base_radius": sc.arms.base_radius,
            "drive.stall_torque": sc.drive.stall_torque,
        }
        return sc, "custom", design_mass(ov)
    if isinstance(design, Mapping):
        ov = dict(design)
        return scenario_with(**ov), "custom", design_mass(ov)
    raise TypeError(
        f"{argname} must be a Design, a GrappleScenario or a dict of dotted scenario overrides, "
        f"got {type(design).__name__}"
    )


def stowed_pose(scenario: GrappleScenario) -> StowedPose:
    """The stowed (folded) joint angles of a design's arms (module docstring's rule).

    Parameters
    ----------
    scenario : GrappleScenario
        The design (``arms``, ``bus.size``); the rock is irrelevant.

    Returns
    -------
    StowedPose
        Joint angles on the :data:`GRID_STEP_RAD` grid of ``[arms.q_min, arms.q_max]`` that
        minimise the stowed height with the footprint inside the face; if none fits the face,
        those that minimise the footprint (``within_face`` False).

    Raises
    ------
    TypeError
        If ``scenario`` is not a :class:`GrappleScenario`.
    ValueError
        If no collision-free fold exists within the joint travel (naming the parameters).
    """
    if not isinstance(scenario, GrappleScenario):
        raise TypeError(f"scenario must be a GrappleScenario, got {type(scenario).__name__}")
    pl = _plane(scenario)
    q, exhaustive = None, True
    if pl.base_r + pl.radius <= pl.face_half:  # else the ring itself leaves the face
        q, _, exhaustive = _search(pl, "height")
    within = q is not None
    if q is None:
        q, _, ex2 = _search(pl, "footprint")
        exhaustive = exhaustive and ex2
    if q is None:
        a = scenario.arms
        raise ValueError(
            f"no collision-free stowed pose within the joint travel [arms.q_min, arms.q_max] = "
            f"[{a.q_min}, {a.q_max}] rad for arms.n_links = {a.n_links} links of "
            f"arms.link_length = {a.link_length} m and arms.link_width = {a.link_width} m"
        )
    xs, zs = _chain(pl, q)
    return StowedPose(
        q=tuple(float(round(v, 10)) + 0.0 for v in q),
        footprint_radius_m=max(xs) + pl.radius,
        height_m=max(zs) + pl.radius,
        within_face=within,
        exhaustive=exhaustive,
    )


# ------------------------------------------------------------------------------ MuJoCo check


def _set_pose(gm: Any, d: mujoco.MjData, q: tuple[float, ...] | np.ndarray) -> None:
    d.qpos[:] = gm.model.qpos0
    qa = np.asarray(q, float)
    for i in range(gm.shape[0]):
        d.qpos[gm.joint_qpos[i]] = qa
    mujoco.mj_forward(gm.model, d)


def _pairs(gm: Any) -> list[tuple[int, int]]:
    """Link-link and link-bus geom pairs that are not a hinge (parent-child bodies)."""
    m = gm.model
    geoms = [int(g) for g in gm.link_geoms.ravel()]
    bus_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "g_bus")
    out = [(g, bus_geom) for g in geoms]
    for a in range(len(geoms)):
        for b in range(a + 1, len(geoms)):
            ba, bb = m.geom_bodyid[geoms[a]], m.geom_bodyid[geoms[b]]
            if m.body_parentid[ba] == bb or m.body_parentid[bb] == ba:
                continue
            out.append((geoms[a], geoms[b]))
    return out


def _min_clearance(gm: Any, d: mujoco.MjData, pairs: list[tuple[int, int]]) -> float:
    """Smallest signed distance over ``pairs`` [m] (negative: interpenetration)."""
    fromto = np.zeros(6)
    return min(mujoco.mj_geomDistance(gm.model, d, a, b, 0.05, fromto) for a, b in pairs)


def _extent(gm: Any, d: mujoco.MjData) -> tuple[float, float]:
    """(footprint radius, height above the face) of the links' capsules [m]."""
    m = gm.model
    foot, top = 0.0, -math.inf
    for g in gm.link_geoms.ravel():
        c = d.geom_xpos[g]
        axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
        r, half = m.geom_size[g, 0], m.geom_size[g, 1]
        for p in (c + half * axis, c - half * axis):
            foot = max(foot, math.hypot(p[0], p[1]) + r)
            top = max(top, p[2] + r)
    return foot, top


def _penetration(gm: Any, d: mujoco.MjData) -> float:
    """Deepest link-link or link-bus contact of ``mj_collision`` [m] (rock excluded)."""
    deepest = 0.0
    for i in range(d.ncon):
        con = d.contact[i]
        if gm.rock_geom in (con.geom1, con.geom2):
            continue
        deepest = max(deepest, -float(con.dist))
    return deepest


def measure_pose(scenario: GrappleScenario, q: Any) -> dict[str, float]:
    """Measure one arm pose on the compiled MuJoCo model (every arm at the joint angles ``q``).

    Parameters
    ----------
    scenario : GrappleScenario
        The design.
    q : sequence of float
        Joint angles [rad], proximal first, one per link (``arms.n_links``).

    Returns
    -------
    dict
        ``footprint_radius_m`` (largest distance of a capsule surface from the approach axis),
        ``height_m`` (highest capsule surface above the face), ``interpenetration_m`` (deepest
        link-link or link-bus contact of ``mj_collision``, 0 if none) and ``min_clearance_m``
        (smallest ``mj_geomDistance`` over the link-link pairs that are not a hinge and every
        link-bus pair; negative when geoms interpenetrate), all [m].

    Raises
    ------
    TypeError
        If ``scenario`` is not a :class:`GrappleScenario`.
    ValueError
        If ``q`` does not hold ``arms.n_links`` finite angles.
    """
    from ejecta.grappler.model import build_model

    if not isinstance(scenario, GrappleScenario):
        raise TypeError(f"scenario must be a GrappleScenario, got {type(scenario).__name__}")
    qa = np.asarray(q, float).ravel()
    if qa.size != scenario.arms.n_links or not np.all(np.isfinite(qa)):
        raise ValueError(
            f"q must hold arms.n_links = {scenario.arms.n_links} finite joint angles [rad], "
            f"got {np.asarray(q).tolist()}"
        )
    gm = build_model(scenario)
    d = mujoco.MjData(gm.model)
    _set_pose(gm, d, qa)
    foot, height = _extent(gm, d)
    return {
        "footprint_radius_m": float(foot),
        "height_m": float(height),
        "interpenetration_m": float(_penetration(gm, d)),
        "min_clearance_m": float(_min_clearance(gm, d, _pairs(gm))),
    }


def _move_time(delta: float, speed: float, accel: float) -> float:
    """Time [s] of a rest-to-rest joint move of ``delta`` rad (trapezoid, ramps at accel)."""
    delta = abs(delta)
    if delta <= 0.0:
        return 0.0
    if delta >= speed * speed / accel:
        return delta / speed + speed / accel
    return 2.0 * math.sqrt(delta / accel)


def _schedules(q: tuple[float, ...]) -> dict[str, list[list[int]]]:
    """Deployment orders: groups of joints that move together, one group after the other."""
    n = len(q)
    return {
        "synchronised": [list(range(n))],
        "simultaneous": [list(range(n))],
        "distal-first": [[k] for k in reversed(range(n))],
        "proximal-first": [[k] for k in range(n)],
    }


def _path(pl: _Plane, q: tuple[float, ...], groups: list[list[int]], synchronised: bool) -> list:
    """Joint-space samples of a deployment from ``q`` to 0: each group's joints at one common
    rate (each stopping at 0), or, ``synchronised``, all scaled to arrive together.

    Sampled so that no point of the arm moves more than half the clearance between samples
    (a point beyond joint ``k`` moves at most ``n_links * link_length`` per radian of each
    moving joint): a path whose samples keep the clearance ``c`` cannot touch in between.
    """
    qa = np.asarray(q, float)
    reach = pl.n_links * pl.length
    half_c = 0.5 * pl.clearance
    if synchronised:
        n = max(1, math.ceil(reach * float(np.abs(qa).sum()) / half_c))
        return [qa * (1.0 - s / n) for s in range(n + 1)]
    cur = qa.copy()
    out = [cur.copy()]
    for grp in groups:
        start = cur.copy()
        top = max(abs(start[k]) for k in grp)
        n = max(1, math.ceil(reach * len(grp) * top / half_c))
        for s in range(1, n + 1):
            travel = top * s / n
            for k in grp:
                cur[k] = math.copysign(max(0.0, abs(start[k]) - travel), start[k])
            out.append(cur.copy())
    return out


def stowage_report(design: Any, *, bus_mass_kg: float = BUS_MASS_KG) -> StowageReport:
    """Stowed footprint, height, interpenetration, deploy time and mass of a design, checked.

    Parameters
    ----------
    design : Design or GrappleScenario or dict
        A family member (:class:`ejecta.grappler.designs.Design`), a scenario, or dotted
        scenario overrides (e.g. :func:`ejecta.grappler.designs.scaled_overrides`).
    bus_mass_kg : float, optional
        Mass of the bus the grappler flies on [kg] (default the mission's 1 kg daughter); the
        mass limit is :data:`MASS_FRACTION` of it.

    Returns
    -------
    StowageReport
        MuJoCo-measured footprint radius and height [m] of the stowed pose, interpenetration
        depth [m], smallest clearance [m], deploy time [s] and schedule, mass [kg], the limits,
        one ``fits_*`` flag per limit and the reasons of every violation, naming the parameter.

    Raises
    ------
    TypeError
        If ``design`` is of another type.
    ValueError
        If ``bus_mass_kg`` is not positive, or the design is invalid (naming the parameter).
    """
    from ejecta.grappler.model import build_model

    ok = isinstance(bus_mass_kg, int | float) and not isinstance(bus_mass_kg, bool)
    if not (ok and bus_mass_kg > 0 and math.isfinite(bus_mass_kg)):
        raise ValueError(f"bus_mass_kg must be a positive number [kg], got {bus_mass_kg!r}")
    sc, name, mass = _scenario(design)
    a, dr = sc.arms, sc.drive
    pl = _plane(sc)
    pose = stowed_pose(sc)
    gm = build_model(sc)
    d = mujoco.MjData(gm.model)
    pairs = _pairs(gm)
    _set_pose(gm, d, pose.q)
    foot, height = _extent(gm, d)
    pen = _penetration(gm, d)
    clear = _min_clearance(gm, d, pairs)

    # Deployment: the first schedule whose path keeps the clearances (planar and MuJoCo).
    schedule, deploy_clear, t_deploy = "none", -math.inf, math.inf
    for sname, groups in _schedules(pose.q).items():
        path = _path(pl, pose.q, groups, synchronised=sname == "synchronised")
        if not all(_planar_clear(pl, p, pl.radius + pl.clearance) for p in path):
            continue
        worst = math.inf
        every = max(1, math.ceil((len(path) - 1) / DEPLOY_SAMPLES))
        for p in [*path[::every], path[-1]]:
            _set_pose(gm, d, p)
            worst = min(worst, _min_clearance(gm, d, pairs))
        if worst <= 0.0:
            continue
        schedule, deploy_clear = sname, worst
        t_deploy = sum(
            max(_move_time(pose.q[k], dr.speed, dr.accel) for k in grp) for grp in groups
        )
        break

    limit = MASS_FRACTION * float(bus_mass_kg)
    face = pl.face_half
    fits_face = foot <= face + 1e-9
    fits_height = height <= HEIGHT_ALLOWANCE_M + 1e-9
    fits_mass = mass <= limit + 1e-12
    fits_deploy = t_deploy <= DEPLOY_LIMIT_S
    collision_free = pen <= 0.0 and clear > 0.0 and schedule != "none"
    arm_len = a.n_links * a.link_length
    reasons: list[str] = []
    if not fits_face:
        if a.base_radius + pl.radius > face:
            reasons.append(
                f"footprint {foot:.4f} m > face half {face:.3f} m: arms.base_radius "
                f"{a.base_radius} m plus half arms.link_width puts the ring outside the face "
                f"(bus.size {sc.bus.size[0]} x {sc.bus.size[1]} m)"
            )
        else:
            reasons.append(
                f"footprint {foot:.4f} m > face half {face:.3f} m: arms.n_links x "
                f"arms.link_length = {arm_len:.4g} m of arm does not fold inside the face "
                f"within the joint travel [arms.q_min, arms.q_max]"
            )
    if not fits_height:
        reasons.append(
            f"stowed height {height:.4f} m > allowance {HEIGHT_ALLOWANCE_M} m (one 1U slot): "
            f"arms.n_links x arms.link_length = {arm_len:.4g} m of arm"
        )
    if not fits_mass:
        reasons.append(
            f"mass {mass:.4f} kg > {limit:.3f} kg ({MASS_FRACTION:.0%} of the {bus_mass_kg} kg "
            f"bus): arms.n_arms x arms.n_links = {a.n_arms * a.n_links} links and drives; "
            f"flies only on a bus of >= {mass / MASS_FRACTION:.3f} kg"
        )
    if schedule == "none":
        reasons.append(
            f"no deployment schedule ({', '.join(_schedules(pose.q))}) opens the stowed arms "
            f"without a collision (arms.n_links {a.n_links}, arms.link_length {a.link_length} m)"
        )
    elif not fits_deploy:
        reasons.append(
            f"deploy time {t_deploy:.3f} s > {DEPLOY_LIMIT_S} s at drive.speed {dr.speed} rad/s"
        )
    if pen > 0.0 or clear <= 0.0:
        reasons.append(
            f"stowed links interpenetrate by {max(pen, -clear):.3g} m (arms.link_width "
            f"{a.link_width} m, arms.link_length {a.link_length} m)"
        )
    return StowageReport(
        design=name,
        q_stowed_rad=pose.q,
        footprint_radius_m=float(foot),
        height_m=float(height),
        interpenetration_m=float(max(pen, 0.0, -clear)),
        min_clearance_m=float(clear),
        deploy_time_s=float(t_deploy),
        deploy_schedule=schedule,
        deploy_min_clearance_m=float(deploy_clear),
        mass_kg=float(mass),
        bus_mass_kg=float(bus_mass_kg),
        face_half_m=float(face),
        height_allowance_m=HEIGHT_ALLOWANCE_M,
        mass_limit_kg=float(limit),
        deploy_limit_s=DEPLOY_LIMIT_S,
        fits_face=bool(fits_face),
        fits_height=bool(fits_height),
        fits_mass=bool(fits_mass),
        fits_deploy=bool(fits_deploy),
        collision_free=bool(collision_free),
        search_exhaustive=pose.exhaustive,
        reasons=tuple(reasons),
    )
