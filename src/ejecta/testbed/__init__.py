"""Air-bearing table analogue of low-gravity motion: table design (contoured surface, exports)
and a 3-DOF puck simulator compared with the scaled orbital trajectories it stands for."""

from ejecta.testbed.puck import (
    CASES,
    PuckResult,
    ScaledField,
    reference_trajectory,
    run_case,
    simulate_puck,
)
from ejecta.testbed.table import (
    G_EARTH,
    TableDesign,
    design_table,
    exact_slope,
    integrate_slope,
    static_acceleration,
    write_stl,
)

__all__ = [
    "CASES",
    "G_EARTH",
    "PuckResult",
    "ScaledField",
    "TableDesign",
    "design_table",
    "exact_slope",
    "integrate_slope",
    "reference_trajectory",
    "run_case",
    "simulate_puck",
    "static_acceleration",
    "write_stl",
]
