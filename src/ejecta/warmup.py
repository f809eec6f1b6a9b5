"""Fill the on-disk caches before a big run: compile the numba kernels, build the fast fields.

A fresh machine pays for numba compilation (~30 s per integrator and gravity kernel) and for the
fast field grid of each shape (~50 s for the built-in Bennu) the first time they are used; every
process that starts before the cache exists pays again. ``ejecta cache warm`` does this work once,
spread over ``jobs`` processes, so that a Monte Carlo campaign's Dask workers (or a parallel test
run) start warm. Everything lands under :func:`ejecta.kernel_binding.cache_root` and numba's
``__pycache__`` folders; nothing here changes a result.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

__all__ = ["WARM_GRAVITY_MODELS", "WARM_NAV_MODELS", "warm_caches", "warm_tasks"]

#: Gravity models whose propagation (and field-model navigation) kernels are compiled.
WARM_GRAVITY_MODELS = ("point_mass", "polyhedron", "harmonics", "fast")

#: Field models of the navigation filters compiled here: the one the shipped scenarios use (point
#: mass is compiled with the package; others compile on first use).
WARM_NAV_MODELS = ("harmonics",)


def _body(shape: str | None):  # noqa: ANN202 - Body, imported lazily in the worker
    from ejecta.body import Body

    return Body.default("bennu") if shape is None else Body.from_obj(shape, units="km")


def _warm_field(shape: str | None) -> None:
    _body(shape).gravity_model("fast")


def _warm_propagation(model: str) -> None:
    from ejecta.dynamics import propagate_batch

    body = _body(None)
    r0 = np.array([[1.5 * body.shape.max_radius, 0.0, 0.0]])
    v0 = np.array([[0.0, 0.1, 0.0]])
    propagate_batch(body, r0, v0, 60.0, gravity=model, output_times=[30.0], threads=1)


def _warm_navigation(model: str) -> None:
    from ejecta.nav import NavRunConfig, NavScenario, run_tracking

    scenario = NavScenario(
        filter_gravity=model, shape="default", duration_h=0.1, frame_interval_s=60.0
    )
    run_tracking(NavRunConfig(scenario=scenario, runs=1, seed=0), filter="iekf12_field")


def _warm_mission(_: str | None) -> None:
    from ejecta.mission import load_scenario, run_attempt

    # one attempt of the default campaign: the Lambert, surrogate, navigation and capture kernels
    run_attempt(load_scenario(), 0)


def _warm_terminal(_: str | None) -> None:
    from ejecta.mission.terminal import warm

    # the 6-DOF terminal approach and docking kernels (only attempts that get close reach them)
    warm()


def _warm_grappler(_: str | None) -> None:
    from ejecta.grappler.capture import run_capture

    # one capture of the check rock: the controller's kernels and its compiled stretches
    run_capture(rock_size=0.012, offset=0.003, spin=3.5, rel_speed=0.005, seed=0)


_TASKS: dict[str, Callable[[str | None], None]] = {
    "grappler": _warm_grappler,
    "terminal": _warm_terminal,
    "field": _warm_field,
    "propagation": _warm_propagation,
    "navigation": _warm_navigation,
    "mission": _warm_mission,
}


def warm_tasks(shapes: Sequence[str | Path] = ()) -> list[tuple[str, str | None]]:
    """The warm-up work items ``(kind, argument)``, slowest first.

    Parameters
    ----------
    shapes : sequence of path
        OBJ files (km) whose fast fields to build, besides the built-in Bennu shape.
    """
    tasks: list[tuple[str, str | None]] = [("field", None)]
    tasks += [("field", str(Path(s))) for s in shapes]
    tasks += [("propagation", m) for m in WARM_GRAVITY_MODELS]
    tasks += [("navigation", m) for m in WARM_NAV_MODELS]
    tasks.append(("terminal", None))
    tasks.append(("grappler", None))
    tasks.append(("mission", None))
    return tasks


def _run(task: tuple[str, str | None]) -> tuple[str, str | None, float]:
    kind, arg = task
    tic = time.perf_counter()
    _TASKS[kind](arg)
    return kind, arg, time.perf_counter() - tic


def warm_caches(
    shapes: Sequence[str | Path] = (),
    jobs: int = 2,
    report: Callable[[str, str | None, float], None] | None = None,
) -> list[tuple[str, str | None, float]]:
    """Compile the kernels and build the fast fields in ``jobs`` processes.

    Parameters
    ----------
    shapes : sequence of path
        Extra OBJ shapes (km) whose fast fields to build.
    jobs : int
        Worker processes (>= 1).
    report : callable, optional
        ``report(kind, argument, seconds)`` as each item finishes.

    Returns
    -------
    list of (kind, argument, seconds)
        Wall time of each item (a second process needing a field another is building waits for
        it, see :func:`ejecta.kernel_binding.cache_lock`).

    Raises
    ------
    ValueError
        If ``jobs < 1`` or a shape file does not exist.
    """
    if int(jobs) < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    for s in shapes:
        if not Path(s).is_file():
            raise ValueError(f"shape file not found: {s}")
    tasks = warm_tasks(shapes)
    done: list[tuple[str, str | None, float]] = []
    # spawn: a fresh interpreter per worker, as a Dask worker would have (no forked numba state)
    with ProcessPoolExecutor(max_workers=int(jobs), mp_context=get_context("spawn")) as pool:
        for item in pool.map(_run, tasks):
            done.append(item)
            if report is not None:
                report(*item)
    return done
