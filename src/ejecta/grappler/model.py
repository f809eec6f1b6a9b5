"""MJCF model of the grappler, the bus and the rock, generated from a :class:`GrappleScenario`.

Nothing here is a hand-written XML file: :func:`build_mjcf` writes the MJCF text from the
validated parameters and :func:`build_model` compiles it and collects the indices the controller
needs (joint addresses, worm-drive actuators, touch sensors, geoms).

Geometry (bus frame ``S``: origin at the centre of the front face, +z the approach axis, which
is also the rock's nominal spin axis after rate matching, paper Fig. "Concept of Operations"):

* the bus is a free-floating box behind the face (z < 0);
* arm ``i`` is mounted at azimuth ``2 pi i / n_arms`` on a ring of radius ``base_radius``; its
  links are capsules nested body in body, each with a hinge whose axis is tangential to the
  ring, so that a positive joint angle turns the link from "radially outward, lying on the face"
  (the stowed direction, angle 0) towards +z and then inwards over the rock;
* each link carries a touch sensor on a site slightly larger than its capsule (the contact wire
  of the paper's link concept, Fig. "Link Concept");
* each joint is driven by a worm drive: a torque-limited position servo while the motor runs
  and a hard joint lock (the self-locking worm) while it is off (see
  :mod:`ejecta.grappler.drive`).

Collisions: link-link, link-bus and everything-rock contacts are all enabled. MuJoCo excludes
contacts between a body and its parent (``filterparent``), which here removes only the
overlapping capsule ends at each joint and the base link against the bus it is hinged to - the
same exclusion a real hinge has. (Filtering further pairs was measured and gains nothing: the
narrow phase's cost is the rock mesh against the links, which must stay.)

Physics rules (issue 14): the contact time constant follows the padded link's Hertz impact on
the rock (:func:`contact_timeconst`), the step follows the geometry, the speeds, the drive
servo and that time constant (:func:`geometric_timestep`), and the joint locks are hard
constraints of two steps (:func:`lock_timeconst`). While every drive is locked the arms are one
rigid body with the bus: :func:`build_held_model` compiles that scene (the cage test's).

Contact model (issue 14, ``sim.contact_model``; ``benchmarks/bench_grappler.py --lock-study``):
MuJoCo's soft contact is mass-normalised and regularises a contact by ``R = (1 - d) / d * (w1 +
w2)``, with the bodies' inverse weights computed at compile time (``body_invweight0``). A link's
weight sees its own light inertia through its hinges (45-4300 kg^-1 from base to tip on member
s, against 740 for a 1.2 cm rock), not the worm drive that holds it, which is not back-drivable,
locked or driving; the contact time constant was calibrated for the rock on a rigidly held pad
(:func:`contact_timeconst`). The default ``"rigid_pad"`` makes every rock-link contact an
explicit pair whose impedance compensates the link's weight, pair by pair
(:func:`rigid_pad_impedance`): each rock contact regularises as on the scene with the arms fused
with the bus, within 5 % (``tests/grappler/test_grappler_lock_contacts.py``); link-link and
link-bus contacts keep MuJoCo's weights. Study options, on 100 paper contacts against the
default (``--lock-study 100``):

* ``"compiled"`` (MuJoCo's weights; the default until this was measured): no outcome changes,
  peak forces x0.64 [0.56, 0.73] and pressures x0.86 [0.82, 0.91] - softer than calibrated;
* ``"locked_links_as_bus"`` (a link held rigid by locked joints weighs as the bus, switched as
  it locks) and ``"all_links_as_bus"``: the rock's forces as the default's (x1.01, x0.99), but
  the lock torques read 4-6x the holding limit at the median (up to 100x and 2300x, against
  0.91 and 4.9x on the default) while the rock's forces barely change: the over-stiff link-link
  contacts fight the locks, an artefact; the second also crushes 2 rocks at 7.1e5 Pa.

On the default a drive's torque passes its self-locking limit in 46 of those 100 captures
(11 with MuJoCo's weights): the worm then slips (:mod:`ejecta.grappler.drive`, ``SLIP``), which
costs no capture there, but the family's holding torque has little margin for the impacts.

Angles are radians: ``<compiler angle="radian"/>`` is written explicitly because MJCF defaults
to degrees (REFERENCES.md section 6).
"""

from __future__ import annotations

import json
import math
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from ejecta.constants import BENNU
from ejecta.grappler.config import GrappleScenario
from ejecta.grappler.contact import effective_modulus, hertz_impact
from ejecta.seeding import case_rng

#: Default reflected inertia of a worm drive's rotor at the joint [kg m^2] (``drive.armature``).
DRIVE_ARMATURE = 1.0e-4

#: Timestep rule (see :func:`geometric_timestep`): the fastest surface may move at most this
#: fraction of the smallest contact feature (link radius, rock radius) per step. A contact is
#: found at the first overlap, so a body passes through another only if it moves more than
#: both thicknesses (>= two link radii) in one step; one radius per step keeps the largest
#: undetected overlap at half the thinner body's thickness.
STEP_FEATURE_FRACTION = 1.0

