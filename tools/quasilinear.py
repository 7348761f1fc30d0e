"""The catalogue's preview MPCs on prediction models fitted to their own closed loop:
python tools/quasilinear.py [--params SET[,SET...]] [--designs mpc-preview,nmpc-preview] [--classes A,B,C,D]
                            [--out FILE]   (about two minutes per set)

For each named set whose weights of a design the catalogue holds (``hasctl/data/designs.json``), with those
weights, on ISO 8608 roads of ``--classes`` (default A-D) at 60 km/h, 10 s each, on a road seed of their
own (``SEED``, which neither the weight selection (1..12), the judging grid (101..112) nor the
physical-limit study (1..3) uses), ``ITERATIONS`` times:

* ``mpc-preview`` (:func:`hasctl.studies.quasilinear.quasilinear_mpc`): the linear MPC run on the roads, the
  Jacobians averaged over the states visited, designed again;
* ``nmpc-preview`` (:func:`hasctl.studies.quasilinear.frozen_supply_nmpc`): the NMPC run on the roads, its
  reduced model's frozen supply set to the mean supply pressure of the runs, designed again.

What is found is kept for a set only when, on the selection grid (:data:`hasctl.studies.grid.SELECTION_GRID`),
the design with it holds every cell the design without it holds and rides better on the grid's mean.
Writes ``hasctl/data/quasilinear.json`` (or ``--out``), which the catalogue reads: each entry holds its
weights and the fingerprint of the plant and settings it was computed for
(:func:`hasctl.registry.quasilinear_fingerprint`), so it is only used with the weights and the car it
belongs to.  Prints, per set and design, both on class C at 60 km/h and on the grid, and why one is not
kept; ``--classes C --out /tmp/c.json`` shows what a model averaged on class C alone does on the grid.
"""

import argparse
import datetime
import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", category=RuntimeWarning)

import numpy as np  # noqa: E402

from hasctl import evaluate, registry  # noqa: E402
from hasctl.model.parameters import named  # noqa: E402
from hasctl.model.roads import iso8608  # noqa: E402
from hasctl.registry import PREVIEW_S, PREVIEW_TRAVEL_BUDGET, QUASILINEAR_DATA, quasilinear_fingerprint  # noqa: E402
from hasctl.studies.grid import SELECTION_GRID, evaluate_grid  # noqa: E402
from hasctl.studies.quasilinear import frozen_supply_nmpc, quasilinear_mpc  # noqa: E402

SPEED_KMH, DURATION, SEED = 60.0, 10.0, 1000
ITERATIONS, EVERY = 2, 5
#: the designs whose prediction model it computes: the linear MPC's quasi-linear model, the NMPC's frozen supply
DESIGNS = ("mpc-preview", "nmpc-preview")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=None, help="sets, comma-separated (default: every set with mpc-preview weights)")
    ap.add_argument("--classes", default="A,B,C,D", help="ISO 8608 classes of the roads averaged over (default A,B,C,D)")
    ap.add_argument("--designs", default=",".join(DESIGNS), help=f"designs (default {','.join(DESIGNS)})")
    ap.add_argument("--out", default=str(QUASILINEAR_DATA), help="output file (default hasctl/data/quasilinear.json)")
    a = ap.parse_args(argv)
    chosen = registry.choices()["sets"]
    sets = [s.strip() for s in a.params.split(",")] if a.params else [s for s in chosen if "mpc-preview" in chosen[s]]
    designs = [d.strip() for d in a.designs.split(",") if d.strip()]
    if any(d not in DESIGNS for d in designs):
        print(f"quasilinear: --designs {a.designs!r}: one or more of {', '.join(DESIGNS)}", file=sys.stderr)
        return 2
    bad = [s for s in sets if "mpc-preview" not in chosen.get(s, {})]
    classes = [c.strip() for c in a.classes.split(",") if c.strip()]
    if bad or not classes or any(c not in "ABCDEFGH" or len(c) != 1 for c in classes):
        print(f"quasilinear: no mpc-preview weights for {', '.join(bad)} in hasctl/data/designs.json" if bad else
              f"quasilinear: --classes {a.classes!r}: ISO 8608 classes, e.g. A,B,C,D", file=sys.stderr)
        return 2
    roads = [iso8608(c, speed=SPEED_KMH / 3.6, duration=DURATION, seed=SEED) for c in classes]
    out = Path(a.out)
    data = json.loads(out.read_text()) if out.exists() else {"sets": {}}
    check = iso8608("C", speed=60 / 3.6, duration=DURATION, seed=SEED + 1)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False).stdout.strip()
    for set_name, design in [(s_, n) for s_ in sets for n in designs if n in chosen[s_]]:
        params = named(set_name)
        w = chosen[set_name][design]
        kw = {"limits": w["limits"], "command_limit": w["command_limit"], "preview": PREVIEW_S,
              "travel_budget": PREVIEW_TRAVEL_BUDGET, "name": design}
        t = time.time()
        d0 = registry.with_weights(design, params, limits=w["limits"], command_limit=w["command_limit"])
        if design == "mpc-preview":
            d, op = quasilinear_mpc(params, roads=roads, mpc=kw, iterations=ITERATIONS, every=EVERY)
            what = f"the quasi-linear model ({op.samples} samples of classes {', '.join(classes)})"
            stored = {"samples": op.samples, "source": op.source, "every": EVERY,
                      **{k: np.asarray(M).tolist() for k, M in zip("ABCD", op.jacobians)}}
        else:
            d, ps = frozen_supply_nmpc(params, roads=roads, nmpc=kw, iterations=ITERATIONS)
            what = f"the supply frozen at {ps / 1e6:.3f} MPa (the mean on classes {', '.join(classes)})"
            stored = {"supply_pressure": ps}
        g0, g = evaluate_grid(d0, SELECTION_GRID), evaluate_grid(d, SELECTION_GRID)
        held0 = {c for c in g0.cells if not any(f.startswith(c + ":") for f in g0.failures)}
        lost = sorted(f for f in g.failures if f.split(":")[0] in held0)
        keep = not lost and g.comfort < g0.comfort
        acc0, acc = (evaluate(x, check).ratios["body_acc_rms"] for x in (d0, d))
        print(f"{set_name}, {design}: class C at 60 km/h (seed {SEED + 1}) body acc {acc0:.3f} x passive on the "
              f"equilibrium's model, {acc:.3f} with {what}; selection grid comfort {g0.comfort:.3f} -> {g.comfort:.3f}, cells held {g0.cells_held} -> "
              f"{g.cells_held} of {len(g.cells)}"
              + ("" if keep else "; not kept: " + ("; ".join(lost) if lost else "no better on the grid"))
              + f" ({time.time() - t:.0f} s)", flush=True)
        entries = data["sets"].setdefault(set_name, {})
        if not keep:
            entries.pop(design, None)
            continue
        entries[design] = {
            "limits": w["limits"], "command_limit": w["command_limit"],
            "fingerprint": quasilinear_fingerprint(params, design),
            "roads": {"classes": classes, "speed_kmh": SPEED_KMH, "duration": DURATION, "seed": SEED},
            "iterations": ITERATIONS, "selection_comfort": g.comfort, "selection_comfort_equilibrium_model": g0.comfort,
            "generated_by": "tools/quasilinear.py", "date": datetime.date.today().isoformat(), "commit": commit,
            **stored}
    data["sets"] = {k: v for k, v in data["sets"].items() if v}
    data.pop("roads", None)
    data.update({"generated_by": "tools/quasilinear.py"})
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, out)                       # a reader never sees half a file
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
