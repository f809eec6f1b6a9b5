"""Capture envelope: interpolation, vectorisation, the shipped table, sweep reproducibility."""

import itertools

import numpy as np
import pandas as pd
import pytest

from ejecta.grappler.config import EnvelopeConfig
from ejecta.grappler.envelope import (
    ENVELOPE_AXES,
    ENVELOPE_AXES5,
    CaptureEnvelope,
    envelope_cases,
    envelope_table,
    family_cases,
    family_table,
    load_default_envelope,
    sweep,
    wilson_interval,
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


def test_envelope_is_monotone_between_grid_points_and_never_clamps_outside():
    t = _synthetic(np.random.default_rng(2))
    env = CaptureEnvelope(t, {})
    # Multilinear interpolation stays within the values of the enclosing cell.
    p = env.probability(0.015, 0.01, 2.0, 0.04)
    cell = t[(t.offset_m.isin([0.01, 0.02]))]
    assert cell.p_capture.min() - 1e-12 <= p <= cell.p_capture.max() + 1e-12
    # Beyond the measured offset / spin / size: not promised, never the nearest edge.
    with pytest.raises(ValueError, match="offset_m"):
        env.probability(0.2, 0.0, 1.0, 0.05)
    with pytest.raises(ValueError, match="spin_rad_s"):
        env.probability(0.0, 0.0, 50.0, 0.05)
    with pytest.raises(ValueError, match="diameter_m"):
        env.probability(0.0, 0.0, 1.0, 0.01)
    p = env.probability([0.0, 0.2], 0.0, 1.0, 0.04, out_of_range="nan")
    assert np.isfinite(p[0]) and np.isnan(p[1])
    assert env.in_range([0.0, 0.2], 0.0, 1.0, 0.04).tolist() == [True, False]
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


def test_default_envelope_ships_measured_probabilities_with_intervals():
    env = load_default_envelope()
    assert env.axis_names == ENVELOPE_AXES5
    assert env.meta["mass_kg"] > 0 and "design" in env.meta
    t = env.table
    # Every cell measured on >= 8 seeded rocks, with its Wilson 95 % interval stored.
    assert (t["n"] >= 8).all()
    assert ((t["p_lo"] <= t["p_capture"] + 1e-9) & (t["p_capture"] <= t["p_hi"] + 1e-9)).all()
    lo, hi = wilson_interval(t["k"].to_numpy(), t["n"].to_numpy())
    np.testing.assert_allclose(lo, t["p_lo"], atol=1e-5)
    # Diameters from 5 mm to 10 cm; beyond any axis: raise naming it, or NaN.
    assert env.axes[3][0] == pytest.approx(0.005) and env.axes[3][-1] == pytest.approx(0.10)
    with pytest.raises(ValueError, match="diameter_m"):
        env.probability(0.0, 0.005, 1.0, 0.2)
    with pytest.raises(ValueError, match="misalign_deg"):
        env.probability(0.0, 0.005, 1.0, 0.02, 45.0)
    assert np.isnan(env.probability(0.2, 0.005, 1.0, 0.02, out_of_range="nan"))
    assert env.in_range(np.array([0.0, 0.2]), 0.005, 1.0, 0.02).tolist() == [True, False]
    # A centred, slow 1.5 cm rock (the median contact): mostly captured.
    assert env.probability(0.002, 0.005, 1.0, 0.015, 3.0) > 0.5


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(np.array([8, 0, 4]), np.array([8, 8, 8]))
    # Wilson (1927): 8/8 -> [0.676, 1], 0/8 -> [0, 0.324], 4/8 -> [0.215, 0.785]
    np.testing.assert_allclose(lo, [0.6756, 0.0, 0.2152], atol=1e-3)
    np.testing.assert_allclose(hi, [1.0, 0.3244, 0.7848], atol=1e-3)


def test_family_cases_seed_every_rock_and_pick_the_design_by_size():
    grid = {
        "diameter_m": (0.005, 0.015, 0.05),
        "offset_m": (0.0,),
        "rel_speed_m_s": (0.0,),
        "spin_rad_s": (1.0,),
        "misalign_deg": (0.0, 10.0),
    }
    a = family_cases(grid, rocks=8, root_seed=3)
    assert len(a) == 3 * 2 * 8
    assert len({c["seed"] for c in a}) == len(a)
    assert [c["design"] for c in a[::16]] == ["xs", "s", "l"]
    assert [c["seed"] for c in a] == [c["seed"] for c in family_cases(grid, rocks=8, root_seed=3)]
    df = pd.DataFrame(
        [
            {
                **c,
                "captured": c["rock"] < 6,
                "crushed": False,
                "peak_contact_pressure_pa": 1.0,
                "peak_contact_force_n": 1.0,
            }
            for c in a
        ]
    )
    t = family_table(df)
    assert (t["n"] == 8).all() and (t["k"] == 6).all()
    env = CaptureEnvelope(t, {})
    assert env.probability(0.0, 0.0, 1.0, 0.03, 5.0) == pytest.approx(0.75)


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
