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

``izzo`` (a further step): Izzo (2015) shows that the whole zero-revolution problem reduces to
one unknown, his x, a function of two numbers only, lambda = +-sqrt(1 - c/s) and the
dimensionless time T = sqrt(2 mu / s^3) tof (his eqs. 1-9). The network learns log(1 + x) from
(lambda, log T); v1 and v2 then follow from Izzo's closed-form reconstruction (his Algorithm 1,
lines 21-25) and r_min from the exact arc formula (``ejecta.lambert.arc_min_radius``). The
network replaces only the iterative part of the solver, which is the only part the paper wants
to avoid; everything else stays exact.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ejecta.config import UnknownNameError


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


class IzzoFeatures:
    """Izzo's (lambda, log T) -> log(1 + x), exact reconstruction (module docstring)."""

    name = "izzo"
    n_in = 2
    n_out = 1
    output_names = ("log1p_x",)

    def encode(self, mu: float, r1: np.ndarray, r2: np.ndarray, tof: np.ndarray) -> Encoded:
        """Inputs (lambda, log T) and the geometry of Izzo's reconstruction."""
        r1n = np.linalg.norm(r1, axis=1)
        r2n = np.linalg.norm(r2, axis=1)
        c = np.linalg.norm(r2 - r1, axis=1)
        s = 0.5 * (r1n + r2n + c)
        ir1 = r1 / r1n[:, None]
        ir2 = r2 / r2n[:, None]
        ih = np.cross(ir1, ir2)
        ih /= np.linalg.norm(ih, axis=1)[:, None]
        lam = np.sqrt(np.clip(1.0 - c / s, 0.0, 1.0))
        sgn = np.where(ih[:, 2] < 0.0, -1.0, 1.0)  # prograde: long way when h_z < 0
        lam = lam * sgn
        it1 = sgn[:, None] * np.cross(ih, ir1)
        it2 = sgn[:, None] * np.cross(ih, ir2)
        t = np.sqrt(2.0 * mu / s**3) * tof
        rho = (r1n - r2n) / c
        ctx = {
            "ir1": ir1,
            "ir2": ir2,
            "it1": it1,
            "it2": it2,
            "r1n": r1n,
            "r2n": r2n,
            "lam": lam,
            "gamma": np.sqrt(mu * s / 2.0),
            "rho": rho,
            "sigma": np.sqrt(np.clip(1 - rho**2, 0, 1)),
            "mu": np.full(r1n.shape, mu),
            "r1": r1,
            "r2": r2,
            "tof": tof,
        }
        return Encoded(np.column_stack([lam, np.log(t)]), ctx)

    def targets(
        self, enc: Encoded, v1: np.ndarray, v2: np.ndarray, r_min: np.ndarray
    ) -> np.ndarray:
        """log(1 + x), with x recovered from the teacher's v1, v2 (inverting Izzo's lines 21-25)."""
        c = enc.ctx
        vr1 = np.einsum("ij,ij->i", v1, c["ir1"])
        vr2 = np.einsum("ij,ij->i", v2, c["ir2"])
        vt1 = np.einsum("ij,ij->i", v1, c["it1"])
        a = (vr1 * c["r1n"] - vr2 * c["r2n"]) / (2.0 * c["gamma"])  # lambda y - x
        d = vt1 * c["r1n"] / (c["gamma"] * c["sigma"])  # y + lambda x
        lam = c["lam"]
        x = (lam * d - a) / (1.0 + lam * lam)
        return np.log1p(x)[:, None]

    def decode(self, enc: Encoded, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(v1, v2, r_min) from the predicted x: Izzo's reconstruction, exact arc minimum."""
        from ejecta.lambert import arc_min_radius

        c = enc.ctx
        x = np.expm1(y[:, 0])
        lam = c["lam"]
        yy = np.sqrt(1.0 - lam**2 + lam**2 * x * x)
        ly = lam * yy
        g, rho = c["gamma"], c["rho"]
        vr1 = g * ((ly - x) - rho * (ly + x)) / c["r1n"]
        vr2 = -g * ((ly - x) + rho * (ly + x)) / c["r2n"]
        vt = g * c["sigma"] * (yy + lam * x)
        v1 = vr1[:, None] * c["ir1"] + (vt / c["r1n"])[:, None] * c["it1"]
        v2 = vr2[:, None] * c["ir2"] + (vt / c["r2n"])[:, None] * c["it2"]
        r_min = arc_min_radius(float(c["mu"][0]), c["r1"], v1, c["tof"], r2=c["r2"]).r_min
        return v1, v2, np.asarray(r_min)


FEATURES: dict[str, Any] = {"raw": RawFeatures(), "plane": PlaneFeatures(), "izzo": IzzoFeatures()}


def get_features(name: str) -> Any:
    """Feature set by name (``FEATURES``)."""
    if name not in FEATURES:
        raise UnknownNameError(f"unknown feature set {name!r}; known: {sorted(FEATURES)}")
    return FEATURES[name]
