"""Scenario models of the guidance room (``scenarios/guidance_*.toml``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from ejecta.config import StrictModel
from ejecta.constants import BENNU


class DomainConfig(StrictModel):
    """Sampling domain of Lambert problems (issue 6's benchmark domain by default).

    Bennu GM (Scheeres et al. 2019); |r1|, |r2| uniform in their ranges, directions uniform on the
    sphere, tof uniform; zero revolutions, prograde; the short transfer angle kept within
    [angle_margin_deg, 180 - angle_margin_deg], i.e. the prograde angle in [10, 170] or [190, 350].
    """

    # Bennu's published GM (BENNU.gm = 4.892, Scheeres et al. 2019): the shipped surrogate's mu
    mu: float = Field(BENNU.gm, gt=0, description="GM [m^3/s^2]")
    r1_min: float = Field(500.0, gt=0)
    r1_max: float = Field(1200.0, gt=0)
    r2_min: float = Field(260.0, gt=0)
    r2_max: float = Field(800.0, gt=0)
    tof_min: float = Field(1000.0, gt=0)
    tof_max: float = Field(12000.0, gt=0)
    angle_margin_deg: float = Field(10.0, ge=0, lt=90)

    @model_validator(mode="after")
    def _ranges(self) -> DomainConfig:
        for lo, hi in (("r1_min", "r1_max"), ("r2_min", "r2_max"), ("tof_min", "tof_max")):
            if getattr(self, lo) >= getattr(self, hi):
                raise ValueError(f"{lo} must be < {hi}")
        return self


class NetworkConfig(StrictModel):
    """Architecture: feature set, hidden layer widths, one network per output or one joint."""

    features: Literal["raw", "plane", "izzo"] = "plane"
    hidden: list[int] = Field(default_factory=lambda: [16, 8])
    separate: bool = True


class LMConfig(StrictModel):
    """Levenberg-Marquardt settings (Hagan & Menhaj 1994; the paper's mu adaptation)."""

    epochs: int = Field(300, ge=1)
    mu0: float = Field(1e-3, gt=0)
    mu_dec: float = Field(0.1, gt=0, lt=1)
    mu_inc: float = Field(10.0, gt=1)
    mu_max: float = Field(1e10, gt=0)
    patience: int = Field(50, ge=1, description="epochs without validation improvement")


class TrainScenario(StrictModel):
    """``ejecta guidance train SCENARIO.toml``."""

    seed: int = Field(2024, ge=0)
    n_train: int = Field(10000, ge=10)
    n_val: int = Field(2000, ge=10)
    n_test: int = Field(10000, ge=10)
    workers: int = Field(1, ge=1)
    scheduler: str | None = None
    domain: DomainConfig = Field(default_factory=DomainConfig)
    network: NetworkConfig = Field(default_factory=NetworkConfig)
    lm: LMConfig = Field(default_factory=LMConfig)
    out: str = "results/guidance/train"
    width_sweep: list[int] = Field(default_factory=list, description="first-layer widths to sweep")
