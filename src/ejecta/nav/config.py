"""Scenario models of the navigation room (TOML table ``[nav]``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from ejecta.config import StrictModel


class ManeuverConfig(StrictModel):
    """One known impulsive spacecraft manoeuvre (applied to truth and filter alike)."""

    time_h: float = Field(2.0, ge=0.0, description="epoch of the burn [h]")
    dv_m_s: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.01), description="inertial Delta-v [m/s]"
    )


class NavScenario(StrictModel):
    """The paper's proof of concept (section 2.2) and its variations.

    Defaults: spacecraft on an 800 m circular polar orbit; particle launched from 45 deg
    latitude at 17.5 cm/s along the local vertical relative to the rotating surface (Bennu's
    rotation is added, otherwise it re-impacts before 10 h, REFERENCES.md section 4); 10 h track
    at one frame a minute, 0.1 mrad noise; 10 m / 1 mm/s initial 1-sigma errors per axis.
    """

    body: str = Field("bennu", description="body with cited constants")
    truth_gravity: Literal["point_mass", "polyhedron", "fast"] = "point_mass"
    filter_gravity: Literal["point_mass", "harmonics", "fast", "polyhedron"] = Field(
        "point_mass", description="the 12-state filters' own field (the paper: point mass)"
    )
    shape: Literal["sphere", "default", "v20"] = Field(
        "sphere", description="surface for launch/landing: sphere of R_eq, synthetic, or v20 OBJ"
    )
    duration_h: float = Field(10.0, gt=0.0, le=200.0)
    frame_interval_s: float = Field(60.0, gt=0.0, le=3600.0)
    sc_radius_m: float = Field(800.0, gt=0.0)
    sc_inclination_deg: float = Field(90.0, ge=0.0, le=180.0)
    sc_raan_deg: float = 0.0
    sc_arg_lat_deg: float = 0.0
    launch_lat_deg: float = Field(45.0, ge=-90.0, le=90.0)
    launch_lon_deg: float = 0.0
    launch_speed_m_s: float = Field(0.175, gt=0.0, le=5.0)
    launch_adds_spin: bool = True
    noise_rad: float = Field(1e-4, gt=0.0, le=0.1)
    bennu_los: bool = False
    noise_bennu_rad: float = Field(1e-4, gt=0.0, le=0.1)
    dropout_probability: float = Field(0.0, ge=0.0, lt=1.0)
    occultation: bool = True
    max_range_m: float = Field(1e6, gt=0.0)
    sigma_pos_m: float = Field(10.0, gt=0.0)
    sigma_vel_m_s: float = Field(1e-3, gt=0.0)
    maneuver: ManeuverConfig | None = None
    converge_sigma_m: float = Field(
        2.0, gt=0.0, description="convergence: particle 1-sigma RSS position below this [m]"
    )


class NavRunConfig(StrictModel):
    """A Monte Carlo run of one filter on one scenario."""

    scenario: NavScenario = NavScenario()
    filter: str = "iekf12"
    runs: int = Field(50, ge=1, le=100000)
    seed: int = Field(0, ge=0)
    workers: int = Field(1, ge=1)
    scheduler: str | None = None

    @field_validator("filter")
    @classmethod
    def _registered_filter(cls, name: str) -> str:
        # checked when the scenario loads, not when the first run starts
        from ejecta.nav.filters import FILTERS

        if name not in FILTERS:
            raise ValueError(f"unknown filter {name!r}; registered: {sorted(FILTERS)}")
        return name
