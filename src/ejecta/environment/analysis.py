"""Statistics of a population table: outcome split, lifetimes, observation biases and the
double-top analysis (where re-impacting particles land, and the net mass moved per latitude
band).

The double-top question (concept paper, first section; McMahon et al. 2020 find re-impacts
favour the equator): does ejection move material towards the equator? The answer is read off
:func:`mass_redeposition`: per band, the mass launched from it, the mass landing in it, and the
net gain per unit area.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ejecta.environment.population import OUTCOMES

__all__ = [
    "landing_latitude_histogram",
    "mass_redeposition",
    "observation_biases",
    "observed_per_day",
    "summary",
]

SECONDS_PER_DAY = 86_400.0


def summary(table: pd.DataFrame) -> dict[str, Any]:
    """Headline numbers: counts, outcome fractions (with binomial 1-sigma errors), flight times.

    Returns
    -------
    dict
        ``n``, ``days``, ``launched_per_day``, ``observed_per_day``, ``fraction_<outcome>`` and
        ``fraction_<outcome>_sigma``, ``mean_speed_rel_m_s``, ``median_flight_h``,
        ``mean_flight_h``, ``median_lifetime_h`` (all outcomes), ``max_flight_h``,
        ``observed_fraction``; for the observed (tracked) sample, the one Chesley et al. 2020
        describe: ``observed_n``, ``observed_fraction_<outcome>`` (and ``_sigma``),
        ``observed_median_lifetime_h``, ``observed_median_diameter_cm``,
        ``observed_max_lifetime_d``.
    """
    n = len(table)
    days = max(1.0, math.ceil(table["launch_time_s"].max() / SECONDS_PER_DAY)) if n else 0.0
    out: dict[str, Any] = {"n": n, "days": days}
    if n == 0:
        return out
    out["launched_per_day"] = n / days
    out["observed_per_day"] = float(table["observed"].sum()) / days
    out["observed_fraction"] = float(table["observed"].mean())
    for o in OUTCOMES:
        p = float((table["outcome"] == o).mean())
        out[f"fraction_{o}"] = p
        out[f"fraction_{o}_sigma"] = math.sqrt(p * (1.0 - p) / n)
    ft = table["flight_time_s"].to_numpy(float) / 3600.0
    out["mean_speed_rel_m_s"] = float(table["speed_rel_m_s"].mean())
    out["median_lifetime_h"] = float(np.median(ft))
    out["mean_lifetime_h"] = float(np.mean(ft))
    out["max_flight_h"] = float(np.max(ft))
    re = table["outcome"] == "reimpact"
    out["median_reimpact_flight_h"] = float(np.median(ft[re])) if re.any() else math.nan
    out["mean_reimpact_flight_h"] = float(np.mean(ft[re])) if re.any() else math.nan
    seen = table["observed"].to_numpy(bool)
    n_seen = int(seen.sum())
    out["observed_n"] = n_seen
    if n_seen:
        for o in OUTCOMES:
            p = float((table["outcome"][seen] == o).mean())
            out[f"observed_fraction_{o}"] = p
            out[f"observed_fraction_{o}_sigma"] = math.sqrt(p * (1.0 - p) / n_seen)
        out["observed_median_lifetime_h"] = float(np.median(ft[seen]))
        out["observed_max_lifetime_d"] = float(np.max(ft[seen]) / 24.0)
        out["observed_median_diameter_cm"] = float(table["diameter_m"][seen].median() * 100.0)
    return out


def observed_per_day(table: pd.DataFrame) -> pd.DataFrame:
    """Launched and observed particles per launch day (day = floor(launch_time / 1 day))."""
    day = np.floor(table["launch_time_s"].to_numpy(float) / SECONDS_PER_DAY).astype(int)
    g = pd.DataFrame({"day": day, "observed": table["observed"].to_numpy(bool)}).groupby("day")
    days = np.arange(day.max() + 1) if len(day) else np.arange(0)
    launched = g.size().reindex(days, fill_value=0)
    observed = g["observed"].sum().reindex(days, fill_value=0)
    return pd.DataFrame(
        {"day": days, "launched": launched.to_numpy(), "observed": observed.to_numpy().astype(int)}
    )


def observation_biases(table: pd.DataFrame) -> pd.DataFrame:
    """Medians of size, launch speed and flight time in the launched vs the observed sample,
    and the outcome split of each (the observed sample's biases)."""
    rows = {}
    for name, sel in (
        ("launched", np.ones(len(table), bool)),
        ("observed", table["observed"].to_numpy(bool)),
    ):
        t = table[sel]
        rows[name] = {
            "n": int(sel.sum()),
            "median_diameter_m": float(t["diameter_m"].median()) if len(t) else math.nan,
            "median_speed_rel_m_s": float(t["speed_rel_m_s"].median()) if len(t) else math.nan,
            "median_flight_h": float(t["flight_time_s"].median() / 3600.0) if len(t) else math.nan,
            **{
                f"fraction_{o}": float((t["outcome"] == o).mean()) if len(t) else math.nan
                for o in OUTCOMES
            },
        }
    return pd.DataFrame(rows).T


def landing_latitude_histogram(table: pd.DataFrame, bin_deg: float = 10.0) -> pd.DataFrame:
    """Launch and landing latitude histograms, raw and per unit area.

    Per-area densities divide counts by the band's share of a sphere's area,
    (sin(lat_hi) - sin(lat_lo)) / 2, so a uniform areal rate gives a flat line.
    """
    if not 0 < bin_deg <= 90:
        raise ValueError(f"bin_deg must lie in (0, 90], got {bin_deg}")
    edges = np.arange(-90.0, 90.0 + 1e-9, bin_deg)
    landed = table["land_lat_deg"].dropna().to_numpy(float)
    launched = table["lat_deg"].to_numpy(float)
    n_land, _ = np.histogram(landed, edges)
    n_launch, _ = np.histogram(launched, edges)
    area = 0.5 * (np.sin(np.radians(edges[1:])) - np.sin(np.radians(edges[:-1])))
    return pd.DataFrame(
        {
            "lat_lo": edges[:-1],
            "lat_hi": edges[1:],
            "launched": n_launch,
            "landed": n_land,
            "launched_per_area": n_launch / max(len(launched), 1) / area,
            "landed_per_area": n_land / max(len(landed), 1) / area,
        }
    )


def mass_redeposition(
    table: pd.DataFrame, bands: tuple[float, ...] = (0.0, 20.0, 40.0, 60.0, 90.0)
) -> pd.DataFrame:
    """Mass launched from and landing in |latitude| bands, and the net per unit area.

    Parameters
    ----------
    table : DataFrame
        A population table.
    bands : tuple of float
        Edges of |latitude| bands [deg], increasing from 0 to 90.

    Returns
    -------
    DataFrame
        Per band: ``mass_launched_kg`` (of particles that landed again), ``mass_landed_kg``,
        ``net_kg`` (landed - launched: the redistribution), ``mass_not_returned_kg`` (launched
        from the band and escaped or still in orbit),
        ``area_fraction`` (of a sphere), ``net_per_area_kg`` (net / area_fraction).
        ``attrs["equatorward"]`` is True when the lowest band gains mass and the highest loses.
    """
    e = np.asarray(bands, dtype=float)
    if e[0] != 0.0 or e[-1] != 90.0 or np.any(np.diff(e) <= 0):
        raise ValueError(f"bands must increase from 0 to 90, got {bands}")
    m = table["mass_kg"].to_numpy(float)
    la = np.abs(table["lat_deg"].to_numpy(float))
    ll = np.abs(table["land_lat_deg"].to_numpy(float))
    landed = np.isfinite(ll)
    launched_m, _ = np.histogram(la[landed], e, weights=m[landed])
    lost_m, _ = np.histogram(la[~landed], e, weights=m[~landed])
    landed_m, _ = np.histogram(ll[landed], e, weights=m[landed])
    area = np.sin(np.radians(e[1:])) - np.sin(np.radians(e[:-1]))
    df = pd.DataFrame(
        {
            "abs_lat_lo": e[:-1],
            "abs_lat_hi": e[1:],
            "mass_launched_kg": launched_m,
            "mass_landed_kg": landed_m,
            "net_kg": landed_m - launched_m,
            "mass_not_returned_kg": lost_m,
            "area_fraction": area,
        }
    )
    df["net_per_area_kg"] = df["net_kg"] / df["area_fraction"]
    df.attrs["equatorward"] = bool(df["net_kg"].iloc[0] > 0 and df["net_kg"].iloc[-1] < 0)
    return df
