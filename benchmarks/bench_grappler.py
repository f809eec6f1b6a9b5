"""Grappler speed: simulated seconds per wall second, ours beside bare MuJoCo (issue 14).

Side by side in one process, on the design the mission sends for the issue's check rock
(1.2 cm at 3 mm offset spinning 3.5 rad/s: family member ``s``, timestep from the geometry):

* ours - one full ``run_capture`` (controller at 250 Hz over the physics substeps, logging,
  contact forces, cage test), simulated s / wall s;
* ours, controller phases only - the capture state machine from deployment to the end of the
  hold phase (no cage test), as ``run_capture`` runs it (the compiled stretches,
  ``CaptureController.advance``), and the same through the Python period loop
  (``CaptureController.step``) for comparison;
* anchor - bare ``mujoco.mj_step`` on the same compiled scene at the same timestep, the drives
  locked, timed now on this machine (the issue's anchor: from the start state, arms stowed and
  the rock not yet touching);
* anchor, held rock - bare ``mj_step`` from the end of the hold phase (the rock caged, 4-16
  contacts, the state the cage test and most of a capture are in): what MuJoCo alone costs in
  the contact-rich states a capture spends its time in;
* anchor, MuJoCo inside our capture - MuJoCo's own step timer over one full capture
  (:func:`mujoco_share`, ``run_capture``'s ``mujoco_time_s``, which counts the steps the
  compiled stretches take): MuJoCo's rate on exactly the states ours visits.

Measured (check rock, 2 ms step, 2 cores, three runs, default contact model ``"rigid_pad"``):
ours 41.2-42.7 sim s per wall s, 0.66-0.68 of bare ``mj_step`` (62.4-63.2); MuJoCo inside the
capture 49.9-50.2, 83-84 % of its wall time; the Python period loop 26.5-27.2. Before: 37.7-38.8
(compiled stretches, the scenes parsed from text, MuJoCo's compile-time contact weights), and
26.8-31.4 before the compiled stretches.

Where the time goes now (MuJoCo's timers, check case): a deployment step ~50-60 us (constraint
solver ~30 %, narrow phase ~17 %), a step of the cage test's held scene ~27 us (narrow phase
~75 %: the rock mesh against the links, with or without contact); what is ours is ~17 % of a
capture: building the two scenes (~3.8 ms: each compiled from a copy of its design's parsed
template, ~1 ms a compile; the seeded rock ~0.7 ms), the approach and close periods in Python,
the success test. Taken in the last round: the templates (an MJCF parse and its text were
~1.3 ms a scene), a vectorised rock centroid (bit-identical), the cage test's pulls restarted
from the saved state instead of a fresh ``MjData`` (0.4 ms each), and ``qpos`` snapshots written
inside the compiled stretches (38 -> 2 stretch calls a capture). Earlier rounds (cProfile and
MuJoCo's timers): ``mj_step`` was ~85 % of a capture's wall time (per step: narrow phase of the rock
mesh against the links ~25 %, constraint solver with the 36 joint locks ~30 %), half of it in
the cage test's nine pulls (now on the rigid held scene,
:func:`ejecta.grappler.model.build_held_model`, 2-4x cheaper a step); the controller's Python
per period most of the rest (then one compiled call before and one after the physics substeps,
logging into preallocated rows; now whole stretches of periods in one call). Levers
measured and not taken (check case, 2 ms step, 6 seeds, same outcomes; sim s per wall s
relative to Newton / elliptic / condim 4 / dense / implicitfast):
collision filtering (no link-bus 1.0x, no link-link 0.86x, link-rock only 0.88x: the narrow
phase's cost is the rock mesh against the links), CG 0.70x, PGS 0.19x, sparse Jacobian 0.90x,
tolerance 1e-6 1.0x, pyramidal cone with condim 3 1.02x, explicit Euler 1.15x (the servo's
damping would turn explicit). The step is 2 ms for the check rock (contact time constant
4.2 ms from the pad's Hertz impact, :func:`ejecta.grappler.model.contact_timeconst`).

Prints the ratios and exits non-zero when ours, as a fraction of bare ``mj_step`` in the same
run, is below :data:`TARGET_RATIO_TO_BARE`: the issue's target of
:data:`TARGET_SIM_S_PER_WALL_S` simulated s per wall s beside the anchor it measured,
:data:`ISSUE_BARE_SIM_S_PER_WALL_S` (the absolute figure is printed too, met or missed).
Optional sweep throughput (serial vs 2 dask workers) with ``--sweep``.

``--lock-stiffness`` prints a contact-modelling finding (:func:`lock_stiffness_probe`) on
MuJoCo's compile-time weights (``sim.contact_model = "compiled"``): at one configuration the
rock's contact force is 0.81 N with them, 3.17 N with locked links weighted as the bus and
20.4 N with the arms fused with the bus (a snapshot of a soft run's penetrations on stiffer
models, so only the order matters). MuJoCo takes a contact's softness from compile-time inverse
weights that see a link's own inertia, not its worm drive. It is also why the hold does not run
on the cheaper fused scene: switching scenes made force spikes (peak forces up to 3.8x on 8 of
40 paper contacts, on the compiled weights).
``--lock-study N`` runs N paper contacts on each contact model of :data:`LOCK_VARIANTS`; N = 100
(~70 s), against the default ``"rigid_pad"`` (100 captured, none crushed, largest pressure
3.3e5 Pa against the 4.4e5 Pa strength, a drive torque above its holding limit in 46 captures,
median peak 0.91 of the limit, largest 4.9): ``"compiled"`` peak force x0.64 [0.56, 0.73],
pressure x0.86 [0.82, 0.91], 11 captures over the holding limit; ``"locked_links_as_bus"`` and
``"all_links_as_bus"`` the default's rock forces (x1.01, x0.99) but lock torques at a median
6.5x and 4.5x the holding limit (largest 100x, 2340x) and, for the second, 2 crushed rocks: the
over-stiff link-link contacts fight the locks (ejecta.grappler.model, 'Contact model').

``--convergence N`` also runs the timestep study of issue 14 item 1 on N contacts drawn from the
paper population (seed 123; each at its geometric step, at half of it, and at the geometric step
with the rock's initial offset moved by 0.1 um and by 10 um, :data:`PERTURBATIONS`) and prints
how many outcomes change (with the Wilson interval; target <= 2 %) and how much the peak force
and pressure move: per case (the issue's 10 %), and over the population as the median of the
paired ratios and the ratios of the means and 90th percentiles, with paired bootstrap intervals
(the numbers quoted in ``tests/grappler/test_grappler_convergence.py``; N = 100 takes ~80 s).

``--halvings N [--levels K]`` follows N of the same contacts from the geometric step through
K - 1 halvings (default down to h/8) and prints, per halving, the paired median ratios of the
peak force and pressure with bootstrap intervals (N = 40, K = 4: ~30 s).

Usage: ``.venv/bin/python benchmarks/bench_grappler.py [--quick] [--sweep] [--convergence N]
[--halvings N [--levels K]] [--lock-stiffness] [--lock-study N]``;
writes ``results/bench/grappler.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import mujoco

from ejecta.grappler import CaptureController, State, build_model, initial_data, scenario_with
from ejecta.grappler.capture import run_capture

TARGET_SIM_S_PER_WALL_S = 40.0
#: The anchor the issue measured the target beside: bare ``mj_step`` on the same model ran at 81
#: sim s per wall s on its machine, so the target is this fraction of bare MuJoCo in one run.
ISSUE_BARE_SIM_S_PER_WALL_S = 81.0
TARGET_RATIO_TO_BARE = TARGET_SIM_S_PER_WALL_S / ISSUE_BARE_SIM_S_PER_WALL_S
CHECK = {"rock_size": 0.012, "offset": 0.003, "spin": 3.5, "rel_speed": 0.005, "seed": 0}


def bare_stepping(sc, seconds: float) -> float:
    gm = build_model(sc)
    d = initial_data(gm)
    d.eq_active[gm.drive_lock.ravel()] = 1
    n = int(seconds / gm.model.opt.timestep)
    t0 = time.perf_counter()
    mujoco.mj_step(gm.model, d, n)
    return seconds / (time.perf_counter() - t0)


def bare_held(sc, seconds: float) -> float:
    """Bare ``mj_step`` from the held state (end of the hold phase), drives as they are."""
    gm = build_model(sc)
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    while ctl.state not in (State.CHECK, State.FAILED) and d.time < 10.0:
        ctl.step()
    n = int(seconds / gm.model.opt.timestep)
    t0 = time.perf_counter()
    mujoco.mj_step(gm.model, d, n)
    return seconds / (time.perf_counter() - t0)


def controller_only(sc, compiled: bool = True) -> tuple[float, float]:
    """The capture state machine from deployment to the end of the hold (no cage test):
    (sim s / wall s, sim s). ``compiled``: as ``run_capture`` runs it (the compiled stretches,
    ``CaptureController.advance``); else the Python period loop (``CaptureController.step``)."""
    gm = build_model(sc)
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    t0 = time.perf_counter()
    while ctl.state not in (State.CHECK, State.FAILED) and ctl.time < 10.0:
        if compiled:
            ctl.advance(10.0)
        else:
            ctl.step()
    wall = time.perf_counter() - t0
    return ctl.time / wall, ctl.time


def mujoco_share(sc) -> tuple[float, float, float]:
    """One full capture and MuJoCo's own share of it: (sim s / wall s of the capture, sim s /
    wall s of its ``mj_step`` calls alone, their share of the wall time).

    The anchor that shares the capture's states exactly: what MuJoCo alone costs on the
    trajectory ours follows (deployment, close, hold, and the nine pulls on the held scene),
    timed by MuJoCo's own step timer (``run_capture``'s ``mujoco_time_s``), which also counts
    the steps the compiled stretches take.
    """
    r = run_capture(sc)
    mj = r["mujoco_time_s"]
    return r["realtime_factor"], r["sim_time_s"] / mj, mj / r["wall_time_s"]


#: A 3.4 cm contact of the paper population (draw 6 of :func:`_paper_contacts`), pressed by
#: several locked links at the start of its hold: the lock-stiffness probe's case.
LOCK_PROBE = {
    "rock_size": 0.034121853375462974,
    "spin": 0.0534464615629565,
    "rel_speed": 0.006687501357035507,
    "seed": 1006,
    "design": "auto",
    "offset": 0.0024745088567766625,
    "rock.spin_tilt": 0.00583014419276415,
}


def lock_stiffness_probe() -> dict[str, float]:
    """The rock's contact forces at one configuration under three contact weightings.

    MuJoCo's soft contact is mass-normalised: its regulariser ``efc_R`` comes from the bodies'
    inverse weights computed at compile time (``body_invweight0``), which see a link's own
    light inertia through its hinges, not the worm lock that holds it. The probe case runs with
    those compiled weights (``sim.contact_model = "compiled"``, the default before the
    ``"rigid_pad"`` pairs) to the start of its hold; at that configuration (same velocities)
    this prints the total normal force on the rock with the compiled weights, with links held
    rigid by locked joints weighted as the bus (the ``"locked_links_as_bus"`` option,
    :func:`ejecta.grappler.kernels.write_commands`) and on the held scene, where the arms are
    fused rigidly with the bus as the contact calibration
    (:func:`ejecta.grappler.model.contact_timeconst`) assumes.
    """
    import numpy as np

    from ejecta.grappler.drive import HOLD
    from ejecta.grappler.model import build_held_model, held_data

    def rock_force(d, rock):
        """Total normal force on the rock [N], the largest regulariser R, and the normal
        velocity of the deepest contact [m/s] (positive: separating)."""
        sel = [i for i in range(d.ncon) if rock in (d.contact[i].geom1, d.contact[i].geom2)]
        sel = [i for i in sel if d.contact[i].efc_address >= 0]
        adr = [d.contact[i].efc_address for i in sel]
        deep = min(sel, key=lambda i: d.contact[i].dist)
        return (
            float(sum(abs(d.efc_force[a]) for a in adr)),
            float(max(d.efc_R[a] for a in adr)),
            float(d.efc_vel[d.contact[deep].efc_address]),
        )

    gm = build_model(scenario_with(**LOCK_PROBE, **{"sim.contact_model": "compiled"}))
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    while ctl.state != State.HOLD:
        ctl.step()
    m = gm.model
    probe = mujoco.MjData(m)
    mujoco.mj_copyData(probe, m, d)
    mujoco.mj_forward(m, probe)
    compiled, r_compiled, v_compiled = rock_force(probe, gm.rock_geom)
    rigid_links = np.cumprod((ctl.mode == HOLD).reshape(gm.shape), axis=1).astype(bool)
    m.body_invweight0[gm.link_bodies[rigid_links]] = m.body_invweight0[gm.bus_body]
    mujoco.mj_forward(m, probe)
    shipped, r_shipped, _ = rock_force(probe, gm.rock_geom)
    hm = build_held_model(gm, ctl.q)
    hd = held_data(hm, gm, d)
    rock_h = mujoco.mj_name2id(hm.model, mujoco.mjtObj.mjOBJ_GEOM, "g_rock")
    rigid, r_rigid, v_rigid = rock_force(hd, rock_h)
    out = {
        "contacts": float(d.ncon),
        "locked_links": float(rigid_links.sum()),
        "compiled_weights_n": compiled,
        "rigid_lock_weights_n": shipped,
        "rigid_held_scene_n": rigid,
        "largest_R_compiled": r_compiled,
        "largest_R_rigid_lock": r_shipped,
        "largest_R_rigid": r_rigid,
        "deepest_contact_velocity_compiled_m_s": v_compiled,
        "deepest_contact_velocity_rigid_m_s": v_rigid,
    }
    print(
        f"lock stiffness ({out['contacts']:.0f} contacts, {out['locked_links']:.0f} links held "
        f"rigid, start of the hold), rock contact force: {compiled:.2f} N with the compiled "
        f"weights (largest efc_R {r_compiled:.2f}), {shipped:.2f} N with the locked links "
        f"weighted as the bus (efc_R {r_shipped:.2f}), {rigid:.2f} N with the "
        f"arms fused with the bus (efc_R {r_rigid:.2f}); the rest is the locks' compliance: the "
        f"deepest contact separates at {v_compiled * 1e3:.1f} mm/s on the locked scene, "
        f"{v_rigid * 1e3:.1f} mm/s on the fused one"
    )
    return out


#: The contact models of the lock study (``sim.contact_model``): the shipped one first.
LOCK_VARIANTS = (
    ("rigid_pad", {}),
    ("compiled", {"sim.contact_model": "compiled"}),
    ("locked_links_as_bus", {"sim.contact_model": "locked_links_as_bus"}),
    ("all_links_as_bus", {"sim.contact_model": "all_links_as_bus"}),
)


def lock_study(n: int) -> dict[str, object]:
    """``n`` paper contacts on each contact model of :data:`LOCK_VARIANTS` (``sim.contact_model``:
    the default ``"rigid_pad"``, MuJoCo's ``"compiled"`` weights, ``"locked_links_as_bus"``
    switched as links lock, ``"all_links_as_bus"`` from the start): per model the captures,
    crushes, outcomes changed against the default, the paired median ratios of peak force and
    pressure (model / default), the largest pressure, and the captures in which a drive's
    torque exceeds its holding (self-locking) limit."""
    from collections import Counter

    import numpy as np

    from ejecta.stats import wilson_interval

    contacts = _paper_contacts(n)
    scenarios = [scenario_with(offset=o, **kw) for kw, o in contacts]
    limits = np.array([sc.drive.holding_torque for sc in scenarios])
    runs = {
        name: [run_capture(scenario_with(offset=o, **kw, **on)) for kw, o in contacts]
        for name, on in LOCK_VARIANTS
    }
    base = runs[LOCK_VARIANTS[0][0]]
    fa = np.array([r["peak_contact_force_n"] for r in base])
    pa = np.array([r["peak_contact_pressure_pa"] for r in base])
    out: dict[str, object] = {"n": n, "strength_pa": float(base[0]["rock_strength_pa"])}
    print(f"lock study, {n} paper contacts (strength {out['strength_pa']:.3g} Pa):")
    for name, rows in runs.items():
        rng = np.random.default_rng(5)
        fb = np.array([r["peak_contact_force_n"] for r in rows])
        pb = np.array([r["peak_contact_pressure_pa"] for r in rows])
        caught = sum(r["captured"] for r in rows)
        torque = np.array([r["peak_drive_torque_nm"] for r in rows]) / limits
        lo, hi = wilson_interval(np.array([caught]), np.array([n]))
        row = {
            "captured": caught,
            "captured_wilson95": [float(lo[0]), float(hi[0])],
            "crushed": sum(r["crushed"] for r in rows),
            "changed": sum(a["captured"] != b["captured"] for a, b in zip(base, rows, strict=True)),
            "force_ratio": _paired_ratio(fa, fb, rng),
            "pressure_ratio": _paired_ratio(pa, pb, rng),
            "max_pressure_pa": float(pb.max()),
            "torque_over_holding": int(np.sum(torque > 1.0)),
            "torque_to_holding_median_max": [float(np.median(torque)), float(torque.max())],
            "reasons": dict(Counter(r["reason"] for r in rows if not r["captured"])),
        }
        out[name] = row
        print(
            f"  {name:24s} captured {caught}, crushed {row['crushed']}, {row['changed']} "
            f"changed; peak force x{row['force_ratio'][0]:.2f} "
            f"{[round(x, 2) for x in row['force_ratio'][1]]}, pressure "
            f"x{row['pressure_ratio'][0]:.2f} {[round(x, 2) for x in row['pressure_ratio'][1]]}"
            f", largest {row['max_pressure_pa']:.3g} Pa; a drive torque above its holding "
            f"limit in {row['torque_over_holding']} captures (peak / limit: median "
            f"{np.median(torque):.2f}, largest {torque.max():.1f}); failures {row['reasons']}"
        )
    return out


def _paired_ratio(a, b, rng):
    """Median of the per-case ratios b/a and its bootstrap 95 % interval (cases resampled)."""
    import numpy as np

    ratio = b / a
    boot = [np.median(rng.choice(ratio, ratio.size)) for _ in range(2000)]
    return float(np.median(ratio)), [float(x) for x in np.quantile(boot, [0.025, 0.975])]


#: Perturbations of the convergence study, beside the geometric step (column 0): the half step,
#: and the rock's initial lateral offset moved by 0.1 um and by 10 um (the terminal phase
#: delivers the offset to ~2.4 mm, ``bench_terminal``: 10 um is 240x finer than what the
#: mission can know of a contact).
PERTURBATIONS = (("halving", None), ("nudge", 1e-7), ("nudge10um", 1e-5))


def _paper_contacts(n: int) -> list[tuple[dict, float]]:
    """``n`` contacts of the paper population (seed 123): (capture inputs, lateral offset [m])."""
    import math

    from ejecta.grappler.population import sample_contacts

    pts = sample_contacts("paper", n, seed=123)
    out = []
    for i in range(n):
        kw = {
            "rock_size": float(min(pts["diameter_m"][i], 0.1)),
            "spin": float(pts["spin_rad_s"][i]),
            "rel_speed": float(pts["rel_speed_m_s"][i]),
            "seed": 1000 + i,
            "design": "auto",
            "rock.spin_tilt": math.radians(float(pts["misalign_deg"][i])),
        }
        out.append((kw, float(pts["offset_m"][i])))
    return out


def convergence_rows(n: int) -> list[tuple[dict, ...]]:
    """(geometric step, then one run per :data:`PERTURBATIONS`) for ``n`` paper contacts."""
    from ejecta.grappler.model import geometric_timestep

    rows = []
    for kw, off in _paper_contacts(n):
        sc = scenario_with(offset=off, **kw)
        h = geometric_timestep(sc)
        row = [run_capture(sc)]
        for _, nudge in PERTURBATIONS:
            if nudge is None:
                row.append(run_capture(sc, **{"sim.timestep": 0.5 * h}))
            else:
                row.append(run_capture(scenario_with(offset=off + nudge, **kw)))
        rows.append(tuple(row))
    return rows


def halving_study(n: int, levels: int) -> dict[str, object]:
    """The geometric step and ``levels - 1`` successive halvings on ``n`` paper contacts: for
    each halving, the paired median ratio of the peak force and of the peak pressure (finer /
    coarser) with its bootstrap 95 % interval, the set means, and the captures at each step."""
    import numpy as np

    from ejecta.grappler.model import geometric_timestep

    keys = ("peak_contact_force_n", "peak_contact_pressure_pa")
    vals = {k: np.zeros((n, levels)) for k in keys}
    captured = np.zeros(levels, dtype=int)
    for i, (kw, off) in enumerate(_paper_contacts(n)):
        sc = scenario_with(offset=off, **kw)
        h = geometric_timestep(sc)
        for j in range(levels):
            r = run_capture(sc, **{"sim.timestep": h / 2**j})
            captured[j] += bool(r["captured"])
            for k in keys:
                vals[k][i, j] = r[k]
    rng = np.random.default_rng(0)
    out: dict[str, object] = {"n": n, "levels": levels, "captured": captured.tolist()}
    print(
        f"halving study on {n} paper contacts, steps h .. h/{2 ** (levels - 1)}: "
        f"captured {out['captured']}"
    )
    for k in keys:
        v = vals[k]
        out[f"{k}_means"] = v.mean(axis=0).tolist()
        steps = []
        for j in range(1, levels):
            ok = (v[:, j - 1] > 0) & (v[:, j] > 0)
            med, ci = _paired_ratio(v[ok, j - 1], v[ok, j], rng)
            steps.append({"ratio": med, "ci95": ci})
        out[f"{k}_paired_median_ratios"] = steps
        print(
            f"  {k}: means {', '.join(f'{x:.4g}' for x in out[f'{k}_means'])}; paired median "
            "ratio per halving "
            + ", ".join(f"{d['ratio']:.3f} [{d['ci95'][0]:.3f}, {d['ci95'][1]:.3f}]" for d in steps)
        )
    return out


def _mean_last(x):
    import numpy as np

    return np.mean(x, axis=-1)


def _p90_last(x):
    import numpy as np

    return np.quantile(x, 0.9, axis=-1)


def convergence_study(n: int) -> dict[str, object]:
    """Halving the step against nudges of the initial offset on ``n`` paper contacts.

    Outcomes: cases whose captured / crushed result changes (issue: <= 2 %), with the Wilson
    95 % interval. Peak force and pressure, per case (the issue's reading: every case within
    10 %): the fraction of cases within 10 % and the median |change|. A nudge of the initial
    state far below what the mission can know moving single peaks as much as halving the step
    does marks the single peak as chaotic. Population figures, the ones a chaotic quantity
    has: the ratios of the means and of the 90th percentiles over the cases, and the median of
    the paired ratios, each with a paired bootstrap 95 % interval (cases resampled).
    """
    import numpy as np

    from ejecta.stats import wilson_interval

    rows = convergence_rows(n)
    rng = np.random.default_rng(0)

    def changed(j: int) -> int:
        return sum(
            r[0]["captured"] != r[j]["captured"] or r[0]["crushed"] != r[j]["crushed"] for r in rows
        )

    names = [name for name, _ in PERTURBATIONS]
    out: dict[str, object] = {"n": n}
    for j, name in enumerate(names, start=1):
        out[f"changed_{name}"] = changed(j)
    lo, hi = wilson_interval(np.array([changed(1)]), np.array([n]))
    out["changed_halving_wilson95"] = [float(lo[0]), float(hi[0])]
    out["captured"] = [sum(bool(r[j]["captured"]) for r in rows) for j in range(len(names) + 1)]
    idx = rng.integers(0, n, size=(2000, n))
    for key in ("peak_contact_force_n", "peak_contact_pressure_pa"):
        a = np.array([r[0][key] for r in rows])
        ok = a > 0
        for j, name in enumerate(names, start=1):
            b = np.array([r[j][key] for r in rows])
            ok_j = ok & (b > 0)
            lr = np.log(b[ok_j] / a[ok_j])
            pre = f"{key}_{name}"
            out[f"{pre}_within10_fraction"] = float(np.mean(np.abs(lr) <= np.log(1.1)))
            out[f"{pre}_median_abs_pct"] = 100 * (np.exp(np.median(np.abs(lr))) - 1)
            out[f"{pre}_range_pct"] = [100 * (np.exp(x) - 1) for x in (lr.min(), lr.max())]
            med, ci = _paired_ratio(a[ok_j], b[ok_j], rng)
            out[f"{pre}_paired_median_ratio"] = med
            out[f"{pre}_paired_median_ratio_ci95"] = ci
            out[f"{pre}_set_median_pct"] = 100 * (np.median(b) / np.median(a) - 1)
            for stat, fn in (("mean", _mean_last), ("p90", _p90_last)):
                out[f"{pre}_{stat}_ratio"] = float(fn(b) / fn(a))
                boot = fn(b[idx]) / fn(a[idx])
                out[f"{pre}_{stat}_ratio_ci95"] = [
                    float(x) for x in np.quantile(boot, [0.025, 0.975])
                ]
    print(
        f"convergence on {n} paper contacts: outcomes changed by halving the step "
        f"{out['changed_halving']} ({100 * out['changed_halving'] / n:.1f} %, Wilson 95 % "
        f"[{100 * lo[0]:.1f}, {100 * hi[0]:.1f}] %; target <= 2 %), by a 0.1 um nudge "
        f"{out['changed_nudge']}, by a 10 um nudge {out['changed_nudge10um']}; captured "
        f"{out['captured']} (step, {', '.join(names)})"
    )
    for key in ("peak_contact_force_n", "peak_contact_pressure_pa"):
        for name in names:
            pre = f"{key}_{name}"
            lo_, hi_ = out[f"{pre}_range_pct"]
            c_lo, c_hi = out[f"{pre}_paired_median_ratio_ci95"]
            m_lo, m_hi = out[f"{pre}_mean_ratio_ci95"]
            q_lo, q_hi = out[f"{pre}_p90_ratio_ci95"]
            print(
                f"  {key} {name:9s}: per case {lo_:+.0f} .. {hi_:+.0f} %, within 10 % "
                f"{100 * out[f'{pre}_within10_fraction']:.0f} % of cases, median |change| "
                f"{out[f'{pre}_median_abs_pct']:.0f} %; paired median ratio "
                f"{out[f'{pre}_paired_median_ratio']:.3f} [{c_lo:.3f}, {c_hi:.3f}]; mean ratio "
                f"{out[f'{pre}_mean_ratio']:.3f} [{m_lo:.3f}, {m_hi:.3f}]; p90 ratio "
                f"{out[f'{pre}_p90_ratio']:.3f} [{q_lo:.3f}, {q_hi:.3f}]"
            )
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sweep", action="store_true", help="also time a small dask sweep")
    ap.add_argument("--rock-size", type=float, default=CHECK["rock_size"], help="[m]")
    ap.add_argument("--convergence", type=int, default=0, help="contacts of the step study")
    ap.add_argument("--halvings", type=int, default=0, help="contacts of the h .. h/8 study")
    ap.add_argument("--levels", type=int, default=4, help="steps of the halving study")
    ap.add_argument("--lock-stiffness", action="store_true", help="print the lock probe")
    ap.add_argument("--lock-study", type=int, default=0, help="contacts of the lock study")
    args = ap.parse_args()
    case = {**CHECK, "rock_size": args.rock_size}
    sc = scenario_with(design="auto", **case)
    repeats = 1 if args.quick else 3
    out: dict[str, object] = {"case": case, "timestep_s": None}
    run_capture(sc)  # load the compiled kernels before timing
    full = [run_capture(sc) for _ in range(repeats)]
    rt_full = max(r["realtime_factor"] for r in full)
    rt_ctl = max(controller_only(sc)[0] for _ in range(repeats))
    rt_py = max(controller_only(sc, compiled=False)[0] for _ in range(repeats))
    bare = max(bare_stepping(sc, 2.0 if args.quick else 5.0) for _ in range(repeats))
    held = max(bare_held(sc, 1.0 if args.quick else 2.0) for _ in range(repeats))
    # Best of the repeats by the capture's own rate; the share belongs to that run.
    share = max((mujoco_share(sc) for _ in range(repeats)), key=lambda x: x[0])
    out.update(
        timestep_s=full[0]["timestep_s"],
        design=full[0]["design"],
        captured=[r["captured"] for r in full],
        ours_full_sim_s_per_wall_s=rt_full,
        ours_controller_sim_s_per_wall_s=rt_ctl,
        ours_controller_python_loop_sim_s_per_wall_s=rt_py,
        bare_mj_step_sim_s_per_wall_s=bare,
        bare_mj_step_held_sim_s_per_wall_s=held,
        ratio_full_to_bare=rt_full / bare,
        target_ratio_to_bare=TARGET_RATIO_TO_BARE,
        in_run_mj_step_sim_s_per_wall_s=share[1],
        in_run_mj_step_share_of_wall=share[2],
        target=TARGET_SIM_S_PER_WALL_S,
    )
    print(
        f"design {full[0]['design']}, timestep {full[0]['timestep_s'] * 1e3:.3f} ms, "
        f"controller 250 Hz (best of {repeats}; machine shared)"
    )
    print(f"{'':38s} {'sim s/wall s':>12s} {'vs bare':>8s} {'vs held':>8s}")
    for label, v in (
        ("ours: full capture + cage test", rt_full),
        ("ours: controller phases", rt_ctl),
        ("ours: same, Python period loop", rt_py),
        ("anchor: bare mj_step, same model", bare),
        ("anchor: bare mj_step, held rock", held),
    ):
        print(f"{label:38s} {v:12.1f} {v / bare:8.3f} {v / held:8.3f}")
    print(
        f"anchor: MuJoCo inside our capture: its mj_step calls alone run at {share[1]:.1f} sim s "
        f"per wall s, {100 * share[2]:.0f} % of the capture's wall time (capture {share[0]:.1f}; "
        f"ours / MuJoCo-in-run {share[0] / share[1]:.2f})"
    )
    if args.sweep:
        from ejecta.grappler.envelope import family_cases, run_cases, run_family_case

        grid = {
            "diameter_m": (0.012,),
            "offset_m": (0.0, 0.004),
            "rel_speed_m_s": (0.005,),
            "spin_rad_s": (1.0,),
            "misalign_deg": (0.0,),
        }
        cases = family_cases(grid, rocks=2)
        t0 = time.perf_counter()
        a = run_cases(run_family_case, cases, workers=1)
        t1 = time.perf_counter()
        b = run_cases(run_family_case, cases, workers=2)
        t2 = time.perf_counter()
        same = [r["captured"] for r in a] == [r["captured"] for r in b]
        out["sweep"] = {"cases": len(cases), "serial_s": t1 - t0, "dask2_s": t2 - t1, "same": same}
        print(
            f"sweep of {len(cases)}: serial {t1 - t0:.1f} s, 2 dask workers {t2 - t1:.1f} s, "
            f"identical: {same}"
        )
    if args.lock_stiffness:
        out["lock_stiffness"] = lock_stiffness_probe()
    if args.lock_study > 0:
        out["lock_study"] = lock_study(args.lock_study)
    if args.convergence > 0:
        out["convergence"] = convergence_study(args.convergence)
    if args.halvings > 0:
        out["halvings"] = halving_study(args.halvings, args.levels)
    path = Path("results/bench/grappler.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2, default=float))
    print(f"wrote {path}")
    ratio = rt_full / bare
    absolute = "met" if rt_full >= TARGET_SIM_S_PER_WALL_S else "missed"
    print(
        f"absolute target {TARGET_SIM_S_PER_WALL_S:.0f} sim s per wall s: {absolute} "
        f"({rt_full:.1f}; bare MuJoCo runs at {bare:.1f} here, {ISSUE_BARE_SIM_S_PER_WALL_S:.0f} "
        f"where the issue measured)"
    )
    if ratio < TARGET_RATIO_TO_BARE:
        print(
            f"TARGET MISSED: ours / bare {ratio:.3f} < {TARGET_RATIO_TO_BARE:.3f} "
            f"({TARGET_SIM_S_PER_WALL_S:.0f} / {ISSUE_BARE_SIM_S_PER_WALL_S:.0f})"
        )
        return 1
    print(
        f"target met: ours / bare {ratio:.3f} >= {TARGET_RATIO_TO_BARE:.3f} "
        f"({TARGET_SIM_S_PER_WALL_S:.0f} / {ISSUE_BARE_SIM_S_PER_WALL_S:.0f}, the issue's "
        f"target beside its anchor)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