#: Timestep rule: bound on kp h^2 / I of the drive position loop (its spring is explicit, its
#: damping implicit in ``implicitfast``): omega h <= 0.71, at least 9 steps a natural period.
SERVO_STABILITY = 0.5

#: Upper bound of the timestep [s].
MAX_TIMESTEP = 0.002

#: Margin of the touch site around the link capsule [m]: contact points lie on the surface, so
#: the sensing volume must enclose it.
TOUCH_MARGIN = 0.0008

#: The mechanical hard stops sit this far beyond the drive's travel [rad], so a drive never
#: pushes a joint into its stop.
HARD_STOP_MARGIN = 0.05


def drive_gains(scenario: GrappleScenario) -> tuple[float, float]:
    """Position-servo gains of each worm drive while its motor runs: (kp [N m/rad], kv [N m s/rad]).

    ``kp`` reaches the stall torque at a tracking error of 0.02 rad; ``kv`` damps the joint
    critically on the drive's reflected inertia ``drive.armature``. The timestep rule keeps the
    explicit position loop inside kp h^2 / I <= :data:`SERVO_STABILITY`.
    """
    kp = scenario.drive.stall_torque / 0.02
    kv = 2.0 * math.sqrt(kp * scenario.drive.armature)
    return kp, kv


def geometric_timestep(scenario: GrappleScenario) -> float:
    """MuJoCo timestep derived from the geometry and the speeds [s].

    Rule (issue 14): the largest step ``h`` that satisfies

    * contact resolution - the fastest surface speed ``v_max`` (drive speed times the arm's
      reach from its joint 0, plus the rock's rim speed ``spin * r`` and its closing and lateral
      speeds) moves at most :data:`STEP_FEATURE_FRACTION` of the smallest contact feature
      (link radius, rock radius) per step: ``h <= min(w/2, D/2) / v_max``;
    * drive stability - ``kp h^2 / armature <=`` :data:`SERVO_STABILITY` for the position loop;
    * contact resolution in time - ``h <= tc / 2`` with ``tc`` from :func:`contact_timeconst`
      (MuJoCo's documented minimum: a time constant of at least two steps);
    * ``h <=`` :data:`MAX_TIMESTEP`;

    rounded down so that the control period ``controller.control_dt`` is a whole number of
    steps. ``sim.timestep`` overrides the step but never the contact or lock parameters: the
    convergence test halves the step, not the physics.
    """
    sc = scenario
    arms = sc.arms
    rock = sc.rock
    reach = arms.n_links * arms.link_length
    v_max = (
        sc.drive.speed * reach
        + rock.spin * 0.5 * rock.diameter
        + abs(rock.rel_speed)
        + rock.lateral_speed
        + 1e-6
    )
    feature = _smallest_feature(sc)
    h_contact = STEP_FEATURE_FRACTION * feature / v_max
    kp, _ = drive_gains(sc)
    h_servo = math.sqrt(SERVO_STABILITY * sc.drive.armature / kp)
    h = min(MAX_TIMESTEP, h_contact, h_servo, 0.5 * contact_timeconst(sc))
    n = math.ceil(sc.controller.control_dt / h - 1e-9)
    return sc.controller.control_dt / n


def _smallest_feature(sc: GrappleScenario) -> float:
    return min(0.5 * sc.arms.link_width, 0.5 * sc.rock.diameter)


def impact_speed(scenario: GrappleScenario) -> float:
    """Normal speed at which a link meets the rock [m/s] (the contact rule's reference).

    A ripple-deploying arm's undeployed remainder translates with the tip of its active link
    (:mod:`ejecta.grappler.controller`), so a link arrives at ``drive.speed * link_length``; the
    rock adds its closing and lateral speeds. Its spin moves its surface tangentially, not
    towards the link, and is left out.
    """
    sc = scenario
    return sc.drive.speed * sc.arms.link_length + abs(sc.rock.rel_speed) + sc.rock.lateral_speed


def contact_timeconst(scenario: GrappleScenario) -> float:
    """Contact ``solref`` time constant [s], from the padded link's Hertz impact on the rock.

    MuJoCo's contact is a linear spring-damper; with damping ratio 1 (critical, as used: the
    foam pad is lossy) its compression after an impact peaks ``tc`` after first contact. The
    rule sets that time to the real one: half the duration of the Hertzian impact
    (:func:`ejecta.grappler.contact.hertz_impact`) of the rock (volume-equivalent sphere) on
    the padded link (``arms.pad_modulus``, ``pad_poisson``; radius of curvature ``w / 2``) at
    :func:`impact_speed` - the usual calibration of a linear contact to Hertz (matching the
    collision time; e.g. Di Renzo & Di Maio 2004, Chem. Eng. Sci. 59, 525). The stiffness
    therefore follows the pad, the rock's mass and size, not the timestep.
    """
    sc = scenario
    mass = sc.rock.density * math.pi / 6.0 * sc.rock.diameter**3
    e_star = effective_modulus(
        sc.arms.pad_modulus, sc.arms.pad_poisson, sc.rock.youngs_modulus, sc.rock.poisson
    )
    duration, _ = hertz_impact(
        mass, 0.5 * sc.arms.link_width, 0.5 * sc.rock.diameter, e_star, impact_speed(sc)
    )
    return 0.5 * duration


