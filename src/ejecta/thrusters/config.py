"""Scenario models for the thrusters room (``[thrusters]`` tables of scenarios/thrusters_*.toml)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from ejecta.config import StrictModel


class ManoeuvreConfig(StrictModel):
    """Rest-to-rest manoeuvre: a translation and a slew on quintic (minimum-jerk) profiles."""

    translation_m: list[float] = Field(default=[1.0, 0.5, 0.0], min_length=3, max_length=3)
    slew_axis: list[float] = Field(default=[0.0, 0.0, 1.0], min_length=3, max_length=3)
    slew_deg: float = Field(default=30.0, ge=-360.0, le=360.0)
    start_s: float = Field(default=5.0, ge=0.0)
    duration_s: float = Field(default=60.0, gt=0.0)

    @field_validator("slew_axis")
    @classmethod
    def _axis_nonzero(cls, v: list[float]) -> list[float]:
        if sum(c * c for c in v) == 0.0:
            raise ValueError("slew_axis must be non-zero")
        return v


class FailureConfig(StrictModel):
    """A thruster that fails off mid-manoeuvre and is detected after a delay."""

    # An index, "busiest" (the thruster with the largest impulse so far when the failure occurs,
    # the most damaging choice known causally) or None for no failure.
    thruster: int | Literal["busiest"] | None = None
    time_s: float = Field(default=30.0, ge=0.0)
    detection_delay_s: float = Field(default=2.0, ge=0.0)


class WheelsConfig(StrictModel):
    """Three orthogonal reaction wheels along the body axes for fine attitude control."""

    enabled: bool = False
    max_torque_n_m: float = Field(default=2e-3, gt=0.0)
    max_momentum_n_m_s: float = Field(default=0.05, gt=0.0)


class SimulationConfig(StrictModel):
    """Closed-loop 6-DOF time-history simulation (see :func:`ejecta.thrusters.simulate`)."""

    layout: str = "ft9_best"
    allocators: list[Literal["pinv_null", "lp"]] = ["pinv_null", "lp"]
    mass_kg: float = Field(default=4.0, gt=0.0)
    inertia_kg_m2: list[float] = Field(default=[0.016, 0.016, 0.016], min_length=3, max_length=3)
    duration_s: float = Field(default=90.0, gt=0.0)
    control_period_s: float = Field(default=0.1, gt=0.0)
    max_thrust_n: float | None = Field(default=0.05, gt=0.0)
    min_impulse_bit_n_s: float | None = Field(default=1e-4, ge=0.0)
    isp_s: float = Field(default=60.0, gt=0.0)
    pos_bandwidth_rad_s: float = Field(default=0.3, gt=0.0)
    att_bandwidth_rad_s: float = Field(default=0.6, gt=0.0)
    damping: float = Field(default=0.9, gt=0.0)
    max_step_s: float = Field(default=0.05, gt=0.0)
    manoeuvre: ManoeuvreConfig = ManoeuvreConfig()
    failure: FailureConfig = FailureConfig()
    wheels: WheelsConfig = WheelsConfig()

    @field_validator("inertia_kg_m2")
    @classmethod
    def _positive(cls, v: list[float]) -> list[float]:
        if min(v) <= 0:
            raise ValueError("principal inertias must be > 0 kg m^2")
        return v


class DesignConfig(StrictModel):
    """Design search (see :func:`ejecta.thrusters.design_layout`)."""

    n: int = Field(default=9, ge=7)
    seed: int = Field(default=0, ge=0)
    objective: Literal["worst_failure", "nominal"] = "worst_failure"
    radius_m: float = Field(default=0.1, gt=0.0)
    max_thrust_n: float = Field(default=1.0, gt=0.0)
    plume_half_angle_deg: float = Field(default=0.0, ge=0.0, lt=90.0)
    restarts: int = Field(default=3, ge=1)
    pop_size: int = Field(default=100, ge=4)
    slp_iter: int = Field(default=300, ge=0)
    time_s: float | None = Field(default=None, gt=0.0)


class ThrustersScenario(StrictModel):
    """Top-level ``[thrusters]`` table."""

    seed: int = Field(default=0, ge=0)
    simulation: SimulationConfig = SimulationConfig()
    design: DesignConfig | None = None
