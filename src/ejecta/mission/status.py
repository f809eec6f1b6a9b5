"""Named strings of the mission: failure reasons, phase statuses and campaign statuses.

Each is a :class:`enum.StrEnum`, so its members *are* the strings stored in the attempt table
(``failure_reason`` column) and the campaign manifest (``status``): comparing with a plain
string, writing to Parquet or JSON behave as before.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["FAILURE_REASONS", "CampaignStatus", "FailureReason", "PhaseStatus"]


class FailureReason(StrEnum):
    """Why an attempt failed: the fixed list of issue 9 (``""`` in the table means success)."""

    NOT_DETECTED = "not detected"
    FILTER_NOT_CONVERGED = "filter not converged"
    NO_FEASIBLE_INTERCEPT = "no feasible intercept"
    DV_EXCEEDED = "dv exceeded"
    PARTICLE_LANDED_FIRST = "particle landed first"
    CAPTURE_FAILED = "capture failed"
    DOCKING_FAILED = "docking failed"


#: The failure reasons as plain strings, in their fixed order.
FAILURE_REASONS: tuple[str, ...] = tuple(r.value for r in FailureReason)


class PhaseStatus(StrEnum):
    """Result of a planned or flown phase (transfer plan, intercept, return)."""

    OK = "ok"
    LATE = "late"  # no arrival time before the (predicted) end of flight
    LANDED = "landed"  # the particle's flight ended before the craft arrived
    INFEASIBLE = "infeasible"  # no arc above the minimum altitude
    DV = "dv"  # the best plan is over the Delta-v budget
    CRASHED = "crashed"  # the craft hit the body while flying the phase
    PROPELLANT = "propellant"  # propellant exhausted or thrust allocation infeasible


class CampaignStatus(StrEnum):
    """``status`` of a campaign manifest."""

    RUNNING = "running"
    COMPLETE = "complete"
    PARTIAL = "partial"  # stopped early (``max_batches``) or batches missing
    INTERRUPTED = "interrupted"  # KeyboardInterrupt
    FAILED = "failed"  # any other exception
