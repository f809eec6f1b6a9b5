"""Fleet design space: the levers a mission designer owns, and how one design is scored.

The world is fixed, the spacecraft is ours. A design sets only spacecraft and operations keys of
a :class:`~ejecta.mission.config.MissionScenario` (:func:`levers`); the ejection preset, the
camera's detection physics (flux law and its calibrated reference limit), the particle spin law
and Bennu are never touched (:func:`world_keys` lists what must stay equal, and
``tests/mission/test_design.py`` checks it on every lever).

A design is scored in days mode (:mod:`ejecta.mission.days`): ``days`` days of launches met by
the whole shared fleet, ``replicates`` times. Every design of a search sees the same launches
and the same per-particle random streams (common random numbers: the scenario's
``campaign.seed`` is the same for all), so two designs differ by what they do, not by the
particles they met. Objectives:

* samples returned per week (maximised): mean over replicates, with the exact Poisson (Garwood)
  95 % interval of the total count over ``replicates x days``;
* fleet wet mass (minimised): the daughters' bus, grappler and propellant
  (:func:`ejecta.mission.phases.fleet_wet_mass_kg`) plus the mothership camera's mass, the only
  hardware outside the daughters a design changes.

Levers not offered, and why:

* *stations* (hovering daughters): holding a fixed point 800 m from Bennu against its
  mu / r^2 = 7.6e-6 m/s^2 costs 0.66 m/s a day (:func:`station_keeping_dv_per_day`), the whole
  3.5 m/s sortie budget of the default 6 g load in five days; the dynamics do not allow them for
  a week-long campaign, so daughters wait docked or on (free) circular orbits.
* the Isp, the thruster layout and the terminal phase's settings: fixed by the hardware of the
  earlier issues (thrusters, terminal), not searched here.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ejecta.mission.config import MissionScenario, scenario_from_dict
from ejecta.mission.phases import dv_capacity_m_s, fleet_wet_mass_kg
from ejecta.stats import poisson_rate_interval

WEEK_DAYS = 7.0

#: The daughter's bus without a grappler [kg] (the paper's ~1 kg nanospacecraft class; an
#: assumption of the design space, like the grappler mass model).
BUS_MASS_KG = 1.0

#: Grappler options: the family members a fleet carries, daughter k takes member k mod n (one
#: member a daughter: a member fills the 10 cm face when stowed, :mod:`ejecta.grappler.stowage`).
#: Only flyable members are offered: each fits the face, the height allowance and 25 % of the
#: 1 kg bus; ``xl`` (0.28 kg) needs a 1.12 kg bus and is not offered. Repeats weight the fleet
#: towards the common sizes (``paper``: ~75 % of contacts are 1-2 cm, member ``s``).
GRAPPLER_SETS: dict[str, tuple[str, ...]] = {
    "s": ("s",),
    "s+m": ("s", "m"),
    "s+s+m": ("s", "s", "m"),
    "xs+s+m": ("xs", "s", "m"),
    "xs+s+s+m": ("xs", "s", "s", "m"),
    "s+m+l": ("s", "m", "l"),
    "s+s+m+l": ("s", "s", "m", "l"),
    "xs+s+m+l": ("xs", "s", "m", "l"),
}


@dataclass(frozen=True)
class Lever:
    """One design variable, encoded on [0, 1] for the optimiser.

    Attributes
    ----------
    name : str
        Column name in the results table.
    kind : {"int", "float", "choice"}
    low, high : float
        Bounds of ``int`` and ``float`` levers (in the lever's unit).
    choices : tuple
        Options of a ``choice`` lever.
    unit : str
    description : str
    """

    name: str
    kind: str
    low: float = 0.0
    high: float = 1.0
    choices: tuple[Any, ...] = ()
    unit: str = ""
    description: str = ""

    def decode(self, u: float) -> Any:
        """The lever's value for the encoded ``u`` in [0, 1] (clipped)."""
        u = min(max(float(u), 0.0), 1.0)
        if self.kind == "choice":
            return self.choices[min(int(u * len(self.choices)), len(self.choices) - 1)]
        if self.kind == "int":
            return int(min(self.high, math.floor(self.low + u * (self.high - self.low + 1))))
        return round(self.low + u * (self.high - self.low), 6)

    def encode(self, value: Any) -> float:
        """An encoded ``u`` that decodes to ``value`` (the centre of its cell)."""
        if self.kind == "choice":
            return (self.choices.index(value) + 0.5) / len(self.choices)
        if self.kind == "int":
            return (int(value) - self.low + 0.5) / (self.high - self.low + 1)
        return (float(value) - self.low) / (self.high - self.low)


def _camera_names() -> tuple[str, ...]:
    from ejecta.mission.cameras import CATALOGUE

    return tuple(CATALOGUE)


def levers() -> tuple[Lever, ...]:
    """The design levers (spacecraft and operations only), in encoding order."""
    return (
        Lever("fleet_size", "int", 2, 10, unit="daughters", description="fleet.size"),
        Lever("deployment", "choice", choices=("docked", "low_orbit"), description="waiting"),
        Lever("orbit_radius_m", "float", 400.0, 1500.0, unit="m", description="low orbits"),
        Lever("orbit_inclination_deg", "float", 0.0, 90.0, unit="deg", description="low orbits"),
        Lever("phase_step_deg", "float", 0.0, 360.0, unit="deg", description="low-orbit phasing"),
        Lever("mothership_radius_m", "float", 700.0, 3000.0, unit="m", description="mothership"),
        Lever(
            "mothership_orbit", "choice", choices=("terminator", "equatorial"), description="plane"
        ),
        Lever("camera", "choice", choices=_camera_names(), description="mothership camera"),
        Lever("propellant_kg", "float", 0.003, 0.03, unit="kg", description="load per daughter"),
        Lever("grapplers", "choice", choices=tuple(GRAPPLER_SETS), description="members carried"),
        Lever("tracking_cadence_s", "float", 10.0, 120.0, unit="s", description="LOS cadence"),
        Lever("converge_pos_m", "float", 2.0, 15.0, unit="m", description="convergence test"),
        Lever(
            "policy",
            "choice",
            choices=("nearest", "first_free", "min_size"),
            description="dispatch policy",
        ),
        Lever("min_diameter_m", "float", 0.005, 0.03, unit="m", description="min_size policy"),
    )


def lever_names() -> tuple[str, ...]:
    """Names of :func:`levers`, in encoding order."""
    return tuple(lv.name for lv in levers())


def decode(x: np.ndarray) -> dict[str, Any]:
    """Encoded vector (n_levers,) in [0, 1] -> named lever values."""
    lv = levers()
    x = np.asarray(x, dtype=float).ravel()
    if x.size != len(lv):
        raise ValueError(f"design vector must have {len(lv)} entries, got {x.size}")
    return {lever.name: lever.decode(u) for lever, u in zip(lv, x, strict=True)}


def encode(values: dict[str, Any]) -> np.ndarray:
    """Named lever values -> an encoded vector that decodes to them."""
    return np.array([lv.encode(values[lv.name]) for lv in levers()])


def levers_of(scenario: MissionScenario) -> dict[str, Any]:
    """The lever values of a scenario as written (the incumbent a search starts from): its
    fleet, orbits, camera (None = the reference camera), propellant, grappler set (one of
    :data:`GRAPPLER_SETS`, else ValueError naming ``fleet.grapplers``), tracking and dispatch.
    Float levers are clipped to the search bounds."""
    from ejecta.mission.cameras import REFERENCE_CAMERA

    f, ms, tr = scenario.fleet, scenario.mothership, scenario.tracking
    sets = {v: k for k, v in GRAPPLER_SETS.items()}
    raw = {
        "fleet_size": f.size,
        "deployment": f.deployment,
        "orbit_radius_m": f.orbit_radius_m,
        "orbit_inclination_deg": f.orbit_inclination_deg,
        "phase_step_deg": 360.0 / f.size if f.phase_step_deg is None else f.phase_step_deg,
        "mothership_radius_m": ms.orbit_radius_m,
        "mothership_orbit": ms.orbit,
        "camera": ms.camera or REFERENCE_CAMERA,
        "propellant_kg": f.propellant_kg,
        "grapplers": _grappler_set_name(f.grapplers, sets),
        "tracking_cadence_s": tr.cadence_s,
        "converge_pos_m": tr.converge_pos_m,
        "policy": scenario.days.policy,
        "min_diameter_m": scenario.days.min_diameter_m,
    }
    out = {}
    for lv in levers():
        v = raw[lv.name]
        if lv.kind == "float":
            v = round(min(max(float(v), lv.low), lv.high), 6)
        elif lv.kind == "int":
            v = int(min(max(int(v), lv.low), lv.high))
        out[lv.name] = v
    return out


def _grappler_set_name(members: list[str], sets: dict[tuple[str, ...], str]) -> str:
    """The lever value of a scenario's ``fleet.grapplers`` (an offered, flyable set)."""
    try:
        return sets[tuple(members)]
    except KeyError:
        offered = ", ".join(f"{list(v)}" for v in sets)
        raise ValueError(
            f"fleet.grapplers = {members} is not an offered flyable set (one member a daughter, "
            f"xs/s/m/l; an empty list would put the whole family on every face): {offered}"
        ) from None


def design_overrides(values: dict[str, Any], base: MissionScenario) -> dict[str, Any]:
    """Dotted scenario overrides of a design (lever values -> scenario keys).

    The propellant load sets both ``fleet.propellant_kg`` and the planner's
    ``guidance.dv_budget_m_s``: the ideal Delta-v of the load on the heaviest daughter
    (Tsiolkovsky with the terminal's Isp); the mass ledger of every sortie enforces the real
    propellant.
    """
    members = GRAPPLER_SETS[values["grapplers"]]  # never empty: one member a daughter
    dry = BUS_MASS_KG
    from ejecta.grappler.designs import get_design

    heaviest = dry + max((get_design(m).mass_kg() for m in members), default=0.0)
    dv = dv_capacity_m_s(heaviest, values["propellant_kg"], base.terminal.isp_s)
    return {
        "fleet.size": values["fleet_size"],
        "fleet.deployment": values["deployment"],
        "fleet.orbit_radius_m": values["orbit_radius_m"],
        "fleet.orbit_inclination_deg": values["orbit_inclination_deg"],
        "fleet.phase_step_deg": values["phase_step_deg"],
        "fleet.grapplers": list(members),
        "fleet.dry_mass_kg": dry,
        "fleet.propellant_kg": values["propellant_kg"],
        "guidance.dv_budget_m_s": round(min(dv, 100.0), 6),
        "mothership.orbit_radius_m": values["mothership_radius_m"],
        "mothership.orbit": values["mothership_orbit"],
        "mothership.camera": values["camera"],
        "tracking.cadence_s": values["tracking_cadence_s"],
        "tracking.converge_pos_m": values["converge_pos_m"],
        "days.policy": values["policy"],
        "days.min_diameter_m": values["min_diameter_m"],
        "days.variants": [],
    }


def design_scenario(values: dict[str, Any], base: MissionScenario) -> MissionScenario:
    """The base scenario with a design's levers applied (validated)."""
    from ejecta.config import apply_overrides

    return apply_overrides(base, design_overrides(values, base), source="design")


def design_id(values: dict[str, Any]) -> str:
    """A stable 12-hex-digit id of a design's lever values (the cache and file key)."""
    text = json.dumps(values, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


#: Keys of the world a design must never change (dotted paths in the scenario's JSON form).
WORLD_KEYS: tuple[str, ...] = (
    "environment",
    "campaign.body",
    "campaign.seed",
    "campaign.gravity",
    "mothership.detect_diameter_at_1km_m",
    "mothership.size_sigma_ln",
    "mothership.camera_cadence_s",
    "mothership.min_track_frames",
    "mothership.detect_window_s",
    "tracking.sigma_los_rad",
    "tracking.init_sigma_pos_m",
    "tracking.init_sigma_vel_m_s",
    "capture",
)


def world_keys(scenario: MissionScenario) -> dict[str, Any]:
    """The values of :data:`WORLD_KEYS` in ``scenario`` (to check a design left them alone)."""
    data = scenario.model_dump(mode="json", by_alias=True)
    out = {}
    for key in WORLD_KEYS:
        node: Any = data
        for part in key.split("."):
            node = node[part]
        out[key] = node
    return out


def fleet_mass_kg(scenario: MissionScenario) -> float:
    """Objective 2: the daughters' wet mass plus the mothership camera's mass [kg]."""
    from ejecta.mission.cameras import get_camera

    cam = scenario.mothership.camera
    cam_kg = get_camera(cam).mass_kg if cam is not None else 0.0
    return fleet_wet_mass_kg(scenario.fleet) + cam_kg


def score(attempts: pd.DataFrame, days: float) -> dict[str, float]:
    """Samples per week of one design from its days-mode attempts (all replicates).

    Returns mean and std over replicates, the Garwood interval of the pooled count, and the
    pooled launch, detection and sortie counts.
    """
    reps = sorted(attempts["replicate"].unique())
    weeks = days / WEEK_DAYS
    per = [float(attempts.loc[attempts["replicate"] == r, "success"].sum()) / weeks for r in reps]
    total = int(attempts["success"].sum())
    lo, hi = poisson_rate_interval(total, weeks * len(reps))
    return {
        "samples_per_week": float(np.mean(per)),
        "samples_per_week_std": float(np.std(per, ddof=1)) if len(per) > 1 else 0.0,
        "samples_per_week_lo": lo,
        "samples_per_week_hi": hi,
        "samples": total,
        "launches": int(len(attempts)),
        "detected": int(np.isfinite(attempts["t_detect_s"].to_numpy(float)).sum()),
        "sorties": int(np.isfinite(attempts["t_depart_s"].to_numpy(float)).sum()),
        "sample_mass_per_week_kg": float(attempts["sample_mass_kg"].sum()) / (weeks * len(reps)),
    }


def _lightest_first(df: pd.DataFrame) -> pd.DataFrame:
    """Designs by wet mass, then most samples/week, then id (independent of evaluation order)."""
    return df.sort_values(
        ["fleet_wet_mass_kg", "samples_per_week", "design_id"],
        ascending=[True, False, True],
        kind="mergesort",
    )


def _most_first(df: pd.DataFrame) -> pd.DataFrame:
    """Designs by most samples/week, then wet mass, then id."""
    return df.sort_values(
        ["samples_per_week", "fleet_wet_mass_kg", "design_id"],
        ascending=[False, True, True],
        kind="mergesort",
    )


def choose(results: pd.DataFrame, target: float, max_fleet: int) -> tuple[pd.Series, str]:
    """The design to ship, and why.

    Rule (stated): among designs of at most ``max_fleet`` daughters whose *lower* 95 % bound of
    samples per week reaches ``target``, the lightest; if none, those whose mean reaches it, the
    lightest; if none, the one with most samples per week (ties: lighter, then the smaller
    design id, so the choice does not depend on the order of evaluation).
    """
    ok = results[results["fleet_size"] <= max_fleet]
    if ok.empty:
        raise ValueError(f"no evaluated design has at most {max_fleet} daughters")
    tiers = (
        (
            "samples_per_week_lo",
            f"the lightest design with <= {max_fleet} daughters whose 95 % lower bound reaches "
            f"{target:g} samples/week",
        ),
        (
            "samples_per_week",
            f"no design's lower bound reaches {target:g}/week: the lightest design with <= "
            f"{max_fleet} daughters whose mean does",
        ),
    )
    for column, why in tiers:
        reach = ok[ok[column] >= target]
        if not reach.empty:
            return _lightest_first(reach).iloc[0], why
    row = _most_first(ok)
    why = f"no design reaches {target:g}/week: the one with most samples/week"
    return row.iloc[0], why


def finalists(results: pd.DataFrame, target: float, max_fleet: int, k: int) -> pd.DataFrame:
    """Up to ``k`` designs (at most ``max_fleet`` daughters) to re-score on fresh launches: the
    lightest whose search mean reaches ``target`` (up to ``k - 1`` of them), then the best by
    mean; when none reaches it, the ``k`` best by mean."""
    ok = results[results["fleet_size"] <= max_fleet]
    if ok.empty:
        raise ValueError(f"no evaluated design has at most {max_fleet} daughters")
    by_mean = _most_first(ok)
    meet = _lightest_first(ok[ok["samples_per_week"] >= target])
    picked = list(meet["design_id"][: max(k - 1, 1)]) if not meet.empty else []
    for did in by_mean["design_id"]:
        if len(picked) >= k:
            break
        if did not in picked:
            picked.append(did)
    return ok.set_index("design_id").loc[picked].reset_index()


def pareto_mask(samples: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Non-dominated designs (maximise ``samples``, minimise ``mass``)."""
    s = np.asarray(samples, float)
    m = np.asarray(mass, float)
    keep = np.ones(s.size, dtype=bool)
    for i in range(s.size):
        dominated = (s >= s[i]) & (m <= m[i]) & ((s > s[i]) | (m < m[i]))
        keep[i] = not dominated.any()
    return keep


def sensitivity_designs(values: dict[str, Any]) -> list[tuple[str, str, dict[str, Any]]]:
    """One-at-a-time neighbours of a design: each lever moved to its bounds (``int``/``float``)
    or to each other option (``choice``). Returns (lever, label, values)."""
    out = []
    for lv in levers():
        if lv.kind == "choice":
            alts = [c for c in lv.choices if c != values[lv.name]]
        else:
            alts = [v for v in (lv.decode(0.0), lv.decode(1.0)) if v != values[lv.name]]
        for alt in alts:
            v = dict(values)
            v[lv.name] = alt
            out.append((lv.name, str(alt), v))
    return out


def station_keeping_dv_per_day(mu: float, radius_m: float) -> float:
    """Delta-v [m/s per day] to hover at ``radius_m`` against a point mass ``mu`` [m^3/s^2]."""
    return float(mu / radius_m**2 * 86_400.0)


def scenario_json(scenario: MissionScenario) -> str:
    """The JSON a Dask task rebuilds the scenario from."""
    return json.dumps(scenario.model_dump(mode="json", by_alias=True))


def scenario_of(json_text: str) -> MissionScenario:
    """Inverse of :func:`scenario_json`."""
    return scenario_from_dict(json.loads(json_text))
