"""CLI (acceptance interface) and every thrusters scenario end to end at small size."""

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.config import apply_overrides, load_toml
from ejecta.thrusters import ThrusterSet, check, compare_allocators, load_layout
from ejecta.thrusters.config import ThrustersScenario

runner = CliRunner()
REPO = Path(__file__).resolve().parents[2]
# The table scenario (thrusters_table_*.toml, [table]) runs end to end in tests/testbed.
SCENARIOS = sorted(
    p
    for p in (REPO / "scenarios").glob("thrusters_*.toml")
    if not p.name.startswith("thrusters_table")
)


def test_check_json_pure_couple_not_fault_tolerant(tmp_path):
    p = load_layout("pure_couple_12").to_json(tmp_path / "pc12.json")
    res = runner.invoke(app, ["thrusters", "check", str(p), "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    assert d["controllable"] is True and d["fault_tolerant"] is False
    assert d["nominal_radius"] == pytest.approx(np.sqrt(2))
    assert d["worst_failure_radius"] == pytest.approx(0.0, abs=1e-12)


def test_check_accepts_minimal_acceptance_format(tmp_path):
    lay = load_layout("ft9_best")
    p = tmp_path / "min.json"
    p.write_text(
        json.dumps(
            {
                "positions": lay.positions.tolist(),
                "directions": lay.directions.tolist(),
                "max_thrust": 1.0,
                "bus_radius": 0.1,
            }
        )
    )
    res = runner.invoke(app, ["thrusters", "check", str(p), "--json", "--no-details"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    assert d["fault_tolerant"] is True and d["worst_failure_radius"] > 0.1


def test_check_bad_layout_message(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"positions": [[0, 0, 0.1]], "directions": [[1, 0, 0]]}))
    res = runner.invoke(app, ["thrusters", "check", str(p)])
    assert res.exit_code != 0
    assert "max_thrust" in res.output


def test_design_writes_acceptance_format(tmp_path):
    out = tmp_path / "lay.json"
    res = runner.invoke(
        app,
        [
            "thrusters",
            "design",
            "--n",
            "9",
            "--seed",
            "2",
            "--out",
            str(out),
            "--restarts",
            "1",
            "--max-gen",
            "40",
            "--slp-iter",
            "5",
            "--pop",
            "40",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    d = json.loads(out.read_text())
    assert len(d["positions"]) == 9 and len(d["directions"]) == 9
    assert d["bus_radius"] == 0.1 and d["max_thrust"] == 1.0
    rep = check(ThrusterSet.from_json(out), lp_details=False)
    assert rep["worst_failure_radius"] == pytest.approx(d["metrics"]["worst_failure_radius"])


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_scenarios_end_to_end_small(path):
    scen = load_toml(path, ThrustersScenario, section="thrusters")
    if scen.design is not None and path.name == "thrusters_design.toml":
        from ejecta.thrusters import design_layout

        d = scen.design
        res = design_layout(
            d.n,
            d.seed,
            radius=d.radius_m,
            restarts=1,
            candidates=1,
            pop_size=30,
            max_gen=30,
            extra_gen=1,
            slp_iter=3,
        )
        assert res.layout.n == d.n
        return
    sim = apply_overrides(
        scen.simulation,
        {
            "duration_s": 6.0,
            "control_period_s": 0.2,
            "failure.time_s": 2.0,
            "failure.detection_delay_s": 0.4,
        },
    )
    out = compare_allocators(load_layout(sim.layout), sim)
    assert set(out) == set(sim.allocators)
    for r in out.values():
        assert np.isfinite(r.metrics["pos_err_rms_m"])


def test_simulate_cli_writes_results(tmp_path):
    res = runner.invoke(
        app,
        [
            "thrusters",
            "simulate",
            str(REPO / "scenarios/thrusters_failure.toml"),
            "--duration",
            "4",
            "--allocator",
            "pinv_null",
            "--fail",
            "3",
            "--out",
            str(tmp_path),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    assert d["pinv_null"]["failed_thruster"] == 3
    assert (tmp_path / "history_pinv_null.parquet").is_file()
    assert (tmp_path / "manifest.json").is_file()
    assert (tmp_path / "time_history.png").is_file()


def test_layout_figures(tmp_path):
    from ejecta.plotting.thrusters import layout_figure, layout_figure_plotly

    fig = layout_figure(load_layout("ft9_best"))
    assert len(fig.axes) == 1
    assert len(layout_figure_plotly(load_layout("ft9_best")).data) == 3


def test_check_text_layouts_and_plot(tmp_path):
    res = runner.invoke(app, ["thrusters", "check", "minimal7", "--no-details"])
    assert res.exit_code == 0, res.output
    assert "fault_tolerant       False" in res.output and "N >= 9" in res.output
    res = runner.invoke(app, ["thrusters", "layouts"])
    assert "ft9_best" in res.output.split()
    out = tmp_path / "lay.png"
    res = runner.invoke(app, ["thrusters", "plot", "ft9_best", "--out", str(out)])
    assert res.exit_code == 0 and out.is_file()
