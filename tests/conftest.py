"""Shared fixtures: paths to the project's shared data (the real Bennu shape models)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (reproducible CI; a failure found once stays
# found). ``pytest --hypothesis-profile=explore`` draws fresh ones to hunt for new failures.
settings.register_profile("ci", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile("ci")

REPO = Path(__file__).resolve().parents[1]
SHARED_BENNU = Path(os.environ.get("EJECTA_SHARED_DATA", REPO.parent / "shared" / "data" / "bennu"))
V20_OBJ = SHARED_BENNU / "g_12580mm_spc_obj_0000n00000_v020_noComments.obj"
RADAR_OBJ = SHARED_BENNU / "bennu_radar_model_sbgat.obj"
PCK = SHARED_BENNU / "bennu_draft_v12.tpc"


@pytest.fixture(scope="session")
def v20_obj_path() -> Path:
    """The OSIRIS-REx SPC v20 Bennu shape (12,288 facets, km)."""
    if not V20_OBJ.is_file():
        pytest.skip(f"shared Bennu shape not found at {V20_OBJ}")
    return V20_OBJ


@pytest.fixture(scope="session")
def radar_obj_path() -> Path:
    """The pre-arrival radar shape of Bennu (2,692 facets, km)."""
    if not RADAR_OBJ.is_file():
        pytest.skip(f"shared Bennu radar shape not found at {RADAR_OBJ}")
    return RADAR_OBJ
