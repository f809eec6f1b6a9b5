"""Campaigns on dask: the acceptance interface, worker-count independence, resume, a killed
worker, and scenario errors before any work starts."""

import json
import os
import signal
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.config import ConfigError
from ejecta.mission import load_scenario
from ejecta.mission.campaign import done_batches, load_attempts, run_campaign

REPO = Path(__file__).resolve().parents[2]
N_EVENTS = 8
SEED = 7


def _scen(**kw):
    return load_scenario(
        **{"campaign.events": N_EVENTS, "campaign.seed": SEED, "campaign.batch_size": 2, **kw}
    )


def _frame(path):
    df = load_attempts(path)
    return df[[c for c in df.columns if not c.startswith("wall_")]]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The acceptance command itself, one worker."""
    out = tmp_path_factory.mktemp("ref")
    res = CliRunner().invoke(
        app,
        [
            "mission",
            "run",
            "--events",
            str(N_EVENTS),
            "--seed",
            str(SEED),
            "--workers",
            "1",
            "--batch-size",
            "2",
            "--out",
            str(out),
            "--no-progress",
        ],
    )
    assert res.exit_code == 0, res.output
    return out


def test_acceptance_interface(reference):
    df = pd.read_parquet(reference / "attempts.parquet")
    for col in ("attempt", "success", "failure_reason", "dv_total_m_s", "particle_diameter_m"):
        assert col in df.columns
    assert df["success"].dtype == bool
    assert sorted(df["attempt"]) == list(range(N_EVENTS))
    man = json.loads((reference / "manifest.json").read_text())
    assert man["seed"] == SEED and man["status"] == "complete"
    assert man["config"]["campaign"]["events"] == N_EVENTS
    assert set(man["providers"]) >= {"lambert", "nav", "capture", "thrusters", "environment"}


def test_four_workers_same_table(reference, tmp_path):
    run_campaign(_scen(), tmp_path, workers=4)
    pd.testing.assert_frame_equal(_frame(reference), _frame(tmp_path))


def test_interrupted_campaign_resumes(reference, tmp_path):
    run_campaign(_scen(), tmp_path, workers=1, max_batches=2)
    assert len(done_batches(tmp_path)) == 2
    assert json.loads((tmp_path / "manifest.json").read_text())["status"] == "partial"
    with pytest.raises(ConfigError, match="resume"):
        run_campaign(_scen(), tmp_path, workers=1)  # not without --resume
    res = CliRunner().invoke(
        app, ["mission", "run", "--resume", str(tmp_path), "--workers", "1", "--no-progress"]
    )
    assert res.exit_code == 0, res.output
    df = _frame(tmp_path)
    assert df["attempt"].is_unique
    pd.testing.assert_frame_equal(_frame(reference), df)
    with pytest.raises(ConfigError, match="differs"):
        run_campaign(_scen(**{"campaign.seed": SEED + 1}), tmp_path, resume=True)


def test_killed_worker_loses_and_duplicates_nothing(reference, tmp_path):
    killed = []

    def kill_one(batch, client):
        if killed:
            return
        pids = client.run(os.getpid)  # {worker address: pid}
        pid = sorted(pids.values())[0]
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    run_campaign(_scen(), tmp_path, workers=2, on_batch=kill_one)
    assert killed
    df = _frame(tmp_path)
    assert df["attempt"].is_unique and len(df) == N_EVENTS
    pd.testing.assert_frame_equal(_frame(reference), df)


def test_bad_scenario_fails_before_work(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[guidance]\nmethod = 'warp'\n[fleet]\nsize = 0\n")
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["mission", "run", str(bad), "--out", str(out)])
    assert res.exit_code == 2
    assert "guidance.method" in res.output and "fleet.size" in res.output
    assert not out.exists()
    res = CliRunner().invoke(
        app, ["mission", "run", str(tmp_path / "missing.toml"), "--out", str(out)]
    )
    assert res.exit_code == 2 and "not found" in res.output


def test_default_campaign_returns_its_stated_samples(tmp_path):
    """`make run`'s campaign (README: 5 of 36 returned, 13.9 %, Wilson 95 % [6.1, 28.7] %; it
    was 12 when every daughter carried the whole, unflyable, grappler family).

    Seeded, so the count is exact; it may only improve. The failure budget keeps its order."""
    from ejecta.mission.analysis import failure_budget

    scen = load_scenario(REPO / "scenarios" / "mission_default.toml")
    assert scen.campaign.events == 36
    res = run_campaign(scen, tmp_path, workers=1, progress=False)
    assert res.n_attempts == 36
    assert res.n_success >= 5
    budget = failure_budget(load_attempts(tmp_path))
    counts = budget.set_index("stage")["attempts"]
    assert list(counts) == sorted(counts, reverse=True)  # a waterfall: never grows
    assert counts["launched"] == 36 and counts["docked"] == res.n_success


def test_interrupt_marks_the_manifest_and_prints_the_resume_command(tmp_path, monkeypatch):
    """Issue 18: an interrupt leaves status 'interrupted' (not 'running') and says how to go on."""
    out = tmp_path / "camp"

    def interrupt(b, client):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(_scen(), out, workers=1, progress=False, on_batch=interrupt)
    man = json.loads((out / "manifest.json").read_text())
    assert man["status"] == "interrupted"
    assert man["n_attempts_written"] == 2  # the batch written before the interrupt stays
    res = run_campaign(None, out, workers=1, resume=True, progress=False)
    assert res.n_attempts == N_EVENTS
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"

    import ejecta.mission.campaign as campaign

    def stop(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(campaign, "run_campaign", stop)
    res = CliRunner().invoke(app, ["mission", "run", "--events", "2", "--out", str(out)])
    assert res.exit_code == 130
    assert f"ejecta mission run --resume {out}" in res.output
    assert f"{N_EVENTS} attempts written" in res.output


def test_hundred_attempt_campaign_figure(tmp_path):
    """README / CHANGELOG: 100 attempts of the default scenario, seed 7, return 19 (19 %,
    Wilson 95 % [12.5, 27.8] %). Seeded: the count may only improve."""
    scen = load_scenario(
        REPO / "scenarios" / "mission_default.toml", **{"campaign.events": 100, "campaign.seed": 7}
    )
    res = run_campaign(scen, tmp_path, workers=1, progress=False)
    assert res.n_attempts == 100
    assert res.n_success >= 19
