"""Tracking: simulate the camera, run a filter, judge it; single runs and seeded Monte Carlo.

:func:`track` is the entry point for other rooms (the mission decides "filter converged" with
it); :func:`run_tracking` is the Monte Carlo behind ``ejecta nav run``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ejecta.core import nav_geometry as _k
from ejecta.core.nav_args import STATUS_LOST_PD
from ejecta.nav.config import NavRunConfig, NavScenario
from ejecta.nav.consistency import nees as _nees
from ejecta.nav.consistency import summarize
from ejecta.nav.filters import (
    DEFAULT_FILTER,
    STATUS_NAMES,
    FilterResult,
    FilterSpec,
    NavFilter,
    concat_results,
    get_filter,
    is_positive_definite,
)
from ejecta.nav.scenario import Truth, make_truth
from ejecta.seeding import case_rng

AXES = ("x", "y", "z")


@dataclass
class TrackResult:
    """One tracking run.

    Attributes
    ----------
    converged : bool
        Track not lost and the particle's 1-sigma RSS position stays below the threshold from
        ``convergence_time`` to the end (a covariance test: what the spacecraft itself knows).
    convergence_time : float or None [s]
        First epoch from which the criterion holds (None if never).
    x_particle, P_particle : (6,), (6, 6)
        Estimated particle [r, v] (inertial, Bennu-centred [m, m/s]) and covariance at the end.
    x_spacecraft, P_spacecraft : (6,), (6, 6)
        Same for the spacecraft.
    t_end : float [s]
        Last epoch of the track (the last frame in reach when the particle left the view).
    end_reason : str
        ``"duration"``, ``"landed"`` (the particle reached the surface), ``"left the view"``
        (beyond ``max_range_m`` at the end) or why the filter lost the track.
    errors : (T, 12)
        Estimate minus truth [r_s, v_s, r_p, v_p].
    nees : (T,)
        NEES of the 12-state error (dof 12).
    filter : FilterResult
    """

    converged: bool
    convergence_time: float | None
    x_particle: np.ndarray
    P_particle: np.ndarray
    x_spacecraft: np.ndarray
    P_spacecraft: np.ndarray
    t_end: float
    end_reason: str
    errors: np.ndarray
    nees: np.ndarray
    filter: FilterResult
    valid: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    @property
    def final_position_error(self) -> dict[str, float]:
        """Final position error norms {"spacecraft": m, "particle": m}."""
        e = self.errors[-1]
        return {
            "spacecraft": float(np.linalg.norm(e[0:3])),
            "particle": float(np.linalg.norm(e[6:9])),
        }


def _convergence(
    times: np.ndarray, P: np.ndarray, threshold: float, lost: bool
) -> tuple[bool, float | None]:
    sig = np.sqrt(np.trace(P[:, 6:9, 6:9], axis1=1, axis2=2))
    bad = ~(sig < threshold)
    if lost or bad[-1]:
        return False, None
    idx = np.flatnonzero(bad)
    k = 0 if idx.size == 0 else int(idx[-1]) + 1
    return True, float(times[k])


def track(
    truth_sc: np.ndarray,
    truth_particle: np.ndarray,
    times: np.ndarray,
    *,
    mu: float,
    noise_rad: float = 1e-4,
    filter: str | FilterSpec = DEFAULT_FILTER,
    seed: int | np.random.Generator = 0,
    use_bennu: bool = False,
    noise_bennu_rad: float | None = None,
    sigma_pos_m: float = 10.0,
    sigma_vel_m_s: float = 1e-3,
    x0: np.ndarray | None = None,
    P0: np.ndarray | None = None,
    dropout_probability: float = 0.0,
    occultation_radius_m: float | None = None,
    max_range_m: float = np.inf,
    maneuvers: list[tuple[float, np.ndarray]] | None = None,
    converge_sigma_m: float = 2.0,
    landed: bool = False,
    gravity: object | None = None,
    spin: tuple[float, float] | None = None,
) -> TrackResult:
    """Track a particle from a spacecraft with line-of-sight measurements only.

    Simulates the camera along given true trajectories, runs a registered filter, and reports
    convergence and the final estimate (what the mission needs to plan an intercept).

    Parameters
    ----------
    truth_sc, truth_particle : (T, 6)
        True inertial Bennu-centred [r, v] of spacecraft and particle at ``times`` [m, m/s].
    times : (T,) [s]
        Camera epochs (frame interval = spacing). Truncate them where the particle lands.
    mu : float [m^3/s^2]
        Gravitational parameter the filter assumes (Bennu: 4.892, Scheeres et al. 2019).
    noise_rad : float [rad]
        1-sigma angular noise per axis of the particle line of sight.
    filter : str or FilterSpec
        Name in :data:`ejecta.nav.FILTERS` (default: the consistent ``iekf12``).
    seed : int or Generator
        Seed of the initial-error and noise draws.
    use_bennu, noise_bennu_rad
        Also measure the line of sight to Bennu's centre, with its noise [rad].
    sigma_pos_m, sigma_vel_m_s
        Initial 1-sigma error per axis of both bodies (when ``x0``/``P0`` are not given); the
        initial estimate is drawn as truth + N(0, P0).
    x0, P0 : (12,), (12, 12), optional
        An explicit initial estimate [r_s, v_s, r_p, v_p] and covariance.
    dropout_probability : float
        Chance that a frame is lost.
    occultation_radius_m : float, optional
        Frames where the segment spacecraft->particle crosses this sphere are lost.
    max_range_m : float
        Frames beyond this range are lost (the particle is too faint).
    maneuvers : list of (t [s], dv (3,) [m/s]), optional
        Known impulsive spacecraft burns, applied to the estimate at the first epoch >= t (the
        truth must already contain them).
    converge_sigma_m : float [m]
        Convergence threshold on the particle's 1-sigma RSS position.
    landed : bool
        The truth ends because the particle reached the surface (reported as the end reason).
    gravity, spin : optional
        The filter's own body-fixed field and the body's (spin rate, spin acceleration), for
        12-state filters (see :class:`ejecta.nav.NavFilter`); default: the point mass ``mu``.

    Returns
    -------
    TrackResult
    """
    times = np.ascontiguousarray(times, dtype=np.float64)
    xs = np.ascontiguousarray(truth_sc, dtype=np.float64)
    xp = np.ascontiguousarray(truth_particle, dtype=np.float64)
    T = times.shape[0]
    if xs.shape != (T, 6) or xp.shape != (T, 6):
        raise ValueError(
            f"truth_sc and truth_particle must be ({T}, 6), got {xs.shape}, {xp.shape}"
        )
    if not np.all(np.isfinite(xs)) or not np.all(np.isfinite(xp)):
        raise ValueError("truth trajectories must be finite (truncate times at the landing)")
    if not 0.0 <= dropout_probability < 1.0:
        raise ValueError(f"dropout_probability must be in [0, 1), got {dropout_probability}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    spec = get_filter(filter)
    nf = NavFilter(
        spec,
        mu,
        noise_rad,
        use_bennu=use_bennu,
        eps_bennu=noise_bennu_rad,
        gravity=gravity,
        spin=spin,
    )
    x_true0 = np.r_[xs[0], xp[0]]
    if P0 is None:
        sig = np.r_[[sigma_pos_m] * 3, [sigma_vel_m_s] * 3, [sigma_pos_m] * 3, [sigma_vel_m_s] * 3]
        P0 = np.diag(sig**2)
    P0 = np.asarray(P0, dtype=np.float64)
    if x0 is None:
        L = np.linalg.cholesky(P0)
        x0 = x_true0 + L @ rng.standard_normal(12)
    noise = rng.standard_normal((T, 4))
    eb = noise_rad if noise_bennu_rad is None else noise_bennu_rad
    z_p, z_b = _k.simulate_measurements(
        np.ascontiguousarray(xs[:, :3]), np.ascontiguousarray(xp[:, :3]), noise_rad, eb, noise
    )
    drop = rng.random(T) < dropout_probability
    valid = ~drop
    if occultation_radius_m is not None:
        valid &= ~_k.occulted(
            np.ascontiguousarray(xs[:, :3]), np.ascontiguousarray(xp[:, :3]), occultation_radius_m
        )
    if np.isfinite(max_range_m):
        valid &= np.linalg.norm(xp[:, :3] - xs[:, :3], axis=1) <= max_range_m
    res = _run_with_maneuvers(nf, times, z_p, z_b, valid, np.asarray(x0, float), P0, maneuvers)
    err = res.x - np.c_[xs, xp]
    ne = _nees(err, res.P)
    conv, tconv = _convergence(times, res.P, converge_sigma_m, res.lost)
    reason = res.status if res.lost else ("landed" if landed else "duration")
    t_end = float(times[-1])
    out_of_range = np.linalg.norm(xp[:, :3] - xs[:, :3], axis=1) > max_range_m
    if not res.lost and out_of_range[-1]:
        # the particle left the camera's reach for good: the track ends at the last frame
        seen = np.flatnonzero(~out_of_range)
        reason = "left the view"
        t_end = float(times[seen[-1]]) if seen.size else float(times[0])
    return TrackResult(
        converged=conv,
        convergence_time=tconv,
        x_particle=res.x[-1, 6:12].copy(),
        P_particle=res.P[-1, 6:12, 6:12].copy(),
        x_spacecraft=res.x[-1, 0:6].copy(),
        P_spacecraft=res.P[-1, 0:6, 0:6].copy(),
        t_end=t_end,
        end_reason=reason,
        errors=err,
        nees=ne,
        filter=res,
        valid=valid,
    )


def _run_with_maneuvers(
    nf: NavFilter,
    times: np.ndarray,
    z_p: np.ndarray,
    z_b: np.ndarray,
    valid: np.ndarray,
    x0: np.ndarray,
    P0: np.ndarray,
    maneuvers: list[tuple[float, np.ndarray]] | None,
) -> FilterResult:
    if not maneuvers:
        return nf.run(times, z_p, x0, P0, z_b=z_b, valid=valid)
    cuts = sorted(int(np.searchsorted(times, t - 1e-9)) for t, _ in maneuvers)
    dvs = [np.asarray(dv, float) for _, dv in sorted(maneuvers, key=lambda m: m[0])]
    parts: list[FilterResult] = []
    start, x, P = 0, x0, P0
    for cut, dv in [*zip(cuts, dvs, strict=True), (len(times) - 1, None)]:
        sl = slice(start, cut + 1)
        v = valid[sl].copy()
        if start > 0:
            v[0] = False  # that frame was already used at the end of the previous leg
        r = nf.run(times[sl], z_p[sl], x, P, z_b=z_b[sl], valid=v)
        parts.append(r)
        x = r.x[-1].copy()
        P = r.P[-1].copy()
        if dv is not None and not r.lost and not is_positive_definite(P):
            # the leg ended on a propagation step, which the kernel's health check (run after
            # updates) does not see: the same verdict as the kernel's, not a crash of the run
            r.lost, r.status, r.t_lost = True, STATUS_NAMES[STATUS_LOST_PD], float(times[cut])
        if dv is not None:
            x[3:6] += dv
        start = cut
        if r.lost:
            break
    res = concat_results(parts, times)
    res.filter_name = nf.spec.name
    return res


# ----------------------------------------------------------------------------------------------
# Monte Carlo


def _filter_field(cfg: NavScenario, truth: Truth) -> tuple[Any, Any]:
    if cfg.filter_gravity == "point_mass":
        return None, None
    body = truth.body
    if body is None:
        from ejecta.body import Body

        body = Body.default(cfg.body)
    return body.gravity_model(cfg.filter_gravity), (body.spin_rate, body.spin_accel)


def _track_case(
    cfg: NavScenario, truth: Truth, filt: str | FilterSpec, seed: int, i: int
) -> dict[str, Any]:
    rng = case_rng(seed, i)
    grav, spin = _filter_field(cfg, truth)
    man = None
    if cfg.maneuver is not None:
        man = [(cfg.maneuver.time_h * 3600.0, np.asarray(cfg.maneuver.dv_m_s))]
    r = track(
        truth.x_s,
        truth.x_p,
        truth.times,
        mu=truth.mu,
        noise_rad=cfg.noise_rad,
        filter=filt,
        seed=rng,
        use_bennu=cfg.bennu_los,
        noise_bennu_rad=cfg.noise_bennu_rad,
        sigma_pos_m=cfg.sigma_pos_m,
        sigma_vel_m_s=cfg.sigma_vel_m_s,
        dropout_probability=cfg.dropout_probability,
        occultation_radius_m=truth.surface_radius if cfg.occultation else None,
        max_range_m=cfg.max_range_m,
        maneuvers=man,
        converge_sigma_m=cfg.converge_sigma_m,
        landed=truth.landed,
        gravity=grav,
        spin=spin,
    )
    return {
        "errors": r.errors,
        "sigma": np.sqrt(np.einsum("tii->ti", r.filter.P)),
        "nees": r.nees,
        "nis": r.filter.nis,
        "nis_dof": r.filter.nis_dof,
        "lost": r.filter.lost,
        "converged": r.converged,
        "convergence_time": r.convergence_time,
        "accepted": r.filter.accepted,
    }


def run_tracking(config: NavRunConfig, *, filter: str | None = None) -> dict[str, Any]:
    """Seeded Monte Carlo of one filter on one scenario (``ejecta nav run``).

    Each case i draws its initial error, noise and dropouts from ``case_rng(seed, i)``; the truth
    is the scenario's nominal. Cases run on dask when ``workers > 1`` (same results whatever the
    worker count).

    Returns
    -------
    dict with ``summary`` (JSON-able), ``history`` (a long DataFrame: run, t, errors, sigmas,
    nees, nis) and ``truth``.
    """
    import pandas as pd

    cfg = config.scenario
    fname = filter or config.filter
    spec = get_filter(fname)
    t0 = time.perf_counter()
    truth = make_truth(cfg)
    runs = config.runs
    if config.workers > 1 or config.scheduler:
        from ejecta.parallel import dask_client

        with dask_client(config.workers, config.scheduler) as client:
            futs = [
                client.submit(_track_case, cfg, truth, spec, config.seed, i, pure=False)
                for i in range(runs)
            ]
            cases = client.gather(futs)
    else:
        cases = [_track_case(cfg, truth, spec, config.seed, i) for i in range(runs)]
    wall = time.perf_counter() - t0
    E = np.stack([c["errors"] for c in cases])
    NE = np.stack([c["nees"] for c in cases])
    NI = np.stack([c["nis"] for c in cases])
    lost = np.array([c["lost"] for c in cases])
    NE_ok = NE.copy()
    nees_sum = summarize(NE_ok, 12)
    nis_sum = summarize(NI, cases[0]["nis_dof"])
    fin = E[:, -1]
    ctimes = [c["convergence_time"] for c in cases if c["converged"]]
    summary = {
        "filter": spec.name,
        "filter_description": spec.description,
        "runs": runs,
        "seed": config.seed,
        "anees": nees_sum["mean"],
        "anees_band": nees_sum["band"],
        "anees_final": nees_sum["final"],
        "anees_in_band_fraction": nees_sum["in_band_fraction"],
        "nees_dof": 12,
        "anis": nis_sum["mean"],
        "anis_band": nis_sum["band"],
        "anis_in_band_fraction": nis_sum["in_band_fraction"],
        "nis_dof": nis_sum["dof"],
        "final_position_error_m": {
            "spacecraft": float(np.sqrt(np.mean(np.sum(fin[:, 0:3] ** 2, 1)))),
            "particle": float(np.sqrt(np.mean(np.sum(fin[:, 6:9] ** 2, 1)))),
        },
        "final_velocity_error_m_s": {
            "spacecraft": float(np.sqrt(np.mean(np.sum(fin[:, 3:6] ** 2, 1)))),
            "particle": float(np.sqrt(np.mean(np.sum(fin[:, 9:12] ** 2, 1)))),
        },
        "track_hours": float(truth.t_end / 3600.0),
        "particle_landed": truth.landed,
        "frames": int(len(truth.times)),
        "lost_runs": int(lost.sum()),
        "converged_runs": int(len(ctimes)),
        "median_convergence_time_h": float(np.median(ctimes) / 3600.0) if ctimes else None,
        "wall_s": wall,
    }
    rows = []
    for i, c in enumerate(cases):
        d = {"run": np.full(len(truth.times), i), "t_s": truth.times}
        for b, name in ((0, "sc"), (6, "p")):
            for q, qn in ((0, "r"), (3, "v")):
                for a, an in enumerate(AXES):
                    d[f"err_{name}_{qn}{an}"] = c["errors"][:, b + q + a]
                    d[f"sig_{name}_{qn}{an}"] = c["sigma"][:, b + q + a]
        d["nees"] = c["nees"]
        d["nis"] = c["nis"]
        d["accepted"] = c["accepted"]
        rows.append(pd.DataFrame(d))
    history = pd.concat(rows, ignore_index=True)
    return {"summary": summary, "history": history, "truth": truth}
