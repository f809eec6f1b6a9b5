"""Thruster layouts for 6-DOF nanospacecraft control with single-failure redundancy.

Geometry (:class:`ThrusterSet`), controllability / redundancy analysis (:func:`check`: rank, LP
positive-null-vector test, 12-direction test, exact command-ball radii from the attainable-set
facets, per-axis authority, minimum fuel), allocation (:data:`ALLOCATORS`: ``"pinv_null"`` and
``"lp"``), evolutionary design search (:func:`design_layout`), closed-loop 6-DOF time histories
(:func:`simulate`) and the mission's Delta-v budget (:func:`delta_v_plan`).
"""

from ejecta.thrusters.allocation import (
    ALLOCATORS,
    AllocationResult,
    Allocator,
    DeltaVPlan,
    LPAllocator,
    PinvNullAllocator,
    delta_v_plan,
    make_allocator,
)
from ejecta.thrusters.analysis import (
    AXIS_LABELS,
    axis_authority,
    check,
    command_ball_radii,
    counting_explanation,
    is_positive_spanning_lp,
    min_fuel,
    positive_null_vector,
    twelve_direction_test,
)
from ejecta.thrusters.design import DesignResult, design_layout
from ejecta.thrusters.geometry import (
    ThrusterSet,
    available_layouts,
    load_default_layout,
    load_layout,
    pure_couple_12,
)
from ejecta.thrusters.simulate import SimResult, compare_allocators, simulate

__all__ = [
    "ALLOCATORS",
    "AXIS_LABELS",
    "AllocationResult",
    "Allocator",
    "DeltaVPlan",
    "DesignResult",
    "LPAllocator",
    "PinvNullAllocator",
    "SimResult",
    "ThrusterSet",
    "available_layouts",
    "axis_authority",
    "check",
    "command_ball_radii",
    "compare_allocators",
    "counting_explanation",
    "delta_v_plan",
    "design_layout",
    "is_positive_spanning_lp",
    "load_default_layout",
    "load_layout",
    "make_allocator",
    "min_fuel",
    "positive_null_vector",
    "pure_couple_12",
    "simulate",
    "twelve_direction_test",
]
