"""Every grapple scenario file validates and runs end to end (at small size)."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.config import load_toml
from ejecta.grappler import GrappleScenario
from ejecta.grappler.config import EnvelopeConfig
from ejecta.results import read_manifest, read_table

SCEN = Path(__file__).resolve().parents[2] / "scenarios"
RUNS = sorted(p for p in SCEN.glob("grapple_*.toml") if "envelope" not in p.name)
SWEEPS = sorted(SCEN.glob("grapple_envelope*.toml"))


def test_there_are_scenarios():
    assert RUNS and SWEEPS


@pytest.mark.parametrize("path", RUNS, ids=lambda p: p.name)
def test_capture_scenario_runs(path, tmp_path):
    sc = load_toml(path, GrappleScenario, section="grapple")
    assert sc.rock.diameter > 0
    res = CliRunner().invoke(app, ["grapple", "run", str(path), "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "captured" in res.output
    assert (tmp_path / "summary.json").is_file()
    assert (tmp_path / "sequence.png").is_file()
    assert read_manifest(tmp_path)["command"] == "grapple run"


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.name)
def test_envelope_scenario_runs_small(path, tmp_path):
    cfg = load_toml(path, EnvelopeConfig, section="grapple_envelope")
    assert len(cfg.offsets) >= 2
    # Small size: one far-off-axis offset and spin, one strategy, in process.
    res = CliRunner().invoke(
        app,
        [
            "grapple",
            "envelope",
            str(path),
            "--out",
            str(tmp_path),
            "--offsets",
            "0.3",
            "--spins",
            "1.0",
            "--strategies",
            "naive",
            "--workers",
            "1",
        ],
    )
    assert res.exit_code == 0, res.output
    df = read_table(tmp_path / "envelope.parquet")
    n_designs = len(cfg.n_arms) * len(cfg.n_links) * len(cfg.speeds) * len(cfg.shapes)
    n_states = len(cfg.diameters) * len(cfg.rel_speeds) * len(cfg.tilts) * cfg.repeats
    assert len(df) == n_designs * n_states
    assert not df.captured.any()
    assert (tmp_path / "success_map_naive.png").is_file()
