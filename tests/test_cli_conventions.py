"""Option conventions shared by every room (issue 18): same names, short flags and aliases."""

from __future__ import annotations

import pytest
import typer.main
from typer.testing import CliRunner

from ejecta.cli import app

SHORT = {"--out": "-o", "--seed": "-s", "--workers": "-w", "--json": "-j"}


def _leaves(cmd, path=()):
    subs = getattr(cmd, "commands", None)
    if not subs:
        return [(path, cmd)]
    return [leaf for name, sub in sorted(subs.items()) for leaf in _leaves(sub, (*path, name))]


LEAVES = _leaves(typer.main.get_command(app))


def _visible_opts(cmd):
    return [p for p in cmd.params if getattr(p, "opts", None) and not getattr(p, "hidden", False)]


@pytest.mark.parametrize("path,cmd", LEAVES, ids=[" ".join(p) for p, _ in LEAVES])
def test_common_options_carry_their_short_flags(path, cmd):
    for p in _visible_opts(cmd):
        for long, short in SHORT.items():
            if long in p.opts:
                assert short in p.opts + p.secondary_opts, f"{' '.join(path)}: {long} lacks {short}"


@pytest.mark.parametrize("path,cmd", LEAVES, ids=[" ".join(p) for p, _ in LEAVES])
def test_no_room_spells_the_common_options_its_own_way(path, cmd):
    names = {o for p in _visible_opts(cmd) for o in p.opts}
    assert not names & {"--jobs", "--obj", "--figure-dir", "--gifs"}, names
    # a scenario file is the first positional argument, never an option
    assert "--scenario" not in names, f"{' '.join(path)}: --scenario should be positional"


def test_deprecated_spellings_still_work_with_a_warning(tmp_path):
    bad = tmp_path / "x.obj"
    res = CliRunner().invoke(app, ["body", "info", "--obj", str(bad)])
    assert res.exit_code == 2
    assert "--obj is deprecated" in res.output and "x.obj" in res.output


def test_json_flag_switches_the_summary_format():
    plain = CliRunner().invoke(app, ["body", "info"])
    js = CliRunner().invoke(app, ["body", "info", "-j"])
    assert plain.exit_code == js.exit_code == 0
    assert js.output.lstrip().startswith("{") and not plain.output.lstrip().startswith("{")
