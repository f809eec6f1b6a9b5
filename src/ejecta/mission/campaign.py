"""Campaigns of independent capture attempts on dask.distributed, streamed to Parquet.

Layout of a campaign folder ``DIR``::

    DIR/manifest.json                      seed, resolved scenario, providers, progress
    DIR/attempts.parquet/part-000000.parquet   one file per finished batch, written atomically

Batch ``b`` always holds attempts ``[b * batch_size, (b + 1) * batch_size)`` and attempt ``i``
draws from ``case_rng(seed, i)``: a batch's file is the same whoever computed it, so a resumed or
re-executed batch (a worker died) can neither lose nor duplicate an attempt — the client writes a
batch's file once, under its fixed name, by atomic rename.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from ejecta.config import ConfigError
from ejecta.mission.attempt import COLUMNS, run_attempt
from ejecta.mission.config import CampaignConfig, MissionScenario, scenario_from_dict
from ejecta.mission.context import get_context
from ejecta.mission.status import CampaignStatus
from ejecta.progress import ProgressBar
from ejecta.results import (
    MANIFEST_NAME,
    check_out_dir,
    read_manifest,
    write_manifest,
    write_table,
)

ATTEMPTS_NAME = "attempts.parquet"
_INT_COLS = {
    "attempt",
    "daughter",
    "failed_thruster",
    "n_replans",
    "n_lambert_surrogate",
    "n_lambert_exact",
}
_STR_COLS = {
    "failure_reason",
    "failure_detail",
    "preset",
    "particle_fate",
    "terminal_model",
    "grappler",
}


def _dtype(col: str) -> pa.DataType:
    if col == "success":
        return pa.bool_()
    if col in _INT_COLS:
        return pa.int64()
    if col in _STR_COLS:
        return pa.string()
    return pa.float64()


#: Arrow schema of the attempts table (fixed, so that every part file unifies).
SCHEMA = pa.schema([(c, _dtype(c)) for c in COLUMNS])


def rows_to_table(rows: list[dict[str, Any]], extra: dict[str, Any] | None = None) -> pa.Table:
    """Attempt rows -> Arrow table with the fixed :data:`SCHEMA` (plus constant ``extra``)."""
    cols = {c: [r[c] for r in rows] for c in COLUMNS}
    arrays = [pa.array(cols[c], type=SCHEMA.field(c).type, from_pandas=True) for c in COLUMNS]
    names = list(COLUMNS)
    for k, v in (extra or {}).items():
        arrays.append(pa.array([v] * len(rows)))
        names.append(k)
    return pa.Table.from_arrays(arrays, names=names)


def single_threaded() -> None:
    """One numba thread in this worker: a worker is one core (``threads_per_worker=1``); numba's
    parallel kernels (surface tests, batch propagation) would otherwise start a thread per core
    in every worker and the workers would fight over the cores."""
    import numba

    if numba.get_num_threads() != 1:
        numba.set_num_threads(1)


def run_batch(scenario_json: str, batch: int, batch_size: int, n_events: int) -> pa.Table:
    """Run one batch of attempts (a dask task); returns its rows as an Arrow table."""
    single_threaded()
    scen = scenario_from_dict(json.loads(scenario_json))
    lo = batch * batch_size
    hi = min(lo + batch_size, n_events)
    rows = [run_attempt(scen, i) for i in range(lo, hi)]
    return rows_to_table(rows)


def part_path(out_dir: Path, batch: int) -> Path:
    """File of batch ``batch`` inside the attempts dataset."""
    return Path(out_dir) / ATTEMPTS_NAME / f"part-{batch:06d}.parquet"


def done_batches(out_dir: Path) -> set[int]:
    """Batches whose part file exists (complete: files appear only by atomic rename)."""
    folder = Path(out_dir) / ATTEMPTS_NAME
    if not folder.is_dir():
        return set()
    return {int(p.stem.split("-")[1]) for p in folder.glob("part-*.parquet")}


def load_attempts(out_dir: str | Path) -> pd.DataFrame:
    """All attempts of a campaign folder, sorted by attempt number."""
    path = Path(out_dir) / ATTEMPTS_NAME
    if not path.exists():
        raise FileNotFoundError(f"no {ATTEMPTS_NAME} in {out_dir}")
    df = pd.read_parquet(path)
    return df.sort_values("attempt", kind="stable").reset_index(drop=True)


def preflight(scenario: MissionScenario) -> dict[str, str]:
    """Check a scenario before any work starts: resolve every model it names (surrogate,
    thruster layout, capture envelope ...). Returns the providers' ``sources``.

    Raises
    ------
    ConfigError
        If a named model cannot be built.
    """
    try:
        prov = get_context(scenario)
    except (ImportError, FileNotFoundError, KeyError, ValueError) as err:
        raise ConfigError(f"scenario cannot be run: {err}") from err
    # one short propagation here compiles (or loads) the integrator and writes numba's cache
    # once, before several workers would each compile it at the same time
    r0 = np.array([scenario.mothership.orbit_radius_m, 0.0, 0.0])
    prov.propagate(r0, np.array([0.0, np.sqrt(prov.mu / r0[0]), 0.0]), 0.0, 60.0, 30.0)
    return dict(prov.sources)


@dataclass
class CampaignResult:
    """What :func:`run_campaign` did."""

    out_dir: Path
    n_attempts: int
    n_success: int
    batches_run: int
    batches_skipped: int
    wall_s: float

    @property
    def success_rate(self) -> float:
        return self.n_success / self.n_attempts if self.n_attempts else float("nan")


class _Progress:
    """The campaign's progress bar, with the live success rate."""

    def __init__(self, enabled: bool, total: int, done: int, successes: int) -> None:
        self.n = done
        self.ok = successes
        self.bar = ProgressBar(enabled, "attempts", total, done, self._rate())

    def _rate(self) -> str:
        if self.n == 0:
            return "success -"
        return f"success {100.0 * self.ok / self.n:5.1f}% ({self.ok}/{self.n})"

    def advance(self, n: int, ok: int) -> None:
        self.n += n
        self.ok += ok
        self.bar.advance(n, self._rate())

    def close(self) -> None:
        self.bar.close()


