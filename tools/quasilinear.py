"""The catalogue's preview NMPC on a reduced model fitted to its own closed loop:
python tools/quasilinear.py [--params SET[,SET...]] [--classes A,B,C,D] [--out FILE]   (a few minutes per set)

For each named set whose ``nmpc-preview`` weights the catalogue holds (``hasctl/data/designs.json``), with
those weights, on ISO 8608 roads of ``--classes`` (default A-D; :func:`hasctl.studies.quasilinear.fitting_roads`),
``ITERATIONS`` times (:func:`hasctl.studies.quasilinear.frozen_supply_nmpc`): the NMPC run on the roads, its
reduced model's frozen supply set to the mean supply pressure of the runs, designed again.

What is found is kept for a set only when, on the selection grid (:data:`hasctl.studies.grid.SELECTION_GRID`),
the design with it holds every cell the design without it holds and rides better on the grid's mean.
Writes ``hasctl/data/quasilinear.json`` (or ``--out``), which the catalogue reads: each entry holds its
weights and the fingerprint of the plant and settings it was computed for
(:func:`hasctl.registry.quasilinear_fingerprint`), so it is only used with the weights and the car it
belongs to.  Prints, per set, both on class C at 60 km/h and on the grid, and why one is not kept.
(``mpc-preview`` needs nothing fitted: its valve is flow-linearised, :mod:`hasctl.synthesis.flowlin`.)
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

from hasctl import evaluate, registry  # noqa: E402
from hasctl.model.parameters import named  # noqa: E402
from hasctl.model.roads import iso8608  # noqa: E402
from hasctl.registry import QUASILINEAR_DATA, quasilinear_fingerprint  # noqa: E402
from hasctl.studies.grid import SELECTION_GRID, evaluate_grid  # noqa: E402
from hasctl.studies.quasilinear import FIT_DURATION, FIT_SEED, FIT_SPEED_KMH, fitting_roads, frozen_supply_nmpc  # noqa: E402

ITERATIONS = 2
#: the designs whose model it fits: the NMPC's frozen supply
DESIGNS = ("nmpc-preview",)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=None, help="sets, comma-separated (default: every set with nmpc-preview weights)")
    ap.add_argument("--classes", default="A,B,C,D", help="ISO 8608 classes of the roads averaged over (default A,B,C,D)")
    ap.add_argument("--out", default=str(QUASILINEAR_DATA), help="output file (default hasctl/data/quasilinear.json)")
    a = ap.parse_args(argv)
    chosen = registry.choices()["sets"]
    sets = [s.strip() for s in a.params.split(",")] if a.params else [s for s in chosen if "nmpc-preview" in chosen[s]]
    bad = [s for s in sets if "nmpc-preview" not in chosen.get(s, {})]
    classes = [c.strip() for c in a.classes.split(",") if c.strip()]
    if bad or not classes or any(c not in "ABCDEFGH" or len(c) != 1 for c in classes):
        print(f"quasilinear: no nmpc-preview weights for {', '.join(bad)} in hasctl/data/designs.json" if bad else
              f"quasilinear: --classes {a.classes!r}: ISO 8608 classes, e.g. A,B,C,D", file=sys.stderr)
        return 2
    roads = fitting_roads("".join(classes))
    out = Path(a.out)
    data = json.loads(out.read_text()) if out.exists() else {"sets": {}}
    check = iso8608("C", speed=60 / 3.6, duration=FIT_DURATION, seed=FIT_SEED + 1)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False).stdout.strip()
    for set_name, design in [(s_, n) for s_ in sets for n in DESIGNS if n in chosen[s_]]:
        params = named(set_name)
        w = chosen[set_name][design]
        kw = registry.preview_kwargs(design, w)
        t = time.time()
        d0 = registry.with_weights(design, params, limits=w["limits"], command_limit=w["command_limit"])
        d, ps = frozen_supply_nmpc(params, roads=roads, nmpc=kw, iterations=ITERATIONS)
        what = f"the supply frozen at {ps / 1e6:.3f} MPa (the mean on classes {', '.join(classes)})"
        stored = {"supply_pressure": ps}
        g0, g = evaluate_grid(d0, SELECTION_GRID), evaluate_grid(d, SELECTION_GRID)
        held0 = {c for c in g0.cells if not any(f.startswith(c + ":") for f in g0.failures)}
        lost = sorted(f for f in g.failures if f.split(":")[0] in held0)
        keep = not lost and g.comfort < g0.comfort
        acc0, acc = (evaluate(x, check).ratios["body_acc_rms"] for x in (d0, d))
        print(f"{set_name}, {design}: class C at 60 km/h (seed {FIT_SEED + 1}) body acc {acc0:.3f} x passive on the "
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
            "roads": {"classes": classes, "speed_kmh": FIT_SPEED_KMH, "duration": FIT_DURATION, "seed": FIT_SEED},
            "iterations": ITERATIONS, "selection_comfort": g.comfort, "selection_comfort_equilibrium_model": g0.comfort,
            "generated_by": "tools/quasilinear.py", "date": datetime.date.today().isoformat(), "commit": commit,
            **stored}
    # only what the catalogue reads: entries of designs this tool no longer fits are dropped
    data["sets"] = {k: {n: e for n, e in v.items() if n in DESIGNS} for k, v in data["sets"].items()}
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