def lock_timeconst(scenario: GrappleScenario) -> float:
    """``solref`` time constant of the worm-drive joint locks [s]: two geometric steps.

    The lock is a hard constraint (impedance 0.999: it carries any load with a negligible
    static deflection); its time constant only sets how fast a violation is recovered, and two
    steps is the fastest MuJoCo resolves. Tied to the geometric step, not ``sim.timestep``.
    """
    return 2.0 * geometric_timestep(scenario)


def sim_timestep(scenario: GrappleScenario) -> float:
    """The step the model runs at [s]: ``sim.timestep`` if given, else the geometric one."""
    if scenario.sim.timestep is not None:
        return float(scenario.sim.timestep)
    return geometric_timestep(scenario)


@dataclass
class RockGeometry:
    """The rock as built: shape, vertices (mesh) or semi-axes, mass properties, attitude."""

    shape: str
    semi_axes: np.ndarray  # (3,) [m] (sphere/ellipsoid; bounding for the mesh)
    vertices: np.ndarray | None  # (V,3) [m] in the rock frame (irregular)
    quat_wxyz: np.ndarray  # (4,) initial attitude rock -> bus frame
    z_extent: float  # half-extent along the bus z axis at the initial attitude [m]
    max_radius: float  # largest distance of the surface from the centroid [m]
    volume: float  # [m^3]


@dataclass
class GrapplerModel:
    """A compiled MuJoCo model plus the indices the controller reads and writes."""

    scenario: GrappleScenario
    model: mujoco.MjModel
    rock: RockGeometry
    bus_body: int
    rock_body: int
    rock_geom: int
    link_geoms: np.ndarray  # (n_arms, n_links) geom ids
    link_bodies: np.ndarray  # (n_arms, n_links) body ids
    joint_qpos: np.ndarray  # (n_arms, n_links) qpos addresses
    joint_dof: np.ndarray  # (n_arms, n_links) dof addresses
    drive_act: np.ndarray  # (n_arms, n_links) actuator ids (motor on)
    drive_lock: np.ndarray  # (n_arms, n_links) equality ids (self-locking worm, motor off)
    touch_adr: np.ndarray  # (n_arms, n_links) sensordata addresses
    rock_qpos: int
    rock_dof: int
    bus_qpos: int
    bus_dof: int
    geom_to_link: dict[int, tuple[int, int]] = field(default_factory=dict)
    # the compiled bodies' inverse weights (the controller rewrites the model's for locked links)
    invweight0: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    @property
    def shape(self) -> tuple[int, int]:
        """(n_arms, n_links)."""
        return self.link_geoms.shape

    @property
    def xml(self) -> str:
        """The MJCF text of this scene (:func:`build_mjcf`; compiles to :attr:`model`)."""
        return build_mjcf(self.scenario, self.rock)


def _fmt(values: np.ndarray | list[float] | tuple[float, ...]) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def stowed_height(scenario: GrappleScenario) -> float:
    """Height of the top of the stowed arms above the bus face [m]; the rock's gap is above it."""
    return scenario.arms.link_width + 0.001


