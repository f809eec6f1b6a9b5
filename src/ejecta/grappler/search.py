"""Design search: pymoo (NSGA-II) over geometry and drive parameters, evaluated on dask.

The search designs the family member for one size slot (default ``s``: 1-2 cm, which carries
~75 % of the ``paper`` preset's D^-3 contacts). Variables (continuous; counts rounded):

* ``scale`` - geometric scale of the reference design (:mod:`ejecta.grappler.designs` laws),
* ``n_arms`` (3-8), ``n_links`` (4-8),
* ``speed_factor`` - drive speed relative to the scaling law (0.5-2),
* ``torque_factor`` - stall/grip/holding torques relative to the scaling law (0.5-4).

Objectives: maximise the capture fraction over a fixed seeded sample of the slot's contacts
(common random numbers: every design meets the same rocks; contacts from
:func:`ejecta.grappler.population.sample_contacts`), minimise the grappler mass.

Constraints of a nanospacecraft's front face (stated in :mod:`ejecta.grappler.stowage`, which
measures them on the MuJoCo model of each design with its arms folded for launch):

* stowed footprint radius <= :data:`FACE_HALF_M` = 0.05 m (the 10 cm face of the 10 cm bus
  cube of :class:`ejecta.grappler.config.BusConfig`);
* stowed height ahead of the face <= :data:`HEIGHT_ALLOWANCE_M` = 0.10 m (one 1U slot ahead of
  the bus);
* grappler mass <= :data:`MASS_LIMIT_KG` = 0.25 kg, a quarter of the mission room's 1.0 kg
  daughter bus (``ejecta.mission.design.BUS_MASS_KG``; not the 4 kg reaction mass of the
  capture simulation's ``bus.mass``), links, drives and ring
  (:func:`ejecta.grappler.designs.design_mass`);
* deploy time (stowed -> open at drive speed) <= :data:`DEPLOY_LIMIT_S` = 10 s, 1/30 of the
  mission's 300 s terminal phase;
* validity: the builder's own rules (arms reaching the axis, arms not colliding at rest) and a
  collision-free stowed pose and deployment (0 ok / 1 rejected).

These replace the flat-stow rule ``base_radius + n_links * link_length <= 0.05 m`` of the first
search, which assumed the arms stowed lying flat and radially outward.

Resumable: every evaluated (design, contact) result is appended to ``evals.jsonl`` in the output
folder and reused on ``--resume``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ejecta.grappler.designs import design_mass, get_design, scaled_overrides
from ejecta.grappler.population import sample_contacts
from ejecta.grappler.stowage import (
    DEPLOY_LIMIT_S,
    HEIGHT_ALLOWANCE_M,
    MASS_LIMIT_KG,
    stowage_report,
)

#: Half the 10 cm front face [m]: the stowed footprint radius limit.
FACE_HALF_M = 0.05
#: Value of a constraint that cannot be measured (an invalid design): violated by a wide margin.
UNMEASURED = 1.0e3
BOUNDS = {
    "scale": (0.1, 0.4),
    "n_arms": (3, 8),
    "n_links": (4, 8),
    "speed_factor": (0.5, 2.0),
    "torque_factor": (0.5, 4.0),
}
VARS = tuple(BOUNDS)


def decode(x: np.ndarray) -> dict[str, Any]:
    """Design variables (one row) -> named, rounded parameters."""
    p = {k: float(v) for k, v in zip(VARS, x, strict=True)}
    p["n_arms"] = int(round(p["n_arms"]))
    p["n_links"] = int(round(p["n_links"]))
    for k in ("scale", "speed_factor", "torque_factor"):
        p[k] = round(p[k], 4)
    return p


def design_overrides(p: dict[str, Any]) -> dict[str, Any]:
    """Dotted scenario overrides of a decoded design."""
    ov = scaled_overrides(p["scale"], n_arms=p["n_arms"], n_links=p["n_links"])
    ov["drive.speed"] *= p["speed_factor"]
    ov["drive.accel"] *= p["speed_factor"] ** 2
    for k in ("drive.stall_torque", "drive.grip_torque", "drive.holding_torque"):
        ov[k] *= p["torque_factor"]
    return ov


def constraint_values(p: dict[str, Any]) -> dict[str, float]:
    """Front-face constraint values of a decoded design (module docstring).

    Returns
    -------
    dict
        ``mass_kg``, ``stowed_radius_m``, ``stowed_height_m``, ``deploy_time_s`` (NaN for an
        invalid design) and ``invalid`` (0 ok / 1 rejected by the builder or unable to stow and
        deploy without a collision).
    """
    ov = design_overrides(p)
    mass = design_mass(ov)
    nan = float("nan")
    try:
        rep = stowage_report(ov)
    except ValueError:
        return {
            "mass_kg": mass,
            "stowed_radius_m": nan,
            "stowed_height_m": nan,
            "deploy_time_s": nan,
            "invalid": 1.0,
        }
    return {
        "mass_kg": mass,
        "stowed_radius_m": rep.footprint_radius_m,
        "stowed_height_m": rep.height_m,
        "deploy_time_s": rep.deploy_time_s,
        "invalid": 0.0 if rep.collision_free else 1.0,
    }


def constraints(p: dict[str, Any]) -> tuple[float, float, float]:
    """(mass [kg], stowed footprint radius [m], validity: 0 ok / 1 rejected) of a decoded design;
    the full set is :func:`constraint_values`."""
    v = constraint_values(p)
    return v["mass_kg"], v["stowed_radius_m"], v["invalid"]


def constraint_violations(rec: dict[str, Any]) -> list[float]:
    """pymoo inequality constraints (``<= 0`` feasible) of a :func:`constraint_values` record;
    an unmeasured value counts as violated by :data:`UNMEASURED`."""

    def g(value: float, limit: float) -> float:
        v = float(value)
        return v - limit if math.isfinite(v) else UNMEASURED

    return [
        g(rec["mass_kg"], MASS_LIMIT_KG),
        g(rec["stowed_radius_m"], FACE_HALF_M),
        g(rec["stowed_height_m"], HEIGHT_ALLOWANCE_M),
        g(rec["deploy_time_s"], DEPLOY_LIMIT_S),
        float(rec["invalid"]) - 0.5,
    ]


def _key(p: dict[str, Any]) -> str:
    return json.dumps(p, sort_keys=True)


def eval_case(task: dict[str, Any]) -> dict[str, Any]:
    """One (design, contact) capture (picklable; the dask task)."""
    from ejecta.grappler.capture import run_capture

    p = task["design"]
    c = task["contact"]
    try:
        r = run_capture(
            rock_size=c["diameter_m"],
            offset=c["offset_m"],
            spin=c["spin_rad_s"],
            rel_speed=c["rel_speed_m_s"],
            seed=c["seed"],
            design=None,
            **design_overrides(p),
            **{"rock.spin_tilt": math.radians(c["misalign_deg"])},
        )
        ok, reason, pp = bool(r["captured"]), r["reason"], r["peak_contact_pressure_pa"]
    except ValueError as err:
        ok, reason, pp = False, f"invalid: {err}", float("nan")
    return {"key": _key(p), "contact": c["index"], "captured": ok, "reason": reason, "p_pa": pp}


def run_search(
    out: Path,
    *,
    population: str = "paper",
    slot: str = "s",
    pop_size: int = 6,
    generations: int = 2,
    contacts: int = 6,
    workers: int = 1,
    resume: Path | None = None,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """Run the NSGA-II search; writes ``evals.jsonl``, ``designs.csv`` and ``search.json``
    (the plot of capture against mass: :func:`ejecta.app.grappler.run_design_search`).

    Returns
    -------
    DataFrame
        One row per evaluated design: variables, capture fraction, Wilson interval, mass,
        stowed radius, feasibility.
    """
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    from ejecta.grappler.envelope import run_cases, wilson_interval

    out.mkdir(parents=True, exist_ok=True)
    des = get_design(slot)
    pts = sample_contacts(population, 20 * contacts, seed=seed)
    inside = (pts["diameter_m"] >= des.d_min) & (pts["diameter_m"] < des.d_max)
    idx = np.flatnonzero(inside)[:contacts]
    if idx.size < contacts:
        raise ValueError(f"population {population!r} has too few contacts in slot {slot!r}")
    rng = np.random.default_rng(seed + 1)
    cont = [
        {
            "index": int(j),
            "seed": int(rng.integers(0, 2**31 - 1)),
            **{k: float(v[i]) for k, v in pts.items()},
        }
        for j, i in enumerate(idx)
    ]
    store = out / "evals.jsonl"
    done: dict[tuple[str, int], dict[str, Any]] = {}
    for src in [resume / "evals.jsonl"] if resume else []:
        if src.is_file():
            for line in src.read_text().splitlines():
                row = json.loads(line)
                done[(row["key"], row["contact"])] = row
    if resume and resume.resolve() != out.resolve():
        with store.open("a") as fh:
            for row in done.values():
                fh.write(json.dumps(row) + "\n")
    n_total = pop_size * generations * contacts
    n_done = [0]
    records: dict[str, dict[str, Any]] = {}

    def evaluate(designs: list[dict[str, Any]]) -> list[float]:
        tasks = []
        for p in designs:
            vals = constraint_values(p)
            records[_key(p)] = {**p, **vals}
            if vals["invalid"]:
                continue
            for c in cont:
                if (_key(p), c["index"]) not in done:
                    tasks.append({"design": p, "contact": c})

        def _prog(k: int, total: int) -> None:
            if progress:
                progress(min(n_done[0] + k, n_total), n_total)

        rows = run_cases(eval_case, tasks, workers=workers, progress=_prog) if tasks else []
        with store.open("a") as fh:
            for row in rows:
                done[(row["key"], row["contact"])] = row
                fh.write(json.dumps(row, default=float) + "\n")
        n_done[0] += len(designs) * contacts
        fracs = []
        for p in designs:
            rec = records[_key(p)]
            got = [done[(_key(p), c["index"])] for c in cont if (_key(p), c["index"]) in done]
            k = sum(bool(g["captured"]) for g in got)
            n = len(got)
            lo, hi = wilson_interval(np.array([k]), np.array([max(n, 1)]))
            rec.update(
                n=n,
                k=k,
                capture=k / n if n else 0.0,
                capture_lo=float(lo[0]) if n else 0.0,
                capture_hi=float(hi[0]) if n else 0.0,
            )
            fracs.append(rec["capture"])
        return fracs

    class _Problem(Problem):
        def __init__(self) -> None:
            lo = np.array([BOUNDS[k][0] for k in VARS], float)
            hi = np.array([BOUNDS[k][1] for k in VARS], float)
            super().__init__(n_var=len(VARS), n_obj=2, n_ieq_constr=5, xl=lo, xu=hi)

        def _evaluate(self, x: np.ndarray, out_: dict[str, Any], *args: Any, **kw: Any) -> None:
            designs = [decode(row) for row in x]
            fr = evaluate(designs)
            g = [constraint_violations(records[_key(p)]) for p in designs]
            out_["F"] = np.column_stack(
                [-np.asarray(fr), [records[_key(p)]["mass_kg"] for p in designs]]
            )
            out_["G"] = np.asarray(g)

    algo = NSGA2(pop_size=pop_size)
    minimize(_Problem(), algo, ("n_gen", generations), seed=seed, verbose=False)
    table = pd.DataFrame(list(records.values()))
    table["feasible"] = [
        all(v <= 0.0 for v in constraint_violations(rec)) for rec in table.to_dict("records")
    ]
    table = table.sort_values(["feasible", "capture", "mass_kg"], ascending=[False, False, True])
    table.to_csv(out / "designs.csv", index=False)
    meta = {
        "population": population,
        "slot": slot,
        "contacts": cont,
        "pop_size": pop_size,
        "generations": generations,
        "mass_limit_kg": MASS_LIMIT_KG,
        "face_half_m": FACE_HALF_M,
        "height_allowance_m": HEIGHT_ALLOWANCE_M,
        "deploy_limit_s": DEPLOY_LIMIT_S,
        "shipped_member_stowage": des.stowage().as_dict(),
        "shipped_member": des.as_dict(),
    }
    (out / "search.json").write_text(json.dumps(meta, indent=2, default=float))
    return table.reset_index(drop=True)
