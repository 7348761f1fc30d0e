"""Closed-loop regression: each design's metrics against the baselines made by designs/make_baselines.py.

A run fails when any stored metric (smaller is better for all of them) is more than 2 % worse than
its baseline.  Improvements pass; rerun the script to move the baseline after a deliberate change.
"""

import json
from pathlib import Path

import pytest

from hasctl.evaluation import evaluate
from hasctl.parameters import named

DATA = json.loads((Path(__file__).with_name("baselines.json")).read_text())


@pytest.mark.parametrize("run", DATA["runs"], ids=lambda r: f"{r['design']}-{r['params']}-{r['scenario']}")
def test_design_no_more_than_two_percent_worse(run):
    got = evaluate(run["design"], named(run["params"]), run["scenario"])["metrics"]
    worse = {k: (got[k], v) for k, v in run["metrics"].items() if got[k] > v * (1 + DATA["tolerance"]) + 1e-12}
    assert not worse, f"{run['design']} on {run['params']}/{run['scenario']} got worse (now, baseline): {worse}"


def test_baselines_name_their_script():
    assert DATA["generated_by"] == "designs/make_baselines.py"
    assert (Path(__file__).parents[2] / DATA["generated_by"]).exists()
