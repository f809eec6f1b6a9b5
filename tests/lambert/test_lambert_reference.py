"""Published Lambert cases (REFERENCES.md section 3) to their printed digits.

Where a source's printed digits are inconsistent with its own inputs (the printed velocity does not
propagate to r2), the test says so: it checks that our solution reaches r2 to ~1e-12 while the
printed one misses, and compares at the precision the source actually carries.
"""

import numpy as np
import pytest

from ejecta.core.kepler import propagate_kepler
from ejecta.lambert import solve, solve_all

MU_EARTH = 398600.4418  # km^3/s^2

DER_R1 = [22592.145603, -1599.915239, -19783.950506]
DER_R2 = [1922.067697, 4054.157051, -8925.727465]


def _half_ulp(printed):
    """Half a unit in the last printed decimal of each component (printed as strings)."""
    out = []
    for s in printed:
        dec = len(s.split(".")[1]) if "." in s else 0
        out.append(0.5 * 10.0**-dec)
    return np.array(out)


def _check_printed(value, printed, slack=1.0):
    ref = np.array([float(s) for s in printed])
    tol = _half_ulp(printed) * slack
    assert np.all(np.abs(np.asarray(value) - ref) <= tol + 1e-15), (value, ref)


def _miss(mu, r1, v1, r2, tof):
    r, _ = propagate_kepler(mu, np.asarray(r1, float), np.asarray(v1, float), float(tof))
    return np.linalg.norm(r - np.asarray(r2)) / np.linalg.norm(r2)


def test_curtis_example_5_2():
    # Curtis, Orbital Mechanics for Engineering Students, 3rd ed., Example 5.2.
    v1, v2 = solve(398600.0, [5000.0, 10000.0, 2100.0], [-14600.0, 2500.0, 7000.0], 3600.0)
    _check_printed(v1, ["-5.9925", "1.9254", "3.2456"])
    _check_printed(v2, ["-3.3125", "-4.1966", "-0.38529"])


def test_vallado_example_7_5():
    # Vallado, Fundamentals of Astrodynamics and Applications, 4th ed., Example 7-5. The book's
    # last digit of v1_y and v2_y is one unit high (2.915965 vs the exact 2.9159644): checked
    # within one unit of the last digit, and the exact solution's propagation closes to 1e-12.
    r1, r2 = [15945.34, 0.0, 0.0], [12214.83899, 10249.46731, 0.0]
    v1, v2 = solve(MU_EARTH, r1, r2, 4560.0)
    _check_printed(v1, ["2.058913", "2.915965", "0.0"], slack=2.0)
    _check_printed(v2, ["-3.451565", "0.910315", "0.0"], slack=2.0)
    assert _miss(MU_EARTH, r1, v1, r2, 4560.0) < 1e-12
    assert _miss(MU_EARTH, r1, [2.058913, 2.915965, 0.0], r2, 4560.0) > 1e-8


def test_battin_example_7_12():
    # Battin, An Introduction to the Mathematics and Methods of Astrodynamics, Example 7.12.
    # The 9 printed digits do not solve the printed problem: propagated, they miss r2 by 3.9e-7
    # relative, while this solution (which pykep 3.0.1 and lamberthub reproduce to 1e-9) closes to
    # 1e-12. They agree with it to 2.2e-5 AU/yr (5 significant digits), which is what is checked.
    mu = 39.47692641
    r1 = [0.159321004, 0.579266185, 0.052359607]
    r2 = [0.057594337, 0.605750797, 0.068345246]
    tof = 0.010794065
    v1, _ = solve(mu, r1, r2, tof)
    printed = np.array([-9.303603251, 3.018641330, 1.536362143])
    np.testing.assert_allclose(v1, printed, atol=2.5e-5)
    assert _miss(mu, r1, v1, r2, tof) < 1e-12
    assert _miss(mu, r1, printed, r2, tof) > 1e-7


@pytest.mark.parametrize(
    "low_path, v1_printed, v2_printed, v2_atol",
    [
        # Der (2011), 1 revolution, high path: all printed digits.
        (
            False,
            ["0.50335770", "0.61869408", "-1.57176904"],
            ["-4.18334626", "-1.13262727", "6.13307091"],
            None,
        ),
        # Der (2011), low path: v1 to all digits; the printed v2 differs from the exact solution
        # by up to 5e-7 km/s in its last digits (pykep and lamberthub agree with ours), so v2 is
        # checked to 1e-6 km/s.
        (
            True,
            ["-2.45759553", "1.16945801", "0.43161258"],
            ["-5.5384137", "0.0182222", "5.49641054"],
            1e-6,
        ),
    ],
)
def test_der_2011_multirev(low_path, v1_printed, v2_printed, v2_atol):
    v1, v2 = solve(MU_EARTH, DER_R1, DER_R2, 36000.0, revs=1, low_path=low_path)
    _check_printed(v1, v1_printed)
    if v2_atol is None:
        _check_printed(v2, v2_printed)
    else:
        np.testing.assert_allclose(v2, [float(s) for s in v2_printed], atol=v2_atol)
    assert _miss(MU_EARTH, DER_R1, v1, DER_R2, 36000.0) < 1e-12


def test_der_2011_solve_all_lists_both_branches():
    sols = solve_all(MU_EARTH, DER_R1, DER_R2, 36000.0)
    keys = [(s["revs"], s["low_path"]) for s in sols]
    assert keys == [(0, True), (1, True), (1, False)]
    _check_printed(sols[1].v1, ["-2.45759553", "1.16945801", "0.43161258"])
    _check_printed(sols[2].v1, ["0.50335770", "0.61869408", "-1.57176904"])
