"""The end-to-end capture mission: attempt timeline, campaigns on Dask, days of activity.

See :mod:`ejecta.mission.context` (the typed :class:`MissionContext`: the other rooms' models and
the one mothership), :mod:`ejecta.mission.phases` (the timeline, decisions on estimates),
:mod:`ejecta.mission.terminal` (the simulated 6-DOF terminal approach and docking),
:mod:`ejecta.mission.attempt` (one attempt), :mod:`ejecta.mission.campaign` (many attempts on
dask.distributed, streamed to Parquet) and :mod:`ejecta.mission.days` (D days of activity with a
shared fleet).
"""

from ejecta.mission.attempt import COLUMNS, PHASE_PHYSICS, run_attempt
from ejecta.mission.config import MissionScenario, load_scenario
from ejecta.mission.context import MissionContext, get_context
from ejecta.mission.status import FAILURE_REASONS, CampaignStatus, FailureReason, PhaseStatus

__all__ = [
    "COLUMNS",
    "FAILURE_REASONS",
    "PHASE_PHYSICS",
    "CampaignStatus",
    "FailureReason",
    "MissionContext",
    "MissionScenario",
    "PhaseStatus",
    "get_context",
    "load_scenario",
    "run_attempt",
]
