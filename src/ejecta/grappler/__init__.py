"""Generic grappler: link-by-link envelopment of a tumbling rock, simulated in MuJoCo.

Paper, "Generic Capture Mechanism": several arms of identical links on single-axis worm-drive
joints, each link with a contact sensor; after matching position and rate along the target's
spin axis the arms deploy link by link, each link stopping on contact, the undeployed links
rippling. This package builds the MuJoCo scene from parameters (:mod:`.model`), models the
non-back-drivable drives (:mod:`.drive`), runs the capture state machine (:mod:`.controller`),
decides success by a caging test (:mod:`.capture`) and measures capture envelopes
(:mod:`.envelope`).

Public API::

    run_capture(...) -> dict          # one capture: captured, forces, time, energy ...
    load_default_envelope()           # .captured(offset_m, rel_speed_m_s, spin_rad_s, diameter_m)
"""

from ejecta.grappler.capture import PULL_DIRECTIONS, cage_test, run_capture, scenario_with
from ejecta.grappler.config import EnvelopeConfig, GrappleScenario
from ejecta.grappler.controller import STRATEGIES, CaptureController, State
from ejecta.grappler.envelope import CaptureEnvelope, load_default_envelope, sweep
from ejecta.grappler.model import build_mjcf, build_model, initial_data

__all__ = [
    "PULL_DIRECTIONS",
    "STRATEGIES",
    "CaptureController",
    "CaptureEnvelope",
    "EnvelopeConfig",
    "GrappleScenario",
    "State",
    "build_mjcf",
    "build_model",
    "cage_test",
    "initial_data",
    "load_default_envelope",
    "run_capture",
    "scenario_with",
    "sweep",
]
