"""Scenario model of a capture campaign (``scenarios/mission_*.toml``).

Every table of the file maps to one phase of the attempt timeline (:mod:`ejecta.mission.phases`);
unknown keys and out-of-range values are errors that name the key, raised before any work starts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import Field, model_validator

from ejecta.config import StrictModel, apply_overrides, load_toml, validate_config
from ejecta.mission.terminal import TerminalConfig as SimTerminalConfig


class CampaignConfig(StrictModel):
    """Size, seed and batching of a campaign of independent attempts."""

    name: str = "mission"
    body: str = "bennu"
    events: int = Field(36, ge=1, le=10_000_000, description="number of attempts")
    seed: int = Field(2026, ge=0)
    batch_size: int = Field(
        4, ge=1, le=10_000, description="attempts per task and per Parquet file"
    )
    gravity: str = Field("fast", description="gravity model used for truth propagation")
    fast_exact_below_m: float | None = Field(
        0.0,
        ge=0.0,
        description=(
            "'fast' gravity only: exact polyhedron within this height of the surface [m]; 0 = "
            "the grid everywhere (the environment's default, same outcomes), None = the "
            "model's default shell"
        ),
    )


class EnvironmentConfig(StrictModel):
    """Which ejection model draws the events."""

    preset: Literal["paper", "literature"] = "paper"
    max_flight_s: float = Field(
        6 * 3600.0, gt=0, le=30 * 86400.0, description="propagation cap [s]"
    )


class MothershipConfig(StrictModel):
    """Parking orbit and camera of the mothership (detection)."""

    orbit: Literal["terminator", "equatorial"] = "terminator"
    orbit_radius_m: float = Field(1500.0, gt=300.0, le=50_000.0)
    camera_cadence_s: float = Field(60.0, gt=0, le=3600.0)
    #: Smallest diameter detected at 1 km and zero phase [m] (the environment's calibrated 3.5 mm).
    detect_diameter_at_1km_m: float = Field(0.0035, gt=0, le=1.0)
    min_track_frames: int = Field(3, ge=1, le=100, description="frames to confirm a detection")
    detect_window_s: float = Field(1800.0, gt=0, description="give up after this long [s]")
    camera: str | None = Field(
        None,
        description="camera from ejecta.mission.cameras.CATALOGUE (a design lever: its aperture, "
        "noise and field of view set the detection limit through the fixed flux law, relative "
        "to the calibrated reference camera); None = the reference camera (NavCam)",
    )
    size_sigma_ln: float = Field(
        0.2,
        ge=0.0,
        le=2.0,
        description="1-sigma of the mothership's photometric diameter estimate in ln D "
        "(assumed: albedo and phase-function spread between particles)",
    )


class FleetConfig(StrictModel):
    """The daughters: how many, where they wait, how fast they turn around."""

    size: int = Field(4, ge=1, le=1000)
    deployment: Literal["docked", "low_orbit"] = "low_orbit"
    orbit_radius_m: float = Field(800.0, gt=300.0, le=50_000.0)
    orbit_inclination_deg: float = Field(90.0, ge=0.0, le=180.0)
    raan_spread_deg: float = Field(
        180.0,
        ge=0.0,
        le=360.0,
        description="low orbits: ascending nodes spread evenly over this angle [deg]",
    )
    phase_step_deg: float | None = Field(
        None,
        ge=0.0,
        le=360.0,
        description="low orbits: in-orbit phase step between consecutive daughters [deg]; "
        "None = 360 / size",
    )
    grapplers: list[str] = Field(
        default_factory=list,
        description="grappler family members carried (ejecta.grappler.designs.FAMILY names), "
        "daughter k carries grapplers[k % len]; the scheduler sends only a daughter whose member "
        "covers the estimated diameter, and a member sent to a rock outside its measured range "
        "fails. Empty = every daughter carries the whole family, its mass inside dry_mass_kg: "
        "an idealised bound, not flyable (one stowed member fills the 10 cm face, "
        "ejecta.grappler.stowage); the design search offers only flyable sets",
    )
    turnaround_s: float = Field(3600.0, ge=0.0, description="dock-to-ready time [s]")
    dry_mass_kg: float = Field(
        1.0,
        gt=0,
        le=100.0,
        description="daughter dry mass [kg]: the bus without its grappler when grapplers is "
        "given (the member's mass is added), the bus with the whole family when it is empty",
    )
    propellant_kg: float = Field(
        0.006,
        gt=0,
        le=100.0,
        description="propellant load per sortie [kg] (the budget; cold gas, terminal.isp_s)",
    )
    separation_dv_m_s: float = Field(
        0.02, ge=0.0, le=1.0, description="docked daughters: separation burn [m/s] (assumed)"
    )
    separation_time_s: float = Field(
        120.0, ge=0.0, description="docked daughters: undock-to-clear time before departure [s]"
    )


class TrackingConfig(StrictModel):
    """Line-of-sight tracking by the assigned daughter until the filter converges."""

    filter: str = Field(
        "iekf12_field",
        description="ejecta.nav filter; default the iterated EKF tuned for its own field",
    )
    filter_gravity: Literal["point_mass", "harmonics"] = Field(
        "harmonics",
        description="the filter's own dynamics: Bennu's point mass, or the body-fixed "
        "spherical-harmonics field (with filter = 'iekf12_field', see ejecta.nav.filters)",
    )
    cadence_s: float = Field(60.0, gt=0, le=3600.0)
    sigma_los_rad: float = Field(1e-4, gt=0, le=0.1)
    converge_pos_m: float = Field(5.0, gt=0, description="1-sigma RSS position threshold [m]")
    init_sigma_pos_m: float = Field(20.0, gt=0, description="particle prior from detection [m]")
    init_sigma_vel_m_s: float = Field(0.02, gt=0, description="particle prior [m/s]")
    craft_sigma_pos_m: float = Field(
        1.0,
        gt=0,
        description="daughter's own navigation fix, 1-sigma per axis [m] (mothership-relative "
        "ranging and line of sight; assumed)",
    )
    craft_sigma_vel_m_s: float = Field(
        0.001, gt=0, description="daughter's own navigation fix, 1-sigma per axis [m/s] (assumed)"
    )
    max_time_s: float = Field(3600.0, gt=0, description="declare 'filter not converged' after [s]")


class GuidanceConfig(StrictModel):
    """Intercept planning: exact Lambert or the neural surrogate."""

    method: Literal["lambert", "surrogate"] = "lambert"
    dv_budget_m_s: float = Field(2.0, gt=0, le=100.0, description="per-sortie budget [m/s]")
    min_altitude_m: float = Field(10.0, ge=0.0, description="above the local surface [m]")
    latency_s: float = Field(60.0, ge=0.0, description="planning delay after convergence [s]")
    arrival_margin_s: float = Field(300.0, ge=0.0, description="arrive this long before landing")
    tof_min_s: float = Field(300.0, gt=0)
    tof_max_s: float = Field(4 * 3600.0, gt=0)
    n_tof: int = Field(48, ge=2, le=2000, description="arrival-time grid")
    replan_interval_s: float = Field(900.0, gt=0, description="mid-course re-plan interval [s]")
    min_replan_tof_s: float = Field(
        225.0, ge=0.0, description="no re-plan when less than this remains to the hand-over [s]"
    )

    @model_validator(mode="after")
    def _tof_order(self) -> GuidanceConfig:
        if self.tof_max_s <= self.tof_min_s:
            raise ValueError(
                f"tof_max_s ({self.tof_max_s}) must exceed tof_min_s ({self.tof_min_s})"
            )
        return self


class TerminalConfig(SimTerminalConfig):
    """Terminal approach and docking: every key of :class:`ejecta.mission.terminal.TerminalConfig`
    (the simulated 6-DOF approach: thrusters, sensing, guidance, docking tolerances), plus the
    mission's choices below."""

    handover_s: float = Field(
        300.0, gt=0.0, description="the terminal phase starts this long before arrival [s]"
    )
    failure_probability: float = Field(
        0.0, ge=0.0, le=1.0, description="chance of a random single thruster failure per sortie"
    )


