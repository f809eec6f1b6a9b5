"""Input features and output targets of the Lambert surrogate (registry ``FEATURES``).

``raw`` (the paper's choice): inputs r1 (3), r2 (3), tof; outputs v1 (3), v2 (3) in the inertial
frame and the arc's minimum radius. Seven inputs for what is intrinsically a three-parameter
problem, so small networks must also learn rotations.

``plane`` (this toolkit's alternative): the problem is invariant under rotations, and with a fixed
GM under scaling (Kepler's third law), so it is posed in the transfer-plane frame and made
dimensionless with |r1| and the circular speed sqrt(mu/|r1|):

- x_hat = r1/|r1|, z_hat = the transfer normal oriented with z_hat_z >= 0 (prograde, the Lambert
  solver's convention), y_hat = z_hat x x_hat;
- inputs: log(|r2|/|r1|), the prograde transfer angle theta in (0, 2 pi), log(tof sqrt(mu/|r1|^3));
- outputs: v1 radial and tangential, v2 radial and tangential (at r2), in units of sqrt(mu/|r1|),
  and r_min/|r1|. v1, v2 have no out-of-plane component, so 5 outputs carry all of (v1, v2, r_min).

Decoding rotates back exactly, so the networks only approximate a smooth map R^3 -> R^5.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Encoded:
    """Network inputs ``x`` (N, n_in) and what decoding needs (frame, scales)."""

    x: np.ndarray
    ctx: dict[str, np.ndarray]


class RawFeatures:
    """The paper's inputs and targets (module docstring)."""

    name = "raw"
    n_in = 7
    n_out = 7
    output_names = ("v1x", "v1y", "v1z", "v2x", "v2y", "v2z", "r_min")

    def encode(self, mu: float, r1: np.ndarray, r2: np.ndarray, tof: np.ndarray) -> Encoded:
        """Inputs [r1, r2, tof] in SI."""
        return Encoded(np.column_stack([r1, r2, tof]), {})

    def targets(
        self, enc: Encoded, v1: np.ndarray, v2: np.ndarray, r_min: np.ndarray
    ) -> np.ndarray:
        """Targets [v1, v2, r_min] in SI."""
        return np.column_stack([v1, v2, r_min])

    def decode(self, enc: Encoded, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(v1, v2, r_min) [m/s, m/s, m] from outputs."""
        return y[:, 0:3].copy(), y[:, 3:6].copy(), y[:, 6].copy()


class PlaneFeatures:
    """Transfer-plane, dimensionless inputs and targets (module docstring)."""

    name = "plane"
    n_in = 3
    n_out = 5
    output_names = ("v1_r", "v1_t", "v2_r", "v2_t", "r_min")

    def encode(self, mu: float, r1: np.ndarray, r2: np.ndarray, tof: np.ndarray) -> Encoded:
        """Inputs (log rho, theta, log tau) and the frame (x_hat, y_hat, z_hat, scales)."""
        r1n = np.linalg.norm(r1, axis=1)
        r2n = np.linalg.norm(r2, axis=1)
        xh = r1 / r1n[:, None]
        nrm = np.cross(r1, r2)
        sgn = np.where(nrm[:, 2] < 0.0, -1.0, 1.0)
        nrm = nrm * sgn[:, None]
        zh = nrm / np.linalg.norm(nrm, axis=1)[:, None]
        yh = np.cross(zh, xh)
        theta = np.mod(
            np.arctan2(np.einsum("ij,ij->i", r2, yh), np.einsum("ij,ij->i", r2, xh)), 2 * np.pi
        )
        vs = np.sqrt(mu / r1n)
        tau = tof * vs / r1n
        x = np.column_stack([np.log(r2n / r1n), theta, np.log(tau)])
        e2r = r2 / r2n[:, None]
        e2t = np.cross(zh, e2r)
        return Encoded(x, {"xh": xh, "yh": yh, "e2r": e2r, "e2t": e2t, "vs": vs, "r1n": r1n})

    def targets(
        self, enc: Encoded, v1: np.ndarray, v2: np.ndarray, r_min: np.ndarray
    ) -> np.ndarray:
        """Dimensionless (v1_r, v1_t, v2_r, v2_t, r_min/|r1|)."""
        c = enc.ctx
        vs = c["vs"]
        return np.column_stack(
            [
                np.einsum("ij,ij->i", v1, c["xh"]) / vs,
                np.einsum("ij,ij->i", v1, c["yh"]) / vs,
                np.einsum("ij,ij->i", v2, c["e2r"]) / vs,
                np.einsum("ij,ij->i", v2, c["e2t"]) / vs,
                r_min / c["r1n"],
            ]
        )

    def decode(self, enc: Encoded, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(v1, v2, r_min) [m/s, m/s, m], rotated back to the inertial frame."""
        c = enc.ctx
        vs = c["vs"][:, None]
        v1 = vs * (y[:, 0:1] * c["xh"] + y[:, 1:2] * c["yh"])
        v2 = vs * (y[:, 2:3] * c["e2r"] + y[:, 3:4] * c["e2t"])
        return v1, v2, y[:, 4] * c["r1n"]


FEATURES: dict[str, Any] = {"raw": RawFeatures(), "plane": PlaneFeatures()}


def get_features(name: str) -> Any:
    """Feature set by name (``FEATURES``)."""
    if name not in FEATURES:
        raise KeyError(f"unknown feature set {name!r}; known: {sorted(FEATURES)}")
    return FEATURES[name]
