"""Training data for the Lambert surrogate: the toolkit's Lambert solver as teacher.

Problems are drawn in fixed-size chunks, chunk i from ``ejecta.seeding.case_rng(seed, i)``, so a
data set depends only on (seed, n, domain), never on the number of workers; large sets fan out
over ``ejecta.parallel.dask_client``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ejecta.guidance.config import DomainConfig
from ejecta.lambert import arc_min_radius, solve_batch
from ejecta.seeding import case_rng

CHUNK = 20000
FIELDS = ("r1", "r2", "tof", "v1", "v2", "r_min")


def _unit(rng: np.random.Generator, n: int) -> np.ndarray:
    d = rng.normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1)[:, None]


def sample_problems(
    domain: DomainConfig, n: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw ``n`` problems (r1, r2 [m], tof [s]) in the domain, rejecting near-collinear angles."""
    cos_lim = np.cos(np.radians(domain.angle_margin_deg))
    r1s, r2s, tofs = [], [], []
    have = 0
    while have < n:
        m = int(1.1 * (n - have)) + 16
        u1, u2 = _unit(rng, m), _unit(rng, m)
        r1 = u1 * rng.uniform(domain.r1_min, domain.r1_max, m)[:, None]
        r2 = u2 * rng.uniform(domain.r2_min, domain.r2_max, m)[:, None]
        tof = rng.uniform(domain.tof_min, domain.tof_max, m)
        ok = np.abs(np.einsum("ij,ij->i", u1, u2)) <= cos_lim
        r1s.append(r1[ok])
        r2s.append(r2[ok])
        tofs.append(tof[ok])
        have += int(ok.sum())
    return np.concatenate(r1s)[:n], np.concatenate(r2s)[:n], np.concatenate(tofs)[:n]


def label(mu: float, r1: np.ndarray, r2: np.ndarray, tof: np.ndarray) -> dict[str, np.ndarray]:
    """Teacher labels: zero-revolution prograde Lambert v1, v2 and the arc's minimum radius."""
    v1, v2, st = solve_batch(mu, r1, r2, tof, 0, True, True)
    if np.any(st != 0):
        raise RuntimeError(f"Lambert failed on {int(np.sum(st != 0))} rows of the data set")
    r_min = arc_min_radius(mu, r1, v1, tof, r2=r2).r_min
    return {"r1": r1, "r2": r2, "tof": tof, "v1": v1, "v2": v2, "r_min": np.asarray(r_min)}


def _chunk(domain_json: str, seed: int, index: int, n: int) -> dict[str, np.ndarray]:
    domain = DomainConfig.model_validate_json(domain_json)
    r1, r2, tof = sample_problems(domain, n, case_rng(seed, index))
    return label(domain.mu, r1, r2, tof)


def generate_dataset(
    n: int,
    seed: int,
    domain: DomainConfig | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    stream: int = 0,
) -> dict[str, np.ndarray]:
    """Labelled data set of ``n`` problems.

    Parameters
    ----------
    n : int
        Number of problems.
    seed : int
        Root seed; chunk i (of ``CHUNK`` rows) uses ``case_rng(seed, stream * 10**6 + i)``.
    domain : DomainConfig, optional
        Sampling domain (issue 6's benchmark domain by default).
    workers, scheduler :
        As in :func:`ejecta.parallel.dask_client`; with one worker and no scheduler the chunks run
        in this process. The result is the same either way.
    stream : int
        Separates training, validation and test sets drawn under one seed.

    Returns
    -------
    dict
        ``r1, r2`` (n,3) [m], ``tof`` (n,) [s], ``v1, v2`` (n,3) [m/s], ``r_min`` (n,) [m].
    """
    domain = domain or DomainConfig()
    sizes = [min(CHUNK, n - k) for k in range(0, n, CHUNK)]
    idx = [stream * 10**6 + i for i in range(len(sizes))]
    dj = domain.model_dump_json()
    if workers <= 1 and scheduler is None:
        parts = [_chunk(dj, seed, i, m) for i, m in zip(idx, sizes, strict=True)]
    else:
        from ejecta.parallel import dask_client

        with dask_client(workers, scheduler) as client:
            futs = [
                client.submit(_chunk, dj, seed, i, m, pure=False)
                for i, m in zip(idx, sizes, strict=True)
            ]
            parts = client.gather(futs)
    return {k: np.concatenate([p[k] for p in parts]) for k in FIELDS}


def save_dataset(path: str | Path, data: dict[str, np.ndarray], meta: dict[str, Any]) -> Path:
    """Save a data set as ``.npz`` with its metadata (seed, domain, n) as JSON inside."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, meta=np.array(json.dumps(meta)), **data)
    return path


def load_dataset(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Inverse of :func:`save_dataset`."""
    with np.load(Path(path)) as z:
        data = {k: z[k] for k in FIELDS}
        meta = json.loads(str(z["meta"]))
    return data, meta
