"""Generic grappler: link-by-link envelopment of a tumbling rock, simulated in MuJoCo.

Paper, "Generic Capture Mechanism": several arms of identical links on single-axis worm-drive
joints, each link with a contact sensor; after matching position and rate along the target's
spin axis the arms deploy link by link, each link stopping on contact, the undeployed links
rippling. This package builds the MuJoCo scene from parameters (:mod:`.model`), models the
non-back-drivable drives (:mod:`.drive`), runs the capture state machine (:mod:`.controller`),
decides success by a caging test (:mod:`.capture`) and measures capture envelopes
(:mod:`.envelope`).

The shipped design is a family of five geometrically similar members (:mod:`.designs`), the
daughter carrying the member for the estimated particle size; the MuJoCo contact stiffness
follows the padded link's Hertz impact on the rock (:func:`.model.contact_timeconst`) and the
timestep the geometry, the speeds and that contact (:func:`.model.geometric_timestep`); contact
pressure and the crush test follow Hertz (:mod:`.contact`); the capture-probability envelope
is measured on seeded rocks per cell with Wilson intervals (:mod:`.envelope`), weighted over
the mission's contacts in :mod:`.population`; :mod:`.search` is the pymoo design search.

Public API::

    run_capture(...) -> dict          # one capture: captured, crushed, forces, pressure, design
    default_design_for(diameter_m)    # the family member the mission sends
    load_default_envelope()           # .probability(offset, speed, spin, diameter, misalign_deg)
"""

from ejecta.grappler.capture import PULL_DIRECTIONS, cage_test, run_capture, scenario_with
from ejecta.grappler.config import EnvelopeConfig, GrappleScenario
from ejecta.grappler.controller import STRATEGIES, CaptureController, State
from ejecta.grappler.designs import FAMILY, Design, default_design_for, get_design
from ejecta.grappler.envelope import (
    CaptureEnvelope,
    load_default_envelope,
    sweep,
    wilson_interval,
)
from ejecta.grappler.model import build_mjcf, build_model, initial_data

__all__ = [
    "PULL_DIRECTIONS",
    "STRATEGIES",
    "CaptureController",
    "CaptureEnvelope",
    "Design",
    "FAMILY",
    "default_design_for",
    "get_design",
    "wilson_interval",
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
