"""Scenario models of the air-bearing table (``[table]`` in scenarios/thrusters_table_*.toml)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ejecta.config import StrictModel


class TableDesignConfig(StrictModel):
    """Arguments of :func:`ejecta.testbed.design_table`."""

    body: str = "bennu"
    gravity: Literal["point_mass", "polyhedron"] = "point_mass"
    scale: float = Field(default=500.0, gt=0.0)
    time_scale: float = Field(default=1500.0, gt=0.0)
    size_m: float = Field(default=2.4, gt=0.0)
    resolution_m: float = Field(default=0.01, gt=0.0)
    max_slope_deg: float = Field(default=20.0, gt=0.0, lt=45.0)
    machining_m: float = Field(default=2e-6, ge=0.0)
    include_centrifugal: bool = False


class PuckConfig(StrictModel):
    """Arguments of :func:`ejecta.testbed.run_case` for each case."""

    cases: list[Literal["hop", "orbit", "intercept"]] = ["hop", "orbit", "intercept"]
    mu_friction: float = Field(default=0.0, ge=0.0)
    viscous_per_s: float = Field(default=0.0, ge=0.0)
    tilt_rad: list[float] = Field(default=[0.0, 0.0], min_length=2, max_length=2)
    thrusters: bool = False
    n_out: int = Field(default=400, ge=10)


class TableScenario(StrictModel):
    """Top-level ``[table]`` table."""

    seed: int = Field(default=0, ge=0)
    design: TableDesignConfig = TableDesignConfig()
    puck: PuckConfig = PuckConfig()
