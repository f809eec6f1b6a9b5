"""The other rooms' pieces, behind one object, with provenance.

:class:`Providers` gives the timeline everything it needs from below (body, propagation, Lambert,
ejection events, navigation, thrusters, capture envelope), each from the owning room's module;
``sources`` names what ran with its options, and manifests and reports print it.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ejecta import dynamics, lambert
from ejecta.constants import get_body_constants
from ejecta.environment import sample_launches
from ejecta.mission.config import MissionScenario
from ejecta.nav import FILTERS


@dataclass
class Trajectory:
    """Sampled trajectory: ``times (T,)`` [s] and inertial ``states (T,6)`` [m, m/s]; the last
    sample is the end (event or cap). ``outcome``: 0 timeout, 1 impact, 2 escape."""

    times: np.ndarray
    states: np.ndarray
    outcome: int

    @property
    def t_end(self) -> float:
        return float(self.times[-1])

    def state_at(self, t: float | np.ndarray) -> np.ndarray:
        """Cubic Hermite interpolation of the state at ``t`` (clipped to the span) -> (...,6)."""
        t = np.clip(np.asarray(t, dtype=float), self.times[0], self.times[-1])
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        t0 = self.times[k]
        h = self.times[k + 1] - t0
        s = np.where(h > 0, (t - t0) / np.where(h > 0, h, 1.0), 0.0)
        p0 = self.states[k, :3]
        p1 = self.states[k + 1, :3]
        m0 = self.states[k, 3:] * h[..., None]
        m1 = self.states[k + 1, 3:] * h[..., None]
        s_ = s[..., None]
        h00 = 2 * s_**3 - 3 * s_**2 + 1
        h10 = s_**3 - 2 * s_**2 + s_
        h01 = -2 * s_**3 + 3 * s_**2
        h11 = s_**3 - s_**2
        pos = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1
        hh = np.where(h > 0, h, 1.0)[..., None]
        vel = (
            (6 * s_**2 - 6 * s_) * p0
            + (3 * s_**2 - 4 * s_ + 1) * m0
            + (-6 * s_**2 + 6 * s_) * p1
            + (3 * s_**2 - 2 * s_) * m1
        ) / hh
        return np.concatenate((pos, vel), axis=-1)


@dataclass
class Providers:
    """Everything the timeline takes from the other rooms, resolved once per process."""

    scenario: MissionScenario
    sources: dict[str, str] = field(default_factory=dict)
    body: Any = None
    mu: float = 0.0
    radius_ref: float = 0.0
    brillouin: float = 0.0
    spin_rate: float = 0.0
    gravity: str = ""
    _surrogate: Any = None
    _envelope: Any = None
    _thrusters: Any = None
    _obs_config: Any = None
    _sun_config: Any = None
    _surface_grid: Any = None
    _run_capture: Any = None
    _best_dir: dict[int, tuple[np.ndarray, float]] = field(default_factory=dict)
    counters: dict[str, int] = field(default_factory=lambda: {"surrogate": 0, "exact": 0})

    def __post_init__(self) -> None:
        self._resolve_body()
        self._resolve_propagation()
        self._resolve_lambert()
        self._resolve_environment()
        self._resolve_nav()
        self._resolve_thrusters()
        self._resolve_capture()

    # ---------------------------------------------------------------- resolution
    def _resolve_body(self) -> None:
        from ejecta.body import Body

        name = self.scenario.campaign.body
        consts = get_body_constants(name)
        self.body = Body.default(name)
        self.brillouin = float(self.body.shape.max_radius)
        self.sources["body"] = f"ejecta.body.Body.default({name!r})"
        self.mu = float(consts.gm)
        self.radius_ref = float(consts.radius_vol_eq)
        self.spin_rate = float(consts.spin_rate)

    def _resolve_propagation(self) -> None:
        name = self.scenario.campaign.gravity
        shell = self.scenario.campaign.fast_exact_below_m
        try:
            self.gravity = dynamics.gravity_for_propagation(self.body, name, shell)
        except KeyError as err:
            raise ValueError(f"campaign.gravity: {err.args[0]}") from None
        self.sources["propagation"] = f"ejecta.dynamics (gravity={name}, exact shell {shell} m)"

    def _resolve_lambert(self) -> None:
        self.sources["lambert"] = "ejecta.lambert.solve_batch"
        if self.scenario.guidance.method == "surrogate":
            from ejecta.guidance import load_default_surrogate  # errors before work starts

            self._surrogate = load_default_surrogate()
            self.sources["guidance"] = (
                "ejecta.guidance default surrogate (prograde arcs inside its training domain; "
                "exact Lambert elsewhere and for returns)"
            )
        else:
            self.sources["guidance"] = "exact Lambert"

    def _resolve_environment(self) -> None:
        from ejecta.environment.config import (
            CameraConfig,
            ObservationConfig,
            OrbitConfig,
            SunConfig,
        )

        self.sources["environment"] = (
            f"ejecta.environment.sample_launches (preset={self.scenario.environment.preset}); "
            "particle spin: log-uniform 0.05-5 rad/s (assumption)"
        )
        ms = self.scenario.mothership
        # same orbit as ejecta.mission.phases.mothership_state: the environment's in-plane
        # axes are (-y, -z) for a terminator orbit where ours are (y, z), hence phase 180 deg
        self._obs_config = ObservationConfig(
            orbit=OrbitConfig(
                radius_m=ms.orbit_radius_m,
                normal_from_sun_deg=0.0 if ms.orbit == "terminator" else 90.0,
                phase0_deg=180.0 if ms.orbit == "terminator" else 0.0,
            ),
            camera=CameraConfig(
                cadence_s=ms.camera_cadence_s,
                min_diameter_at_ref_m=ms.detect_diameter_at_1km_m,
                ref_range_m=1000.0,
                min_track_frames=ms.min_track_frames,
            ),
        )
        self._sun_config = SunConfig()
        self.sources["observation"] = (
            "ejecta.environment.observe (nadir camera, Lambert-sphere phase, eclipse, occultation)"
        )

    def _resolve_nav(self) -> None:
        name = self.scenario.tracking.filter
        if name not in FILTERS:
            raise ValueError(f"tracking.filter must be one of {sorted(FILTERS)}, got {name!r}")
        self.sources["nav"] = f"ejecta.nav.track (filter={name})"

    def _resolve_thrusters(self) -> None:
        from ejecta import thrusters as thr

        term = self.scenario.terminal
        if term.allocator not in thr.ALLOCATORS:
            raise ValueError(
                f"terminal.allocator must be one of {sorted(thr.ALLOCATORS)}, "
                f"got {term.allocator!r}"
            )
        if term.layout == "default":
            layout = thr.load_default_layout()
        else:
            path = Path(term.layout)
            if not path.is_file():
                raise FileNotFoundError(f"terminal.layout: no such file {path}")
            layout = thr.ThrusterSet.from_json(path)
        if term.failed_thruster >= layout.n:
            raise ValueError(
                f"terminal.failed_thruster must be in [-1, {layout.n - 1}], "
                f"got {term.failed_thruster}"
            )
        self._thrusters = (thr.delta_v_plan, layout)
        self.sources["thrusters"] = (
            f"ejecta.thrusters.delta_v_plan ({layout.n} thrusters, allocator={term.allocator})"
        )

    def _resolve_capture(self) -> None:
        if self.scenario.capture.model == "mujoco":
            from ejecta.grappler import run_capture  # errors before work starts

            self._run_capture = run_capture
            self.sources["capture"] = "ejecta.grappler.run_capture (full MuJoCo simulation)"
            return
        from ejecta.grappler import load_default_envelope

        self._envelope = load_default_envelope()
        meta = getattr(self._envelope, "meta", {}) or {}
        design = meta.get("design", meta.get("name", "default design"))
        self.sources["capture"] = f"envelope=ejecta.grappler measured ({design})"

    # ---------------------------------------------------------------- services
    def surface_radius(self, r_N: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Radius of the surface [m] under inertial points ``r_N`` (N,3) at times ``t`` (N,).

        A 2-degree latitude/longitude table of ``body.surface_point`` built once per process; the
        largest of the 4 surrounding nodes is returned (conservative for clearance tests)."""
        if self._surface_grid is None:
            lat = np.linspace(-90.0, 90.0, 91)
            lon = np.linspace(-180.0, 180.0, 181)
            la, lo = np.meshgrid(lat, lon, indexing="ij")
            pts = self.body.surface_point(la.ravel(), lo.ravel())[0]
            self._surface_grid = np.linalg.norm(pts, axis=1).reshape(la.shape)
        theta = np.asarray(self.body.rotation_angle(np.asarray(t, dtype=float)))
        c, s_ = np.cos(theta), np.sin(theta)
        x = c * r_N[:, 0] + s_ * r_N[:, 1]
        y = -s_ * r_N[:, 0] + c * r_N[:, 1]
        lat = np.degrees(np.arctan2(r_N[:, 2], np.hypot(x, y)))
        lon = np.degrees(np.arctan2(y, x))
        i = np.clip(((lat + 90.0) / 2.0).astype(int), 0, 89)
        j = np.clip(((lon + 180.0) / 2.0).astype(int), 0, 179)
        g = self._surface_grid
        return np.maximum.reduce([g[i, j], g[i + 1, j], g[i, j + 1], g[i + 1, j + 1]])

    def arc_clearance(
        self, r1: np.ndarray, v1: np.ndarray, t0: float, tof: float, n: int = 16
    ) -> float:
        """Smallest altitude above the local surface [m] along the two-body arc leaving ``r1``
        with ``v1`` at ``t0`` for ``tof`` seconds (n + 1 samples, ends included)."""
        from ejecta.core.kepler import propagate_kepler_into

        ts = np.linspace(0.0, tof, n + 1)
        pts = np.empty((n + 1, 3))
        ro, vo = np.empty(3), np.empty(3)
        r1 = np.ascontiguousarray(r1, dtype=float)
        v1 = np.ascontiguousarray(v1, dtype=float)
        pts[0] = r1
        for k in range(1, n + 1):
            propagate_kepler_into(self.mu, r1, v1, float(ts[k]), ro, vo)
            pts[k] = ro
        alt = np.linalg.norm(pts, axis=1) - self.surface_radius(pts, t0 + ts)
        return float(alt.min())

    def escape_radius(self) -> float:
        """Radius beyond which a particle counts as having left [m]: 5x the mothership orbit."""
        return 5.0 * self.scenario.mothership.orbit_radius_m

    def propagate(
        self, r0: np.ndarray, v0: np.ndarray, t0: float, t_max: float, dt: float
    ) -> Trajectory:
        """Truth propagation of one body from ``(r0, v0)`` at ``t0`` for up to ``t_max`` [s],
        sampled every ``dt`` [s], stopping at impact or escape."""
        n = max(2, int(np.ceil(t_max / dt)) + 1)
        grid = t0 + np.linspace(0.0, t_max, n)
        res = dynamics.propagate_batch(
            self.body,
            r0[None, :],
            v0[None, :],
            t0 + t_max,
            gravity=self.gravity,
            t0=t0,
            escape_radius=self.escape_radius(),
            output_times=grid,
        )
        valid = np.asarray(res.valid[0], dtype=bool) & (grid <= res.t_end[0])
        times = grid[valid]
        states = np.asarray(res.states[0])[valid]
        t_end = float(res.t_end[0])
        if times.size == 0 or t_end > times[-1] + 1e-9:
            end = np.concatenate((res.r_end_N[0], res.v_end_N[0]))
            times = np.append(times, t_end)
            states = np.vstack((states.reshape(-1, 6), end))
        return Trajectory(times, states, int(res.outcome[0]))

    def lambert(
        self,
        r1: np.ndarray,
        r2: np.ndarray,
        tof: np.ndarray,
        prograde: bool = True,
        planner: bool = False,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Zero-revolution Lambert arcs, vectorised.

        ``prograde`` picks the branch whose angular momentum has a positive z_N component.
        ``planner``: the intercept planner asks (the neural surrogate answers when
        ``guidance.method = "surrogate"``, inside its training domain)."""
        r1 = np.ascontiguousarray(
            np.broadcast_to(r1, np.broadcast_shapes(np.shape(r1), np.shape(r2)))
        )
        r2 = np.ascontiguousarray(np.broadcast_to(r2, r1.shape))
        tof = np.ascontiguousarray(np.broadcast_to(np.asarray(tof, dtype=float), (r1.shape[0],)))
        if self._surrogate is not None and planner and prograde:
            # the surrogate (zero-rev, prograde) answers inside its training domain; the rest
            # (and retrograde arcs, returns) go to exact Lambert; both are counted per attempt
            inside = np.asarray(self._surrogate.in_domain(r1, r2, tof), dtype=bool)
            v1 = np.zeros_like(r1)
            v2 = np.zeros_like(r1)
            status = np.ones(len(r1), dtype=np.int64)
            if inside.any():
                a, b, _rmin = self._surrogate.predict(r1[inside], r2[inside], tof[inside])
                v1[inside], v2[inside] = a, b
                ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
                status[inside] = np.where(ok, 0, 1)
            self.counters["surrogate"] += int(inside.sum())
            rest = ~inside
            if rest.any():
                a, b, st = self._exact(r1[rest], r2[rest], tof[rest], prograde)
                v1[rest], v2[rest], status[rest] = a, b, st
            return v1, v2, status
        return self._exact(r1, r2, tof, prograde)

    def _exact(
        self, r1: np.ndarray, r2: np.ndarray, tof: np.ndarray, prograde: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        self.counters["exact"] += len(r1)
        v1, v2, status = lambert.solve_batch(self.mu, r1, r2, tof, prograde=prograde)
        return np.asarray(v1), np.asarray(v2), np.asarray(status)

    def arc_min_radius(
        self, r1: np.ndarray, v1: np.ndarray, r2: np.ndarray, tof: np.ndarray
    ) -> np.ndarray:
        """Smallest two-body radius along each arc r1 -> r2 leaving with v1 [m]."""
        ok = np.isfinite(v1).all(axis=1) & (np.linalg.norm(v1, axis=1) > 0)
        out = np.minimum(np.linalg.norm(r1, axis=1), np.linalg.norm(r2, axis=1))
        if ok.any():
            res = lambert.arc_min_radius(self.mu, r1[ok], v1[ok], np.asarray(tof)[ok], r2[ok])
            out[ok] = np.asarray(res[0])
        return out

    def draw_event(self, rng: np.random.Generator) -> dict:
        """One ejected particle with its inertial launch state ``r0_N``, ``v0_N`` at
        ``t_launch_s``: a particle drawn uniformly from the environment's launches of a quarter
        day (so bursts weigh by their size), seeded from ``rng``."""
        preset = self.scenario.environment.preset
        for _ in range(100):
            seed = int(rng.integers(0, 2**62))
            df = sample_launches(preset, 0.25, seed, body=self.body)
            if len(df):
                break
        else:  # pragma: no cover - a quarter day without launches 100 times running
            raise RuntimeError("the environment produced no launches in 25 days")
        row = df.iloc[int(rng.integers(0, len(df)))]
        return launch_event_from_row(row, rng)

    def capture(
        self,
        offset_m: float,
        closing_speed: float,
        spin: float,
        diameter: float,
        rng: np.random.Generator,
    ) -> bool:
        """Capture decision from the relative state at contact.

        With the grappler's measured envelope the capture probability p (measured fraction,
        interpolated) decides by a Bernoulli draw; with the full MuJoCo model one simulation
        runs."""
        if self._envelope is not None:
            p = float(
                np.asarray(
                    self._envelope.probability(offset_m, closing_speed, spin, diameter)
                ).ravel()[0]
            )
            return bool(rng.random() < p)
        res = self._run_capture(
            rock_size=float(np.clip(diameter, 0.005, 0.15)),
            offset=offset_m,
            spin=spin,
            rel_speed=closing_speed,
            seed=int(rng.integers(0, 2**31)),
        )
        return bool(res["captured"])

    def n_thrusters(self) -> int:
        """Number of thrusters in the layout (for a random single failure)."""
        return int(self._thrusters[1].n)

    def best_attitude(self, failed: int = -1) -> tuple[np.ndarray, float]:
        """Body direction along which the layout delivers a torque-free force most efficiently,
        and that efficiency (|net force| / sum of thrusts); the craft turns this axis along a
        burn whose attitude is free. Searched over the thrust axes and 26 cube directions;
        cached per failed thruster."""
        if failed not in self._best_dir:
            plan_fn, layout = self._thrusters
            cube = np.array(
                [
                    (i, j, k)
                    for i in (-1, 0, 1)
                    for j in (-1, 0, 1)
                    for k in (-1, 0, 1)
                    if (i, j, k) != (0, 0, 0)
                ],
                dtype=float,
            )
            cand = np.vstack(
                (
                    -np.asarray(layout.directions, dtype=float),
                    np.asarray(layout.directions, dtype=float),
                    cube,
                )
            )
            cand /= np.linalg.norm(cand, axis=1, keepdims=True)
            best = (cand[0], 0.0)
            for d in cand:
                plan = plan_fn(
                    layout,
                    0.01 * d,
                    1.0,
                    self.scenario.terminal.isp_s,
                    allocator=self.scenario.terminal.allocator,
                    failed=None if failed < 0 else failed,
                )
                if plan.feasible and plan.efficiency > best[1]:
                    best = (d.copy(), float(plan.efficiency))
            self._best_dir[failed] = best
        return self._best_dir[failed]

    def dv_factor(self) -> float:
        """Propellant-equivalent Delta-v per unit of physical Delta-v for a free-attitude burn
        with the nominal layout (1 / best efficiency)."""
        return 1.0 / self.best_attitude(-1)[1]

    def thrust(self, dv_vec_body: np.ndarray, mass_kg: float, failed: int) -> dict:
        """Deliver a Delta-v (craft body axes) with the layout and allocator.

        Returns ``dv_achieved`` (3,), ``dv_cost_m_s`` (the ideal-rocket Delta-v of the propellant
        spent: |dv| / efficiency, efficiency = |net force| / sum of thrusts, so opposing and
        off-axis thrust counts against the budget), ``impulse_n_s``, ``propellant_kg`` and
        ``feasible`` (False when the remaining thrusters cannot produce that force without
        torque)."""
        dv_vec_body = np.asarray(dv_vec_body, dtype=float)
        dv = float(np.linalg.norm(dv_vec_body))
        term = self.scenario.terminal
        plan_fn, layout = self._thrusters
        plan = plan_fn(
            layout,
            dv_vec_body,
            mass_kg,
            term.isp_s,
            allocator=term.allocator,
            failed=None if failed < 0 else failed,
        )
        if not plan.feasible:
            return {
                "dv_achieved": np.zeros(3),
                "dv_cost_m_s": 0.0,
                "impulse_n_s": 0.0,
                "propellant_kg": 0.0,
                "feasible": False,
            }
        eff = max(float(plan.efficiency), 1e-12)
        return {
            "dv_achieved": dv_vec_body.copy(),
            "dv_cost_m_s": dv / eff,
            "impulse_n_s": float(plan.total_impulse_n_s),
            "propellant_kg": float(plan.propellant_kg),
            "feasible": True,
        }


def launch_event_from_row(row: Any, rng: np.random.Generator) -> dict:
    """An event dict from one row of ``ejecta.environment.sample_launches``; the particle's spin
    (not modelled by the environment) is drawn log-uniform in 0.05-5 rad/s (an assumption)."""
    return {
        "t_launch_s": float(row["launch_time_s"]),
        "speed_m_s": float(row["speed_rel_m_s"]),
        "diameter_m": float(row["diameter_m"]),
        "mass_kg": float(row["mass_kg"]),
        "spin_rad_s": float(np.exp(rng.uniform(np.log(0.05), np.log(5.0)))),
        "r0_N": np.array([row["r0_N_x"], row["r0_N_y"], row["r0_N_z"]], dtype=float),
        "v0_N": np.array([row["v0_N_x"], row["v0_N_y"], row["v0_N_z"]], dtype=float),
        "lat_deg": float(row["lat_deg"]),
        "lst_h": float(row["local_solar_time_h"]),
    }


@functools.lru_cache(maxsize=4)
def _cached(key: str) -> Providers:
    from ejecta.mission.config import scenario_from_dict

    return Providers(scenario_from_dict(json.loads(key)))


def get_providers(scenario: MissionScenario) -> Providers:
    """Providers for ``scenario``, cached per process (workers build them once)."""
    return _cached(json.dumps(scenario.model_dump(mode="json", by_alias=True), sort_keys=True))
