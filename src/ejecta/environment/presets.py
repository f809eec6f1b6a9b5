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
    2019). Diameters: Chesley et al. 2020 (doi 10.1029/2019JE006363) give 0.22-6.1 cm with
    median 0.74 cm for the particles they *tracked*; the launched population is richer in
    small particles, which the camera misses, so the launch law here is dN/dD ~ D^-2 on
    1 mm - 6.1 cm (launched median 2 mm) and the camera's detection limit does the rest: the
    tracked sample comes out at median 0.60-0.79 cm, smallest 0.16-0.22 cm (four seeds below).
    The burst law (Zipf, P(n) ~ n^-2 up to 200) and the event rate (7 per day, ~26 particles
    per day, the paper's rate) are this toolkit's assumptions.

    Physics (:func:`ejecta.environment.population.default_dynamics`): gravity (the fast
    polyhedral field), spin, solar radiation pressure with Bennu's shadow, and the pressure of
    Bennu's thermal emission (McMahon et al. 2020, doi 10.1029/2019JE006229; a zero-thermal-
    inertia Lambertian sphere, :mod:`ejecta.core.thermal_emission`). Which of it matters
    (180 days, seeds 1 and 2, same launches and selection; full physics 66.5 / 20.1 / 13.5 %,
    6.3 h): without SRP the tracked sample is 81 / 11.5 / 7.6 % (launched escape 19 % instead
    of 29 %); without the thermal emission, or without it and the shadow, 67.5 / 18.6 /
    13.9 %, 6.0-6.3 h, within the seed-to-seed scatter. SRP does the work; the thermal term
    (at most as strong as the direct sunlight, over the day side, falling as (R/r)^2 and
    roughly radial) does not change the classes here.

    Calibration against Chesley et al. 2020 (65 % suborbital / 20 % more than one orbit / 15 %
    escape, ~6 h median lifetime, longest 6 days, diameters median 0.74 cm). Those numbers
    describe the 313 particles *tracked* well enough for orbit fits, a sample that favours
    long-lived particles: no launch law gives 20 % multi-orbit particles among the *launched*
    ones (gravity + spin + SRP + thermal give 2-3 % over every speed law, cone and size law
    tried). Orbiters are particles launched at low elevation with inertial speeds of 17-19
    cm/s, just under escape, whose periapsis SRP lifts off the surface while they are far out.
    The selection is the observation model of
    :func:`ejecta.environment.population.default_observation`, calibrated: the mothership on a
    1.4 km orbit (OSIRIS-REx observed particles from its ~1-2 km orbital phases), a camera that
    sees 1.5 mm at 1 km (the smallest tracked particles, 2.2 mm, were seen from 1-2 km), imaging
    in 2 h monitoring windows every 12 h (OSIRIS-REx imaged particles in intermittent
    campaigns, Hergenrother et al. 2020), and a particle counting as tracked after 45 min
    (9 frames at the 5 min cadence) of continuous track inside one window. Launch speeds
    log-normal, median 13 cm/s, sigma 0.35, cut to 0.07-3.3 m/s; directions isotropic over the
    local hemisphere (cone 90 deg). The fit used seeds 1-2 over speed medians of 12-14 cm/s
    (sigma 0.25-0.5), launched size laws D^-2 to D^-3, particle densities 1190-2000 kg/m^3,
    orbit radii of 1.0-1.75 km, windows of 1-4 h every 6-24 h and tracks of 30 min-3 h;
    seeds 3-4 were held out.

    Result, 180 days, seeds 1-4 (``ejecta environment run --preset literature --days 180
    --seed S``; 5,800-7,300 launched and 175-209 tracked per seed, ~1.1 tracked per day):
    launched 69 / 2.7 / 29 % (median life 2.5 h); tracked 66.7 / 18.4 / 14.9 % (seed to seed:
    orbit 14.4-20.6 %, escape 12.6-16.3 %), median lifetime 6.0 h pooled (5.8-6.3 h), median
    diameter 0.69 cm (0.60-0.79). Against Chesley's sampling errors (n = 313: +-2.7 / 2.3 /
    2.0 %) every fraction is within 1 sigma; a 313-particle sample of our tracked population has
    a median lifetime of 6.0 +- 0.4 h. What does not match: 2-7 % of the tracked particles
    outlive Chesley's longest (6 days; some still orbit at the 7-day horizon). The previous
    calibrations gave 68 / 21 / 12 % with 8.2 h (3 h of continuous track from 1.75 km,
    the tracked-size law launched) and 69 / 16 / 14.5 % with 6.8 h (3 h windows every 12 h,
    1 h tracks, 1.75 km): from 1.75 km the camera keeps escaping particles in view for hours,
    and more orbiters came with a longer median; the closer orbit breaks that coupling.
    Still open: thermal inertia (afternoon-shifted, rotating emission), non-spherical
    particles, and Chesley's exact definition of an escaping particle's lifetime (here: time
    to 10 Brillouin radii).
"""

from __future__ import annotations

from ejecta.config import UnknownNameError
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
    # launched sizes; the camera turns them into Chesley's tracked 0.22-6.1 cm, median 0.74 cm
    diameter_m=PowerLaw(low=0.001, high=0.061, index=2.0),
    particle_density_kg_m3=2000.0,
    description=(
        "Published statistics: speeds 0.07-3.3 m/s, >80% mid-latitude events, 12:44-19:00 LST, "
        "bursts; launched diameters 0.1-6.1 cm (D^-2) so that the tracked sample has Chesley's "
        "0.22-6.1 cm, median ~0.74 cm."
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
        raise UnknownNameError(f"unknown preset {name!r}; choose one of {sorted(PRESETS)}")
    return PRESETS[name].model_copy(deep=True)