class CaptureConfig(StrictModel):
    """Capture decision at contact."""

    model: Literal["envelope", "mujoco"] = "envelope"


class ReturnConfig(StrictModel):
    """Return transfer and docking."""

    tof_min_s: float = Field(600.0, gt=0)
    tof_max_s: float = Field(4 * 3600.0, gt=0)
    n_tof: int = Field(32, ge=2, le=2000)
    docking_approach_s: float = Field(
        300.0, gt=0.0, description="docking starts this long before the return arrival [s]"
    )
    transfer_time_s: float = Field(
        600.0, ge=0.0, description="sample transfer to the mothership after docking [s]"
    )

    @model_validator(mode="after")
    def _tof_order(self) -> ReturnConfig:
        if self.tof_max_s <= self.tof_min_s:
            raise ValueError(
                f"tof_max_s ({self.tof_max_s}) must exceed tof_min_s ({self.tof_min_s})"
            )
        return self


class DaysVariant(StrictModel):
    """One fleet/orbit/policy variant compared in the days-of-activity mode."""

    name: str
    fleet_size: int | None = Field(None, ge=1, le=1000)
    deployment: Literal["docked", "low_orbit"] | None = None
    orbit_radius_m: float | None = Field(None, gt=300.0, le=50_000.0)
    policy: Literal["nearest", "first_free", "min_size"] | None = None
    min_diameter_m: float | None = Field(None, ge=0.0)

    @model_validator(mode="after")
    def _overrides_something(self) -> DaysVariant:
        if self.name == "default":
            raise ValueError("variant name 'default' is reserved for the scenario as written")
        fields = ("fleet_size", "deployment", "orbit_radius_m", "policy", "min_diameter_m")
        if all(getattr(self, f) is None for f in fields):
            raise ValueError(
                f"variant {self.name!r} overrides nothing: the scenario as written already runs "
                "as the variant 'default'"
            )
        return self