def count_attempts(out_dir: str | Path) -> tuple[int, int]:
    """(attempts written, attempts that returned a sample) in a campaign folder."""
    folder = Path(out_dir) / ATTEMPTS_NAME
    if not folder.is_dir() or not any(folder.glob("part-*.parquet")):
        return 0, 0
    df = pd.read_parquet(folder, columns=["success"])
    return len(df), int(df["success"].sum())


def read_campaign_manifest(out_dir: str | Path, option: str = "DIR") -> dict[str, Any]:
    """The manifest of a campaign folder, or an error that names the file and the problem.

    Raises
    ------
    FileNotFoundError
        If the folder has no manifest.
    ConfigError
        If the manifest is unreadable, or belongs to another command ("not a campaign").
    """
    path = Path(out_dir) / MANIFEST_NAME
    if not path.is_file():
        raise FileNotFoundError(f"{option} {out_dir}: no {MANIFEST_NAME} (not a campaign folder)")
    try:
        manifest = read_manifest(out_dir)
    except (OSError, ValueError) as err:
        raise ConfigError(
            f"{option} {out_dir}: {path} is not a readable manifest ({err})"
        ) from None
    if not isinstance(manifest, dict) or manifest.get("command") != "mission run":
        what = manifest.get("command") if isinstance(manifest, dict) else None
        raise ConfigError(
            f"{option} {out_dir}: not a campaign (its manifest is from '{what}', not 'mission run')"
        )
    if "config" not in manifest:
        raise ConfigError(f"{option} {out_dir}: {path} has no 'config' entry")
    return manifest


