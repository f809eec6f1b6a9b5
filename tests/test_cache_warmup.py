"""The cache lock serialises builders across processes; the warm-up lists its work and
rejects bad input by name."""

import multiprocessing as mp
import time

import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.kernel_binding import cache_lock, cache_root
from ejecta.warmup import WARM_GRAVITY_MODELS, warm_caches, warm_tasks


def _hold(name: str, cache: str, seconds: float, out) -> None:
    import os

    os.environ["EJECTA_CACHE_DIR"] = cache
    with cache_lock(name):
        t0 = time.time()
        time.sleep(seconds)
        out.put((t0, time.time()))


def test_lock_excludes_other_processes(tmp_path):
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    procs = [ctx.Process(target=_hold, args=("x", str(tmp_path), 0.5, q)) for _ in range(2)]
    for p in procs:
        p.start()
    spans = sorted(q.get(timeout=60) for _ in procs)
    for p in procs:
        p.join(timeout=60)
    assert spans[1][0] >= spans[0][1]  # the second started only after the first let go
    assert (tmp_path / "locks" / "x.lock").is_file()


def test_cache_root_follows_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("EJECTA_CACHE_DIR", str(tmp_path))
    assert cache_root() == tmp_path
    assert CliRunner().invoke(app, ["cache", "path"]).output.strip() == str(tmp_path)


def test_task_list_covers_every_model_and_extra_shapes(tmp_path):
    tasks = warm_tasks([tmp_path / "a.obj"])
    assert tasks[0] == ("field", None)  # the slowest first
    assert ("field", str(tmp_path / "a.obj")) in tasks
    assert {m for k, m in tasks if k == "propagation"} == set(WARM_GRAVITY_MODELS)
    assert ("mission", None) in tasks
    assert ("grappler", None) in tasks  # the controller's compiled stretches


def test_bad_input_is_named(tmp_path):
    with pytest.raises(ValueError, match="jobs"):
        warm_caches(jobs=0)
    with pytest.raises(ValueError, match="shape file not found"):
        warm_caches([tmp_path / "missing.obj"])
    res = CliRunner().invoke(app, ["cache", "warm", "--shape", str(tmp_path / "missing.obj")])
    assert res.exit_code != 0 and "shape file not found" in res.output
