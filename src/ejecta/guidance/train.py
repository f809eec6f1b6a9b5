"""Levenberg-Marquardt training of the surrogate networks, and their evaluation.

The classic damped Gauss-Newton loop the paper describes (its eq. for w_i; Hagan & Menhaj 1994):
w <- w + (J^T J + mu I)^-1 J^T e, with e = y_train - y. After a step that lowers the sum of
squared errors mu is multiplied by ``mu_dec`` (towards Gauss-Newton), after one that raises it the
step is rejected and mu multiplied by ``mu_inc`` (towards gradient descent). The paper only says
mu changes "fractionally"; the factors 0.1 / 10 are Marquardt's and MATLAB trainlm's. Error and mu
are recorded per epoch (the paper's Figure 8). The best weights on a validation set are kept.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from ejecta.core import mlp
from ejecta.guidance.config import LMConfig, NetworkConfig
from ejecta.guidance.features import get_features
from ejecta.guidance.model import Network, Surrogate
from ejecta.seeding import case_rng


@dataclass
class LMHistory:
    """Per-epoch record: training and validation rms (scaled units), mu, accepted step."""

    rms_train: list[float] = field(default_factory=list)
    rms_val: list[float] = field(default_factory=list)
    mu: list[float] = field(default_factory=list)
    seconds: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        """Plain lists (for JSON / Parquet)."""
        return {
            "rms_train": self.rms_train,
            "rms_val": self.rms_val,
            "mu": self.mu,
            "seconds": self.seconds,
        }


def _normal_equations(
    params: np.ndarray, sizes: tuple[int, ...], x: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    """J^T J, J^T e and the SSE, accumulated over chunks (J never held whole)."""
    npar = mlp.n_params(sizes)
    n_out = sizes[-1]
    chunk = max(64, int(2_000_000 // (n_out * npar)))
    jtj = np.zeros((npar, npar))
    jte = np.zeros(npar)
    sse = 0.0
    for k in range(0, x.shape[0], chunk):
        yp, jac = mlp.forward_jacobian(params, sizes, x[k : k + chunk])
        e = (y[k : k + chunk] - yp).reshape(-1)
        j2 = jac.reshape(-1, npar)
        jtj += j2.T @ j2
        jte += j2.T @ e
        sse += float(e @ e)
    return jtj, jte, sse


def _sse(params: np.ndarray, sizes: tuple[int, ...], x: np.ndarray, y: np.ndarray) -> float:
    e = y - mlp.forward(params, sizes, x)
    return float(np.sum(e * e))


def levenberg_marquardt(
    params: np.ndarray,
    sizes: tuple[int, ...],
    x: np.ndarray,
    y: np.ndarray,
    cfg: LMConfig | None = None,
    x_val: np.ndarray | None = None,
    y_val: np.ndarray | None = None,
) -> tuple[np.ndarray, LMHistory]:
    """Train one network by Levenberg-Marquardt (module docstring).

    Parameters
    ----------
    params : (P,) ndarray
        Initial parameters (``ejecta.core.mlp`` layout).
    sizes : tuple of int
        Layer sizes.
    x, y : ndarray
        Scaled inputs (N, n_in) and targets (N, n_out).
    cfg : LMConfig
        Epochs, mu schedule, early-stopping patience.
    x_val, y_val : ndarray, optional
        Validation set: the parameters with the lowest validation error are returned.

    Returns
    -------
    params, history
    """
    cfg = cfg or LMConfig()
    t0 = time.perf_counter()
    hist = LMHistory()
    p = params.copy()
    y = y.reshape(x.shape[0], -1)
    n_res = y.size
    mu = cfg.mu0
    have_val = x_val is not None and y_val is not None
    best_p, best_val, since_best = p.copy(), np.inf, 0
    eye = np.eye(p.size)
    for _ in range(cfg.epochs):
        jtj, jte, sse = _normal_equations(p, sizes, x, y)
        accepted = False
        while mu <= cfg.mu_max:
            try:
                c = scipy.linalg.cho_factor(jtj + mu * eye, check_finite=False)
                step = scipy.linalg.cho_solve(c, jte, check_finite=False)
            except np.linalg.LinAlgError:
                mu *= cfg.mu_inc
                continue
            p_new = p + step
            sse_new = _sse(p_new, sizes, x, y)
            if sse_new < sse:
                p, sse = p_new, sse_new
                mu = max(mu * cfg.mu_dec, 1e-20)
                accepted = True
                break
            mu *= cfg.mu_inc
        hist.rms_train.append(float(np.sqrt(sse / n_res)))
        hist.mu.append(float(mu))
        if have_val:
            v = float(
                np.sqrt(_sse(p, sizes, x_val, y_val.reshape(x_val.shape[0], -1)) / y_val.size)
            )
            hist.rms_val.append(v)
            if v < best_val:
                best_p, best_val, since_best = p.copy(), v, 0
            else:
                since_best += 1
                if since_best >= cfg.patience:
                    break
        if not accepted:
            break  # mu reached mu_max: no descent step exists at this point
    hist.seconds = time.perf_counter() - t0
    return (best_p if have_val else p), hist


def _scalers(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, ...]:
    lo, hi = x.min(axis=0), x.max(axis=0)
    center = 0.5 * (lo + hi)
    scale = np.where(hi > lo, 0.5 * (hi - lo), 1.0)
    y_mean = y.mean(axis=0)
    y_std = np.where(y.std(axis=0) > 0, y.std(axis=0), 1.0)
    return center, scale, y_mean, y_std


def train_surrogate(
    train: dict[str, np.ndarray],
    val: dict[str, np.ndarray] | None,
    mu: float,
    network: NetworkConfig | None = None,
    lm: LMConfig | None = None,
    seed: int = 0,
    meta: dict[str, Any] | None = None,
) -> tuple[Surrogate, list[LMHistory]]:
    """Fit a surrogate to a labelled data set (``ejecta.guidance.dataset``).

    ``network.separate=True`` trains one network per output (the paper's seven networks for the
    raw features), ``False`` one joint network. Network i starts from ``case_rng(seed, i)``.
    """
    network = network or NetworkConfig()
    lm = lm or LMConfig()
    feat = get_features(network.features)
    enc = feat.encode(mu, train["r1"], train["r2"], train["tof"])
    y = feat.targets(enc, train["v1"], train["v2"], train["r_min"])
    xc, xs, ym, ys = _scalers(enc.x, y)
    xt = (enc.x - xc) / xs
    yt = (y - ym) / ys
    if val is not None:
        ev = feat.encode(mu, val["r1"], val["r2"], val["tof"])
        xv = (ev.x - xc) / xs
        yv = (feat.targets(ev, val["v1"], val["v2"], val["r_min"]) - ym) / ys
    groups = [(k,) for k in range(feat.n_out)] if network.separate else [tuple(range(feat.n_out))]
    nets, hists = [], []
    for i, outs in enumerate(groups):
        sizes = (feat.n_in, *network.hidden, len(outs))
        p0 = mlp.init_params(sizes, case_rng(seed, i))
        p, h = levenberg_marquardt(
            p0,
            sizes,
            xt,
            yt[:, list(outs)],
            lm,
            xv if val is not None else None,
            yv[:, list(outs)] if val is not None else None,
        )
        nets.append(Network(sizes, p, outs))
        hists.append(h)
    info = dict(meta or {})
    info.update(
        {
            "network": network.model_dump(),
            "lm": lm.model_dump(),
            "seed": seed,
            "n_train": int(xt.shape[0]),
            "output_names": list(feat.output_names),
            "train_seconds": float(sum(h.seconds for h in hists)),
            "epochs": [len(h.mu) for h in hists],
        }
    )
    return Surrogate(feat.name, float(mu), nets, xc, xs, ym, ys, info), hists


def evaluate(model: Surrogate, test: dict[str, np.ndarray]) -> dict[str, Any]:
    """Errors of a surrogate on a labelled test set, in SI and where they sit.

    Returns rms and worst errors of the six velocity components [m/s] (the paper's rms error),
    of the velocity vectors |dv1|, |dv2| [m/s], and of the minimum radius [m]; plus the rms by
    transfer-angle and tof bins (near 10/170/190/350 deg, short and long tof).
    """
    v1, v2, rmin = model.predict(test["r1"], test["r2"], test["tof"])
    d1 = v1 - test["v1"]
    d2 = v2 - test["v2"]
    comp = np.concatenate([d1, d2], axis=1)
    n1 = np.linalg.norm(d1, axis=1)
    n2 = np.linalg.norm(d2, axis=1)
    dr = rmin - test["r_min"]
    r1, r2, tof = test["r1"], test["r2"], test["tof"]
    cosang = np.einsum("ij,ij->i", r1, r2) / (
        np.linalg.norm(r1, axis=1) * np.linalg.norm(r2, axis=1)
    )
    ang = np.degrees(np.arccos(np.clip(cosang, -1, 1)))  # short angle 0..180
    per_comp2 = np.sum(comp * comp, axis=1)
    bins_ang = [(10, 30), (30, 60), (60, 120), (120, 150), (150, 170)]
    bins_tof = [(1000, 2000), (2000, 4000), (4000, 8000), (8000, 12000)]

    def rms_in(mask: np.ndarray) -> float:
        return float(np.sqrt(per_comp2[mask].mean() / 6)) if mask.any() else float("nan")

    return {
        "n_test": int(len(tof)),
        "rms_velocity_component_m_s": float(np.sqrt(np.mean(comp * comp))),
        "rms_dv1_norm_m_s": float(np.sqrt(np.mean(n1 * n1))),
        "rms_dv2_norm_m_s": float(np.sqrt(np.mean(n2 * n2))),
        "max_dv1_norm_m_s": float(n1.max()),
        "max_dv2_norm_m_s": float(n2.max()),
        "p99_dv1_norm_m_s": float(np.quantile(n1, 0.99)),
        "rms_r_min_m": float(np.sqrt(np.mean(dr * dr))),
        "max_r_min_m": float(np.abs(dr).max()),
        "rms_by_short_angle_deg": {f"{a}-{b}": rms_in((ang >= a) & (ang < b)) for a, b in bins_ang},
        "rms_by_tof_s": {f"{a}-{b}": rms_in((tof >= a) & (tof < b)) for a, b in bins_tof},
        "worst_case": {
            "r1": r1[int(np.argmax(n1))].tolist(),
            "r2": r2[int(np.argmax(n1))].tolist(),
            "tof": float(tof[int(np.argmax(n1))]),
            "short_angle_deg": float(ang[int(np.argmax(n1))]),
        },
        "n_weights": model.n_weights,
    }
