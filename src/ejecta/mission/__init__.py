"""The end-to-end capture mission: attempt timeline, campaigns on Dask, days of activity.

See :mod:`ejecta.mission.phases` (the timeline), :mod:`ejecta.mission.attempt` (one attempt),
:mod:`ejecta.mission.campaign` (many attempts on dask.distributed, streamed to Parquet) and
:mod:`ejecta.mission.days` (D days of activity with a shared fleet).
"""

from ejecta.mission.attempt import COLUMNS, run_attempt
from ejecta.mission.config import MissionScenario, load_scenario
from ejecta.mission.phases import FAILURE_REASONS

__all__ = ["COLUMNS", "FAILURE_REASONS", "MissionScenario", "load_scenario", "run_attempt"]
