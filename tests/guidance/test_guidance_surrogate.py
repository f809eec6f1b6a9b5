"""Data set, features, training end to end (tiny), save/load, and the shipped default model."""

import numpy as np
import pytest

from ejecta.guidance import (
    DomainConfig,
    NetworkConfig,
    Surrogate,
    generate_dataset,
    load_dataset,
    load_default_surrogate,
    save_dataset,
    train_surrogate,
)
from ejecta.guidance.config import LMConfig
from ejecta.guidance.features import FEATURES
from ejecta.guidance.train import evaluate
from ejecta.lambert import solve_batch

MU = 4.892


def test_dataset_in_domain_labelled_and_reproducible(tmp_path):
    d = generate_dataset(500, 11)
    dom = DomainConfig()
    r1n, r2n = np.linalg.norm(d["r1"], axis=1), np.linalg.norm(d["r2"], axis=1)
    assert r1n.min() >= dom.r1_min and r1n.max() <= dom.r1_max
    assert r2n.min() >= dom.r2_min and r2n.max() <= dom.r2_max
    c = np.einsum("ij,ij->i", d["r1"], d["r2"]) / (r1n * r2n)
    assert np.abs(c).max() <= np.cos(np.radians(10.0)) + 1e-12
    v1, _, _ = solve_batch(MU, d["r1"], d["r2"], d["tof"])
    np.testing.assert_array_equal(v1, d["v1"])
    assert np.all(d["r_min"] <= np.minimum(r1n, r2n) + 1e-9)
    again = generate_dataset(500, 11)
    np.testing.assert_array_equal(again["r1"], d["r1"])
    other = generate_dataset(500, 11, stream=1)
    assert not np.allclose(other["r1"], d["r1"])
    path = save_dataset(tmp_path / "d.npz", d, {"seed": 11})
    back, meta = load_dataset(path)
    assert meta["seed"] == 11
    np.testing.assert_array_equal(back["v2"], d["v2"])


def test_dataset_same_with_dask_workers(monkeypatch):
    # Chunks are seeded by index, not by worker: two dask workers give the identical set.
    import ejecta.guidance.dataset as ds

    monkeypatch.setattr(ds, "CHUNK", 150)
    serial = ds.generate_dataset(400, 3)
    par = ds.generate_dataset(400, 3, workers=2)
    for k in ds.FIELDS:
        np.testing.assert_array_equal(serial[k], par[k])


@pytest.mark.parametrize("name", sorted(FEATURES))
def test_features_round_trip_exactly(name):
    d = generate_dataset(200, 4)
    f = FEATURES[name]
    enc = f.encode(MU, d["r1"], d["r2"], d["tof"])
    assert enc.x.shape == (200, f.n_in)
    y = f.targets(enc, d["v1"], d["v2"], d["r_min"])
    v1, v2, rmin = f.decode(enc, y)
    np.testing.assert_allclose(v1, d["v1"], atol=1e-13)
    np.testing.assert_allclose(v2, d["v2"], atol=1e-13)
    # izzo recomputes r_min from the reconstructed v1 (exact formula, rounding-level v1 change)
    np.testing.assert_allclose(rmin, d["r_min"], rtol=1e-9)


def test_tiny_training_save_load(tmp_path):
    tr, va, te = (generate_dataset(n, 8, stream=s) for n, s in ((400, 0), (100, 1), (300, 2)))
    model, hists = train_surrogate(
        tr, va, MU, NetworkConfig(features="plane", hidden=[6, 4]), LMConfig(epochs=10), seed=1
    )
    assert len(model.nets) == 5 and len(hists) == 5
    ev = evaluate(model, te)
    assert ev["rms_velocity_component_m_s"] < 0.05  # 10 epochs of a tiny net: cm/s already
    model.meta["domain"] = DomainConfig().model_dump()
    path = model.save(tmp_path / "m.npz")
    back = Surrogate.load(path)
    a = model.predict(te["r1"], te["r2"], te["tof"])
    b = back.predict(te["r1"], te["r2"], te["tof"])
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert back.n_weights == model.n_weights
    joint, _ = train_surrogate(
        tr, None, MU, NetworkConfig(features="raw", hidden=[5], separate=False), LMConfig(epochs=3)
    )
    assert len(joint.nets) == 1 and joint.nets[0].sizes == (7, 5, 7)


def test_default_surrogate_accuracy_in_domain():
    model = load_default_surrogate()
    te = generate_dataset(3000, 99, stream=9)  # not the training streams
    v1, v2, rmin = model.predict(te["r1"], te["r2"], te["tof"])
    assert v1.shape == (3000, 3) and v2.shape == (3000, 3) and rmin.shape == (3000,)
    comp = np.concatenate([v1 - te["v1"], v2 - te["v2"]], axis=1)
    rms = np.sqrt(np.mean(comp**2))
    assert rms < 0.0005  # the target, 0.05 cm/s (this 3000-problem draw: 0.0115 cm/s)
    assert np.sqrt(np.mean((rmin - te["r_min"]) ** 2)) < 5.0  # metres
    assert model.n_weights <= 1911  # no more weights than the paper's seven networks
    assert np.all(model.in_domain(te["r1"], te["r2"], te["tof"]))
    with pytest.raises(ValueError, match="tof"):
        model.predict(te["r1"][:2], te["r2"][:2], np.array([1.0, -1.0]))


def _rms_cm_s(model, data):
    v1, v2, _ = model.predict(data["r1"], data["r2"], data["tof"])
    comp = np.concatenate([v1 - data["v1"], v2 - data["v2"]], axis=1)
    return 100.0 * float(np.sqrt(np.mean(comp**2)))


def test_default_surrogate_headline_rms():
    """CHANGELOG #6 / ``load_default_surrogate``: 0.0064 cm/s rms per velocity component.

    That figure is the rms on the model's own 10,000-problem test set (training seed 2024,
    stream 2 of ``ejecta.guidance.study``): recomputed here from fresh Lambert labels it must
    come out at 0.0064 cm/s (+-2 %). The error is heavy-tailed (rms set by a few short-arc,
    short-flight problems), so other draws scatter: 20 fresh 10,000-problem sets gave
    0.0061-0.0106 cm/s, 200,000 fresh problems pooled 0.0074 cm/s. A fresh 100,000-problem
    set (seed 31, an unused stream; measured 0.0084 cm/s) must stay below 0.0085 cm/s.
    """
    model = load_default_surrogate()
    stated = _rms_cm_s(model, generate_dataset(10_000, 2024, stream=2))
    assert stated == pytest.approx(0.0064, rel=0.02)
    assert stated == pytest.approx(
        100.0 * model.meta["test_metrics"]["rms_velocity_component_m_s"], rel=1e-6
    )
    fresh = _rms_cm_s(model, generate_dataset(100_000, 31, stream=7))
    assert fresh < 0.0085, fresh
