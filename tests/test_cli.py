"""Every CLI command answers --help; the body command prints cited constants."""

import json

import pytest
import typer
from typer.testing import CliRunner

from ejecta.cli import app

runner = CliRunner()


def _all_command_paths(typer_app: typer.Typer, prefix=()):
    click_cmd = typer.main.get_command(typer_app)

    def walk(cmd, path):
        yield path
        for name, sub in getattr(cmd, "commands", {}).items():
            yield from walk(sub, (*path, name))

    yield from walk(click_cmd, prefix)


@pytest.mark.parametrize(
    "path", list(_all_command_paths(app)), ids=lambda p: " ".join(p) or "ejecta"
)
def test_help_everywhere(path):
    result = runner.invoke(app, [*path, "--help"])
    assert result.exit_code == 0, result.output
    assert "Usage" in result.output


def test_body_constants_json():
    result = runner.invoke(app, ["body", "constants", "bennu", "--json"])
    assert result.exit_code == 0
    data = json.loads(result.output)
    assert data["gm_m3_s2"] == pytest.approx(4.892)
    assert "Scheeres" in data["sources"]["gm"]


def test_body_constants_unknown_body():
    result = runner.invoke(app, ["body", "constants", "vesta"])
    assert result.exit_code != 0
