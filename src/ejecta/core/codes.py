"""Integer codes shared by the jitted kernels and the Python API, defined once.

The kernels compare plain ``int`` globals (numba freezes module-level ints at compile time); the
API wraps the same values in :class:`Outcome` and :class:`Status` (``IntEnum``, so ``==`` with
the raw ``int8`` arrays returned by the kernels keeps working). Re-exported by
``ejecta.dynamics``.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = [
    "ESCAPE",
    "IMPACT",
    "MAX_STEPS",
    "OK",
    "START_INSIDE",
    "STEP_TOO_SMALL",
    "TIMEOUT",
    "Outcome",
    "Status",
]


class Outcome(IntEnum):
    """How a propagation ended (the physical end event of one particle)."""

    TIMEOUT = 0  # still in flight at the end of the span
    IMPACT = 1  # reached the surface
    ESCAPE = 2  # crossed the escape sphere moving outwards


class Status(IntEnum):
    """Integration health of one particle (independent of the physical outcome)."""

    OK = 0
    MAX_STEPS = 1
    STEP_TOO_SMALL = 2
    START_INSIDE = 3


#: Plain-int copies for the numba kernels (compile-time constants).
TIMEOUT = int(Outcome.TIMEOUT)
IMPACT = int(Outcome.IMPACT)
ESCAPE = int(Outcome.ESCAPE)
OK = int(Status.OK)
MAX_STEPS = int(Status.MAX_STEPS)
STEP_TOO_SMALL = int(Status.STEP_TOO_SMALL)
START_INSIDE = int(Status.START_INSIDE)
