"""Every option's help renders its unit: square brackets are not eaten as markup (issue 18)."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
import typer.main
from typer.testing import CliRunner

from ejecta.cli import app

UNIT = re.compile(r"\[[^\]]+\]")


def _leaves(cmd, path: tuple[str, ...] = ()) -> list:
    """(path, command) of every leaf command; typer vendors click, so test for sub-commands."""
    subs = getattr(cmd, "commands", None)
    if not subs:
        return [(path, cmd)]
    return [leaf for name, sub in sorted(subs.items()) for leaf in _leaves(sub, (*path, name))]


def _bracketed(cmd) -> list[tuple[str, str]]:
    return [(p.name, m) for p in cmd.params for m in UNIT.findall(getattr(p, "help", None) or "")]


LEAVES = _leaves(typer.main.get_command(app))
WITH_UNITS = [(p, c) for p, c in LEAVES if _bracketed(c)]


def test_tree_is_not_empty():
    assert len(LEAVES) > 20
    assert len(WITH_UNITS) >= 10


@pytest.mark.parametrize("path,cmd", WITH_UNITS, ids=[" ".join(p) for p, _ in WITH_UNITS])
def test_units_in_help_render(path, cmd):
    bracketed = _bracketed(cmd)
    res = CliRunner().invoke(app, [*path, "--help"], terminal_width=400)
    assert res.exit_code == 0, res.output
    flat = " ".join(res.output.split())
    for name, unit in bracketed:
        assert unit in flat, f"{' '.join(path)} --{name}: help lost {unit!r}"


def test_python_dash_m_runs_the_cli():
    res = subprocess.run(
        [sys.executable, "-m", "ejecta", "--version"], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("ejecta ")
