"""Cost of the Lambert surrogate vs the exact solver, same inputs, same run, one core.

Per-sample inference time of the paper's seven 16-8 networks (raw inputs) and of the shipped
best model (transfer-plane features, five 16-8 networks) against ejecta.lambert.solve_batch on the
same problems from issue 6's benchmark domain; plus operation counts. The paper assumes the
networks are cheaper than Lambert; this prints what it finds either way. Accuracy of each model on
the same inputs is printed alongside. Writes results/bench/guidance.json.

    .venv/bin/python benchmarks/bench_guidance.py [--quick] [--paper-model PATH]

Without a trained paper model (results/guidance/paper/model.npz from
``ejecta guidance train scenarios/guidance_paper.toml``) the seven raw-input networks are timed
with untrained weights of the same shape (cost does not depend on the weight values).

Targets (exit 1 when one is missed): the shipped model's rms per velocity component on its own
10,000-problem test set (seed 2024, stream 2) <= 0.0065 cm/s (CHANGELOG #6: 0.0064 cm/s), with no
more weights than the paper's seven networks (1911). Whether the paper's networks are cheaper
than Lambert is a finding, printed as a verdict, not a target of ours.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from _common import Targets, machine_load  # noqa: E402
from ejecta.core import lambert as core_lambert  # noqa: E402
from ejecta.core import mlp  # noqa: E402
from ejecta.guidance import Surrogate, generate_dataset, load_default_surrogate  # noqa: E402
from ejecta.guidance.model import Network  # noqa: E402
from ejecta.lambert import arc_min_radius, solve_batch  # noqa: E402

MU = 4.892


def best(fn, repeats):
    fn()
    t = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        t = min(t, time.perf_counter() - t0)
    return t


def paper_like_model(path):
    if path and Path(path).is_file():
        return Surrogate.load(path), True
    rng = np.random.default_rng(0)
    sizes = (7, 16, 8, 1)
    nets = [Network(sizes, mlp.init_params(sizes, rng), (k,)) for k in range(7)]
    z = np.zeros(7)
    return Surrogate("raw", MU, nets, z, np.ones(7), z, np.ones(7), {}), False


def nets_numba_time(model, xs, repeats):
    """Per-sample numba loop over every network (the on-board style evaluation)."""
    params = np.concatenate([nt.params for nt in model.nets])
    sizes = np.concatenate([np.array(nt.sizes, dtype=np.int64) for nt in model.nets])
    n_layers = np.array([len(nt.sizes) - 1 for nt in model.nets], dtype=np.int64)
    return best(lambda: mlp.forward_multi_batch(params, sizes, n_layers, xs), repeats)


def describe(model):
    hidden = "-".join(str(h) for h in model.nets[0].sizes[1:-1])
    return f"{len(model.nets)}x{hidden} {model.features} ({model.n_weights} w)"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--paper-model", default="results/guidance/paper/model.npz")
    ap.add_argument("--out", default="results/bench/guidance.json")
    args = ap.parse_args()
    load_before = machine_load("before")
    rep = 10 if args.quick else 100
    data = generate_dataset(args.n, 123, stream=5)
    r1, r2, tof = data["r1"], data["r2"], data["tof"]
    n = args.n
    best_model = load_default_surrogate()
    paper, trained = paper_like_model(args.paper_model)

    rows = {}
    rows["Lambert solve_batch (v1, v2)"] = best(lambda: solve_batch(MU, r1, r2, tof), rep)
    v1, _, _ = solve_batch(MU, r1, r2, tof)
    rows["Lambert solve_batch + arc_min_radius (v1, v2, r_min)"] = best(
        lambda: arc_min_radius(MU, r1, solve_batch(MU, r1, r2, tof)[0], tof, r2=r2), rep
    )
    from ejecta.guidance.features import get_features

    for label, model in (
        ("paper " + describe(paper), paper),
        ("best " + describe(best_model), best_model),
    ):
        rows[f"{label}: numpy batch predict"] = best(lambda m=model: m.predict(r1, r2, tof), rep)
        enc = get_features(model.features).encode(MU, r1, r2, tof)
        xs = np.ascontiguousarray((enc.x - model.x_center) / model.x_scale)
        rows[f"{label}: numba nets only"] = nets_numba_time(model, xs, rep)
    if best_model.features == "izzo":
        nt = best_model.nets[0]
        sz = np.array(nt.sizes, dtype=np.int64)
        scal = np.array(
            [*best_model.x_center, *best_model.x_scale, best_model.y_mean[0], best_model.y_std[0]]
        )
        rows["best: numba per-sample features + net + v1, v2 reconstruction"] = best(
            lambda: mlp.izzo_surrogate_batch(MU, r1, r2, tof, nt.params, sz, scal), rep
        )

    # Accuracy on these inputs.
    acc = {}
    for label, model in (("paper", paper), ("best", best_model)):
        p1, p2, pr = model.predict(r1, r2, tof)
        comp = np.concatenate([p1 - data["v1"], p2 - data["v2"]], axis=1)
        acc[label] = {
            "rms_cm_s": float(100 * np.sqrt(np.mean(comp**2))),
            "r_min_rms_m": float(np.sqrt(np.mean((pr - data["r_min"]) ** 2))),
            "weights": model.n_weights,
        }
    acc["paper"]["trained"] = trained

    # Operation counts.
    iters = np.array(
        [core_lambert.solve_row(MU, *r1[i], *r2[i], tof[i], 0, True, True)[7] for i in range(n)]
    )
    ops = {
        "paper_nets": [mlp.flops_per_sample(nt.sizes) for nt in paper.nets],
        "best_nets": [mlp.flops_per_sample(nt.sizes) for nt in best_model.nets],
        "lambert_householder_iterations_mean": float(iters.mean()),
        "lambert_note": (
            "Izzo: ~230 flops, ~30 divisions, ~15 sqrt, ~4 transcendentals per solve "
            "(REFERENCES.md sec. 7); each Householder iteration is one acos or log + 2 sqrt"
        ),
    }
    fp = sum(f for f, _ in ops["paper_nets"])
    tp = sum(t for _, t in ops["paper_nets"])
    fb = sum(f for f, _ in ops["best_nets"])
    tb = sum(t for _, t in ops["best_nets"])
    ref = rows["Lambert solve_batch (v1, v2)"]
    print(f"Surrogate vs Lambert, {n} problems of issue 6's domain, one core, best of {rep}")
    print(f"{'what':62s} {'ns/sample':>10s} {'vs Lambert':>11s}")
    out_rows = []
    for k, t in rows.items():
        ns = t / n * 1e9
        print(f"{k:62s} {ns:10.1f} {t / ref:10.2f}x")
        out_rows.append({"what": k, "ns_per_sample": ns, "ratio_to_lambert": t / ref})
    print(f"operation counts: paper nets {fp} flops + {tp} tanh; best nets {fb} flops + {tb} tanh;")
    print(f"  Lambert mean Householder iterations {ops['lambert_householder_iterations_mean']:.2f}")
    for k, v in acc.items():
        print(f"accuracy {k}: {v}")
    paper_keys = [k for k in rows if k.startswith("paper ")]
    cheaper = min(rows[k] for k in paper_keys)
    verdict = "cheaper" if cheaper < ref else "NOT cheaper"
    print(
        f"verdict: the paper's networks are {verdict} than solve_batch here ({cheaper / ref:.2f}x)"
    )
    test_set = generate_dataset(10_000, 2024, stream=2)
    t1, t2, _ = best_model.predict(test_set["r1"], test_set["r2"], test_set["tof"])
    comp = np.concatenate([t1 - test_set["v1"], t2 - test_set["v2"]], axis=1)
    rms_test = float(100 * np.sqrt(np.mean(comp**2)))
    load_after = machine_load("after")
    tg = Targets("bench_guidance", quick=args.quick)
    tg.check("shipped model rms on its test set", rms_test, "<=", 0.0065, "cm/s")
    tg.check("shipped model weights", best_model.n_weights, "<=", 1911)
    tg.report()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        json.dumps(
            {
                "benchmark": "guidance",
                "n": n,
                "rows": out_rows,
                "accuracy": acc,
                "ops": ops,
                "verdict_paper_nets": verdict,
                "targets": tg.as_dict(),
                "load_before": load_before,
                "load_after": load_after,
                "machine": platform.platform(),
                "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            },
            indent=2,
        )
    )
    print(f"wrote {out}")
    return tg.exit_code()


if __name__ == "__main__":
    raise SystemExit(main())
