"""Closed-loop regression: each design's metrics against the baselines made by tools/make_baselines.py.

A run fails when any stored metric (smaller is better for all of them) moves by more than the
tolerance (2 %) from its baseline, either way: worse is a regression; suddenly much better is as
suspicious (a road that no longer reaches the plant makes every design look good).  After a deliberate
change, rerun ``python tools/make_baselines.py`` to move the baselines (and commit the JSON).
The road itself is checked separately: the passive car's RMS on the ISO road agrees with the
spectral (Lyapunov) RMS of its linear model, and a flat road gives no motion.
"""

import json
from pathlib import Path

import pytest

from hasctl import registry
from hasctl.linear.spectral import spectral_rms
from hasctl.model.parameters import named, upgraded
from hasctl.model.roads import flat
from hasctl.studies.evaluate import evaluate

DATA = json.loads((Path(__file__).with_name("baselines.json")).read_text())
TOL = DATA["tolerance"]
RERUN = ("if the change is deliberate, rerun `python tools/make_baselines.py` and commit "
         "tests/regression/baselines.json")
#: designs whose runs take more than a few seconds (an optimisation per move): in the slow set
SLOW = ("mpc", "mpc-preview", "nmpc", "nmpc-preview", "nmpc-scheduled")


def _runs() -> list:
    return [pytest.param(r, marks=(pytest.mark.slow,) if r["design"] in SLOW else (),
                         id=f"{r['design']}-{r['params']}-{r['scenario']}") for r in DATA["runs"]]


@pytest.mark.parametrize("run", _runs())
def test_design_within_two_percent_of_its_baseline(run):
    got = evaluate(registry.design(run["design"], named(run["params"])), run["scenario"]).metrics
    base = run["metrics"]
    worse = {k: (got[k], v) for k, v in base.items() if got[k] > v * (1 + TOL) + 1e-12}
    better = {k: (got[k], v) for k, v in base.items() if got[k] < v * (1 - TOL) - 1e-12}
    where = f"{run['design']} on {run['params']}/{run['scenario']}"
    assert not worse, f"{where} got more than {TOL:.0%} worse (now, baseline): {worse}; {RERUN}"
    assert not better, (f"{where} got more than {TOL:.0%} better (now, baseline): {better}; a sudden "
                        f"improvement usually means the road stopped reaching the plant (see "
                        f"test_the_road_reaches_the_plant); {RERUN}")


def test_the_road_reaches_the_plant():
    """The passive car on the baselines' ISO road (10 s of class C at 60 km/h) has the RMS body
    acceleration and travel of its linear model's spectral RMS (to the 10 s road's statistical spread),
    the active designs feel the same road, and a flat road gives no motion at all."""
    p = upgraded()
    passive = registry.design("passive", p)
    lin = spectral_rms(passive.build_plant().linearize(), road_class="C", speed=60 / 3.6,
                       outputs=["body_acc", "susp_travel"])
    ev = evaluate(registry.design("lqr", p), "iso-c-60-short")
    assert ev.passive["body_acc_rms"] == pytest.approx(lin["body_acc"], rel=0.10)
    assert ev.passive["susp_travel_rms"] == pytest.approx(lin["susp_travel"], rel=0.10)
    assert ev.metrics["body_acc_rms"] > 0.1 * lin["body_acc"]
    assert ev.metrics["susp_travel_rms"] > 0.1 * lin["susp_travel"]
    alone = evaluate(passive, "iso-c-60-short").metrics
    assert alone["body_acc_rms"] == pytest.approx(lin["body_acc"], rel=0.10)
    still = evaluate(registry.design("lqr", p), flat(speed=60 / 3.6, duration=2.0))
    for m in (still.metrics, still.passive):
        assert max(m["body_acc_rms"], m["susp_travel_dyn"], m["tyre_load_rms_rel"]) < 1e-12, m


def test_baselines_name_their_script():
    assert DATA["generated_by"] == "tools/make_baselines.py"
    assert (Path(__file__).parents[2] / DATA["generated_by"]).exists()
