"""Capture envelope: interpolation, vectorisation, the shipped table, sweep reproducibility."""

import itertools

import numpy as np
import pandas as pd
import pytest

from ejecta.grappler.config import EnvelopeConfig
from ejecta.grappler.envelope import (
    ENVELOPE_AXES,
    CaptureEnvelope,
    envelope_cases,
    envelope_table,
    load_default_envelope,
    sweep,
)


def _synthetic(rng):
    offs = [0.0, 0.01, 0.02, 0.03]
    speeds = [0.0, 0.02]
    spins = [0.5, 5.0]
    dias = [0.03, 0.05]
    rows = []
    for o, v, w, d in itertools.product(offs, speeds, spins, dias):
        rows.append((o, v, w, d, float(rng.uniform())))
    return pd.DataFrame(rows, columns=[*ENVELOPE_AXES, "p_capture"])


def test_envelope_reproduces_its_grid_points_and_is_vectorised():
    rng = np.random.default_rng(1)
    t = _synthetic(rng)
    env = CaptureEnvelope(t, {})
    p = env.probability(t.offset_m, t.rel_speed_m_s, t.spin_rad_s, t.diameter_m)
    np.testing.assert_allclose(p, t.p_capture, atol=1e-12)
    shape = (4, 5)
    out = env.captured(rng.uniform(0, 0.03, shape), 0.01, rng.uniform(0.5, 5, shape), 0.04)
    assert out.shape == shape and out.dtype == bool


def test_envelope_is_monotone_between_grid_points_and_zero_outside():
    t = _synthetic(np.random.default_rng(2))
    env = CaptureEnvelope(t, {})
    # Multilinear interpolation stays within the values of the enclosing cell.
    p = env.probability(0.015, 0.01, 2.0, 0.04)
    cell = t[(t.offset_m.isin([0.01, 0.02]))]
    assert cell.p_capture.min() - 1e-12 <= p <= cell.p_capture.max() + 1e-12
    # Beyond the measured offset / spin / speed: not promised.
    assert env.probability(0.2, 0.0, 1.0, 0.05) == 0.0
    assert env.probability(0.0, 0.0, 50.0, 0.05) == 0.0
    with pytest.raises(ValueError, match="finite"):
        env.probability(np.nan, 0.0, 1.0, 0.05)


def test_envelope_rejects_incomplete_grid():
    t = _synthetic(np.random.default_rng(3)).iloc[:-1]
    with pytest.raises(ValueError, match="full grid"):
        CaptureEnvelope(t, {})


def test_csv_round_trip(tmp_path):
    t = _synthetic(np.random.default_rng(4))
    env = CaptureEnvelope(t, {"design": "x"})
    back = CaptureEnvelope.from_csv(env.to_csv(tmp_path / "e.csv"))
    assert back.meta == {"design": "x"}
    np.testing.assert_allclose(back.table.p_capture, t.p_capture, atol=1e-6)


def test_default_envelope_ships_and_answers():
    env = load_default_envelope()
    assert "design" in env.meta
    # Centred, slow, nominal rock: inside the envelope; far off-axis: outside.
    assert env.captured(0.0, 0.0, 1.0, 0.05)
    assert not env.captured(0.2, 0.0, 1.0, 0.05)
    got = env.captured(np.array([0.0, 0.2]), 0.0, np.array([1.0, 1.0]), 0.05)
    assert got.tolist() == [True, False]


def test_cases_are_seeded_per_index():
    cfg = EnvelopeConfig(offsets=[0.0, 0.3], spins=[1.0])
    a = envelope_cases(cfg, 5)
    b = envelope_cases(cfg, 5)
    c = envelope_cases(cfg, 6)
    assert [x["seed"] for x in a] == [x["seed"] for x in b]
    assert [x["seed"] for x in a] != [x["seed"] for x in c]


def test_sweep_same_seed_same_table_whatever_the_worker_count():
    # Rocks out of reach: each capture is short (arms close on nothing), two cases.
    base = {
        "controller": {"hold_time": 0.1, "close_time": 0.1, "pull_time": 0.1},
        "drive": {"speed": 4.0},
    }
    cfg = EnvelopeConfig(base=base, offsets=[0.3, 0.35], spins=[1.0])
    one = sweep(cfg, seed=11, workers=1)
    two = sweep(cfg, seed=11, workers=2)
    cols = ["case", "seed", "captured", "peak_contact_force_n", "drive_energy_j"]
    pd.testing.assert_frame_equal(one[cols], two[cols])
    assert not one.captured.any()
    tab = envelope_table(one)
    assert set(tab.columns) >= {*ENVELOPE_AXES, "p_capture", "n"}
