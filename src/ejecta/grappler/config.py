"""Scenario models of the grappler room (``[grapple]`` tables of ``scenarios/grapple_*.toml``).

Every physical parameter of the capture simulation lives here with its unit and allowed range,
so the MJCF builder (:mod:`ejecta.grappler.model`), the controller and the CLI agree on one
validated source. Values are SI (m, kg, s, rad, N, N m).

Defaults describe a nanospacecraft-scale design: a 4 kg bus with a 10 cm front face carrying
grappling arms of identical links driven by miniature worm drives (paper, "Generic Capture
Mechanism"); they are the reference design (= family member ``xl``) that the shipped family
of :mod:`ejecta.grappler.designs` scales down for smaller rocks. Rock densities span
1,200-2,000 kg/m^3 and sizes 1-10 cm as in the issue (Bennu
particle sizes of 1-10 cm: Lauretta et al. 2019, Science 366, eaay3544).
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from ejecta.config import StrictModel


class ArmConfig(StrictModel):
    """Grappling arms: ``n_arms`` identical chains of ``n_links`` links on the bus front face.

    Each link is a capsule of length ``link_length`` and diameter ``link_width``; its joint is a
    single-axis hinge whose axis is tangential to the ring of arm bases, so every arm curls in
    its own radial plane towards the approach axis.
    """

    n_arms: int = Field(6, ge=2, le=8, description="number of arms")
    n_links: int = Field(6, ge=2, le=12, description="links per arm")
    link_length: float = Field(0.025, ge=0.002, le=0.1, description="link length [m]")
    link_width: float = Field(0.006, ge=0.0005, le=0.03, description="link (capsule) diameter [m]")
    link_mass: float = Field(0.005, gt=0.0, le=0.2, description="mass of one link [kg]")
    base_radius: float = Field(0.04, gt=0.0, le=0.2, description="radius of the arm-base ring [m]")
    q_min: float = Field(-1.2, ge=-math.pi, le=0.0, description="lower joint limit [rad]")
    q_max: float = Field(1.4, gt=0.0, le=math.pi, description="upper joint limit [rad]")
    pad_modulus: float = Field(
        0.5e6,
        gt=1e4,
        le=1e11,
        description="Young's modulus of the links' contact pad [Pa] (soft silicone foam, "
        "assumption)",
    )
    pad_poisson: float = Field(0.45, ge=0.0, lt=0.5, description="pad Poisson ratio [-]")

    @model_validator(mode="after")
    def _check_geometry(self) -> ArmConfig:
        if self.link_width >= 0.5 * self.link_length:
            raise ValueError(
                f"arms.link_width ({self.link_width}) must be below half the arms.link_length "
                f"({self.link_length})"
            )
        # Links colliding at rest: neighbouring arms' first links (radial, from the ring) must
        # clear each other where they start, with 20 % of a link width to spare.
        spacing = 2.0 * self.base_radius * math.sin(math.pi / self.n_arms)
        if spacing < 1.2 * self.link_width:
            raise ValueError(
                f"arms.base_radius ({self.base_radius} m) too small for arms.n_arms "
                f"({self.n_arms}) of arms.link_width {self.link_width} m: neighbouring stowed "
                f"arms collide at rest (base spacing {spacing:.4g} m < 1.2 link widths)"
            )
        # Arms too short to reach the axis: after the first link stands up, the others must
        # span the ring radius to bring the tip over the approach axis.
        reach = (self.n_links - 1) * self.link_length
        if reach < self.base_radius:
            raise ValueError(
                f"arms too short to reach the axis: (arms.n_links - 1) * arms.link_length = "
                f"{reach:.4g} m < arms.base_radius = {self.base_radius} m"
            )
        # The joints together must turn an arm from lying outwards (0) to pointing inwards (pi).
        if self.n_links * self.q_max < math.pi:
            raise ValueError(
                f"arms.q_max ({self.q_max} rad) x arms.n_links ({self.n_links}) < pi: the arm "
                f"cannot curl over the rock"
            )
        return self


class DriveConfig(StrictModel):
    """Miniature worm drive of each joint (non-back-drivable).

    The drive moves its joint at ``speed`` while the torque it must deliver stays below
    ``stall_torque``; above that it stalls (stops where it is). A stopped drive holds its angle
    whatever the load up to ``holding_torque`` (self-locking worm); beyond that it slips.
    """

    speed: float = Field(1.5, gt=0.0, le=20.0, description="joint drive speed [rad/s]")
    accel: float = Field(20.0, gt=0.0, le=1e4, description="drive spin-up rate [rad/s^2]")
    stall_torque: float = Field(0.03, gt=0.0, le=5.0, description="stall torque [N m]")
    holding_torque: float = Field(1.0, gt=0.0, le=50.0, description="self-locking limit [N m]")
    grip_torque: float = Field(0.01, gt=0.0, le=5.0, description="closing preload torque [N m]")
    efficiency: float = Field(0.4, gt=0.0, le=1.0, description="worm gear efficiency [-]")
    armature: float = Field(
        1.0e-4,
        gt=0.0,
        le=1e-2,
        description="reflected rotor inertia N^2 I_rotor at the joint [kg m^2] (worm ratio N ~ "
        "100 on a ~1e-8 kg m^2 micro-motor rotor for the 2.5 cm links; scale with the motor)",
    )

    @model_validator(mode="after")
    def _check_torques(self) -> DriveConfig:
        if self.grip_torque > self.stall_torque:
            raise ValueError(
                f"grip_torque ({self.grip_torque}) must not exceed stall_torque "
                f"({self.stall_torque})"
            )
        if self.holding_torque < self.stall_torque:
            raise ValueError(
                f"holding_torque ({self.holding_torque}) must be >= stall_torque "
                f"({self.stall_torque}): a worm drive holds more than it can drive"
            )
        return self


class BusConfig(StrictModel):
    """Spacecraft bus: a box whose +z face carries the arms; free-floating (6 DOF)."""

    mass: float = Field(4.0, gt=0.1, le=500.0, description="bus mass [kg]")
    size: tuple[float, float, float] = Field(
        (0.1, 0.1, 0.1), description="full box dimensions x, y, z [m]"
    )

    @model_validator(mode="after")
    def _check_size(self) -> BusConfig:
        if any(s <= 0.0 or s > 5.0 for s in self.size):
            raise ValueError(f"bus size must be in (0, 5] m per axis, got {self.size}")
        return self


class RockConfig(StrictModel):
    """The rock to capture and its state relative to the bus at the start of deployment.

    ``diameter`` is the volume-equivalent diameter. ``offset`` is the lateral distance of the
    rock's centre from the grappler axis, ``rel_speed`` the closing speed along the axis
    (positive towards the bus), ``spin`` its rotation rate relative to the bus about an axis
    tilted by ``spin_tilt`` from the approach axis.
    """

    shape: Literal["sphere", "ellipsoid", "irregular"] = "irregular"
    diameter: float = Field(0.05, ge=0.005, le=0.15, description="volume-equivalent diameter [m]")
    density: float = Field(1500.0, ge=500.0, le=4000.0, description="bulk density [kg/m^3]")
    axis_ratios: tuple[float, float] = Field(
        (0.85, 0.7), description="b/a and c/a of the ellipsoid (ellipsoid shape) [-]"
    )
    offset: float = Field(0.0, ge=0.0, le=0.5, description="lateral offset from the axis [m]")
    offset_azimuth: float = Field(
        0.0, ge=-2 * math.pi, le=2 * math.pi, description="azimuth of the offset [rad]"
    )
    rel_speed: float = Field(0.0, ge=-0.2, le=0.5, description="closing speed [m/s]")
    lateral_speed: float = Field(0.0, ge=0.0, le=0.2, description="lateral drift speed [m/s]")
    spin: float = Field(1.0, ge=0.0, le=20.0, description="spin rate relative to the bus [rad/s]")
    spin_tilt: float = Field(0.0, ge=0.0, le=math.pi / 2, description="spin-axis tilt [rad]")
    gap: float = Field(
        0.005, ge=0.0, le=0.2, description="gap between rock and stowed arms at deployment [m]"
    )
    strength: float = Field(
        0.44e6,
        gt=0.0,
        le=1e9,
        description="crush limit on the peak contact pressure [Pa]: lower tensile strength of "
        "Bennu's weaker boulder type, Rozitis et al. 2020 Sci. Adv. 6 eabc3699",
    )
    youngs_modulus: float = Field(
        1.0e9, gt=1e5, le=1e12, description="rock Young's modulus [Pa] (assumption)"
    )
    poisson: float = Field(0.25, ge=0.0, lt=0.5, description="rock Poisson ratio [-]")

    @model_validator(mode="after")
    def _check_ratios(self) -> RockConfig:
        b, c = self.axis_ratios
        if not (0.3 <= c <= b <= 1.0):
            raise ValueError(f"axis_ratios must satisfy 0.3 <= c/a <= b/a <= 1, got {(b, c)}")
        return self


class ControllerConfig(StrictModel):
    """Capture state machine settings (see :mod:`ejecta.grappler.controller`)."""

    strategy: Literal["ripple", "sequential", "naive"] = "ripple"
    contact_threshold: float = Field(
        0.005, gt=0.0, le=10.0, description="touch level that counts as contact [N]"
    )
    control_dt: float = Field(
        0.004, gt=0.0, le=0.05, description="controller period [s] (250 Hz by default)"
    )
    close_angle: float = Field(
        0.15, ge=0.0, le=3.0, description="max extra closing rotation per joint [rad]"
    )
    close_time: float = Field(0.6, ge=0.0, le=10.0, description="closing phase length [s]")
    hold_time: float = Field(0.5, ge=0.0, le=20.0, description="hold (damping) phase [s]")
    hold_time_max: float = Field(
        1.5,
        ge=0.0,
        le=60.0,
        description="longest hold [s]: after hold_time the hold goes on until the rock is "
        "quiet (rate and speed below damp_margin x their tolerances), at most this long",
    )
    damp_margin: float = Field(
        0.5,
        gt=0.0,
        le=1.0,
        description="fraction of rate_tolerance and speed_tolerance that ends the hold early "
        "[-] (a margin below the success test's tolerances, not a knife edge)",
    )
    rate_tolerance: float = Field(
        0.3, gt=0.0, le=10.0, description="relative rate counted as damped [rad/s]"
    )
    speed_tolerance: float = Field(
        0.01, gt=0.0, le=1.0, description="relative speed counted as damped [m/s]"
    )
    pull_accel: float = Field(
        9.0, gt=0.0, le=50.0, description="cage-test pull, as acceleration of the rock [m/s^2]"
    )
    pull_time: float = Field(0.15, gt=0.0, le=5.0, description="cage-test pull duration [s]")
    cage_tolerance: float = Field(
        1.0, gt=0.0, le=2.0, description="allowed pull displacement, in rock radii [-]"
    )
    t_max: float = Field(30.0, gt=0.0, le=600.0, description="deployment time limit [s]")

    @model_validator(mode="after")
    def _check_hold(self) -> ControllerConfig:
        if self.hold_time_max < self.hold_time:
            raise ValueError(
                f"controller.hold_time_max ({self.hold_time_max}) must be >= "
                f"controller.hold_time ({self.hold_time})"
            )
        return self


class SimConfig(StrictModel):
    """Physics settings."""

    timestep: float | None = Field(
        None,
        gt=0.0,
        le=0.01,
        description="MuJoCo time step [s]; None: derived from the geometry "
        "(ejecta.grappler.model.geometric_timestep)",
    )
    gravity: Literal["zero", "bennu"] = "zero"
    friction: float = Field(0.6, ge=0.0, le=2.0, description="sliding friction coefficient [-]")
    contact_model: Literal["rigid_pad", "compiled", "locked_links_as_bus", "all_links_as_bus"] = (
        Field(
            "rigid_pad",
            description="how MuJoCo regularises the links' contacts (ejecta.grappler.model, "
            "'Contact model'): 'rigid_pad', explicit rock-link pairs whose impedance makes the "
            "regulariser that of the rock on a rigidly held pad, the calibration of the contact "
            "time constant (a worm drive is not back-drivable); study options: 'compiled', "
            "MuJoCo's compile-time weights (a link's own light inertia); "
            "'locked_links_as_bus', a link held rigid by locked joints weighs as the bus, "
            "switched as it locks; 'all_links_as_bus', every link weighs as the bus",
        )
    )


class GrappleScenario(StrictModel):
    """One capture: design, rock, controller and physics. Root seed drives rock shape/attitude."""

    seed: int = Field(0, ge=0)
    arms: ArmConfig = ArmConfig()
    drive: DriveConfig = DriveConfig()
    bus: BusConfig = BusConfig()
    rock: RockConfig = RockConfig()
    controller: ControllerConfig = ControllerConfig()
    sim: SimConfig = SimConfig()


class EnvelopeConfig(StrictModel):
    """A capture-envelope sweep: a grid of rock states times design variants."""

    base: GrappleScenario = GrappleScenario()
    offsets: list[float] = Field(default_factory=lambda: [0.0, 0.01, 0.02, 0.03, 0.04])
    rel_speeds: list[float] = Field(default_factory=lambda: [0.0])
    spins: list[float] = Field(default_factory=lambda: [0.5, 2.0, 5.0])
    diameters: list[float] = Field(default_factory=lambda: [0.05])
    tilts: list[float] = Field(default_factory=lambda: [0.0])
    shapes: list[Literal["sphere", "ellipsoid", "irregular"]] = Field(
        default_factory=lambda: ["irregular"]
    )
    n_arms: list[int] = Field(default_factory=lambda: [6])
    n_links: list[int] = Field(default_factory=lambda: [6])
    speeds: list[float] = Field(default_factory=lambda: [1.5])
    strategies: list[Literal["ripple", "sequential", "naive"]] = Field(
        default_factory=lambda: ["ripple"]
    )
    repeats: int = Field(1, ge=1, le=100, description="seeded repeats per grid point")


#: Mass of one joint's worm drive [kg] (assumption: a 6 mm-class micro gearmotor with a worm
#: stage, ~2.5 g, e.g. the 6 mm planetary micro-motors sold for micro-robotics).
DRIVE_MASS_KG = 0.0025


def legacy_design_mass(design: dict) -> float:
    """Grappler mass [kg] of a pre-issue-14 envelope's design dict: links (5 g each, the old
    default) plus one :data:`DRIVE_MASS_KG` drive per joint."""
    n = int(design.get("n_arms", 6)) * int(design.get("n_links", 6))
    return n * (0.005 + DRIVE_MASS_KG)
