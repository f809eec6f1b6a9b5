"""`ejecta guidance train / evaluate / intercept` end to end at small size; scenarios parse."""

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.config import load_toml
from ejecta.guidance.config import TrainScenario
from ejecta.results import read_manifest, read_table

runner = CliRunner()
SCEN = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.mark.parametrize("path", sorted(SCEN.glob("guidance_*.toml")), ids=lambda p: p.name)
def test_every_guidance_scenario_validates(path):
    cfg = load_toml(path, TrainScenario)
    assert cfg.n_train >= 10


def test_train_small_scenario_end_to_end(tmp_path):
    res = runner.invoke(
        app, ["guidance", "train", str(SCEN / "guidance_small.toml"), "--out", str(tmp_path)]
    )
    assert res.exit_code == 0, res.output
    hist = read_table(tmp_path / "history.parquet")
    assert {"epoch", "rms_train", "mu", "net"} <= set(hist.columns)
    assert len(read_table(tmp_path / "sweep.parquet")) == 2  # main width + swept width
    man = read_manifest(tmp_path)
    assert man["seed"] == 5 and man["metrics"]["n_test"] == 300
    res = runner.invoke(
        app, ["guidance", "evaluate", str(tmp_path / "model.npz"), "--n", "200", "-j"]
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["n_test"] == 200


def test_evaluate_default_and_intercept(tmp_path):
    res = runner.invoke(app, ["guidance", "evaluate", "default", "--n", "300", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["rms_velocity_component_m_s"] < 0.001
    fig = tmp_path / "fig9.png"
    res = runner.invoke(app, ["guidance", "intercept", "--mc", "3", "--figure", str(fig), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["lambert"]["miss_m"] < 1e-6 and "monte_carlo" in out
    assert fig.stat().st_size > 1000


def test_bad_scenario_and_missing_model(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("n_train = 5\n")
    assert runner.invoke(app, ["guidance", "train", str(bad)]).exit_code != 0
    assert runner.invoke(app, ["guidance", "evaluate", str(tmp_path / "none.npz")]).exit_code != 0
