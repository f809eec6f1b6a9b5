"""Named launch-model presets: the concept paper's numbers and the published statistics.

``PRESETS["paper"]``
    The concept paper (section "Ejected particle characterization on Bennu"): ~26 launches
    per day (its obscuration-corrected rate), mean launch speed 9.5 cm/s, speeds 6-330 cm/s,
    sizes 1-10 cm. The paper gives no site, time-of-day, direction or size law; the choices
    below (area-uniform sites at any time of day, single-particle events, a 45 deg cone,
    dN/dD ~ D^-3) are this toolkit's and are stated as such. The speed law is a truncated power
    law on [0.06, 3.3] m/s whose index 3.709 gives exactly the 9.5 cm/s mean; its median is
    7.8 cm/s.

``PRESETS["literature"]``
    The published statistics (../shared/REFERENCES.md section 2):
    speeds 7 cm/s - 3.3 m/s (Pelgrift et al. 2020, doi 10.1029/2019EA000938; Lauretta et al.
    2019, doi 10.1126/science.aay3544); more than 80 % of events from mid-latitudes (Pelgrift
    2020; the 6 Jan 2019 event came from 57-75 deg S, Lauretta 2019); 12:44-19:00 local solar
    time (Pelgrift 2020: 12:44-18:52; Leonard et al. 2020: 16:30-19:00); multi-particle bursts
    (Hergenrother et al. 2020, doi 10.1029/2020JE006381; the largest ~200 particles, Lauretta
    2019); diameters 0.22-6.1 cm with median 0.74 cm (Chesley et al. 2020, doi
    10.1029/2019JE006363): a truncated power law dN/dD ~ D^-1.342 on that range has that median
    exactly. That is the *tracked* sample's distribution, taken here as the launched one (the
    launched population is surely richer in small particles, which observation misses).
    The burst law (Zipf, P(n) ~ n^-2 up to 200) and the event rate (7 per day, ~26 particles
    per day, the paper's rate) are this toolkit's assumptions.

    Calibration (this toolkit's, against Chesley et al. 2020). Chesley's 65 / 20 / 15 % split and
    ~6 h median lifetime describe the 313 particles *tracked* well enough for orbit fits, a sample
    that favours long-lived particles. With gravity (the fast polyhedral field) + spin + solar
    radiation pressure, no launch law gives 20 % multi-orbit particles among the *launched*
    ones (a sweep over speed laws, cone widths and sizes gave 0.4-3.3 %): orbiters are the
    particles launched at low elevation with inertial speeds of 17-19 cm/s, just under escape,
    whose periapsis the irregular field lifts off the surface after the first pass; SRP on
    these cm-sized particles (a few 1e-7 m/s^2, <1 % of gravity) changes the split by a few
    per cent only. What reproduces Chesley is the combination of (1) launch directions
    isotropic over the local hemisphere (cone 90 deg), (2) launch speeds concentrated at
    10-20 cm/s (log-normal, median 13 cm/s, sigma 0.35, truncated to the published
    0.07-3.3 m/s range) and (3) the selection of the tracked sample, modelled by
    ``ejecta.environment.population.default_observation``: detection in >= 36 consecutive
    5-min frames (3 h of track). Over 90 days (2,676 particles, seed 1) the launched population
    is 71 % re-impact / 2.4 % orbit / 27 % escape (median life 2.6 h); the tracked sample
    (111 particles) 68 / 21 / 12 % with an 8.2 h median lifetime: the split is within the
    sampling errors, the lifetime ~2 h longer than Chesley's ~6 h (a 2 h track gives 76 / 13 /
    11 % and 7.0 h: no single track length matches both). These figures are the same with the
    population default of the fast field's grid down to the surface (re-measured 2026-12-17).

    Tried and not adopted: a length-biased selection (a particle enters the sample with
    probability proportional to its longest track, >= 3 frames, as sparse imaging sequences
    would select) with the speed law re-fitted gives 67 / 18 / 14 % and a 7.3 h median
    (median 13 cm/s, sigma 0.25); across the fits tried, more orbiters always came with a longer
    median (12 cm/s, sigma 0.15: 83 / 11 / 6 %, 5.9 h). The ~6 h lifetime is not reproduced
    together with the split by gravity + spin + SRP and these selections: the gap is open.
"""

from __future__ import annotations

from ejecta.environment.config import LaunchModel
from ejecta.environment.distributions import Bands, Fixed, LogNormal, PowerLaw, Uniform

__all__ = ["PRESETS", "get_preset"]

_PAPER = LaunchModel(
    name="paper",
    event_rate_per_day=26.0,
    burst_size=Fixed(value=1.0),
    latitude_deg=Bands(edges=[(-90.0, 90.0)], area_weighted=True),
    local_solar_time_h=None,
    speed_m_s=PowerLaw(low=0.06, high=3.3, index=3.709),
    cone_half_angle_deg=45.0,
    cone_law="uniform",
    diameter_m=PowerLaw(low=0.01, high=0.10, index=3.0),
    particle_density_kg_m3=2000.0,
    description=(
        "Concept paper: ~26 launches/day, mean launch speed 9.5 cm/s, speeds 6-330 cm/s, "
        "sizes 1-10 cm; site, time, direction and size laws are toolkit assumptions."
    ),
    sources="concept paper, section 'Ejected particle characterization on Bennu'",
)

_LITERATURE = LaunchModel(
    name="literature",
    event_rate_per_day=7.0,
    # floor(x), x ~ x^-2 on [1, 201): P(n) close to Zipf n^-2, n <= 200, mean ~3.7 particles
    burst_size=PowerLaw(low=1.0, high=201.0, index=2.0),
    latitude_deg=Bands(
        edges=[(-75.0, -30.0), (30.0, 75.0), (-30.0, 30.0), (-90.0, -75.0), (75.0, 90.0)],
        weights=[0.42, 0.42, 0.12, 0.02, 0.02],
        area_weighted=True,
    ),
    local_solar_time_h=Uniform(low=12.0 + 44.0 / 60.0, high=19.0),
    # calibrated against Chesley et al. 2020's tracked sample (module docstring)
    speed_m_s=LogNormal(median=0.13, sigma=0.35, low=0.07, high=3.3),
    cone_half_angle_deg=90.0,
    cone_law="uniform",
    diameter_m=PowerLaw(low=0.0022, high=0.061, index=1.342),
    particle_density_kg_m3=2000.0,
    description=(
        "Published statistics: speeds 0.07-3.3 m/s, >80% mid-latitude events, 12:44-19:00 LST, "
        "bursts, diameters 0.22-6.1 cm (median 0.74 cm)."
    ),
    sources=(
        "Lauretta et al. 2019; Chesley et al. 2020; Pelgrift et al. 2020; Leonard et al. 2020; "
        "Hergenrother et al. 2020"
    ),
)

#: The named presets; ``run_population`` records the preset's name with every result.
PRESETS: dict[str, LaunchModel] = {"paper": _PAPER, "literature": _LITERATURE}


def get_preset(name: str) -> LaunchModel:
    """Return a copy of a preset by name.

    Raises
    ------
    KeyError
        If ``name`` is not one of ``PRESETS``.
    """
    if name not in PRESETS:
        raise KeyError(f"unknown preset {name!r}; choose one of {sorted(PRESETS)}")
    return PRESETS[name].model_copy(deep=True)
