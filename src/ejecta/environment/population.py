"""Population runs: draw the launches of D days, propagate every particle to its outcome,
observe it, and return one row per particle.

Propagation frame. With uniform spin (``Body`` default) the dynamics in the body-fixed frame
are time-invariant, so a particle launched at t_L is propagated from tau = 0 in the launch-aligned
inertial frame ``L`` = ``N`` rotated by theta(t_L) (``L`` coincides with ``B`` at tau = 0, as
``propagate_batch`` expects of ``N`` at t0 = 0): r_L(0) = r_B, v_L(0) = v_B + w x r_B. Positions
in ``N`` follow as r_N(t_L + tau) = R_z(theta(t_L)) r_L(tau). This lets one batch hold particles
launched at any time. The Sun direction (solar radiation pressure, tide) is the one at the
launch time, rotated into ``L``, and held fixed during the flight (Bennu's Sun moves ~0.8 deg
per day; Chesley et al. 2020's longest lifetime is 6 days).

Outcomes (Chesley et al. 2020's classes): ``orbit`` when the particle swept more than one
inertial revolution about the body (whatever it did afterwards), else ``reimpact`` when it hit the
surface, ``escape`` when it left on a positive-energy path; a particle still flying at
``t_max_s`` after less than one revolution is counted as ``orbit`` (bound and long-lived) and
flagged by ``end_state = "timeout"``.

Parallelism: particles are cut into chunks of ``chunk_size`` (by particle index) and mapped over a
dask cluster (:func:`ejecta.parallel.dask_client`). Sampling happens once, on the client, from
per-day and per-event streams of :mod:`ejecta.seeding`; propagation is deterministic and per
particle; so the table is identical for any worker count.
"""

from __future__ import annotations

import math
import pickle
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ejecta.config import apply_overrides
from ejecta.dynamics import Outcome, gravity_for_propagation, propagate_batch
from ejecta.environment.config import (
    CameraConfig,
    DynamicsConfig,
    EnvironmentScenario,
    LaunchModel,
    ObservationConfig,
    OrbitConfig,
    SunConfig,
    deep_merge,
)
from ejecta.environment.launch import default_body, sample_launches, vectors
from ejecta.environment.observation import observe
from ejecta.environment.presets import get_preset

__all__ = [
    "OUTCOMES",
    "default_dynamics",
    "default_observation",
    "run_scenario",
    "sample_trajectories",
    "classify_outcomes",
    "propagate_launches",
    "resolve_launch_model",
    "run_population",
    "scenario_dynamics",
    "scenario_observation",
]

#: Outcome labels of the ``outcome`` column.
OUTCOMES = ("reimpact", "orbit", "escape")

#: ``end_state`` labels by ``ejecta.dynamics.Outcome`` code: "timeout", "impact", "escape".
_END_NAMES = np.array([o.name.lower() for o in sorted(Outcome)])


def classify_outcomes(end_code: np.ndarray, revolutions: np.ndarray) -> np.ndarray:
    """Chesley et al. (2020) classes from the propagator's end event and revolutions.

    Parameters
    ----------
    end_code : (N,) int
        ``ejecta.dynamics.Outcome`` codes (TIMEOUT, IMPACT, ESCAPE).
    revolutions : (N,) float
        Inertial angle swept about the body / 2 pi.

    Returns
    -------
    (N,) ndarray of str
        ``"orbit"`` if revolutions > 1 or timeout, else ``"reimpact"`` (impact) or ``"escape"``.
    """
    end_code = np.asarray(end_code)
    revolutions = np.asarray(revolutions, dtype=np.float64)
    if end_code.shape != revolutions.shape:
        raise ValueError(f"shapes differ: {end_code.shape} vs {revolutions.shape}")
    bad = ~np.isin(end_code, [int(o) for o in Outcome])
    if np.any(bad):
        raise ValueError(
            f"end_code must be an Outcome code {[int(o) for o in Outcome]}, "
            f"got {np.unique(end_code[bad])}"
        )
    out = np.full(end_code.shape, "orbit", dtype=object)
    multi = revolutions > 1.0
    out[(end_code == Outcome.IMPACT) & ~multi] = "reimpact"
    out[(end_code == Outcome.ESCAPE) & ~multi] = "escape"
    return out


