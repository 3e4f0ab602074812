"""studies/robustness_sweep runs end to end on a tiny budget (its figures are not tested)."""

import json

import pytest
from script_runs import page, run_main

from benchmarks import pages

pytestmark = pytest.mark.heavy  # scripts run end to end, seconds each


def test_robustness_sweep_study(tmp_path):
    config = tmp_path / "small.json"
    config.write_text(
        '{"tasks": ["PumaReach-v0"], "policies": ["joint_pd"], "seeds": [0], "grid": {"payload": [0, 1]}}'
    )
    args = [
        "--config",
        str(config),
        "--store",
        str(tmp_path / "store" / "s.sqlite"),
        "--workers",
        "1",
        "--out",
        str(tmp_path),
    ]
    run_main("studies.robustness_sweep", *args)
    text = page(tmp_path, "sweep")
    assert "| PumaReach-v0 | 20 mrad | joint_pd |" in text and "| joint_pd | " in text
    assert (tmp_path / "sweep_PumaReach-v0.png").is_file()
    # The page is its records' render (page() checked it): 2 cells, payload 0 and 1 kg, each with its error.
    cells = pages.read_document(tmp_path / "sweep.md")["records"]["cells"]
    assert sorted(json.dumps(c["condition"]) for c in cells) == ['{"payload": 1}', "{}"]
    assert all(c["status"] == "done" and c["rms_error"] > 0 for c in cells)