class DaysConfig(StrictModel):
    """D days of activity with the whole fleet."""

    days: float = Field(7.0, gt=0, le=3650.0)
    replicates: int = Field(2, ge=1, le=10_000)
    policy: Literal["nearest", "first_free", "min_size"] = Field(
        "nearest",
        description="nearest: least-dv free daughter; first_free: lowest-index free daughter "
        "that can reach; min_size: nearest, but only particles >= min_diameter_m",
    )
    min_diameter_m: float = Field(0.02, ge=0.0, description="min_size policy threshold [m]")
    variants: list[DaysVariant] = Field(default_factory=list)


class DesignConfig(StrictModel):
    """Settings of the fleet design search (``ejecta mission design``, :mod:`~.mission.design`).

    Each design is scored on ``days`` days of launches, ``replicates`` times, with common random
    numbers across designs; NSGA-II evolves ``pop_size`` designs for ``generations``."""

    pop_size: int = Field(20, ge=4, le=1000)
    generations: int = Field(10, ge=1, le=1000)
    seed: int = Field(1, ge=0, description="seed of the optimiser (the world keeps campaign.seed)")
    days: float = Field(3.5, gt=0, le=365.0, description="days of activity per replicate")
    replicates: int = Field(2, ge=1, le=100)
    target_samples_per_week: float = Field(20.0, ge=0.0)
    max_fleet: int = Field(8, ge=1, le=1000, description="largest fleet the chosen design may have")
    sensitivity: bool = Field(True, description="one-at-a-time sensitivity around the choice")
    validation_replicates: int = Field(
        4,
        ge=0,
        le=100,
        description="the finalists re-scored on this many fresh replicates (launches the "
        "search never saw), the choice made on those scores (the winner's-curse check); 0 = "
        "choose on the search's own scores",
    )
    validation_days: float = Field(7.0, gt=0, le=365.0)
    finalists: int = Field(
        4, ge=1, le=50, description="designs re-scored on the validation launches (racing)"
    )


class MissionScenario(StrictModel):
    """A whole mission scenario file."""

    campaign: CampaignConfig = Field(default_factory=CampaignConfig)
    environment: EnvironmentConfig = Field(default_factory=EnvironmentConfig)
    mothership: MothershipConfig = Field(default_factory=MothershipConfig)
    fleet: FleetConfig = Field(default_factory=FleetConfig)
    tracking: TrackingConfig = Field(default_factory=TrackingConfig)
    guidance: GuidanceConfig = Field(default_factory=GuidanceConfig)
    terminal: TerminalConfig = Field(default_factory=TerminalConfig)
    capture: CaptureConfig = Field(default_factory=CaptureConfig)
    return_: ReturnConfig = Field(default_factory=ReturnConfig, alias="return")
    days: DaysConfig = Field(default_factory=DaysConfig)
    design: DesignConfig = Field(default_factory=DesignConfig)

    model_config = StrictModel.model_config | {"populate_by_name": True}

    @model_validator(mode="after")
    def _known_hardware(self) -> MissionScenario:
        from ejecta.grappler.designs import get_design

        for name in self.fleet.grapplers:
            try:
                get_design(name)
            except ValueError as err:
                raise ValueError(f"fleet.grapplers: {err}") from None
        if self.mothership.camera is not None:
            from ejecta.mission.cameras import get_camera

            try:
                get_camera(self.mothership.camera)
            except (KeyError, ValueError) as err:
                raise ValueError(f"mothership.camera: {err}") from None
        return self


def load_scenario(path: str | Path | None = None, **overrides: Any) -> MissionScenario:
    """Load and validate a mission scenario; ``None`` gives the built-in defaults.

    Parameters
    ----------
    path : str or Path, optional
        A TOML file (``scenarios/mission_default.toml``).
    **overrides
        Dotted keys (``"campaign.events"``) with values replacing those of the file. ``None`` is
        a value like any other (it sets an optional key to ``None``, e.g.
        ``campaign.fast_exact_below_m=None``: the model's default shell); leave a key out to
        keep the file's value.

    Raises
    ------
    ConfigError
        Naming the offending key, before any work starts.
    """
    scen = MissionScenario() if path is None else load_toml(path, MissionScenario)
    if overrides:
        scen = apply_overrides(scen, overrides, source=str(path or "<defaults>"))
    return scen


def scenario_from_dict(data: dict[str, Any]) -> MissionScenario:
    """Rebuild a scenario from its resolved JSON form (a manifest's ``config``)."""
    return validate_config(MissionScenario, data, source="<manifest>")
