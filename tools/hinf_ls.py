"""Choose the catalogue's hinf-ls weights: python tools/hinf_ls.py [--params SET] [--out FILE] [--candidates N]

A few minutes for the 60 candidates on one idle core (most are rejected before the grid); writes ``hasctl/data/hinf_ls.json`` (``--out``
elsewhere; ``--candidates N`` screens only the first N, for a quick look: nothing is written unless a
candidate is feasible).  ``--params`` is the named set to choose them for (default ``upgraded``); the file
holds one choice, and the catalogue gives it to the set(s) listed under ``"sets"``.

Grid over the inner LQR's Bryson limits (travel, tyre load) and the outer loop's weights on the
accelerometer (gain k_acc, band-pass f_low..f_high) and the travel (k_travel); each candidate is a
:func:`hasctl.synthesis.hinf_ls` design, checked in order of cost:

1. robust margin: eps >= 0.25;
2. whether the outer loop acts, recorded: the achieved loop ``Gs Ks`` crosses 1 (``crossover_hz``) within
   the accelerometer weight's band widened by an octave each side, and within an octave of where the shaped
   plant ``Gs`` crosses 1 (:func:`hasctl.synthesis.hinfls.outer_loop_acts`: the shaping puts the crossover,
   ncfsyn keeps it); a loop whose gain stays below 1 is only a small correction to the inner LQR.  An acting
   loop is preferred, not required: on this car none holds the limits (below);
3. robust on the car: on each perturbed car of :data:`hasctl.studies.robustness.ROBUSTNESS_CASES` (sprung
   mass +-30 %, bulk modulus / 2), with the nominal controller, on a 30 s ISO 8608 class C road at 60 km/h
   (seed 11): finite, no travel stop, better comfort than the equally perturbed passive car, and dynamic
   travel and tyre load within 0.98 x the limits against it.  The spread (how far a ratio moves from its
   nominal) is recorded beside the catalogue ``lqr``'s on the same cars (``lqr_spread`` in the JSON): an
   outer loop that acts lets the travel ratio move more with the sprung mass than the LQR's does, so a
   bound on the spread would leave only loops that do nothing;
4. every road: on the acceptance grid the LQ designs are chosen on (
   :data:`hasctl.studies.grid.SELECTION_GRID`: ISO 8608 A-D at 30, 60, 100 km/h and the bump, road seeds 1..12), travel and tyre
   load within 0.98 x the limits in every cell (:func:`hasctl.studies.selection.select_on_grid`'s rule).

The feasible candidate with an acting outer loop and the lowest grid comfort (mean body-acceleration ratio
over the ISO cells) is chosen, or, when no acting loop is feasible, the feasible one with the lowest grid
comfort.  Why no acting loop is: the inner closed loop from the outer command to the body acceleration is
flat (about 10 in scaled units) from 2 Hz to 20 Hz but for a zero at the wheel-hop frequency (9 Hz on this
car: the invariant point, where no force between body and wheel changes the body's acceleration), so a
loop with gain above 1 in the body band crosses over at 4-9 Hz, near that zero, and the sensitivity it
must then give back (Bode's integral) lands between crossover and wheel hop: the tyre load rises far
beyond the limit and the body acceleration gains little or gets worse (each candidate's class C ratios are
in the JSON;
``tests/test_hinfls.py`` keeps one such loop and the zero).  Prints every candidate; the catalogue's ``hinf-ls`` reads the choice.
"""

import argparse
import datetime
import itertools
import json
import subprocess
import time
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", category=RuntimeWarning)

import numpy as np  # noqa: E402

import hasctl  # noqa: E402
from hasctl import evaluate  # noqa: E402
from hasctl.model.parameters import SETS, named  # noqa: E402
from hasctl.studies.evaluate import passive_run  # noqa: E402
from hasctl.studies.grid import GRID_LIMITS, SELECTION_GRID, evaluate_grid  # noqa: E402
from hasctl.studies.robustness import ROBUSTNESS_CASES, perturbed  # noqa: E402
from hasctl.studies.selection import _grid_ratios, _violation  # noqa: E402
from hasctl.synthesis.hinfls import HinfLSSettings, outer_loop_acts  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "hasctl" / "data" / "hinf_ls.json"
GRID = {"susp_travel": (0.01, 0.0178, 0.0316), "tyre_force_dyn": (3162.0,),
        "k_acc": (0.05, 0.1, 0.2, 0.5, 1.0), "band": ((2.0, 5.0), (1.0, 3.0)), "k_travel": (0.0, 1e-2)}
F_TRAVEL = 0.3
EPS_MIN = 0.25
MARGIN = 0.98
KEYS = ("body_acc_rms", "susp_travel_rms", "susp_travel_dyn", "tyre_load_rms_rel")
ROBUST_KEYS = ("body_acc_rms", "susp_travel_dyn", "tyre_load_rms_rel")