def resolve_launch_model(
    preset: LaunchModel | str, overrides: dict[str, Any] | None
) -> LaunchModel:
    """A preset (or model) with scenario overrides merged key by key, validated."""
    base = get_preset(preset) if isinstance(preset, str) else preset
    if not overrides:
        return base
    merged = deep_merge(base.model_dump(mode="python", by_alias=True), overrides)
    return LaunchModel.model_validate(merged)


# -- bodies on workers -------------------------------------------------------------------------

_BODY_CACHE: dict[bytes, Any] = {}


def _body_spec(body: Any) -> tuple:
    if body is None:
        return ("default", "bennu")
    if isinstance(body, str | Path):
        return ("obj", str(body))
    return ("pickle", pickle.dumps(body))


def _body_from_spec(spec: tuple) -> Any:
    key = pickle.dumps(spec[:2]) if spec[0] != "pickle" else spec[1]
    if key not in _BODY_CACHE:
        if spec[0] == "default":
            _BODY_CACHE[key] = default_body()
        elif spec[0] == "obj":
            from ejecta.body import Body

            _BODY_CACHE[key] = Body.from_obj(spec[1], units="km")
        else:
            _BODY_CACHE[key] = pickle.loads(spec[1])
    return _BODY_CACHE[key]


def _resolve_body(body: Any) -> Any:
    if body is None:
        return default_body()
    if isinstance(body, str | Path):
        return _body_from_spec(_body_spec(body))
    return body


# -- propagation -------------------------------------------------------------------------------


def _propagate(
    body: Any,
    t_launch: np.ndarray,
    r0_N: np.ndarray,
    v0_N: np.ndarray,
    diameter: np.ndarray,
    density: np.ndarray,
    dyn: DynamicsConfig,
    sun: SunConfig,
    output_times: np.ndarray | None,
    t_max_s: float | None = None,
) -> Any:
    """One ``propagate_batch`` call on absolute times (t0 = launch time per particle)."""
    kwargs: dict[str, Any] = {}
    if dyn.srp:
        kwargs["srp"] = {
            "diameter": diameter,
            "density": density,
            "cr": dyn.radiation_pressure_efficiency,
            "shadow": dyn.srp_shadow,
        }
        if dyn.thermal_emission:
            kwargs["thermal"] = True
    if sun.epoch_tdb_s is not None:
        kwargs["epoch_tdb"] = sun.epoch_tdb_s
    horizon = dyn.t_max_s if t_max_s is None else t_max_s
    gravity = gravity_for_propagation(body, dyn.gravity, dyn.fast_exact_below_m)
    return propagate_batch(
        body,
        r0_N,
        v0_N,
        t_launch + horizon,
        gravity=gravity,
        t0=t_launch,
        rtol=dyn.rtol,
        tide=dyn.tide,
        escape_radius=dyn.escape_radius_m,
        output_times=output_times,
        **kwargs,
    )


