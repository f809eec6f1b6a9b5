"""Bad input across the command line (issue 18): one line naming the problem, exit status 2,
no traceback, nothing left behind.

Each case runs in an empty folder holding only the bad input files below; afterwards that
folder must hold exactly those files again (no empty or half-written output folder).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ejecta.cli import app

SRC_SURROGATE = Path(__file__).resolve().parents[1] / "src/ejecta/data/lambert_surrogate.npz"

FILES: dict[str, str] = {
    "launch_key.toml": "[environment]\ndays = 1\n[environment.launch]\nbogus = 3\n",
    "cone.toml": '[environment]\ndays = 1\n[environment.launch]\ncone_law = "zigzag"\n',
    "warp.toml": '[environment]\ndays = 1\n[environment.dynamics]\ngravity = "warp"\n',
    "topkey.toml": "[environment]\ndays = 1\nwarp = 2\n",
    "syntax.toml": "[environment\n",
    "nav_bad.toml": "[nav]\nruns = 0\n",
    "broken.obj": "v 0 0 0\nv 1 0 0\nf 1 2 3\n",
    "open.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\n",
    "inside_out.obj": ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"),
    "list.json": "[1, 2, 3]\n",
    "str.json": '"hello"\n',
    "trunc.json": '{"name": 3\n',
    "afile": "not a folder\n",
    "text.npz": "hi\n",
}

# (id, argv, words the one-line message must contain)
CASES: list[tuple[str, list[str], list[str]]] = [
    ("lambert-vector", ["lambert", "1,2", "3,4,5", "100"], ["R1", "three"]),
    ("lambert-negative-tof", ["lambert", "800,0,0", "0,900,0", "--", "-5"], ["tof"]),
    ("lambert-body", ["lambert", "800,0,0", "0,900,0", "100", "--body", "pluto"], ["pluto"]),
    (
        "lambert-max-revs",
        ["lambert", "800,0,0", "0,900,0", "100", "--max-revs", "-1"],
        ["--max-revs"],
    ),
    ("env-out-file", ["environment", "run", "--days", "0.01", "--out", "afile"], ["afile", "file"]),
    (
        "env-launch-key",
        ["environment", "run", "launch_key.toml", "--out", "o"],
        ["environment.launch", "bogus"],
    ),
    ("env-cone-law", ["environment", "run", "cone.toml", "--out", "o"], ["cone_law"]),
    ("env-gravity", ["environment", "run", "warp.toml", "--out", "o"], ["gravity", "warp"]),
    ("env-top-key", ["environment", "run", "topkey.toml", "--out", "o"], ["warp", "unknown key"]),
    (
        "env-toml-syntax",
        ["environment", "run", "syntax.toml", "--out", "o"],
        ["syntax.toml", "TOML"],
    ),
    ("env-missing-scenario", ["environment", "run", "nofile.toml", "--out", "o"], ["nofile.toml"]),
    ("env-days", ["environment", "run", "--days", "4000", "--out", "o"], ["days", "3650"]),
    ("env-preset", ["environment", "run", "--preset", "bogus", "--out", "o"], ["--preset"]),
    (
        "env-shape-broken",
        ["environment", "run", "--shape", "broken.obj", "--out", "o"],
        ["broken.obj"],
    ),
    ("env-shape-open", ["environment", "run", "--shape", "open.obj", "--out", "o"], ["open.obj"]),
    (
        "env-shape-inside-out",
        ["environment", "run", "--shape", "inside_out.obj", "--out", "o"],
        ["inside_out.obj", "orientation"],
    ),
    (
        "env-shape-missing",
        ["environment", "run", "--shape", "nope.obj", "--out", "o"],
        ["nope.obj", "not found"],
    ),
    ("env-workers", ["environment", "run", "--workers", "0", "--out", "o"], ["--workers"]),
    (
        "env-out-other-command",
        ["environment", "run", "--days", "0.01", "--out", "navres"],
        ["nav run", "navres"],
    ),
    ("env-demo-out-file", ["environment", "demo", "--out", "afile"], ["afile"]),
    ("nav-filter", ["nav", "run", "--filter", "bogus", "--out", "o"], ["filter", "bogus"]),
    ("nav-out-file", ["nav", "run", "--runs", "1", "--out", "afile"], ["afile"]),
    ("nav-preset", ["nav", "run", "--preset", "bogus", "--out", "o"], ["--preset"]),
    ("nav-scenario-value", ["nav", "run", "nav_bad.toml", "--out", "o"], ["runs"]),
    ("thr-layout-list", ["thrusters", "check", "list.json"], ["list.json", "JSON object"]),
    ("thr-layout-str", ["thrusters", "check", "str.json"], ["str.json", "JSON object"]),
    ("thr-layout-json", ["thrusters", "check", "trunc.json"], ["trunc.json", "not valid JSON"]),
    ("thr-layout-name", ["thrusters", "check", "nosuch"], ["nosuch"]),
    ("thr-fail-index", ["thrusters", "simulate", "--fail", "99", "--out", "o"], ["--fail", "99"]),
    ("thr-fail-word", ["thrusters", "simulate", "--fail", "most", "--out", "o"], ["fail"]),
    ("thr-out-file", ["thrusters", "simulate", "--out", "afile", "--duration", "1"], ["afile"]),
    ("thr-allocator", ["thrusters", "simulate", "--allocator", "bogus", "--out", "o"], ["bogus"]),
    ("table-body", ["table", "design", "--body", "pluto", "--out", "o"], ["pluto"]),
    (
        "table-gravity",
        ["table", "design", "--gravity", "bogus", "--out", "o"],
        ["gravity", "bogus"],
    ),
    ("table-out-file", ["table", "design", "--out", "afile"], ["afile"]),
    ("table-flat", ["table", "design", "--scale", "1e5", "--out", "o"], ["machining", "flat"]),
    ("table-no-design", ["table", "simulate", "--design", "nodesign", "--out", "o"], ["nodesign"]),
    ("guid-corrupt", ["guidance", "evaluate", "corrupt.npz"], ["corrupt.npz"]),
    ("guid-text", ["guidance", "evaluate", "text.npz"], ["text.npz"]),
    ("guid-missing", ["guidance", "evaluate", "missing.npz"], ["missing.npz"]),
    (
        "guid-intercept-missing",
        ["guidance", "intercept", "--model", "missing.npz"],
        ["missing.npz"],
    ),
    ("guid-mc", ["guidance", "intercept", "--mc", "-1"], ["--mc"]),
    ("guid-n", ["guidance", "evaluate", "--n", "0"], ["--n"]),
    ("body-obj", ["body", "info", "--obj", "broken.obj"], ["broken.obj"]),
    ("body-frame", ["body", "info", "--obj", "open.obj", "--frame", "bogus"], ["frame"]),
    ("body-name", ["body", "info", "pluto"], ["pluto"]),
    ("mission-out-file", ["mission", "run", "--events", "2", "--out", "afile"], ["afile"]),
    ("mission-workers", ["mission", "run", "--workers", "0", "--out", "o"], ["--workers"]),
    ("mission-events", ["mission", "run", "--events", "0", "--out", "o"], ["--events"]),
    (
        "mission-resume-corrupt",
        ["mission", "run", "--resume", "corrupt_camp"],
        ["corrupt_camp", "manifest"],
    ),
    ("mission-resume-other", ["mission", "run", "--resume", "navres"], ["not a campaign"]),
    ("mission-resume-empty", ["mission", "run", "--resume", "emptydir"], ["emptydir"]),
    (
        "mission-scheduler",
        ["mission", "run", "--events", "1", "--scheduler", "tcp://127.0.0.1:1", "--out", "o"],
        ["--scheduler", "127.0.0.1:1"],
    ),
    (
        "env-scheduler",
        ["environment", "run", "--scheduler", "tcp://127.0.0.1:1", "--out", "o"],
        ["--scheduler"],
    ),
    ("report-missing", ["report", "nonexist"], ["nonexist"]),
    ("report-not-campaign", ["report", "navres"], ["not a campaign"]),
    ("grapple-out-file", ["grapple", "run", "--rock-size", "0.02", "--out", "afile"], ["afile"]),
    ("grapple-size", ["grapple", "run", "--rock-size", "2.0"], ["diameter"]),
]


@pytest.fixture
def bad_dir(tmp_path, monkeypatch):
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "corrupt.npz").write_bytes(SRC_SURROGATE.read_bytes()[:300])
    (tmp_path / "corrupt_camp").mkdir()
    (tmp_path / "corrupt_camp" / "manifest.json").write_text('{"command": "mission run"')
    (tmp_path / "emptydir").mkdir()
    nav = tmp_path / "navres"
    nav.mkdir()
    (nav / "manifest.json").write_text(json.dumps({"command": "nav run", "seed": 0}))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("EJECTA_SCHEDULER_TIMEOUT_S", "2")
    return tmp_path


def _listing(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*") if p.is_file()} | {
        str(p.relative_to(root)) + "/": b"" for p in root.rglob("*") if p.is_dir()
    }


def test_the_table_is_large_enough():
    assert len(CASES) >= 40
    assert len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("argv,words", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_clear_line(bad_dir, argv, words):
    before = _listing(bad_dir)
    res = CliRunner().invoke(app, argv)
    err = res.stderr if res.stderr_bytes is not None else res.output
    assert res.exit_code == 2, (res.exit_code, res.output, res.exception)
    assert "Traceback" not in res.output
    lines = [ln for ln in err.splitlines() if ln.startswith("error: ")]
    assert len(lines) == 1, err
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert _listing(bad_dir) == before, "output left behind"


def test_debug_variable_restores_the_traceback(bad_dir, monkeypatch):
    monkeypatch.setenv("EJECTA_DEBUG", "1")
    res = CliRunner().invoke(app, ["guidance", "evaluate", "text.npz"])
    assert res.exit_code != 0
    assert isinstance(res.exception, ValueError)