def solid_centroid(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Centroid [m] of the solid convex polyhedron with vertices ``points`` ((V, 3)) and
    triangular ``faces`` ((F, 3) vertex indices, any winding), the origin inside it.

    Sums the tetrahedra from the origin to each face, weighted by six times their volumes. The
    arithmetic is a plain loop's - each triple product summed left to right, the running sums
    in face order - so the seeded rocks are bit-identical to the loop it replaces
    (``tests/grappler/test_grappler_model.py``).
    """
    tri = points[faces]
    a, bxd = tri[:, 0], np.cross(tri[:, 1], tri[:, 2])
    v6 = np.abs(a[:, 0] * bxd[:, 0] + a[:, 1] * bxd[:, 1] + a[:, 2] * bxd[:, 2])
    weighted = np.cumsum(v6[:, None] * (tri[:, 0] + tri[:, 1] + tri[:, 2]) / 4.0, axis=0)[-1]
    return weighted / float(np.cumsum(v6)[-1])


def rock_geometry(scenario: GrappleScenario) -> RockGeometry:
    """Shape, size and initial attitude of the rock, reproducible from ``scenario.seed``.

    The irregular rock is the convex hull of 40 points on an ellipsoid with seeded axis ratios in
    [0.6, 1] and 12 % radial roughness, scaled so that its volume-equivalent diameter equals
    ``rock.diameter`` (the size measure used for Bennu particles). The initial attitude is a
    seeded uniform random rotation followed by the requested spin-axis tilt.
    """
    rc = scenario.rock
    rng = case_rng(scenario.seed, 0, 8)  # stream 8: the grappler room's rock stream
    r_eq = 0.5 * rc.diameter
    vertices = None
    if rc.shape == "sphere":
        semi = np.full(3, r_eq)
        volume = 4.0 / 3.0 * math.pi * r_eq**3
        quat = np.array([1.0, 0.0, 0.0, 0.0])
    else:
        if rc.shape == "ellipsoid":
            ratios = np.array([1.0, *rc.axis_ratios])
        else:
            ratios = np.sort(rng.uniform(0.6, 1.0, 2))[::-1]
            ratios = np.array([1.0, *ratios])
        quat_xyzw = Rotation.random(random_state=rng.integers(2**31)).as_quat()
        quat = np.array([quat_xyzw[3], *quat_xyzw[:3]])
        if rc.shape == "ellipsoid":
            scale = r_eq / np.prod(ratios) ** (1.0 / 3.0)
            semi = ratios * scale
            volume = 4.0 / 3.0 * math.pi * float(np.prod(semi))
        else:
            u = rng.normal(size=(40, 3))
            u /= np.linalg.norm(u, axis=1, keepdims=True)
            pts = u * ratios * rng.uniform(0.88, 1.12, size=(40, 1))
            hull = ConvexHull(pts)
            pts = pts[hull.vertices]
            pts -= pts.mean(axis=0)
            hull = ConvexHull(pts)
            # Centroid of the solid hull, so the mesh frame sits at the centre of mass.
            pts -= solid_centroid(pts, hull.simplices)
            scale = r_eq / (3.0 * hull.volume / (4.0 * math.pi)) ** (1.0 / 3.0)
            vertices = pts * scale
            volume = hull.volume * scale**3
            semi = np.abs(vertices).max(axis=0)
    rot = Rotation.from_quat([quat[1], quat[2], quat[3], quat[0]])
    rmat = rot.as_matrix()
    if vertices is not None:
        z_ext = float(np.max(np.abs((vertices @ rmat.T)[:, 2])))
        max_r = float(np.max(np.linalg.norm(vertices, axis=1)))
    else:
        z_ext = float(np.sqrt(np.sum((rmat[2, :] * semi) ** 2)))
        max_r = float(np.max(semi))
    return RockGeometry(rc.shape, semi, vertices, quat, z_ext, max_r, volume)


def _arm_quat(scenario: GrappleScenario, i_arm: int) -> np.ndarray:
    """Orientation (w, x, y, z) of arm ``i_arm``'s base link in the bus frame (its azimuth)."""
    alpha = 2.0 * math.pi * i_arm / scenario.arms.n_arms
    return np.array([math.cos(alpha / 2), 0.0, 0.0, math.sin(alpha / 2)])


def _held_link_quat(q_base: np.ndarray | None, angle: float) -> np.ndarray:
    """A link's orientation in its parent with the hinge (axis -y) turned by the held
    ``angle`` [rad] and fixed; ``q_base`` is the base link's mounting (None for outer links)."""
    turn = np.array([math.cos(0.5 * angle), 0.0, -math.sin(0.5 * angle), 0.0])
    if q_base is None:
        return turn
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, q_base, turn)
    return out


def _arm_xml(scenario: GrappleScenario, i_arm: int, held: np.ndarray | None = None) -> str:
    """Bodies of arm ``i_arm``; with ``held`` (its joint angles [rad]) the joints are rigid."""
    arms = scenario.arms
    alpha = 2.0 * math.pi * i_arm / arms.n_arms
    r_link = 0.5 * arms.link_width
    z0 = r_link + 0.001  # lie just clear of the face when stowed
    base = (arms.base_radius * math.cos(alpha), arms.base_radius * math.sin(alpha), z0)
    quat = _arm_quat(scenario, i_arm)
    length = arms.link_length
    lo, hi = arms.q_min - HARD_STOP_MARGIN, arms.q_max + HARD_STOP_MARGIN
    lines: list[str] = []
    indent = "      "
    for k in range(arms.n_links):
        pos = _fmt(base) if k == 0 else f"{length:.9g} 0 0"
        q_body = quat if k == 0 else None
        if held is not None:
            q_body = _held_link_quat(q_body, float(held[k]))
        q_attr = f' quat="{_fmt(q_body)}"' if q_body is not None else ""
        name = f"a{i_arm}l{k}"
        lines.append(f'{indent * (k + 1)}<body name="{name}" pos="{pos}"{q_attr}>')
        inner = indent * (k + 2)
        if held is None:
            lines.append(
                f'{inner}<joint name="j_{name}" type="hinge" axis="0 -1 0" limited="true" '
                f'range="{lo:.9g} {hi:.9g}" armature="{scenario.drive.armature:.9g}" '
                f'damping="0"/>'
            )
        lines.append(
            f'{inner}<geom name="g_{name}" type="capsule" fromto="0 0 0 {length:.9g} 0 0" '
            f'size="{r_link:.9g}" mass="{arms.link_mass:.9g}" rgba="0.75 0.6 0.2 1"/>'
        )
        if held is None:
            lines.append(
                f'{inner}<site name="s_{name}" type="capsule" fromto="0 0 0 {length:.9g} 0 0" '
                f'size="{r_link + TOUCH_MARGIN:.9g}" rgba="1 0 0 0.15"/>'
            )
    for k in reversed(range(arms.n_links)):
        lines.append(f"{indent * (k + 1)}</body>")
    return "\n".join(lines)


