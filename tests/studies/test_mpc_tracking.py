"""studies/mpc_tracking runs end to end on a tiny budget; the package's MPC weights are its page's choice."""

import json

import pytest
from script_runs import ROOT, page, run_main

from puma_gym.baselines.mpc import MpcWeights
from studies.mpc_tracking.report import chosen


@pytest.mark.heavy  # a script run end to end, seconds
def test_mpc_tracking(tmp_path):
    run_main("studies.mpc_tracking", "--validation", "1", "--test", "1", "--grid-values", "1", "--jobs", "1",
               "--policies", "osc", "--out", str(tmp_path))  # fmt: skip
    text = page(tmp_path, "mpc_tracking")
    assert "(chosen)" in text and "| osc | friction | 1 |" in text


def test_the_default_weights_are_the_ones_chosen_on_validation_references():
    records = json.loads((ROOT / "docs" / "results" / "mpc_tracking.json").read_text())["records"]
    best = chosen(records)
    assert (best["position"], best["velocity"]) == (MpcWeights().position, MpcWeights().velocity)
