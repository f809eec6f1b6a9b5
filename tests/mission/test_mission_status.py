"""The mission's named strings are drop-in StrEnums: same values, same comparisons, same JSON."""

import json

import pandas as pd

from ejecta.mission import FAILURE_REASONS, CampaignStatus, FailureReason, PhaseStatus


def test_failure_reasons_are_the_enum_values_in_order():
    assert FAILURE_REASONS == tuple(r.value for r in FailureReason)
    assert FailureReason.DV_EXCEEDED == "dv exceeded"
    assert FailureReason("capture failed") is FailureReason.CAPTURE_FAILED


def test_statuses_compare_format_and_serialise_as_their_strings():
    assert {s.value for s in PhaseStatus} == {
        "ok", "late", "landed", "infeasible", "dv", "crashed", "propellant",
    }  # fmt: skip
    assert {s.value for s in CampaignStatus} == {
        "running", "complete", "partial", "interrupted", "failed",
    }  # fmt: skip
    assert f"return transfer {PhaseStatus.CRASHED}" == "return transfer crashed"
    assert json.loads(json.dumps({"status": CampaignStatus.PARTIAL})) == {"status": "partial"}
    col = pd.Series([str(FailureReason.NOT_DETECTED), ""])
    assert (col == FailureReason.NOT_DETECTED).tolist() == [True, False]
