"""Choose the catalogue's hinf-ls weights: python tools/hinf_ls.py [--params SET] [--out FILE] [--candidates N]

About eight minutes for the 156 candidates on one core; writes ``hasctl/data/hinf_ls.json`` (``--out``
elsewhere; ``--candidates N`` screens only the first N, for a quick look: nothing is written unless a
candidate is feasible).  ``--params`` is the named set to choose them for (default ``upgraded``); the file
holds one choice, and the catalogue gives it to the set(s) listed under ``"sets"``.

Two families of candidates (``FAMILIES``), each a grid over the inner LQR's Bryson limits and the outer loop's
weights on the accelerometer (gain k_acc, band-pass f_low..f_high, W1's roll-off f_roll) and the travel
(k_travel):

* ``road holding``: the inner LQR weighs travel and tyre load (and the body acceleration) and does most of
  the comfort work itself; the accelerometer band sits at 1-5 Hz.
* ``force loop``: the inner LQR weighs mostly the actuator force (a limit of 100-300 N), so it holds the
  cylinder's force near its static value and the car rides on its spring and damper; the outer loop does the
  comfort work.  Above ``f_high`` the band-pass falls as 1/f, so on the flat outer plant the weight integrates
  the acceleration into body velocity: a skyhook-like loop whose crossover sits well below the wheel-hop
  zero.

Each candidate is a :func:`hasctl.synthesis.hinf_ls` design, checked in order of cost:

1. robust margin: eps >= 0.25;
2. whether the outer loop acts, recorded: the achieved loop ``Gs Ks`` crosses 1 (``crossover_hz``) within
   the accelerometer weight's band widened by an octave each side, and within an octave of where the shaped
   plant ``Gs`` crosses 1 (:func:`hasctl.synthesis.hinfls.outer_loop_acts`: the shaping puts the crossover,
   ncfsyn keeps it); a loop whose gain stays below 1 is only a small correction to the inner LQR;
3. robust on the car: on each perturbed car of :data:`hasctl.studies.robustness.ROBUSTNESS_CASES` (sprung
   mass +-30 %, bulk modulus / 2), with the nominal controller, on a 30 s ISO 8608 class C road at 60 km/h
   (seed 11): finite, no travel stop, better comfort than the equally perturbed passive car, and dynamic
   travel and tyre load within 0.98 x the limits against it.  The spread (how far a ratio moves from its
   nominal) is recorded beside the catalogue ``lqr``'s on the same cars (``lqr_spread`` in the JSON);
4. every road: on the acceptance grid the LQ designs are chosen on (
   :data:`hasctl.studies.grid.SELECTION_GRID`: ISO 8608 A-D at 30, 60, 100 km/h and the bump, road seeds 1..12), travel and tyre
   load within 0.98 x the limits in every cell (:func:`hasctl.studies.selection.select_on_grid`'s rule).

The feasible candidate with an acting outer loop and the lowest grid comfort (mean body-acceleration ratio
over the ISO cells) is chosen, or, when no acting loop is feasible, the feasible one with the lowest grid
comfort; the best feasible candidate whose loop does not act is stored beside it (``best_not_acting``), so the
price of the acting loop can be read off.  What the screen finds on the upgraded car: the road-holding family's loops act only with a gain
that crosses over at 4-9 Hz, next to the zero of the outer plant at the wheel-hop frequency (the invariant
point, where no force between body and wheel changes the body's acceleration): the sensitivity they must give
back (Bode's integral) lands between crossover and wheel hop, and the tyre load rises beyond the limit.  The
force-loop family's acting loops cross over below 2 Hz and some of them hold the limits, but the sensitivity
they give back lands at a few hertz, where ISO 2631-1's W_k weighs most: against the passive car the
unweighted body acceleration falls and the weighted does not (``body_acc_wk`` in each candidate's grid
figures), and the best feasible loop that does not act rides better on both.
Prints every candidate; the catalogue's ``hinf-ls`` reads the choice.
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
#: the candidate families (module docstring): each a grid over the inner LQR's Bryson limits and the outer
#: loop's weights
FAMILIES = {
    "road holding": {"inner": [{"body_acc": 1.0, "susp_travel": tl, "tyre_force_dyn": 3162.0} for tl in (0.01, 0.0178, 0.0316)],
                     "k_acc": (0.05, 0.1, 0.2, 0.5, 1.0), "band": ((2.0, 5.0), (1.0, 3.0)), "f_roll": (30.0,),
                     "k_travel": (0.0, 1e-2)},
    "force loop": {"inner": [{"actuator_force": f, "body_acc": b} for f, b in ((100.0, 1.0), (100.0, 0.5), (200.0, 1.0),
                                                                              (300.0, 1.0))],
                   "k_acc": (0.15, 0.3, 0.35, 0.45), "band": ((0.05, 0.5), (0.1, 1.0), (0.2, 2.0)), "f_roll": (30.0, 10.0),
                   "k_travel": (0.0,)},
}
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
    grid = [(fam, *c) for fam, g in FAMILIES.items() for c in itertools.product(*g.values())][:a.candidates]
    for fam, inner, ka, (f1, f2), fr, kt in grid:
        s = HinfLSSettings(inner_limits=dict(inner), k_acc=ka, f_low=f1, f_high=f2, f_roll=fr, k_travel=kt,
                           f_travel=F_TRAVEL)
        row = {"family": fam, "settings": {"inner_limits": s.inner_limits, "k_acc": ka, "f_low": f1, "f_high": f2,
                                           "f_roll": fr, "k_travel": kt, "f_travel": F_TRAVEL}, "feasible": False}
        label = (f"{fam}: inner {' '.join(f'{k} {v:g}' for k, v in inner.items())} k_acc {ka:4.2f} band {f1}-{f2} Hz "
                 f"roll {fr:g} Hz k_travel {kt:g}")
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
    comfort = lambda r: r["grid"]["body_acc"]  # noqa: E731
    choice = min(feasible, key=lambda r: (not r["acts"], comfort(r)))
    best_idle = min((r for r in feasible if not r["acts"]), key=comfort, default=None)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    a.out.write_text(json.dumps({"generated_by": "tools/hinf_ls.py", "date": datetime.date.today().isoformat(),
                                 "commit": commit, "sets": [a.params], "families": FAMILIES, "lqr_spread": lqr_spread,
                                 "choice": choice, "best_not_acting": best_idle,
                                 "candidates": rows}, indent=1))
    acting = [r for r in rows if r["acts"]]
    print(f"chosen: {choice['settings']} eps {choice['eps']:.3f} crossover {choice['crossover_hz']} Hz (acts: "
          f"{choice['acts']}) grid comfort {choice['grid']['body_acc']:.3f}; {len(feasible)} of {len(rows)} feasible, "
          f"{sum(r['feasible'] for r in acting)} of the {len(acting)} whose outer loop acts; wrote {a.out} in "
          f"{time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