def run_campaign(
    scenario: MissionScenario | None,
    out_dir: str | Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = False,
    on_batch: Callable[[int, Any], None] | None = None,
    max_batches: int | None = None,
    command: str = "mission run",
) -> CampaignResult:
    """Run (or resume) a campaign of ``scenario.campaign.events`` attempts on dask.

    Parameters
    ----------
    scenario : MissionScenario or None
        The scenario; with ``resume`` it may be None (the manifest's is used) and otherwise must
        equal the manifest's.
    out_dir : str or Path
        Campaign folder (created).
    workers : int
        Local worker processes (a LocalCluster) when no ``scheduler`` is given.
    scheduler : str, optional
        Address of an existing dask scheduler.
    resume : bool
        Continue the campaign in ``out_dir``: batches already on disk are skipped.
    progress : bool
        Show a rich progress bar with the live success rate.
    on_batch : callable, optional
        ``on_batch(batch_index, client)`` after each batch is written (tests use it to kill a
        worker or interrupt a run).
    max_batches : int, optional
        Stop after writing this many batches (an interrupted run, for tests and partial work).
    command : str
        Recorded in the manifest.
    """
    out_dir = Path(out_dir)
    if scheduler is None and workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    scenario = _campaign_scenario(scenario, out_dir, resume, command)
    sources = preflight(scenario)
    if scheduler is not None and not resume:
        from ejecta.parallel import connect

        connect(scheduler).close()  # an unreachable scheduler fails before the folder exists
    camp = scenario.campaign
    n_batches = -(-camp.events // camp.batch_size)
    done = done_batches(out_dir)
    todo = [b for b in range(n_batches) if b not in done]
    t0 = time.perf_counter()
    manifest_extra = {
        "providers": sources,
        "n_events": camp.events,
        "batch_size": camp.batch_size,
        "n_batches": n_batches,
        "workers": workers,
        "scheduler": scheduler,
        "status": CampaignStatus.RUNNING,
    }
    config = scenario.model_dump(mode="json", by_alias=True)

    def record(status: CampaignStatus, **fields: Any) -> None:
        """Write the manifest with the campaign's status and counts so far."""
        n, ok = count_attempts(out_dir)
        manifest_extra.update(status=status, n_attempts_written=n, n_success=ok, **fields)
        write_manifest(
            out_dir, seed=camp.seed, config=config, command=command, extra=manifest_extra
        )

    write_manifest(out_dir, seed=camp.seed, config=config, command=command, extra=manifest_extra)
    n0, ok0 = count_attempts(out_dir)
    bar = _Progress(progress, camp.events, n0, ok0)
    written, stopped = 0, False
    try:
        if todo:
            written, stopped = _run_batches(
                todo, json.dumps(config), camp, out_dir, workers, scheduler, bar, on_batch,
                max_batches,
            )  # fmt: skip
    except BaseException as err:
        # the manifest says what happened; the batches already written stay and resume
        interrupted = isinstance(err, KeyboardInterrupt)
        record(
            CampaignStatus.INTERRUPTED if interrupted else CampaignStatus.FAILED,
            error=f"{type(err).__name__}: {err}"[:500],
        )
        raise
    finally:
        bar.close()
    complete = len(done_batches(out_dir)) == n_batches
    record(
        CampaignStatus.COMPLETE if complete and not stopped else CampaignStatus.PARTIAL,
        wall_s_last_run=time.perf_counter() - t0,
    )
    n, ok = manifest_extra["n_attempts_written"], manifest_extra["n_success"]
    return CampaignResult(out_dir, n, ok, written, len(done), time.perf_counter() - t0)


def _campaign_scenario(
    scenario: MissionScenario | None, out_dir: Path, resume: bool, command: str
) -> MissionScenario:
    """The scenario to run: with ``resume`` the manifest's (a given one must equal it); else
    the given one, in a folder that holds no campaign yet."""
    if resume:
        if not (out_dir / MANIFEST_NAME).is_file():
            raise ConfigError(f"--resume: no {MANIFEST_NAME} in {out_dir}")
        stored = scenario_from_dict(read_campaign_manifest(out_dir, option="--resume")["config"])
        if scenario is not None and scenario.model_dump() != stored.model_dump():
            raise ConfigError(f"--resume: the scenario differs from the one in {out_dir}")
        return stored
    if scenario is None:
        raise ConfigError("a scenario is required unless resuming")
    if (out_dir / ATTEMPTS_NAME).exists() and done_batches(out_dir):
        raise ConfigError(
            f"{out_dir} already holds a campaign; use --resume {out_dir} or a new --out"
        )
    check_out_dir(out_dir, command)
    return scenario


def _run_batches(
    todo: list[int],
    scen_json: str,
    camp: CampaignConfig,
    out_dir: Path,
    workers: int,
    scheduler: str | None,
    bar: _Progress,
    on_batch: Callable[[int, Any], None] | None,
    max_batches: int | None,
) -> tuple[int, bool]:
    """Submit the batches ``todo`` to dask and write each table as it completes. Returns the
    batches written and whether ``max_batches`` stopped the run."""
    import dask
    from dask.distributed import as_completed

    from ejecta.parallel import dask_client

    written = 0
    # generous timeouts: on a loaded machine workers start slowly (numba caches, shape tables),
    # and a worker lost mid-run must not fail the campaign: its batches are simply re-run
    timeouts = {
        "distributed.comm.timeouts.connect": "120s",
        "distributed.comm.timeouts.tcp": "300s",
        "distributed.scheduler.allowed-failures": 6,
    }
    with dask.config.set(timeouts), dask_client(workers, scheduler) as client:
        futures = [
            client.submit(
                run_batch,
                scen_json,
                b,
                camp.batch_size,
                camp.events,
                key=f"mission-batch-{camp.seed}-{b}-{time.time_ns()}",
                pure=False,
                retries=2,
            )
            for b in todo
        ]
        index = {f.key: b for f, b in zip(futures, todo, strict=True)}
        for fut in as_completed(futures):
            b = index[fut.key]
            table = fut.result()
            write_table(table, part_path(out_dir, b))
            written += 1
            bar.advance(table.num_rows, int(np.sum(table.column("success").to_numpy())))
            if on_batch is not None:
                on_batch(b, client)
            if max_batches is not None and written >= max_batches:
                for f in futures:
                    f.cancel()
                return written, True
    return written, False
