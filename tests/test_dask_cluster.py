"""A real Dask cluster: a ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1.

The way a user with several machines runs a population (README, "Running on a cluster"): start a
scheduler, start workers pointing at it, pass its address to ``--scheduler``. Here everything runs
on 127.0.0.1 on free ports; each process has a bounded lifetime (``--idle-timeout`` /
``--death-timeout`` / ``--lifetime``) and is killed in the fixture's teardown whatever happens.

One worker is killed (SIGKILL, no nanny to restart it) while the population's chunks are being
processed: the scheduler re-runs its tasks on the surviving worker, and the table written by
``ejecta environment run --scheduler`` must be complete (every launched particle once, no
duplicates) and equal to the serial run of the same scenario and seed.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

BIN = Path(sys.executable).parent
DASK = BIN / "dask"
EJECTA = BIN / "ejecta"

SCENARIO = """
[environment]
preset = "paper"
days = 2.0
seed = 5
chunk_size = 1

[environment.dynamics]
gravity = "fast"
t_max_s = 86400.0
"""


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start(cmd: list[str], log: Path) -> subprocess.Popen:
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    fh = open(log, "w")  # noqa: SIM115 - closed with the process in the fixture
    p = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    p._log = fh  # type: ignore[attr-defined]
    return p


def _stop(p: subprocess.Popen) -> None:
    if p.poll() is None:
        try:
            os.killpg(p.pid, signal.SIGTERM)
            p.wait(timeout=10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait(timeout=10)
    p._log.close()  # type: ignore[attr-defined]


@pytest.fixture
def cluster(tmp_path):
    """(address, [worker processes], client): scheduler + 2 nanny-less workers, 1 thread each."""
    from dask.distributed import Client

    if not DASK.is_file():
        pytest.fail(f"the dask command is missing at {DASK} (dask[distributed] is a dependency)")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs: list[subprocess.Popen] = []
    client = None
    try:
        procs.append(
            _start(
                [str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                 "--no-dashboard", "--idle-timeout", "120"],
                tmp_path / "scheduler.log",
            )
        )  # fmt: skip
        workers = []
        for k in range(2):
            w = _start(
                [str(DASK), "worker", addr, "--host", "127.0.0.1", "--nthreads", "1",
                 "--nworkers", "1", "--no-nanny", "--no-dashboard", "--name", f"w{k}",
                 "--death-timeout", "30", "--lifetime", "180s", "--memory-limit", "0"],
                tmp_path / f"worker{k}.log",
            )  # fmt: skip
            procs.append(w)
            workers.append(w)
        client = Client(addr, timeout=30)
        client.wait_for_workers(2, timeout=60)
        yield addr, workers, client
    finally:
        if client is not None:
            client.close()
        for p in reversed(procs):
            _stop(p)


def _wait_and_kill_one_worker(
    client, victim: subprocess.Popen, deadline_s: float, min_tasks: int = 10, min_left: int = 6
) -> dict:
    """Poll the scheduler until the victim worker is processing a task while others are still
    waiting, then SIGKILL it. Returns what was seen at the kill."""

    def state(dask_scheduler):  # runs on the scheduler
        ts = dask_scheduler.tasks.values()
        return {
            "n": len(dask_scheduler.tasks),
            "memory": sum(t.state == "memory" for t in ts),
            "processing": {w.name: len(w.processing) for w in dask_scheduler.workers.values()},
            "pids": {w.name: w.pid for w in dask_scheduler.workers.values()},
        }

    t_end = time.monotonic() + deadline_s
    while time.monotonic() < t_end:
        s = client.run_on_scheduler(state)
        victim_name = next((n for n, pid in s["pids"].items() if pid == victim.pid), None)
        busy = victim_name is not None and s["processing"].get(victim_name, 0) > 0
        # chunks (plus the scattered body spec) exist, some are done, many remain
        if busy and s["n"] >= min_tasks and 1 <= s["memory"] <= s["n"] - min_left:
            os.kill(victim.pid, signal.SIGKILL)
            victim.wait(timeout=10)
            return s
        time.sleep(0.05)
    raise AssertionError("the population never reached a state where a worker could be killed")


def test_population_survives_a_killed_worker_and_equals_the_serial_run(cluster, tmp_path):
    from ejecta.app.environment import load_scenario
    from ejecta.environment.population import run_scenario

    addr, workers, client = cluster
    toml = tmp_path / "env.toml"
    toml.write_text(SCENARIO)
    out = tmp_path / "out"
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    cmd = [str(EJECTA), "environment", "run", str(toml), "--scheduler", addr, "--out", str(out),
           "--no-figures", "--json"]  # fmt: skip
    run = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env)
    try:
        seen = _wait_and_kill_one_worker(client, workers[1], deadline_s=90)
        output, _ = run.communicate(timeout=300)
    finally:
        if run.poll() is None:
            run.kill()
    sched_log = (tmp_path / "scheduler.log").read_text()[-3000:]
    assert run.returncode == 0, output.decode()[-3000:] + "\n--- scheduler ---\n" + sched_log
    assert workers[1].poll() is not None  # the victim is really gone
    assert len(client.scheduler_info()["workers"]) == 1
    assert seen["memory"] >= 1  # killed mid-run: some chunks done, others still to do

    table = pd.read_parquet(out / "particles.parquet")
    serial, _ = run_scenario(load_scenario(toml))
    # Complete and without duplicates: every launched particle exactly once.
    assert len(table) == len(serial) > 12
    assert table["particle_id"].is_unique
    assert sorted(table["particle_id"]) == sorted(serial["particle_id"])
    # Equal to the serial run of the same seed, column by column.
    table = table.sort_values("particle_id").reset_index(drop=True)
    serial = serial.sort_values("particle_id").reset_index(drop=True)
    assert list(table.columns) == list(serial.columns)
    for c in serial.columns:
        a, b = table[c].to_numpy(), serial[c].to_numpy()
        if a.dtype.kind == "f":
            np.testing.assert_array_equal(a, b, err_msg=c)
        else:
            assert (a == b).all(), c


def test_mission_campaign_survives_a_killed_worker_and_equals_the_serial_run(cluster, tmp_path):
    """``ejecta mission run --scheduler``: 10 attempts, one per task; one worker killed mid-run;
    the attempts table equals the serial (``--workers 1``) campaign of the same seed."""
    addr, workers, client = cluster
    common = ["--events", "10", "--batch-size", "1", "--seed", "3", "--no-progress"]
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    out = tmp_path / "cluster"
    cmd = [str(EJECTA), "mission", "run", *common, "--scheduler", addr, "--out", str(out)]
    run = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env)
    try:
        seen = _wait_and_kill_one_worker(client, workers[1], 120, min_tasks=8, min_left=3)
        output, _ = run.communicate(timeout=300)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 0, output.decode()[-3000:]
    assert workers[1].poll() is not None and seen["memory"] >= 1
    serial_out = tmp_path / "serial"
    res = subprocess.run(
        [str(EJECTA), "mission", "run", *common, "--workers", "1", "--out", str(serial_out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    a = pd.read_parquet(out / "attempts.parquet")
    b = pd.read_parquet(serial_out / "attempts.parquet")
    key = "attempt" if "attempt" in b.columns else b.columns[0]
    assert len(a) == len(b) == 10 and a[key].is_unique
    # wall_*_s are the attempt's own timings (how long each phase took here), not results
    timing = [c for c in b.columns if c.startswith("wall_")]
    a = a.sort_values(key).reset_index(drop=True).drop(columns=timing)
    b = b.sort_values(key).reset_index(drop=True).drop(columns=timing)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
