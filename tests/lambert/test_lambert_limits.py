"""Revolution cap and the inside-the-body warning (issue 18)."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.constants import BENNU
from ejecta.lambert import (
    DEFAULT_MAX_REVS,
    LambertRevolutionCapWarning,
    max_revolutions,
    solve_all,
)

R1 = np.array([800.0, 0.0, 0.0])
R2 = np.array([0.0, 900.0, 0.0])


def test_default_cap_bounds_the_enumeration_and_warns():
    tof = 1e12  # ~1.8e7 revolutions exist about Bennu
    assert max_revolutions(BENNU.gm, R1, R2, tof) > 1000 * DEFAULT_MAX_REVS
    with pytest.warns(LambertRevolutionCapWarning, match="revolution counts exist"):
        sols = solve_all(BENNU.gm, R1, R2, tof)
    assert max(s.revs for s in sols) == DEFAULT_MAX_REVS
    assert len(sols) == 2 * DEFAULT_MAX_REVS + 1


def test_explicit_max_revs_overrides_the_cap_without_warning(recwarn):
    sols = solve_all(BENNU.gm, R1, R2, 1e12, max_revs=DEFAULT_MAX_REVS + 5)
    assert max(s.revs for s in sols) == DEFAULT_MAX_REVS + 5
    assert not [w for w in recwarn if issubclass(w.category, LambertRevolutionCapWarning)]


def test_few_revolutions_are_all_listed_without_warning(recwarn):
    tof = 20 * 3600.0
    n = max_revolutions(BENNU.gm, R1, R2, tof)
    assert n < DEFAULT_MAX_REVS
    assert max(s.revs for s in solve_all(BENNU.gm, R1, R2, tof)) == n
    assert not [w for w in recwarn if issubclass(w.category, LambertRevolutionCapWarning)]


def test_cli_warns_when_an_arc_passes_inside_the_body():
    res = CliRunner().invoke(app, ["lambert", "800,0,0", "0,900,0", "1e12"])
    assert res.exit_code == 0, res.output
    assert "revolution counts exist" in res.output
    assert "pass inside bennu" in res.output
    assert res.output.count("\n") < 2 * DEFAULT_MAX_REVS + 20  # bounded output


def test_cli_is_quiet_for_an_arc_that_stays_outside():
    # A quarter turn between two 800-900 m radii in ~ a quarter period stays well outside.
    res = CliRunner().invoke(app, ["lambert", "800,0,0", "0,900,0", "5000"])
    assert res.exit_code == 0, res.output
    assert "warning" not in res.output
