"""Contact pressure on the rock and the crush test (issue 14).

Model: Hertzian contact of two elastic spheres (Hertz 1882; Johnson, *Contact Mechanics*,
Cambridge University Press 1985, section 4.2): the link's padded surface, of radius of curvature
the link (capsule) radius ``w / 2``, pressed on the rock, of radius of curvature its
volume-equivalent radius ``D / 2``, by the normal force ``F``. With the effective radius
``R* = (2/w + 2/D)^-1`` and modulus ``1/E* = (1 - nu_p^2)/E_p + (1 - nu_r^2)/E_r`` the contact
radius is ``a = (3 F R* / (4 E*))^(1/3)`` and the peak (centre) pressure
``p0 = 3 F / (2 pi a^2) = (6 F E*^2 / (pi^3 R*^2))^(1/3)``. The sphere-on-sphere model is
conservative for the sphere-on-cylinder contact of a capsule link (it gives the smaller area).
An irregular rock's edges are sharper than its equivalent sphere: not modelled (stated).

The rock counts as **crushed** when ``p0`` exceeds its strength. Default strength 0.44 MPa: the
lower tensile strength of Bennu's weaker (low thermal inertia, more porous) boulder type,
Rozitis et al. 2020, Sci. Adv. 6, eabc3699 (0.44-1.7 MPa over the two types); Ballouz et al.
2020, Nature 587, 205 likewise find weak boulder material from impact craters. Comparing the
peak pressure with the *tensile* strength is conservative (the largest tensile stress under a
Hertzian contact, at its edge, is ``(1 - 2 nu) p0 / 3``).

The force used is the largest single-contact normal force on the rock, sampled every control
period and averaged over :data:`FORCE_WINDOW_S` (the load the rock bears over 20 ms, ~10 contact
time constants: impact transients shorter than that are filtered). The same average of the
total normal force is the reported ``peak_contact_force_n``.

The same pad and Hertz contact set MuJoCo's contact stiffness:
:func:`ejecta.grappler.model.contact_timeconst` matches the soft contact's time to peak
compression to half the Hertzian impact duration (:func:`hertz_impact`) at the link's arrival
speed.

Convergence (``tests/grappler/test_grappler_convergence.py``, ``benchmarks/bench_grappler.py
--convergence 100 --halvings 40``, the default contact model ``"rigid_pad"``): a single
trajectory's peak force is not a converged quantity - halving the step moves it by a median
79 % over 100 paper contacts (14 % of the cases within 10 %), and a 10 um nudge of the rock's
initial offset by a median 44 %: which link squeezes the rock against a locked one, and when, is
chaotic. Over the population the peaks show no trend with the step: paired median ratios 0.86
[0.62, 1.02] for h/2 against h (100 contacts); on 40 contacts 1.05 [0.82, 1.22], 0.76 [0.54,
0.85] and 1.28 [0.91, 1.57] per halving to h/8 (means 531, 425, 375, 399 mN). Sampling is not
the cause: the force averaged over each period's substeps instead of its last one moves alike.
The peak pressure, which the crush test uses (~ F^(1/3)), moves by a median 16 % per case and
converges over the population: paired median ratios 0.94 [0.90, 0.99] (100 contacts), then
0.97, 0.94 and 0.99 (40 contacts) per halving.
"""

from __future__ import annotations

import math

import numpy as np

#: Averaging window of the contact force before the crush test and the reported peaks [s].
FORCE_WINDOW_S = 0.02


def effective_modulus(e_pad: float, nu_pad: float, e_rock: float, nu_rock: float) -> float:
    """Hertz contact modulus E* [Pa] of pad and rock (Young's moduli [Pa], Poisson ratios)."""
    return 1.0 / ((1.0 - nu_pad**2) / e_pad + (1.0 - nu_rock**2) / e_rock)


def hertz_peak_pressure(
    force_n: np.ndarray | float, r_link_m: float, r_rock_m: float, e_star_pa: float
) -> np.ndarray:
    """Peak Hertzian contact pressure p0 [Pa] for normal force(s) ``force_n`` [N].

    Parameters
    ----------
    force_n : array_like
        Normal contact force [N] (>= 0).
    r_link_m, r_rock_m : float
        Radii of curvature of the link surface and of the rock [m].
    e_star_pa : float
        Contact modulus E* [Pa] (:func:`effective_modulus`).
    """
    f = np.maximum(np.asarray(force_n, float), 0.0)
    r_star = 1.0 / (1.0 / r_link_m + 1.0 / r_rock_m)
    return (6.0 * f * e_star_pa**2 / (math.pi**3 * r_star**2)) ** (1.0 / 3.0)


def hertz_contact_area(
    force_n: np.ndarray | float, r_link_m: float, r_rock_m: float, e_star_pa: float
) -> np.ndarray:
    """Hertzian contact area pi a^2 [m^2]."""
    f = np.maximum(np.asarray(force_n, float), 0.0)
    r_star = 1.0 / (1.0 / r_link_m + 1.0 / r_rock_m)
    a = (3.0 * f * r_star / (4.0 * e_star_pa)) ** (1.0 / 3.0)
    return math.pi * a**2


def hertz_impact(
    mass_kg: float, r_link_m: float, r_rock_m: float, e_star_pa: float, speed_m_s: float
) -> tuple[float, float]:
    """Duration [s] and largest compression [m] of a Hertzian impact.

    A body of mass ``mass_kg`` meets a rigidly held surface at the normal speed ``speed_m_s``
    (Johnson 1985, section 11.4): the compression peaks at ``d = (15 m v^2 / (16 E* R*^0.5))
    ^(2/5)`` after half of the contact duration ``t = 2.87 (m^2 / (R* E*^2 v))^(1/5)``.

    Parameters
    ----------
    mass_kg : float
        Mass of the impacting body [kg] (the rock: a held link is rigid with the bus, whose mass
        is much larger).
    r_link_m, r_rock_m : float
        Radii of curvature of the link surface and of the rock [m].
    e_star_pa : float
        Contact modulus E* [Pa] (:func:`effective_modulus`).
    speed_m_s : float
        Normal approach speed [m/s] (> 0).
    """
    if not speed_m_s > 0.0:
        raise ValueError(f"speed_m_s must be positive, got {speed_m_s}")
    r_star = 1.0 / (1.0 / r_link_m + 1.0 / r_rock_m)
    duration = 2.87 * (mass_kg**2 / (r_star * e_star_pa**2 * speed_m_s)) ** 0.2
    squeeze = (15.0 * mass_kg * speed_m_s**2 / (16.0 * e_star_pa * math.sqrt(r_star))) ** 0.4
    return duration, squeeze


def windowed_peak(t: np.ndarray, values: np.ndarray, window_s: float = FORCE_WINDOW_S) -> float:
    """Largest moving average of ``values`` over ``window_s`` (samples at times ``t``)."""
    v = np.asarray(values, float)
    if v.size == 0:
        return 0.0
    if v.size < 2:
        return float(v.max())
    dt = float(np.median(np.diff(t)))
    n = max(1, int(round(window_s / dt)))
    if n >= v.size:
        return float(v.mean())
    c = np.concatenate([[0.0], np.cumsum(v)])
    return float(np.max((c[n:] - c[:-n]) / n))
