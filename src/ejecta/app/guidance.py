"""Guidance studies: train a Lambert surrogate from a scenario and write its results folder.

The application side of ``ejecta guidance train``: :mod:`ejecta.guidance` builds the data sets
and trains and evaluates the networks; this module writes ``model.npz``, ``history.parquet``,
``lm_history.png`` (the paper's Figure 8), ``sweep.parquet`` and ``manifest.json``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from ejecta.guidance.config import NetworkConfig, TrainScenario
from ejecta.guidance.study import make_sets
from ejecta.guidance.train import LMHistory, evaluate, train_surrogate
from ejecta.results import check_out_dir, staged_output, write_manifest, write_table

__all__ = ["run_train_scenario"]


def _history_table(hists: list[LMHistory], label: str) -> dict[str, list[Any]]:
    cols: dict[str, list[Any]] = {
        "model": [],
        "net": [],
        "epoch": [],
        "rms_train": [],
        "rms_val": [],
        "mu": [],
    }
    for i, h in enumerate(hists):
        for e in range(len(h.mu)):
            cols["model"].append(label)
            cols["net"].append(i)
            cols["epoch"].append(e)
            cols["rms_train"].append(h.rms_train[e])
            cols["rms_val"].append(h.rms_val[e] if e < len(h.rms_val) else float("nan"))
            cols["mu"].append(h.mu[e])
    return cols


def run_train_scenario(cfg: TrainScenario, out: str | Path | None = None) -> dict[str, Any]:
    """Train the scenario's network, evaluate on its test set, optional width sweep; write results.

    Writes ``model.npz``, ``history.parquet`` and ``lm_history.png`` (error and mu per epoch and
    network: the paper's Figure 8), ``sweep.parquet`` (if ``width_sweep``) and ``manifest.json``
    (seed, config, metrics) under ``out`` (default ``cfg.out``).
    """
    final = check_out_dir(Path(out or cfg.out), "guidance train")
    with staged_output(final, "guidance train") as tmp:
        return _train_and_write(cfg, tmp)


def _train_and_write(cfg: TrainScenario, out: Path) -> dict[str, Any]:
    t0 = time.perf_counter()
    train, val, test = make_sets(cfg)
    t_data = time.perf_counter() - t0
    meta = {"domain": cfg.domain.model_dump(), "data_seed": cfg.seed}
    model, hists = train_surrogate(train, val, cfg.domain.mu, cfg.network, cfg.lm, cfg.seed, meta)
    metrics = evaluate(model, test)
    model.meta["test_metrics"] = metrics
    model.save(out / "model.npz")
    hist_cols = _history_table(hists, "main")
    sweep_rows: dict[str, list[Any]] = {
        "width1": [],
        "hidden": [],
        "n_weights": [],
        "rms_m_s": [],
        "rms_r_min_m": [],
    }
    if cfg.width_sweep:  # the main model is the sweep's point at its own width
        sweep_rows["width1"].append(cfg.network.hidden[0])
        sweep_rows["hidden"].append(str(cfg.network.hidden))
        sweep_rows["n_weights"].append(model.n_weights)
        sweep_rows["rms_m_s"].append(metrics["rms_velocity_component_m_s"])
        sweep_rows["rms_r_min_m"].append(metrics["rms_r_min_m"])
    for w in cfg.width_sweep:
        if w == cfg.network.hidden[0]:
            continue
        hidden = [w, *cfg.network.hidden[1:]]
        net = NetworkConfig(
            features=cfg.network.features, hidden=hidden, separate=cfg.network.separate
        )
        m, h = train_surrogate(train, val, cfg.domain.mu, net, cfg.lm, cfg.seed, meta)
        ev = evaluate(m, test)
        sweep_rows["width1"].append(w)
        sweep_rows["hidden"].append(str(hidden))
        sweep_rows["n_weights"].append(m.n_weights)
        sweep_rows["rms_m_s"].append(ev["rms_velocity_component_m_s"])
        sweep_rows["rms_r_min_m"].append(ev["rms_r_min_m"])
        for k, v in _history_table(h, f"w{w}").items():
            hist_cols[k].extend(v)
    write_table(hist_cols, out / "history.parquet")
    from ejecta.plotting.guidance import lm_history_figure

    fig = lm_history_figure(hists, names=list(model.meta["output_names"]))
    fig.savefig(out / "lm_history.png", dpi=110)
    if cfg.width_sweep:
        write_table(sweep_rows, out / "sweep.parquet")
    summary = {
        "metrics": metrics,
        "n_weights": model.n_weights,
        "data_seconds": t_data,
        "train_seconds": model.meta["train_seconds"],
        "sweep": sweep_rows if cfg.width_sweep else None,
    }
    write_manifest(out, seed=cfg.seed, config=cfg, command="guidance train", extra=summary)
    return summary