def propagate_launches(
    launches: pd.DataFrame,
    body: Any,
    dynamics: DynamicsConfig,
    sun: SunConfig,
    observation: ObservationConfig | None = None,
) -> pd.DataFrame:
    """Propagate the particles of a launch table and classify (and observe) them.

    Each particle starts at its launch time from its inertial launch state (``r0_N``,
    ``v0_N`` of the table) and is followed for ``dynamics.t_max_s``. The camera takes frames
    on a global clock (multiples of ``cadence_s``), the same for all particles.

    Parameters
    ----------
    launches : DataFrame
        Rows of :func:`ejecta.environment.sample_launches`.
    body : Body
    dynamics : DynamicsConfig
    sun : SunConfig
    observation : ObservationConfig, optional
        If given and enabled, the camera model is applied at its cadence along each flight.

    Returns
    -------
    DataFrame
        Index-aligned with ``launches``: ``outcome``, ``end_state``, ``flight_time_s``,
        ``revolutions``, ``max_radius_m``, ``max_altitude_m`` (above the launch point's radius),
        ``land_lat_deg``, ``land_lon_deg``, ``land_facet`` (NaN / -1 unless it landed),
        ``observed``, ``frames_detected``, ``longest_track_frames``, ``first_detection_s``.
    """
    n = len(launches)
    t_l = launches["launch_time_s"].to_numpy(float)
    r_B = vectors(launches, "r0_B")
    r0_N = vectors(launches, "r0_N")
    v0_N = vectors(launches, "v0_N")
    diameter = launches["diameter_m"].to_numpy(float)
    density = launches["density_kg_m3"].to_numpy(float)
    obs_on = observation is not None and observation.enabled and n > 0
    out_t = None
    if obs_on:
        cad = observation.camera.cadence_s
        k0 = math.floor(t_l.min() / cad) + 1
        k1 = math.ceil((t_l.max() + dynamics.t_max_s) / cad)
        out_t = cad * np.arange(k0, k1 + 1, dtype=np.float64)
    res = _propagate(body, t_l, r0_N, v0_N, diameter, density, dynamics, sun, out_t)
    end = np.asarray(res.outcome, dtype=np.int64)
    revs = np.asarray(res.revolutions, dtype=float)
    t_end = np.asarray(res.t_end, dtype=float)
    landed = end == Outcome.IMPACT
    lat = np.where(landed, np.asarray(res.impact_lat_deg, dtype=float), np.nan)
    lon = np.where(landed, np.asarray(res.impact_lon_deg, dtype=float), np.nan)
    facet = np.where(landed, np.asarray(res.impact_facet, dtype=np.int64), -1)
    r0 = np.linalg.norm(r_B, axis=1)
    cols: dict[str, Any] = {
        "outcome": classify_outcomes(end, revs),
        "end_state": _END_NAMES[end],
        "flight_time_s": t_end - t_l,
        "revolutions": revs,
        "max_radius_m": np.asarray(res.max_radius, dtype=float),
        "max_altitude_m": np.asarray(res.max_radius, dtype=float) - r0,
        "land_lat_deg": lat,
        "land_lon_deg": lon,
        "land_facet": facet.astype(np.int64),
    }
    if obs_on:
        valid = (
            np.asarray(res.valid, dtype=bool)
            & (out_t[None, :] > t_l[:, None])
            & (out_t[None, :] <= t_end[:, None])
        )
        # frames outside the flight are masked; park them far away so no geometry test trips
        traj_N = np.where(valid[..., None], np.asarray(res.trajectories, dtype=float), 1e9)
        ob = observe(traj_N, out_t, valid, diameter, body, observation, sun)
        cols.update(
            observed=ob["observed"],
            frames_detected=ob["frames_detected"].astype(np.int64),
            longest_track_frames=ob["longest_track"].astype(np.int64),
            first_detection_s=ob["first_detection_s"],
        )
    else:
        cols.update(
            observed=np.zeros(n, dtype=bool),
            frames_detected=np.zeros(n, dtype=np.int64),
            longest_track_frames=np.zeros(n, dtype=np.int64),
            first_detection_s=np.full(n, np.nan),
        )
    return pd.DataFrame(cols, index=launches.index)


def _identity(x: Any) -> Any:
    return x


def _chunk_task(
    body_spec: tuple,
    launches: pd.DataFrame,
    dyn: DynamicsConfig,
    sun: SunConfig,
    obs: ObservationConfig,
) -> pd.DataFrame:
    body = _body_from_spec(body_spec)
    return propagate_launches(launches, body, dyn, sun, obs)


