"""Contact population of the mission and population-weighted capture probability (issue 14).

A contact is (diameter, lateral offset, closing speed, spin rate, spin-axis misalignment):

* diameters from the environment preset's launched size law (``paper``: dN/dD ~ D^-3 on
  1-10 cm; ``literature``: D^-2 on 0.1-6.1 cm, truncated here to the family's 5 mm lower edge,
  stated);
* spin rates log-uniform on 0.05-5 rad/s: the environment models no particle spin, and this is
  the law the mission draws (``ejecta.mission.providers.launch_event_from_row``, an assumption
  of that room);
* offsets, closing speeds and misalignments from today's terminal model
  (``ejecta.mission.phases.terminal`` with ``TerminalConfig`` defaults): offset ``|N2(0, 2 mm)|``,
  closing speed ``5 mm/s + N(0, 2 mm/s) + spin D/2 sin(err)`` (>= 0), misalignment
  ``err = |N(0, 3 deg)|``. Issue #12 replaces this with the simulated terminal phase.

The population-weighted probability is the mean of the envelope over a seeded sample of
contacts; a contact outside the envelope counts as a failure. Its 95 % interval is the Wilson
interval at the Kish effective sample size of the cells that carry the weight
(``n_eff = (sum w)^2 / sum(w^2 / n_c)``, ``w`` the multilinear weight of cell ``c`` in the
population and ``n_c`` its rocks): the sampling uncertainty of the measured fractions.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ejecta.grappler.envelope import ENVELOPE_AXES5, CaptureEnvelope, wilson_interval

#: Terminal-model constants (ejecta.mission.config.TerminalConfig defaults, today).
SIGMA_POS_M = 0.002
SIGMA_VEL_M_S = 0.002
ALIGN_SIGMA_DEG = 3.0
APPROACH_SPEED_M_S = 0.005
SPIN_LOW, SPIN_HIGH = 0.05, 5.0
FAMILY_D_MIN = 0.005


def sample_diameters(population: str, rng: np.random.Generator, n: int) -> np.ndarray:
    """Diameters [m] from the environment preset's size law (see module docstring)."""
    from ejecta.environment.distributions import PowerLaw
    from ejecta.environment.presets import get_preset

    if population not in ("paper", "literature"):
        raise ValueError(f"population must be 'paper' or 'literature', got {population!r}")
    law = get_preset(population).diameter_m
    if population == "literature" and isinstance(law, PowerLaw):
        law = PowerLaw(low=max(law.low, FAMILY_D_MIN), high=law.high, index=law.index)
    return np.asarray(law.draw(rng, n), float)


def sample_contacts(
    population: str, n: int, seed: int = 0, diameter_m: float | None = None
) -> dict[str, np.ndarray]:
    """A seeded sample of ``n`` contacts (arrays keyed like the envelope axes).

    ``diameter_m`` fixes the size (per-size tables) instead of drawing it.
    """
    rng = np.random.default_rng(seed)
    d = (
        np.full(n, float(diameter_m))
        if diameter_m is not None
        else sample_diameters(population, rng, n)
    )
    spin = np.exp(rng.uniform(np.log(SPIN_LOW), np.log(SPIN_HIGH), n))
    off = np.linalg.norm(rng.standard_normal((n, 2)) * SIGMA_POS_M, axis=1)
    err = np.radians(ALIGN_SIGMA_DEG) * np.abs(rng.standard_normal(n))
    closing = APPROACH_SPEED_M_S + rng.standard_normal(n) * SIGMA_VEL_M_S
    closing = np.maximum(closing + spin * 0.5 * d * np.sin(err), 0.0)
    return {
        "offset_m": off,
        "rel_speed_m_s": closing,
        "spin_rad_s": spin,
        "diameter_m": d,
        "misalign_deg": np.degrees(err),
    }


