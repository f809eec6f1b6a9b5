"""`ejecta body` commands run end to end on the built-in shape and on an OBJ file."""

import json

from typer.testing import CliRunner

from ejecta.cli import app

runner = CliRunner()


def test_body_info_default_and_obj(v20_obj_path):
    res = runner.invoke(app, ["body", "info", "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    assert d["facets"] == 2048 and abs(d["volume_km3"] - 0.0615) < 1e-9
    res = runner.invoke(
        app, ["body", "info", "--shape", str(v20_obj_path), "--units", "km", "--json"]
    )
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    assert abs(d["volume_km3"] - 0.061652) < 1e-6
    c20, c22, s22 = d["C20_C22_S22_bar_at_245m"]
    assert abs(c20 + 0.0259) < 1e-4 and abs(c22 - 0.0048) < 1e-4 and abs(s22 + 0.0009) < 1e-4


def test_body_gravity_and_errors(tmp_path):
    res = runner.invoke(app, ["body", "gravity", "1000", "0", "0", "--model", "point_mass"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    assert d["accel_m_s2"][0] < 0 and not d["inside"]
    bad = tmp_path / "open.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\n")
    res = runner.invoke(app, ["body", "info", "--shape", str(bad), "--units", "m"])
    assert res.exit_code != 0 and "open" in res.output