def _rock_position(scenario: GrappleScenario, rock: RockGeometry) -> np.ndarray:
    """The rock's initial centre in the bus frame [m]: its offset, and its gap above the
    stowed arms."""
    rc = scenario.rock
    n_hat = np.array([math.cos(rc.offset_azimuth), math.sin(rc.offset_azimuth), 0.0])
    lift = rock.z_extent + rc.gap + stowed_height(scenario)
    return rc.offset * n_hat + np.array([0.0, 0.0, lift])


def _rock_xml(rock: RockGeometry) -> tuple[str, str]:
    """(asset, geom attributes) of the rock."""
    if rock.shape == "sphere":
        return "", f'type="sphere" size="{rock.semi_axes[0]:.9g}"'
    if rock.shape == "ellipsoid":
        return "", f'type="ellipsoid" size="{_fmt(rock.semi_axes)}"'
    assert rock.vertices is not None
    return (
        f'    <mesh name="rock_mesh" vertex="{_fmt(rock.vertices)}"/>\n',
        'type="mesh" mesh="rock_mesh"',
    )


#: The contacts' impedance (MJCF ``solimp``: d at zero and at full width, width [m], midpoint,
#: power), the scene default's.
CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)


def _rock_pairs_xml(scenario: GrappleScenario) -> str:
    """Contact section of ``sim.contact_model = "rigid_pad"``: one explicit pair of the rock
    with each link (the dynamic rock-link contacts excluded), the scene default's friction,
    time constant and impedance; :func:`rigid_pad_impedance` sets each pair's impedance after
    compiling."""
    sc = scenario
    mu = sc.sim.friction
    solimp = _fmt(CONTACT_SOLIMP)
    lines = []
    for i in range(sc.arms.n_arms):
        for k in range(sc.arms.n_links):
            name = f"a{i}l{k}"
            lines.append(f'    <exclude body1="rock" body2="{name}"/>')
            lines.append(
                f'    <pair name="p_{name}" geom1="g_rock" geom2="g_{name}" condim="4" '
                f'friction="{mu:.9g} {mu:.9g} 0.002 0.0001 0.0001" '
                f'solref="{contact_timeconst(sc):.9g} 1" solimp="{solimp}"/>'
            )
    nl = chr(10)
    return f"  <contact>{nl}{nl.join(lines)}{nl}  </contact>{nl}"


def rigid_pad_impedance(m: mujoco.MjModel, rock_body: int) -> None:
    """Set each rock-link pair's impedance so that MuJoCo's contact regulariser is that of the
    rock on a rigidly held pad (``sim.contact_model = "rigid_pad"``), in place.

    MuJoCo regularises a contact by ``R = (1 - d) / d * (w_rock + w_link)``, the bodies'
    compile-time inverse weights (``body_invweight0``); a link's weight sees its own light
    inertia through its hinges, not the worm drive that holds it (not back-drivable, locked or
    driving), so ``R`` is up to ~7x that of the rigid pad the contact time constant was
    calibrated for (:func:`contact_timeconst`). Each pair's ``d`` (at zero and at full width)
    becomes ``d'`` with ``(1 - d') / d' = (1 - d) / d * w_rock / (w_rock + w_link)``: the same
    ``R`` as the rock on a body of the bus's weight (``w_bus << w_rock``).
    """
    w_rock = float(m.body_invweight0[rock_body, 0])
    d = np.array(CONTACT_SOLIMP[:2])
    for p in range(m.npair):
        bodies = {int(m.geom_bodyid[m.pair_geom1[p]]), int(m.geom_bodyid[m.pair_geom2[p]])}
        (link,) = bodies - {rock_body}
        w_link = float(m.body_invweight0[link, 0])
        x = (1.0 - d) / d * w_rock / (w_rock + w_link)
        m.pair_solimp[p, :2] = 1.0 / (1.0 + x)


def _drive_xml(scenario: GrappleScenario) -> str:
    """Actuator, equality and sensor sections: one servo, one lock, one touch per joint."""
    sc = scenario
    acts, eqs, sensors = [], [], []
    kp, kv = drive_gains(sc)
    tc_lock = lock_timeconst(sc)
    for i in range(sc.arms.n_arms):
        for k in range(sc.arms.n_links):
            name = f"a{i}l{k}"
            # Motor on: torque-limited position servo (limit = stall torque while driving).
            acts.append(
                f'    <position name="m_{name}" joint="j_{name}" kp="{kp:.9g}" kv="{kv:.9g}" '
                f'forcelimited="true" forcerange="{-sc.drive.stall_torque:.9g} '
                f'{sc.drive.stall_torque:.9g}"/>'
            )
            # Motor off: the self-locking worm, a hard joint lock (time constant two steps).
            eqs.append(
                f'    <joint name="lock_{name}" joint1="j_{name}" polycoef="0 0 0 0 0" '
                f'solref="{tc_lock:.9g} 1" solimp="0.999 0.9999 0.001 0.5 2"/>'
            )
            sensors.append(f'    <touch name="t_{name}" site="s_{name}"/>')
    nl = chr(10)
    return (
        f"  <actuator>{nl}{nl.join(acts)}{nl}  </actuator>{nl}"
        f"  <equality>{nl}{nl.join(eqs)}{nl}  </equality>{nl}"
        f"  <sensor>{nl}{nl.join(sensors)}{nl}  </sensor>{nl}"
    )