def _cell_weights(env: CaptureEnvelope, pts: dict[str, np.ndarray]) -> np.ndarray:
    """Mean multilinear weight of every table row over the sample (rows in table order)."""
    from scipy.interpolate import RegularGridInterpolator

    names = env.axis_names
    t = env.table.reset_index(drop=True)
    order = t.sort_values(list(names)).index.to_numpy()
    shape = tuple(len(a) for a in env.axes)
    x = np.stack([np.abs(np.asarray(pts[a], float)) for a in names], axis=-1)
    inside = env._inside(x).all(axis=1)
    x = x[inside]
    w = np.zeros(len(t))
    if x.shape[0] == 0:
        return w
    axes = []
    for a in env.axes:
        axes.append(np.array([a[0], a[0] + 1.0]) if a.size == 1 else a)
    for flat in range(len(t)):
        vals = np.zeros(int(np.prod(shape)))
        vals[flat] = 1.0
        v = vals.reshape(shape)
        for j, a in enumerate(env.axes):
            if a.size == 1:
                v = np.concatenate([v, v], axis=j)
        f = RegularGridInterpolator(tuple(axes), v, bounds_error=False, fill_value=0.0)
        w[order[flat]] = float(f(x).sum()) / len(inside)
    return w


def weighted_capture(
    env: CaptureEnvelope, pts: dict[str, np.ndarray], *, with_interval: bool = True
) -> dict[str, Any]:
    """Population-weighted capture probability with its 95 % interval (module docstring).

    Returns
    -------
    dict
        ``p``, ``lo``, ``hi``, ``n_eff``, ``outside_fraction`` (counted as failures),
        ``n_samples``.
    """
    args = [pts[a] for a in ENVELOPE_AXES5]
    p = env.probability(*args, out_of_range="nan")
    outside = ~np.isfinite(p)
    p_mean = float(np.nan_to_num(p, nan=0.0).mean())
    out: dict[str, Any] = {
        "p": p_mean,
        "outside_fraction": float(outside.mean()),
        "n_samples": int(p.size),
    }
    if with_interval:
        w = _cell_weights(env, pts)
        n_c = env.table["n"].to_numpy(float) if "n" in env.table else np.ones(len(w))
        sw = w.sum()
        n_eff = float(sw**2 / np.sum(w**2 / n_c)) if sw > 0 else 0.0
        # The fraction outside the envelope is certain (no capture claimed): scale the
        # interval of the inside part by the inside fraction.
        inside = 1.0 - out["outside_fraction"]
        p_in = p_mean / inside if inside > 0 else 0.0
        lo, hi = wilson_interval(np.array([p_in * n_eff]), np.array([max(n_eff, 1e-9)]))
        out.update(lo=float(lo[0]) * inside, hi=float(hi[0]) * inside, n_eff=n_eff)
    return out


def per_size_table(
    env: CaptureEnvelope,
    sizes_m: tuple[float, ...] = (0.01, 0.015, 0.02, 0.03, 0.05, 0.08),
    *,
    n: int = 20000,
    seed: int = 0,
) -> list[dict[str, Any]]:
    """Capture probability, interval and peak pressure at fixed sizes over the contact law.

    The peak pressure is the envelope cells' median peak Hertz pressure, interpolated in the
    same way and averaged over the contacts (``peak_pressure_pa_median`` column).
    """
    rows = []
    for d in sizes_m:
        pts = sample_contacts("paper", n, seed=seed, diameter_m=d)
        res = weighted_capture(env, pts)
        row = {"diameter_m": d, **res}
        if "peak_pressure_pa_median" in env.table:
            penv = CaptureEnvelope(
                env.table.assign(p_capture=env.table["peak_pressure_pa_median"]), {}
            )
            pp = penv._interp(
                np.stack([np.abs(pts[a]) for a in env.axis_names], axis=-1)[
                    env.in_range(*[pts[a] for a in ENVELOPE_AXES5]).ravel()
                ]
            )
            row["peak_pressure_pa"] = float(np.mean(pp)) if pp.size else float("nan")
        rows.append(row)
    return rows