def _robust(design, road, cars, passives) -> tuple[float, dict, bool]:
    """On the perturbed cars: the largest relative move of a robustness ratio from its nominal, the nominal
    ratios, and whether every car stays finite, off the stops, better than passive and within the
    limits (module docstring)."""
    evs = {case: evaluate(design, road, params=car, passive=passives[case]) for case, car in cars.items()}
    nom = evs["nominal"].ratios
    spread = max(abs(ev.ratios[k] / nom[k] - 1) for ev in evs.values() for k in ROBUST_KEYS)
    ok = all(np.all(np.isfinite(ev.result.x)) and not any("stop" in w for w in ev.warnings)
             and ev.ratios["body_acc_rms"] < 1.0 and ev.ratios["susp_travel_dyn"] <= MARGIN * GRID_LIMITS["susp_travel_rms"]
             and ev.ratios["tyre_load_rms_rel"] <= MARGIN * GRID_LIMITS["tyre_load_rms_rel"] for ev in evs.values())
    return spread, nom, ok


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="upgraded", choices=list(SETS), help="the named set to choose weights for")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--candidates", type=int, default=None, help="screen only the first N candidates")
    a = ap.parse_args(argv)
    t0 = time.time()
    params = named(a.params)
    road = hasctl.roads.iso8608("C", speed=60 / 3.6, duration=30.0, seed=11)
    cars = {case: perturbed(params, mult) for case, mult in ROBUSTNESS_CASES.items()}
    passives = {case: passive_run(car, road) for case, car in cars.items()}
    lqr_spread = _robust(hasctl.registry.design("lqr", params), road, cars, passives)[0]
    print(f"the catalogue lqr's spread on the perturbed cars: {100 * lqr_spread:.1f} %", flush=True)
    rows = []
    grid = list(itertools.product(*GRID.values()))[:a.candidates]
    for tl, fl, ka, (f1, f2), kt in grid:
        s = HinfLSSettings(inner_limits={"body_acc": 1.0, "susp_travel": tl, "tyre_force_dyn": fl}, k_acc=ka,
                           f_low=f1, f_high=f2, k_travel=kt, f_travel=F_TRAVEL)
        row = {"settings": {"inner_limits": s.inner_limits, "k_acc": ka, "f_low": f1, "f_high": f2,
                            "k_travel": kt, "f_travel": F_TRAVEL}, "feasible": False}
        label = f"travel {tl} tyre {fl:6.0f} k_acc {ka:4.2f} band {f1}-{f2} Hz k_travel {kt:g}"
        try:
            d = hasctl.synthesis.hinf_ls(params, settings=s, robustness=False)
            det = d.details
            row.update(eps=det["eps"], crossover_hz=det["crossover_hz"], shaped_crossover_hz=det["shaped_crossover_hz"],
                       acts=outer_loop_acts(det, s))
            why = "eps" if det["eps"] < EPS_MIN else None
            if why is None:
                row["robust_spread"], nom, robust = _robust(d, road, cars, passives)
                row["class_c"] = {k: nom[k] for k in KEYS}
                why = None if robust else "a perturbed car breaks the limits"
            if why is None:
                g = _grid_ratios(evaluate_grid(d, SELECTION_GRID))
                row["grid"] = {k: v for k, v in g.items() if k != "cells"}
                why = "grid limits" if _violation(g, None, MARGIN) > 0 else None
        except Exception as exc:     # a candidate that fails is recorded, not fatal
            print(f"{label}: failed: {type(exc).__name__}: {exc}", flush=True)
            continue
        row["feasible"], row["rejected"] = why is None, why
        rows.append(row)
        fc = row["crossover_hz"]
        text = (f"{label}: eps {row['eps']:.3f} crossover {'none' if fc is None else f'{fc:.2f} Hz'}"
                f"{' (acts)' if row['acts'] else ''}")
        if "robust_spread" in row:
            text += f" spread {100 * row['robust_spread']:4.1f} %"
        if "grid" in row:
            gr = row["grid"]
            text += (f" grid comfort {gr['body_acc']:.3f} worst travel {gr['susp_travel']:.3f} tyre "
                     f"{gr['tyre_force_dyn']:.3f}")
        print(text + (" FEASIBLE" if why is None else f" ({why})"), flush=True)
    feasible = [r for r in rows if r["feasible"]]
    if not feasible:
        raise SystemExit(f"no feasible hinf-ls candidate among {len(rows)}: nothing written")
    choice = min(feasible, key=lambda r: (not r["acts"], r["grid"]["body_acc"]))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    a.out.write_text(json.dumps({"generated_by": "tools/hinf_ls.py", "date": datetime.date.today().isoformat(),
                                 "commit": commit, "sets": [a.params], "grid": GRID, "lqr_spread": lqr_spread,
                                 "choice": choice,
                                 "candidates": rows}, indent=1))
    acting = [r for r in rows if r["acts"]]
    print(f"chosen: {choice['settings']} eps {choice['eps']:.3f} crossover {choice['crossover_hz']} Hz (acts: "
          f"{choice['acts']}) grid comfort {choice['grid']['body_acc']:.3f}; {len(feasible)} of {len(rows)} feasible, "
          f"{sum(r['feasible'] for r in acting)} of the {len(acting)} whose outer loop acts; wrote {a.out} in "
          f"{time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
