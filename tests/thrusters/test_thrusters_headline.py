"""Headline figures of the shipped layouts (CHANGELOG #7: N = 9 worst-failure radius 0.192).

The worst single-failure command-ball radius of each shipped design is asserted at the figure
the CHANGELOG and the layout files state, twice: through :func:`ejecta.thrusters.check` (the
numba facet kernel) and through an independent numpy implementation (SVD normal of every
5-subset of the reduced set, minimum support; Marcus 1984 / REFERENCES.md section 5).
"""

import json
from importlib import resources

import numpy as np
import pytest

from ejecta.core.thrusters import subsets
from ejecta.thrusters import check, load_layout

# name: (stated worst-failure radius, issue target it must beat)
CLAIMS = {"ft9_best": (0.192, 0.109), "ft10_best": (0.585, 0.292), "ft12_best": (1.055, 0.900)}


def _radius_numpy(A: np.ndarray) -> float:
    """Inradius of the zonotope {A f : 0 <= f <= 1} about 0: min over facet normals n (normals
    of 5-column subsets) of sum max(n . a_j, 0), both orientations."""
    best = np.inf
    for s in subsets(A.shape[1], 5):
        u, sv, _ = np.linalg.svd(A[:, s], full_matrices=True)
        if sv[-1] < 1e-10 * sv[0]:
            continue
        p = u[:, -1] @ A
        best = min(best, np.maximum(p, 0).sum(), np.maximum(-p, 0).sum())
    return 0.0 if best == np.inf else float(best)


@pytest.mark.parametrize("name", sorted(CLAIMS))
def test_shipped_layout_worst_failure_radius_is_the_stated_figure(name):
    stated, target = CLAIMS[name]
    lay = load_layout(name)
    rep = check(lay, lp_details=False)
    assert rep["fault_tolerant"] and rep["plume_ok"]
    # The figure quoted to three digits (CHANGELOG: 0.192 for N = 9).
    assert rep["worst_failure_radius"] == pytest.approx(stated, abs=5e-4)
    assert rep["worst_failure_radius"] > target
    A = lay.normalized_columns()
    independent = min(_radius_numpy(np.delete(A, j, axis=1)) for j in range(lay.n))
    assert independent == pytest.approx(rep["worst_failure_radius"], rel=1e-9)
    # The metrics stored in the shipped file are the ones recomputed here.
    path = resources.files("ejecta") / "data" / "layouts" / f"{name}.json"
    stored = json.loads(path.read_text())["metrics"]["worst_failure_radius"]
    assert stored == pytest.approx(rep["worst_failure_radius"], rel=1e-9)