def build_mjcf(
    scenario: GrappleScenario,
    rock: RockGeometry | None = None,
    held: np.ndarray | None = None,
) -> str:
    """MJCF text of the whole scene.

    Parameters
    ----------
    scenario : GrappleScenario
        Design, rock and physics parameters.
    rock : RockGeometry, optional
        Pre-computed rock geometry (from :func:`rock_geometry`).
    held : (n_arms, n_links) array, optional
        Joint angles [rad] of arms held rigid by their locked worm drives: the joints, drives
        and sensors are left out and the arms fused with the bus (:func:`build_held_model`).

    Returns
    -------
    str
        MJCF with explicit radians, zero (or Bennu surface) gravity and one hinge, one worm-drive
        servo, one lock and one touch sensor per link.
    """
    sc = scenario
    rock = rock if rock is not None else rock_geometry(sc)
    arms = sc.arms
    if sc.sim.gravity == "zero":
        gravity = "0 0 0"
    else:
        # Uniform Bennu surface gravity along -z: a free-flying bus and rock fall together, so it
        # only matters for a bus held in place; offered for completeness (issue option).
        g0 = BENNU.gm / BENNU.radius_vol_eq**2
        gravity = f"0 0 {-g0:.9g}"
    bx, by, bz = (0.5 * s for s in sc.bus.size)
    mu = sc.sim.friction
    if arms.base_radius >= min(bx, by):
        raise ValueError(
            f"arms.base_radius ({arms.base_radius}) must be inside the bus face "
            f"(half-size {min(bx, by)} m)"
        )
    rc = sc.rock
    rock_pos = _rock_position(sc, rock)
    asset, rock_geom = _rock_xml(rock)
    arm_xml = "\n".join(
        _arm_xml(sc, i, None if held is None else held[i]) for i in range(arms.n_arms)
    )
    fuse = ' fusestatic="true"' if held is not None else ""
    tail = _drive_xml(sc) if held is None else ""
    if held is None and sc.sim.contact_model == "rigid_pad":
        tail = _rock_pairs_xml(sc) + tail
    return f"""<mujoco model="ejecta_grappler">
  <compiler angle="radian" autolimits="true" inertiafromgeom="true"{fuse}/>
  <option timestep="{sim_timestep(sc):.9g}" gravity="{gravity}" integrator="implicitfast"
          cone="elliptic" impratio="1"/>
  <default>
    <geom contype="1" conaffinity="1" condim="4" friction="{mu:.9g} 0.002 0.0001"
          solref="{contact_timeconst(sc):.9g} 1" solimp="{_fmt(CONTACT_SOLIMP[:3])}"/>
  </default>
  <asset>
{asset}  </asset>
  <worldbody>
    <body name="bus" pos="0 0 0">
      <freejoint name="bus_free"/>
      <geom name="g_bus" type="box" pos="0 0 {-bz:.9g}" size="{bx:.9g} {by:.9g} {bz:.9g}"
            mass="{sc.bus.mass:.9g}" rgba="0.3 0.35 0.45 1"/>
{arm_xml}
    </body>
    <body name="rock" pos="{_fmt(rock_pos)}" quat="{_fmt(rock.quat_wxyz)}">
      <freejoint name="rock_free"/>
      <geom name="g_rock" {rock_geom} density="{rc.density:.9g}" rgba="0.45 0.4 0.35 1"/>
    </body>
  </worldbody>
{tail}</mujoco>
"""


def _r9(value: float) -> float:
    """``value`` as the MJCF text carries it (9 significant digits, :func:`_fmt`): a scene set
    from a template compiles to the model the text compiles to, bit for bit."""
    return float(f"{float(value):.9g}")


@dataclass
class _Template:
    """A parsed scene of one design (and rock shape, held or not); the indices of its compiled
    model, filled at the first compile (the same for every case: the structure is the same)."""

    spec: mujoco.MjSpec
    indices: dict[str, Any] = field(default_factory=dict)


#: Parsed scenes by :func:`_template_key` (least recently used dropped beyond the size).
_TEMPLATES: OrderedDict[tuple[str, bool], _Template] = OrderedDict()
_TEMPLATES_SIZE = 32
_TEMPLATES_LOCK = threading.Lock()


def _template_key(scenario: GrappleScenario, held: bool) -> tuple[str, bool]:
    """What fixes a scene's structure and design values: everything but the case (the rock
    other than its shape, the seed, the controller, the step), which :func:`_set_case` sets."""
    data = scenario.model_dump(mode="json")
    shape = data.pop("rock")["shape"]
    del data["seed"], data["controller"], data["sim"]["timestep"]
    data["rock_shape"] = shape
    return json.dumps(data, sort_keys=True), held


