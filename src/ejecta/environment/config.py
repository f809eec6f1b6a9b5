"""Scenario models of the environment room (``[environment]`` table of a scenario TOML).

A scenario names a preset and may override any part of it::

    [environment]
    preset = "literature"
    days = 45
    seed = 1

    [environment.launch]            # merged key by key onto the preset
    event_rate_per_day = 10.0
    [environment.launch.speed_m_s]
    kind = "lognormal"
    median = 0.12
    sigma = 0.6
    low = 0.07
    high = 3.3

    [environment.dynamics]
    srp = true

    [environment.observation.camera]
    fov_deg = [44.0, 32.0]

Every distribution is one of :mod:`ejecta.environment.distributions`.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from ejecta.config import StrictModel
from ejecta.environment.distributions import Bands, Distribution, Fixed

__all__ = [
    "CameraConfig",
    "DynamicsConfig",
    "EnvironmentScenario",
    "LaunchModel",
    "ObservationConfig",
    "OrbitConfig",
    "SunConfig",
    "deep_merge",
]


class LaunchModel(StrictModel):
    """How particles leave the surface.

    Attributes
    ----------
    name : str
        Preset name recorded with every result.
    event_rate_per_day : float
        Mean rate of ejection events of the Poisson process [1/day].
    burst_size : Distribution
        Particles per event: ``max(1, floor(x))`` of a draw ``x``.
    latitude_deg : Distribution
        Planetocentric latitude of the site [deg], in [-90, 90].
    local_solar_time_h : Distribution or None
        Local solar time of the event [h] in [0, 24]; the longitude follows from it and the
        Sun's direction at the launch time. ``None``: longitude uniform, any time of day.
    speed_m_s : Distribution
        Launch speed relative to the rotating surface [m/s].
    cone_half_angle_deg : float
        Half-angle of the launch cone about the facet's outward normal [deg], in [0, 90].
    cone_law : {"uniform", "cosine"}
        Directions uniform in solid angle inside the cone, or cosine-weighted (Lambertian).
    diameter_m : Distribution
        Particle diameter [m].
    particle_density_kg_m3 : float
        Particle bulk density [kg/m^3] (mass = density * pi D^3 / 6).
    description, sources : str
        Where the numbers come from.
    """

    name: str = "custom"
    event_rate_per_day: float = Field(gt=0.0)
    burst_size: Distribution = Fixed(value=1.0)
    latitude_deg: Distribution = Bands(edges=[(-90.0, 90.0)], area_weighted=True)
    local_solar_time_h: Distribution | None = None
    speed_m_s: Distribution
    cone_half_angle_deg: float = Field(default=45.0, ge=0.0, le=90.0)
    cone_law: Literal["uniform", "cosine"] = "uniform"
    diameter_m: Distribution
    particle_density_kg_m3: float = Field(default=2000.0, gt=0.0)
    description: str = ""
    sources: str = ""

    @field_validator("latitude_deg")
    @classmethod
    def _lat_range(cls, v: Any) -> Any:
        lo, hi = v.bounds()
        if lo < -90.0 or hi > 90.0:
            raise ValueError(f"latitude_deg must lie in [-90, 90], got support [{lo}, {hi}]")
        return v

    @field_validator("local_solar_time_h")
    @classmethod
    def _lst_range(cls, v: Any) -> Any:
        if v is not None:
            lo, hi = v.bounds()
            if lo < 0.0 or hi > 24.0:
                raise ValueError(
                    f"local_solar_time_h must lie in [0, 24], got support [{lo}, {hi}]"
                )
        return v

    @field_validator("speed_m_s", "diameter_m")
    @classmethod
    def _positive(cls, v: Any) -> Any:
        lo, _ = v.bounds()
        if lo < 0.0:
            raise ValueError(f"must be non-negative, got support starting at {lo}")
        return v

    @field_validator("burst_size")
    @classmethod
    def _burst(cls, v: Any) -> Any:
        _, hi = v.bounds()
        if hi < 1.0:
            raise ValueError(f"burst_size must reach at least 1, got support up to {hi}")
        return v


class SunConfig(StrictModel):
    """The Sun as seen from the body: from its heliocentric Kepler orbit
    (:mod:`ejecta.ephemeris`, the same Sun that ``propagate_batch`` uses for radiation pressure
    and tide).

    Attributes
    ----------
    epoch_tdb_s : float or None
        TDB seconds past J2000 of simulation time t = 0; default
        ``ejecta.ephemeris.DEFAULT_EPOCH_TDB`` (2019-01-06, the first large ejection event seen
        by OSIRIS-REx, at ~0.90 au from the Sun).
    """

    epoch_tdb_s: float | None = None


class DynamicsConfig(StrictModel):
    """Propagation options of a population run (see ``ejecta.dynamics.propagate_batch``).

    Attributes
    ----------
    gravity : str
        Gravity-model name (``"fast"``, ``"polyhedron"``, ``"point_mass"`` ...).
    t_max_s : float
        Longest flight followed [s]; particles still flying are classified by their revolutions.
    rtol : float
        Integrator relative tolerance.
    srp : bool
        Solar radiation pressure on each particle (sphere of its diameter and density).
    radiation_pressure_efficiency : float
        Q_pr of the particles (1 = black, absorbing; 1 + albedo for specular-ish reflection).
    srp_shadow : bool
        No SRP in the body's shadow (a cylinder of the volume-equivalent radius).
    thermal_emission : bool
        Pressure of the body's thermal-infrared emission (zero-thermal-inertia Lambertian
        sphere, :mod:`ejecta.core.thermal_emission`; McMahon et al. 2020); needs ``srp``.
    tide : bool
        Solar tide.
    escape_radius_m : float or None
        Radius beyond which positive-energy particles count as escaped (default: the
        propagator's).
    fast_exact_below_m : float or None
        ``"fast"`` model only: within this distance of the surface [m] the exact polyhedron
        replaces the grid (:class:`ejecta.gravity.FastGravity` ``exact_below``). Default 0: the
        grid everywhere. Its error there (max 4e-3 relative acceleration at the surface, 1e-3
        above ~8 m) moves no outcome and flight times by < 4e-4 relative against the default
        9 m exact shell, which costs ~250x more on the 12,288-facet v20 shape (particles spend
        much of their flight near the surface; benchmarks/bench_environment.py checks outcomes
        against scipy DOP853 on the exact polyhedron). None: the model's default shell.
    """

    gravity: str = "fast"
    t_max_s: float = Field(default=7.0 * 86400.0, gt=0.0)
    rtol: float = Field(default=1e-9, gt=0.0, lt=1e-2)
    srp: bool = False
    radiation_pressure_efficiency: float = Field(default=1.0, ge=1.0, le=2.0)
    srp_shadow: bool = True
    thermal_emission: bool = False
    tide: bool = False
    escape_radius_m: float | None = Field(default=None, gt=0.0)
    fast_exact_below_m: float | None = Field(default=0.0, ge=0.0)

    @field_validator("gravity")
    @classmethod
    def _known_gravity(cls, name: str) -> str:
        # checked when the scenario loads, not when the first particle is propagated
        from ejecta.gravity import GRAVITY_MODELS

        if name not in GRAVITY_MODELS:
            raise ValueError(f"unknown gravity model {name!r}; known: {sorted(GRAVITY_MODELS)}")
        return name

    @model_validator(mode="after")
    def _thermal_needs_srp(self) -> DynamicsConfig:
        if self.thermal_emission and not self.srp:
            raise ValueError(
                "thermal_emission needs srp = true (it acts through the particles' "
                "area-to-mass ratio)"
            )
        return self


class OrbitConfig(StrictModel):
    """Circular mothership orbit about the body centre.

    The orbit plane's normal is the Sun direction rotated by ``normal_from_sun_deg`` about
    the axis z x s (0 = a terminator orbit, the OSIRIS-REx Orbital A/B geometry), then the
    spacecraft moves prograde about that normal with phase ``phase0_deg`` at t = 0.
    """

    radius_m: float = Field(default=1750.0, gt=0.0)
    normal_from_sun_deg: float = 0.0
    phase0_deg: float = 0.0


class CameraConfig(StrictModel):
    """Camera on the mothership.

    Attributes
    ----------
    fov_deg : (float, float)
        Full field of view (horizontal, vertical) [deg]; the default is NavCam 2's
        44 x 32 deg (Bos et al. 2018, Space Sci. Rev. 214:37).
    pointing : {"nadir", "sun_opposite"}
        Boresight towards the body centre, or away from the Sun.
    min_diameter_at_ref_m : float
        Smallest diameter detected at ``ref_range_m`` and zero phase [m]. A particle of
        diameter D at range r and phase angle alpha is detected when
        D sqrt(Phi(alpha)) / r >= min_diameter_at_ref_m / ref_range_m (reflected flux ~ D^2
        Phi / r^2, Phi the Lambert-sphere phase function). The default 3.5 mm at 1 km is
        *calibrated*: with the default orbit and cadence it makes the ``paper`` preset's
        ~26 launches/day yield ~13 observed/day, the ratio the concept paper reports; it is not
        a NavCam 2 sensitivity figure.
    ref_range_m : float
        Reference range of the detection limit [m].
    cadence_s : float
        Time between frames [s].
    min_track_frames : int
        Frames in which a particle must be detected to count as observed.
    sky_background_only : bool
        If true a particle seen against the body's disc is not detected (the bright surface
        hides it); only particles against the sky count.
    monitoring_window_s, monitoring_period_s : float or None
        Imaging in campaigns: frames are taken only during windows of ``monitoring_window_s``
        starting every ``monitoring_period_s`` (from t = ``monitoring_phase_s``); None (both):
        frames all the time. OSIRIS-REx imaged particles in dedicated, intermittent
        monitoring sequences, not continuously (Hergenrother et al. 2020, doi
        10.1029/2020JE006381).
    monitoring_phase_s : float
        Start of the first window [s].
    """

    fov_deg: tuple[float, float] = (44.0, 32.0)
    pointing: Literal["nadir", "sun_opposite"] = "nadir"
    min_diameter_at_ref_m: float = Field(default=0.0035, gt=0.0)
    ref_range_m: float = Field(default=1000.0, gt=0.0)
    cadence_s: float = Field(default=300.0, gt=0.0)
    min_track_frames: int = Field(default=3, ge=1)
    sky_background_only: bool = False
    monitoring_window_s: float | None = Field(default=None, gt=0.0)
    monitoring_period_s: float | None = Field(default=None, gt=0.0)
    monitoring_phase_s: float = 0.0

    @field_validator("fov_deg")
    @classmethod
    def _fov(cls, v: tuple[float, float]) -> tuple[float, float]:
        if not all(0.0 < x < 180.0 for x in v):
            raise ValueError(f"fov_deg entries must lie in (0, 180), got {v}")
        return v

    @model_validator(mode="after")
    def _monitoring(self) -> CameraConfig:
        w, p = self.monitoring_window_s, self.monitoring_period_s
        if (w is None) != (p is None):
            raise ValueError("give both monitoring_window_s and monitoring_period_s, or neither")
        if w is not None and p is not None:
            if w > p:
                raise ValueError(f"monitoring_window_s ({w}) exceeds monitoring_period_s ({p})")
            if w < self.cadence_s * self.min_track_frames:
                raise ValueError(
                    f"monitoring_window_s ({w} s) is shorter than min_track_frames x cadence_s "
                    f"({self.min_track_frames} x {self.cadence_s} s): nothing could be observed"
                )
        return self

    def imaging(self, t_s: np.ndarray) -> np.ndarray:
        """True at times [s] when the camera takes frames (inside a monitoring window)."""
        t = np.asarray(t_s, dtype=np.float64)
        if self.monitoring_window_s is None or self.monitoring_period_s is None:
            return np.ones(t.shape, dtype=bool)
        # frame times sit on multiples of the cadence: a small slack keeps edge frames stable
        phase = np.mod(t - self.monitoring_phase_s, self.monitoring_period_s)
        return phase < self.monitoring_window_s - 1e-6 * self.cadence_s


class ObservationConfig(StrictModel):
    """The mothership and its camera; ``enabled = false`` skips the observation model."""

    enabled: bool = True
    orbit: OrbitConfig = OrbitConfig()
    camera: CameraConfig = CameraConfig()
    shadow_radius_m: float | None = Field(default=None, gt=0.0)


class EnvironmentScenario(StrictModel):
    """The ``[environment]`` table of a scenario file.

    ``launch`` holds overrides merged key by key onto the preset named by ``preset``.
    """

    preset: Literal["paper", "literature"] = "paper"
    days: float = Field(default=45.0, gt=0.0, le=3650.0)
    seed: int = Field(default=0, ge=0)
    body: str = "default"
    shape_path: str | None = None
    launch: dict[str, Any] = Field(default_factory=dict)
    dynamics: DynamicsConfig | None = None
    sun: SunConfig = SunConfig()
    observation: ObservationConfig | None = None
    workers: int = Field(default=1, ge=1, le=1024)
    scheduler: str | None = None
    chunk_size: int = Field(default=64, ge=1)


def deep_merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """Recursively merge ``override`` onto ``base``. A table with a ``kind`` key (a
    distribution) replaces the old one whole, so keys of different laws never mix."""
    out = dict(base)
    for k, v in override.items():
        b = out.get(k)
        if isinstance(v, dict) and isinstance(b, dict) and "kind" not in v:
            out[k] = deep_merge(b, v)
        else:
            out[k] = v
    return out