def run_population(
    preset: LaunchModel | str = "paper",
    days: float = 45.0,
    seed: int = 0,
    *,
    body: Any = None,
    dynamics: DynamicsConfig | None = None,
    sun: SunConfig | None = None,
    observation: ObservationConfig | None = None,
    launch_overrides: dict[str, Any] | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    chunk_size: int = 64,
    use_dask: bool | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """Launch, propagate, classify and observe a population of ejected particles.

    Parameters
    ----------
    preset : LaunchModel or {"paper", "literature"}
        Launch model (``PRESETS``); its name is recorded in the ``preset`` column.
    days : float
        Length of the period [day].
    seed : int
        Root seed (>= 0).
    body : Body, str or None
        The body; a str is an OBJ path (km); None: ``Body.default("bennu")``.
    dynamics : DynamicsConfig, optional
        Gravity model, t_max, SRP/tide ... (default: the preset's recommended
        :func:`default_dynamics`).
    sun : SunConfig, optional
    observation : ObservationConfig, optional
        Default :func:`default_observation` of the preset; pass
        ``ObservationConfig(enabled=False)`` to skip.
    launch_overrides : dict, optional
        Keys merged onto the preset (scenario ``[environment.launch]``).
    workers, scheduler :
        Dask workers (LocalCluster) or an existing scheduler's address.
    chunk_size : int
        Particles per task.
    use_dask : bool, optional
        Default: dask unless ``workers == 1`` and no scheduler (then in-process; same table).
    progress : callable, optional
        ``progress(done, total)`` called as chunks complete.

    Returns
    -------
    DataFrame
        The launch columns of :func:`sample_launches` plus those of
        :func:`propagate_launches`, one row per particle, ordered by ``particle_id``.
    """
    model = resolve_launch_model(preset, launch_overrides)
    dyn = dynamics or default_dynamics(model.name)
    sun = sun or SunConfig()
    obs = observation or default_observation(model.name)
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be >= 1, got {chunk_size}")
    spec = _body_spec(body)
    body_obj = _resolve_body(body)
    launches = sample_launches(model, days, seed, body=body_obj, sun=sun)
    n = len(launches)
    chunks = [launches.iloc[i : i + chunk_size] for i in range(0, n, chunk_size)]
    parts: list[pd.DataFrame] = []
    dask_on = use_dask if use_dask is not None else (workers > 1 or scheduler is not None)
    if not dask_on:
        for k, ch in enumerate(chunks):
            parts.append(propagate_launches(ch, body_obj, dyn, sun, obs))
            if progress:
                progress(min((k + 1) * chunk_size, n), n)
    else:
        from dask.distributed import as_completed

        from ejecta.parallel import dask_client

        with dask_client(workers, scheduler) as client:
            # A computed future, not scattered data: if the worker holding it dies, the scheduler
            # recomputes it from the graph (scattered data is lost with its worker).
            spec_f = client.submit(_identity, spec, pure=False)
            futs = [
                client.submit(_chunk_task, spec_f, ch, dyn, sun, obs, pure=False) for ch in chunks
            ]
            order = {f.key: i for i, f in enumerate(futs)}
            got: dict[int, pd.DataFrame] = {}
            done = 0
            for f in as_completed(futs):
                got[order[f.key]] = f.result()
                done += len(chunks[order[f.key]])
                if progress:
                    progress(done, n)
            parts = [got[i] for i in range(len(chunks))]
    if parts:
        res = pd.concat(parts)
    else:
        res = propagate_launches(launches, body_obj, dyn, sun, ObservationConfig(enabled=False))
    table = pd.concat([launches, res], axis=1)
    table.attrs["preset"] = model.name
    return table.reset_index(drop=True)


def default_dynamics(preset_name: str) -> DynamicsConfig:
    """Recommended propagation options per preset: the ``paper`` preset uses gravity and spin
    only (as the paper's simple experiment); ``literature`` adds solar radiation pressure (with
    the body's shadow) and the pressure of the body's thermal emission, the physics that
    McMahon et al. (2020) need for multi-orbit particles."""
    if preset_name == "literature":
        return DynamicsConfig(srp=True, thermal_emission=True)
    return DynamicsConfig()


def default_observation(preset_name: str) -> ObservationConfig:
    """Default observation model per preset. ``literature``: the selection that turns the
    launched population into a sample like Chesley et al. (2020)'s 313 fitted trajectories
    (calibrated, :mod:`ejecta.environment.presets`): the mothership on a 1.4 km orbit, a camera
    that detects 1.5 mm at 1 km, imaging in 2 h windows every 12 h, 45 min (9 frames) of
    continuous track; ``paper``: the defaults (1.75 km orbit, 3.5 mm at 1 km, calibrated to the
    paper's 13 of 26 per day, continuous imaging, 3 frames)."""
    if preset_name == "literature":
        return ObservationConfig(
            orbit=OrbitConfig(radius_m=1400.0),
            camera=CameraConfig(
                min_diameter_at_ref_m=0.0015,
                min_track_frames=9,
                monitoring_window_s=2 * 3600.0,
                monitoring_period_s=12 * 3600.0,
            ),
        )
    return ObservationConfig()


def scenario_dynamics(scenario: EnvironmentScenario) -> DynamicsConfig:
    """The preset's :func:`default_dynamics` with the scenario's explicit settings on top."""
    base = default_dynamics(scenario.preset)
    return base if scenario.dynamics is None else _overlay(base, scenario.dynamics)


def scenario_observation(scenario: EnvironmentScenario) -> ObservationConfig:
    """The preset's :func:`default_observation` with the scenario's explicit settings on top."""
    base = default_observation(scenario.preset)
    return base if scenario.observation is None else _overlay(base, scenario.observation)


def _overlay(base: Any, override: Any) -> Any:
    """``base`` with the fields that ``override`` set explicitly (recursively for models), so
    that a scenario's partial ``[environment.dynamics]`` keeps the preset's other defaults."""
    update: dict[str, Any] = {}
    for name in override.model_fields_set:
        value = getattr(override, name)
        current = getattr(base, name)
        if hasattr(value, "model_fields_set") and hasattr(current, "model_fields_set"):
            value = _overlay(current, value)
        update[name] = value.model_dump() if hasattr(value, "model_dump") else value
    # validated again: a merged config must satisfy the cross-field rules too
    return type(base).model_validate({**base.model_dump(), **update})


def run_scenario(
    scenario: EnvironmentScenario,
    progress: Callable[[int, int], None] | None = None,
    **overrides: Any,
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Run a validated scenario; returns (table, resolved config dict for the manifest).

    ``overrides`` (``days=2``, ``seed=3``, dotted keys as ``**{"dynamics.t_max_s": 3600.0}``)
    go through :func:`ejecta.config.apply_overrides`, validated like the file; a ``None`` sets
    the field to None (leave an option out to keep the scenario's value).
    """
    sc = apply_overrides(scenario, overrides, "run_scenario overrides") if overrides else scenario
    model = resolve_launch_model(sc.preset, sc.launch)
    dyn = scenario_dynamics(sc)
    obs = scenario_observation(sc)
    body: Any = sc.shape_path if sc.shape_path else None
    t0 = time.perf_counter()
    table = run_population(
        model,
        sc.days,
        sc.seed,
        body=body,
        dynamics=dyn,
        sun=sc.sun,
        observation=obs,
        workers=sc.workers,
        scheduler=sc.scheduler,
        chunk_size=sc.chunk_size,
        progress=progress,
    )
    resolved = {
        "scenario": sc.model_dump(mode="json"),
        "launch_model": model.model_dump(mode="json", by_alias=True),
        "dynamics": dyn.model_dump(mode="json"),
        "observation": obs.model_dump(mode="json"),
        "elapsed_s": time.perf_counter() - t0,
    }
    return table, resolved


def sample_trajectories(
    table: pd.DataFrame,
    body: Any,
    dynamics: DynamicsConfig,
    sun: SunConfig | None = None,
    rows: np.ndarray | None = None,
    dt_s: float = 60.0,
    t_max_s: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Re-propagate some particles of a table and return their body-fixed paths.

    Parameters
    ----------
    table : DataFrame
        A launch or population table.
    body : Body
    dynamics : DynamicsConfig
    sun : SunConfig, optional
    rows : (K,) int array, optional
        Row positions to follow (default all).
    dt_s : float
        Output step [s] after each particle's launch.
    t_max_s : float, optional
        Shorter horizon than ``dynamics.t_max_s`` for plotting.

    Returns
    -------
    traj_B : (K, T, 3) ndarray [m] at launch + k dt_s; valid : (K, T) bool ndarray
    """
    sun = sun or SunConfig()
    sub = table if rows is None else table.iloc[np.asarray(rows)]
    horizon = min(t_max_s or dynamics.t_max_s, dynamics.t_max_s)
    taus = np.arange(0.0, horizon + 0.5 * dt_s, dt_s)
    traj_B = np.zeros((len(sub), taus.size, 3))
    valid = np.zeros((len(sub), taus.size), dtype=bool)
    # one call per particle: output times are absolute and shared within a call
    for k in range(len(sub)):
        one = sub.iloc[k : k + 1]
        t_l = one["launch_time_s"].to_numpy(float)
        ts = t_l[0] + taus
        res = _propagate(
            body,
            t_l,
            vectors(one, "r0_N"),
            vectors(one, "v0_N"),
            one["diameter_m"].to_numpy(float),
            one["density_kg_m3"].to_numpy(float),
            dynamics,
            sun,
            ts,
            t_max_s=horizon,
        )
        r_N = np.asarray(res.trajectories, dtype=float)[0]
        ok = np.asarray(res.valid, dtype=bool)[0] & (ts <= float(res.t_end[0]))
        C = np.asarray(body.dcm_NB(ts)).reshape(-1, 3, 3)
        traj_B[k] = np.einsum("tji,tj->ti", C, r_N)
        valid[k] = ok
        if ok.any() and not ok[-1]:  # show the landing point
            last = int(np.flatnonzero(ok)[-1])
            if last + 1 < taus.size:
                traj_B[k, last + 1] = np.asarray(res.r_end_B, dtype=float)[0]
                valid[k, last + 1] = True
    return traj_B, valid