def _set_case(
    spec: mujoco.MjSpec, sc: GrappleScenario, rock: RockGeometry, held: np.ndarray | None
) -> None:
    """Write the case's values into a copy of its scene's template, as :func:`build_mjcf`
    writes them (rounded as the text is): the step, the contact and lock time constants, the
    rock's shape, place, attitude and density, and the held joint angles."""
    spec.option.timestep = _r9(sim_timestep(sc))
    solref = [_r9(contact_timeconst(sc)), 1.0]
    for g in spec.geoms:  # every geom takes the scene default's solref
        g.solref = solref
    body = spec.body("rock")
    body.pos = [_r9(x) for x in _rock_position(sc, rock)]
    body.quat = [_r9(x) for x in rock.quat_wxyz]
    geom = spec.geom("g_rock")
    geom.density = _r9(sc.rock.density)
    if rock.shape == "sphere":
        geom.size = [_r9(rock.semi_axes[0]), 0.0, 0.0]
    elif rock.shape == "ellipsoid":
        geom.size = [_r9(x) for x in rock.semi_axes]
    else:
        assert rock.vertices is not None
        spec.mesh("rock_mesh").uservert = [_r9(x) for x in np.ravel(rock.vertices)]
    if held is None:
        lock = [_r9(lock_timeconst(sc)), 1.0]
        for e in spec.equalities:
            e.solref = lock
        for p in spec.pairs:  # sim.contact_model = "rigid_pad"
            p.solref = solref
        return
    for i in range(sc.arms.n_arms):
        q_base: np.ndarray | None = _arm_quat(sc, i)
        for k in range(sc.arms.n_links):
            q = _held_link_quat(q_base, float(held[i, k]))
            spec.body(f"a{i}l{k}").quat = [_r9(x) for x in q]
            q_base = None


def _compile_scene(
    sc: GrappleScenario, rock: RockGeometry, held: np.ndarray | None = None
) -> tuple[mujoco.MjModel, _Template]:
    """The compiled scene of :func:`build_mjcf` (the same model, bit for bit), from a copy of
    its design's parsed template with the case's values set: parsing and writing the text
    were ~1.3 ms of each of a capture's two scenes (issue 14, item 5)."""
    key = _template_key(sc, held is not None)
    with _TEMPLATES_LOCK:
        tpl = _TEMPLATES.get(key)
        if tpl is not None:
            _TEMPLATES.move_to_end(key)
    if tpl is None:
        tpl = _Template(mujoco.MjSpec.from_string(build_mjcf(sc, rock, held)))
        with _TEMPLATES_LOCK:
            _TEMPLATES[key] = tpl
            while len(_TEMPLATES) > _TEMPLATES_SIZE:
                _TEMPLATES.popitem(last=False)
    with _TEMPLATES_LOCK:  # a spec is not to be copied while another thread copies it
        spec = tpl.spec.copy()
    _set_case(spec, sc, rock, held)
    return spec.compile(), tpl


@dataclass
class HeldModel:
    """The scene with every arm rigid at its held joint angles (fused with the bus)."""

    model: mujoco.MjModel
    bus_body: int
    rock_body: int
    bus_qpos: int
    bus_dof: int
    rock_qpos: int
    rock_dof: int


def build_held_model(gm: GrapplerModel, joint_angles: np.ndarray) -> HeldModel:
    """Compile the scene with the arms rigid at ``joint_angles`` [rad] ((n_arms, n_links)).

    A locked worm drive is not back-drivable: while every drive is off, the arms move as one
    rigid body with the bus. This model has only the two free bodies (12 DOF instead of
    12 + one per joint, no joint locks, no link-link contacts, which would be internal forces
    of the rigid body), the same geometry, masses and contact parameters: the cage test
    (:func:`ejecta.grappler.capture.cage_test`) runs on it, ~2-4x faster a step.
    """
    q = np.asarray(joint_angles, float).reshape(gm.shape)
    m, tpl = _compile_scene(gm.scenario, gm.rock, held=q)
    if not tpl.indices:
        tpl.indices = _free_body_indices(m)
    return HeldModel(model=m, **tpl.indices)


def _free_body_indices(m: mujoco.MjModel) -> dict[str, int]:
    """The bus's and the rock's body ids and free-joint addresses in a compiled scene."""
    obj = mujoco.mjtObj
    bus_j = mujoco.mj_name2id(m, obj.mjOBJ_JOINT, "bus_free")
    rock_j = mujoco.mj_name2id(m, obj.mjOBJ_JOINT, "rock_free")
    return {
        "bus_body": mujoco.mj_name2id(m, obj.mjOBJ_BODY, "bus"),
        "rock_body": mujoco.mj_name2id(m, obj.mjOBJ_BODY, "rock"),
        "bus_qpos": int(m.jnt_qposadr[bus_j]),
        "bus_dof": int(m.jnt_dofadr[bus_j]),
        "rock_qpos": int(m.jnt_qposadr[rock_j]),
        "rock_dof": int(m.jnt_dofadr[rock_j]),
    }


