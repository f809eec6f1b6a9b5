"""CLI of issue 14: the family envelope command and the design search's constraints."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.grappler.envelope import CaptureEnvelope
from ejecta.grappler.search import BOUNDS, FACE_HALF_M, MASS_LIMIT_KG, constraints, decode


def test_envelope_design_default_writes_csv_and_json(tmp_path):
    out = tmp_path / "env.csv"
    res = CliRunner().invoke(
        app,
        [
            "grapple",
            "envelope",
            "--design",
            "default",
            "--out",
            str(out),
            "--diameters",
            "0.012",
            "--offsets",
            "0.3",
            "--rel-speeds",
            "0.0",
            "--spins",
            "1.0",
            "--misaligns",
            "0.0",
            "--rocks",
            "1",
            "--workers",
            "1",
        ],
    )
    assert res.exit_code == 0, res.output
    env = CaptureEnvelope.from_csv(out)
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["rocks_per_cell"] == 1 and meta["mass_kg"] > 0
    assert env.table["n"].tolist() == [1] and env.table["p_capture"].tolist() == [0.0]
    assert env.table["design"].tolist() == ["s"]
    with pytest.raises(ValueError, match="offset_m"):
        env.probability(0.0, 0.0, 1.0, 0.012)


def test_envelope_design_rejects_unknown_design(tmp_path):
    res = CliRunner().invoke(
        app, ["grapple", "envelope", "--design", "best", "--out", str(tmp_path / "e.csv")]
    )
    assert res.exit_code != 0 and "--design" in res.output


def test_design_search_decodes_and_states_the_front_face_constraints():
    lo = np.array([b[0] for b in BOUNDS.values()])
    hi = np.array([b[1] for b in BOUNDS.values()])
    p = decode(0.5 * (lo + hi))
    assert isinstance(p["n_arms"], int) and isinstance(p["n_links"], int)
    mass, outer, bad = constraints(p)
    assert 0 < mass and outer > 0 and bad in (0.0, 1.0)
    # Folded stowage (ejecta.grappler.stowage): the largest design in the box folds inside the
    # face although it lies 0.096 m out when flat; the heavy reference design is flagged by mass.
    big = decode(hi)
    m_big, outer_big, bad_big = constraints(big)
    flat = big["scale"] * (0.04 + big["n_links"] * 0.025)
    assert outer_big <= FACE_HALF_M < flat and bad_big == 0.0
    ref = {**big, "scale": 1.0, "n_arms": 6, "n_links": 6, "speed_factor": 1.0}
    m_ref, _, _ = constraints({**ref, "torque_factor": 1.0})
    assert m_ref > MASS_LIMIT_KG
