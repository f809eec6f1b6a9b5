"""The shipped grappler design family and the rule that picks one for a rock.

Issue 14: one design cannot close on every Bennu particle from 5 mm to 10 cm. Measured with the
link-by-link (ripple) controller, a design of arm-base ring radius ``R`` captures a rock of
radius ``r`` reliably for ``r / R`` between about 0.65 and 1.3-1.5: a smaller rock settles
inside the ring under the arms' first links, a larger one is pushed off before the arms wrap it.
The family therefore holds five geometrically similar designs whose ranges tile 5 mm - 10 cm;
each daughter craft carries one and the scheduler sends the daughter whose design covers the
*estimated* particle size (:func:`default_design_for`).

Every member is the reference design (6 arms x 6 links of 2.5 cm on a 4 cm ring, worm drives of
0.03 N m stall torque at 1.5 rad/s: the issue-8 design) scaled by a factor ``s`` with these laws
(stated, not tuned per member):

* lengths (links, width, ring, trigger gap) ``~ s``;
* link mass ``~ s^3`` (same material); reflected drive inertia ``~ s^5`` (``m L^2``);
* drive torques (stall, grip, self-locking limit) ``~ s^4`` (inertial loads ``m L a`` with
  ``a ~ L / t^2``, and times ``~ s`` below);
* drive speed ``~ 1 / s`` and spin-up rate ``~ 1 / s^2``: the closing speed at contact
  (~5 mm/s, the terminal phase's) does not scale, so a smaller arm must close proportionally
  faster to wrap the rock before it settles on the face;
* touch threshold ``~ s^3`` (the force scale of the smaller chain);
* closing (preload) phase ``~ s`` (the drives are ``1/s`` faster), at least 0.1 s.

Grappler mass (for the envelope metadata and the design search): links, one worm drive per
joint of ``max(0.3 g, 2.5 g x (stall / 0.03 N m)^0.75)`` (an assumption: micro gear motors'
mass grows about as torque^0.75 and bottoms out near 0.3 g), and the arm-base ring
``10 g x (R / 4 cm)^2``.

Stowage and face constraint (:mod:`ejecta.grappler.stowage`, :meth:`Design.stowage`): for
launch and cruise every member folds its arms ahead of the face (the most compact fold within
the joint travel, checked collision-free on the MuJoCo model) and opens them to the capture
pose (all joints 0) at drive speed. Limits: footprint radius <= 0.05 m (the 10 cm face),
stowed height <= 0.10 m (one 1U slot ahead of the bus), grappler mass <= 25 % of the mission's
1.0 kg daughter bus (0.25 kg), deploy time <= 10 s (1/30 of the 300 s terminal phase).
Measured (``tests/grappler/test_grappler_stowage.py``):

====  =====  ===========  ==========  ========  ========  ==================================
name  scale  footprint    height      mass      deploy    fits
====  =====  ===========  ==========  ========  ========  ==================================
xs    0.095  18.3 mm      1.6 mm      11.0 g    0 s       yes (stows flat)
s     0.188  36.2 mm      2.1 mm      12.3 g    0 s       yes (stows flat)
m     0.375  49.8 mm      13.5 mm     21.7 g    0.38 s    yes
l     0.75   49.5 mm      31.8 mm     119.5 g   3.39 s    yes
xl    1.0    49.7 mm      59.6 mm     280.0 g   4.52 s    no: mass 0.280 kg > 0.25 kg; flies
                                                          only on a bus of >= 1.12 kg
====  =====  ===========  ==========  ========  ========  ==================================

The capture-relevant parameters of the members are unchanged by the stowage: the capture
simulation starts from the open pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ejecta.grappler.config import GrappleScenario

if TYPE_CHECKING:
    from ejecta.grappler.stowage import StowageReport

#: The reference (issue-8) design at scale 1, as dotted scenario overrides.
REFERENCE: dict[str, float | int] = {
    "arms.n_arms": 6,
    "arms.n_links": 6,
    "arms.link_length": 0.025,
    "arms.link_width": 0.006,
    "arms.link_mass": 0.005,
    "arms.base_radius": 0.04,
    "drive.stall_torque": 0.03,
    "drive.grip_torque": 0.01,
    "drive.holding_torque": 1.0,
    "drive.armature": 1.0e-4,
    "drive.speed": 1.5,
    "drive.accel": 20.0,
    "controller.contact_threshold": 0.005,
    "rock.gap": 0.005,
    "controller.close_time": 0.6,
}

#: Scaling exponent of each parameter with the design scale ``s``.
SCALING: dict[str, float] = {
    "arms.link_length": 1.0,
    "arms.link_width": 1.0,
    "arms.link_mass": 3.0,
    "arms.base_radius": 1.0,
    "drive.stall_torque": 4.0,
    "drive.grip_torque": 4.0,
    "drive.holding_torque": 4.0,
    "drive.armature": 5.0,
    "drive.speed": -1.0,
    "drive.accel": -2.0,
    "controller.contact_threshold": 3.0,
    "rock.gap": 1.0,
    "controller.close_time": 1.0,
}

#: Lower bounds applied after scaling.
FLOORS: dict[str, float] = {"controller.close_time": 0.1}


@dataclass(frozen=True)
class Design:
    """One member of the family: a name, its scale and the rock diameters it is sent for [m]."""

    name: str
    scale: float
    d_min: float
    d_max: float
    n_arms: int = 6
    n_links: int = 6

    def overrides(self) -> dict[str, Any]:
        """Dotted scenario overrides of this design (see :func:`scaled_overrides`)."""
        return scaled_overrides(self.scale, n_arms=self.n_arms, n_links=self.n_links)

    def mass_kg(self) -> float:
        """Grappler mass [kg] (module docstring's mass model)."""
        return design_mass(self.overrides())

    def stowage(self, *, bus_mass_kg: float | None = None) -> StowageReport:
        """Stowed footprint, height, deploy time, mass and the face limits of this member.

        Parameters
        ----------
        bus_mass_kg : float, optional
            Bus the member flies on [kg] (default the mission's 1 kg daughter,
            :data:`ejecta.grappler.stowage.BUS_MASS_KG`).

        Returns
        -------
        StowageReport
            See :func:`ejecta.grappler.stowage.stowage_report`.
        """
        from ejecta.grappler.stowage import BUS_MASS_KG, stowage_report

        return stowage_report(self, bus_mass_kg=BUS_MASS_KG if bus_mass_kg is None else bus_mass_kg)

    def as_dict(self) -> dict[str, Any]:
        """Name, scale, range, mass and parameters (for metadata)."""
        return {
            "name": self.name,
            "scale": self.scale,
            "d_min_m": self.d_min,
            "d_max_m": self.d_max,
            "mass_kg": self.mass_kg(),
            "parameters": self.overrides(),
        }


def scaled_overrides(scale: float, *, n_arms: int = 6, n_links: int = 6) -> dict[str, Any]:
    """The reference design scaled by ``scale`` (laws in the module docstring).

    Parameters
    ----------
    scale : float
        Geometric scale factor relative to the 4 cm-ring reference (> 0).
    n_arms, n_links : int
        Arm count and links per arm (not scaled).
    """
    if not (scale > 0.0 and math.isfinite(scale)):
        raise ValueError(f"design scale must be positive and finite, got {scale}")
    out: dict[str, Any] = {}
    for key, ref in REFERENCE.items():
        out[key] = float(ref) * scale ** SCALING[key] if key in SCALING else ref
        if key in FLOORS:
            out[key] = max(out[key], FLOORS[key])
    out["arms.n_arms"] = int(n_arms)
    out["arms.n_links"] = int(n_links)
    return out


def drive_mass(stall_torque: float) -> float:
    """Mass of one worm drive [kg] for a stall torque [N m] (assumed law, module docstring)."""
    return max(0.0003, 0.0025 * (stall_torque / 0.03) ** 0.75)


def design_mass(overrides: dict[str, Any]) -> float:
    """Grappler mass [kg] of a design given as dotted overrides on the defaults."""
    sc = GrappleScenario()
    get = {
        "arms.n_arms": sc.arms.n_arms,
        "arms.n_links": sc.arms.n_links,
        "arms.link_mass": sc.arms.link_mass,
        "arms.base_radius": sc.arms.base_radius,
        "drive.stall_torque": sc.drive.stall_torque,
    }
    get.update({k: v for k, v in overrides.items() if k in get})
    n = int(get["arms.n_arms"]) * int(get["arms.n_links"])
    ring = 0.010 * (float(get["arms.base_radius"]) / 0.04) ** 2
    return n * (float(get["arms.link_mass"]) + drive_mass(float(get["drive.stall_torque"]))) + ring


#: The shipped family, smallest first; ranges tile [5 mm, 10 cm] (lower edge inclusive).
FAMILY: tuple[Design, ...] = (
    Design("xs", 0.095, 0.005, 0.010),
    Design("s", 0.1875, 0.010, 0.020),
    Design("m", 0.375, 0.020, 0.040),
    Design("l", 0.75, 0.040, 0.070),
    Design("xl", 1.0, 0.070, 0.100),
)

#: Name of the family (envelope metadata).
FAMILY_NAME = "ripple-family-5 (xs/s/m/l/xl, issue 14)"

_BY_NAME = {d.name: d for d in FAMILY}


def get_design(name: str) -> Design:
    """Family member by name (``xs``, ``s``, ``m``, ``l``, ``xl``)."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(f"design must be one of {sorted(_BY_NAME)}, got {name!r}") from None


def default_design_for(diameter_m: float) -> Design:
    """The family member the mission sends for a rock of (estimated) diameter ``diameter_m`` [m].

    Raises
    ------
    ValueError
        If the diameter is outside the family's range [5 mm, 10 cm] (naming ``diameter_m``).
    """
    d = float(diameter_m)
    if not (FAMILY[0].d_min <= d <= FAMILY[-1].d_max):
        raise ValueError(
            f"diameter_m = {d} outside the design family's range "
            f"[{FAMILY[0].d_min}, {FAMILY[-1].d_max}] m"
        )
    for des in FAMILY:
        if d < des.d_max:
            return des
    return FAMILY[-1]


def designs_for(diameter_m: np.ndarray) -> np.ndarray:
    """Vectorised :func:`default_design_for`: member names (object array)."""
    d = np.asarray(diameter_m, float)
    edges = np.array([des.d_max for des in FAMILY[:-1]])
    idx = np.searchsorted(edges, d, side="right")
    names = np.array([des.name for des in FAMILY], dtype=object)
    return names[idx]
