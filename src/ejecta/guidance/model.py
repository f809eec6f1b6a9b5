"""The Lambert surrogate: feature set + scaled inputs/outputs + one or more small MLPs.

Saved as one small ``.npz`` (weights, scalings) with a JSON metadata string inside (feature set,
architecture, domain, training record), so a model file is self-describing.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ejecta.core import mlp
from ejecta.guidance.features import get_features


@dataclass
class Network:
    """One MLP: layer sizes, flat parameters, and which scaled output columns it predicts."""

    sizes: tuple[int, ...]
    params: np.ndarray
    outputs: tuple[int, ...]

    @property
    def n_params(self) -> int:
        """Number of weights and biases."""
        return mlp.n_params(self.sizes)


@dataclass
class Surrogate:
    """Neural Lambert surrogate ``predict(r1, r2, tof) -> (v1, v2, r_min)``.

    Attributes
    ----------
    features : str
        Feature set name (``ejecta.guidance.features.FEATURES``).
    mu : float
        GM the model was trained for [m^3/s^2].
    nets : list of Network
    x_center, x_scale : (n_in,) ndarray
        Inputs are scaled to [-1, 1]: (x - center) / scale.
    y_mean, y_std : (n_out,) ndarray
        Outputs are standardised: y = mean + std * network output.
    meta : dict
        Domain, training record, test metrics.
    """

    features: str
    mu: float
    nets: list[Network]
    x_center: np.ndarray
    x_scale: np.ndarray
    y_mean: np.ndarray
    y_std: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def n_weights(self) -> int:
        """Total number of weights and biases over all networks."""
        return int(sum(n.n_params for n in self.nets))

    def predict_scaled(self, xs: np.ndarray) -> np.ndarray:
        """Standardised outputs for scaled inputs (N, n_in) -> (N, n_out)."""
        n_out = len(self.y_mean)
        ys = np.empty((xs.shape[0], n_out))
        for net in self.nets:
            ys[:, list(net.outputs)] = mlp.forward(net.params, net.sizes, xs)
        return ys

    def predict(
        self, r1: np.ndarray, r2: np.ndarray, tof: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Predicted transfer for (N,3) r1, r2 [m] and (N,) tof [s].

        Returns
        -------
        v1, v2 : (N, 3) ndarray
            Departure and arrival velocities [m/s] (zero-revolution, prograde).
        r_min : (N,) ndarray
            Minimum radius along the arc [m].

        Notes
        -----
        Valid inside the training domain (``meta["domain"]``); outside it the networks
        extrapolate, and no error is raised (use :meth:`in_domain` to check).
        """
        r1 = np.atleast_2d(np.asarray(r1, dtype=np.float64))
        r2 = np.atleast_2d(np.asarray(r2, dtype=np.float64))
        tof = np.atleast_1d(np.asarray(tof, dtype=np.float64))
        if r1.shape[1:] != (3,) or r2.shape != r1.shape or tof.shape != (r1.shape[0],):
            raise ValueError(
                f"r1, r2 must be (N, 3) and tof (N,), got {r1.shape}, {r2.shape}, {tof.shape}"
            )
        if not (np.all(np.isfinite(r1)) and np.all(np.isfinite(r2)) and np.all(tof > 0)):
            raise ValueError("r1, r2 must be finite and tof positive [s]")
        feat = get_features(self.features)
        enc = feat.encode(self.mu, r1, r2, tof)
        ys = self.predict_scaled((enc.x - self.x_center) / self.x_scale)
        return feat.decode(enc, self.y_mean + self.y_std * ys)

    def in_domain(self, r1: np.ndarray, r2: np.ndarray, tof: np.ndarray) -> np.ndarray:
        """Boolean (N,): whether each problem lies in the training domain."""
        d = self.meta.get("domain", {})
        r1n = np.linalg.norm(np.atleast_2d(r1), axis=1)
        r2n = np.linalg.norm(np.atleast_2d(r2), axis=1)
        tof = np.atleast_1d(tof)
        c = np.einsum("ij,ij->i", np.atleast_2d(r1), np.atleast_2d(r2)) / (r1n * r2n)
        cl = np.cos(np.radians(d.get("angle_margin_deg", 10.0)))
        return (
            (r1n >= d.get("r1_min", 0))
            & (r1n <= d.get("r1_max", np.inf))
            & (r2n >= d.get("r2_min", 0))
            & (r2n <= d.get("r2_max", np.inf))
            & (tof >= d.get("tof_min", 0))
            & (tof <= d.get("tof_max", np.inf))
            & (np.abs(c) <= cl)
        )

    # -- persistence ---------------------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write the model to ``path`` (.npz)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {f"net{i}": n.params for i, n in enumerate(self.nets)}
        header = {
            "format": "ejecta-lambert-surrogate/1",
            "features": self.features,
            "mu": self.mu,
            "nets": [{"sizes": list(n.sizes), "outputs": list(n.outputs)} for n in self.nets],
            "meta": self.meta,
        }
        np.savez_compressed(
            path,
            header=np.array(json.dumps(header)),
            x_center=self.x_center,
            x_scale=self.x_scale,
            y_mean=self.y_mean,
            y_std=self.y_std,
            **arrays,
        )
        return path

    @classmethod
    def load(cls, path: str | Path) -> Surrogate:
        """Read a model written by :meth:`save`.

        Raises
        ------
        FileNotFoundError
            If ``path`` does not exist.
        ValueError
            If it is not a readable ejecta surrogate (corrupt, truncated or another format).
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"surrogate model file not found: {path}")
        try:
            return cls._load(path)
        except (OSError, EOFError, KeyError, ValueError, zipfile.BadZipFile) as err:
            if isinstance(err, ValueError) and "not an ejecta Lambert surrogate" in str(err):
                raise
            raise ValueError(
                f"{path} is not a readable ejecta Lambert surrogate (.npz): {err}"
            ) from None

    @classmethod
    def _load(cls, path: Path) -> Surrogate:
        with np.load(path) as z:
            header = json.loads(str(z["header"]))
            if header.get("format") != "ejecta-lambert-surrogate/1":
                raise ValueError(f"{path} is not an ejecta Lambert surrogate file")
            nets = [
                Network(tuple(h["sizes"]), np.array(z[f"net{i}"]), tuple(h["outputs"]))
                for i, h in enumerate(header["nets"])
            ]
            return cls(
                header["features"],
                float(header["mu"]),
                nets,
                np.array(z["x_center"]),
                np.array(z["x_scale"]),
                np.array(z["y_mean"]),
                np.array(z["y_std"]),
                header.get("meta", {}),
            )