def held_data(hm: HeldModel, gm: GrapplerModel, d: mujoco.MjData) -> mujoco.MjData:
    """MjData of ``hm`` with the bus and rock states of the full scene's ``d`` (time included)."""
    out = mujoco.MjData(hm.model)
    for dst, src, n in (
        (hm.bus_qpos, gm.bus_qpos, 7),
        (hm.rock_qpos, gm.rock_qpos, 7),
    ):
        out.qpos[dst : dst + n] = d.qpos[src : src + n]
    for dst, src in ((hm.bus_dof, gm.bus_dof), (hm.rock_dof, gm.rock_dof)):
        out.qvel[dst : dst + 6] = d.qvel[src : src + 6]
    out.time = d.time
    mujoco.mj_forward(hm.model, out)
    return out


def build_model(scenario: GrappleScenario) -> GrapplerModel:
    """Compile the scene and collect the controller's indices.

    Parameters
    ----------
    scenario : GrappleScenario

    Returns
    -------
    GrapplerModel
    """
    rock = rock_geometry(scenario)
    m, tpl = _compile_scene(scenario, rock)
    if not tpl.indices:
        tpl.indices = _scene_indices(m, scenario)
    ix = tpl.indices
    gm = GrapplerModel(
        scenario=scenario,
        model=m,
        rock=rock,
        **{k: v.copy() if isinstance(v, np.ndarray | dict) else v for k, v in ix.items()},
        invweight0=m.body_invweight0.copy(),
    )
    if m.npair:
        rigid_pad_impedance(m, gm.rock_body)
    if scenario.sim.contact_model == "all_links_as_bus":  # for the whole capture
        m.body_invweight0[gm.link_bodies.ravel()] = m.body_invweight0[gm.bus_body]
    return gm


def _scene_indices(m: mujoco.MjModel, scenario: GrappleScenario) -> dict[str, Any]:
    """The controller's indices into a compiled scene (:class:`GrapplerModel`'s fields)."""
    na, nl = scenario.arms.n_arms, scenario.arms.n_links
    shape = (na, nl)
    link_geoms = np.zeros(shape, dtype=np.int64)
    link_bodies = np.zeros(shape, dtype=np.int64)
    joint_qpos = np.zeros(shape, dtype=np.int64)
    joint_dof = np.zeros(shape, dtype=np.int64)
    drive_act = np.zeros(shape, dtype=np.int64)
    drive_lock = np.zeros(shape, dtype=np.int64)
    touch_adr = np.zeros(shape, dtype=np.int64)
    g2l: dict[int, tuple[int, int]] = {}
    obj = mujoco.mjtObj
    for i in range(na):
        for k in range(nl):
            name = f"a{i}l{k}"
            gid = mujoco.mj_name2id(m, obj.mjOBJ_GEOM, f"g_{name}")
            jid = mujoco.mj_name2id(m, obj.mjOBJ_JOINT, f"j_{name}")
            link_geoms[i, k] = gid
            link_bodies[i, k] = mujoco.mj_name2id(m, obj.mjOBJ_BODY, name)
            joint_qpos[i, k] = m.jnt_qposadr[jid]
            joint_dof[i, k] = m.jnt_dofadr[jid]
            drive_act[i, k] = mujoco.mj_name2id(m, obj.mjOBJ_ACTUATOR, f"m_{name}")
            drive_lock[i, k] = mujoco.mj_name2id(m, obj.mjOBJ_EQUALITY, f"lock_{name}")
            sid = mujoco.mj_name2id(m, obj.mjOBJ_SENSOR, f"t_{name}")
            touch_adr[i, k] = m.sensor_adr[sid]
            g2l[int(gid)] = (i, k)
    return dict(
        **_free_body_indices(m),
        rock_geom=mujoco.mj_name2id(m, obj.mjOBJ_GEOM, "g_rock"),
        link_geoms=link_geoms,
        link_bodies=link_bodies,
        joint_qpos=joint_qpos,
        joint_dof=joint_dof,
        drive_act=drive_act,
        drive_lock=drive_lock,
        touch_adr=touch_adr,
        geom_to_link=g2l,
    )


def initial_data(gm: GrapplerModel) -> mujoco.MjData:
    """MjData at the start of deployment: arms stowed, rock moving and spinning (bus frame).

    The rock's velocity is ``-rel_speed`` along z plus ``lateral_speed`` towards the axis
    (negative offset direction); its angular velocity is ``spin`` about the approach axis tilted
    by ``spin_tilt`` towards the offset azimuth's perpendicular. Free-joint angular velocities in
    MuJoCo are in the body's local frame, so the world vector is rotated into it.
    """
    m = gm.model
    d = mujoco.MjData(m)
    rc = gm.scenario.rock
    n_hat = np.array([math.cos(rc.offset_azimuth), math.sin(rc.offset_azimuth), 0.0])
    v = np.array([0.0, 0.0, -rc.rel_speed]) - rc.lateral_speed * n_hat
    t_hat = np.array([-n_hat[1], n_hat[0], 0.0])
    axis = math.cos(rc.spin_tilt) * np.array([0.0, 0.0, 1.0]) + math.sin(rc.spin_tilt) * t_hat
    w_world = rc.spin * axis
    q = gm.rock.quat_wxyz
    rmat = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    d.qvel[gm.rock_dof : gm.rock_dof + 3] = v
    d.qvel[gm.rock_dof + 3 : gm.rock_dof + 6] = rmat.T @ w_world
    mujoco.mj_forward(m, d)
    return d
