"""Generic grappler: link-by-link envelopment of a tumbling rock, simulated in MuJoCo."""

from ejecta.grappler.capture import PULL_DIRECTIONS, cage_test, run_capture, scenario_with
from ejecta.grappler.config import GrappleScenario
from ejecta.grappler.controller import STRATEGIES, CaptureController, State
from ejecta.grappler.model import build_mjcf, build_model, initial_data

__all__ = [
    "PULL_DIRECTIONS",
    "STRATEGIES",
    "CaptureController",
    "GrappleScenario",
    "State",
    "build_mjcf",
    "build_model",
    "cage_test",
    "initial_data",
    "run_capture",
    "scenario_with",
]
