"""Choose the Bryson weights of the full vehicle's centralised LQR (``lqr-vehicle``).

Run:  python tools/vehicle_lqr.py [--params saloon] [--duration 20] [--out FILE]

Writes ``hasctl/data/vehicle.json``.  For each candidate of the grid (the corners' travel and tyre-load
limits and the valve command's, and how the body's acceleration is weighted: ``corners``, 1 m/s^2 above each
corner, the quarter car's weighting four times; or ``modes``, 1 m/s^2 at the seat and in heave, and in pitch
and roll 1 m/s^2 over the half wheelbase and the half track; or ``modes-pitch-roll``, the same with pitch and
roll three times tighter), the LQR is synthesised on the
full vehicle's linear model (:func:`hasctl.synthesis.vehicle.centralised_lqr`) and run on the nonlinear
full vehicle over two-track ISO 8608 class C roads at 60 km/h (``--seeds``, default 1 and 3; the report judges
on seed 2, which the choice never sees) against the passive full vehicle on the same roads.  The choice is the
lowest RMS seat acceleration, averaged over the seeds (the quarter car's choices minimise the RMS body
acceleration), with every corner's RMS travel and tyre load within 0.98 x the ISO comfort limits (1.0 and
1.2 x passive) on *every* seed and clean runs (no cavitation, no travel stop): a margin chosen on one road
did not hold on another (tyre load 1.105 on seed 1, 1.211 on seed 2).  Every candidate's ratios are kept in the file, with the
decentralised LQR's (each corner its quarter car's) on the same road for comparison.
"""

import argparse
import datetime
import itertools
import json
import subprocess
import sys
import time
from pathlib import Path

from hasctl.model.parameters import CORNERS, VEHICLE_SETS, named_vehicle
from hasctl.model.roads import two_track
from hasctl.registry import vehicle_design
from hasctl.studies.evaluate import evaluate, passive_run
from hasctl.synthesis.vehicle import vehicle_lqr

OUT = Path(__file__).resolve().parents[1] / "hasctl" / "data" / "vehicle.json"
TRAVEL = (0.005, 0.01, 0.0178)
TYRE = (316.23, 562.34, 1000.0, 3162.278)
COMMAND = (3.1623, 10.0)
BODY = ("corners", "modes", "modes-pitch-roll")
MARGIN = 0.98
LIMITS = {"susp_travel_rms": 1.0, "tyre_load_rms_rel": 1.2}
KEYS = ("seat_acc_wk_rms", "seat_acc_rms", "heave_acc_rms", "pitch_acc_rms", "roll_acc_rms", "susp_travel_rms",
        "tyre_load_rms_rel")


def limits_of(v, travel, tyre, body):
    """The Bryson limits of one candidate (module docstring)."""
    k = 3.0 if body == "modes-pitch-roll" else 1.0       # pitch and roll limited three times tighter
    acc = ({f"body_acc_{c}": 1.0 for c in CORNERS} if body == "corners" else
           {"seat_acc": 1.0, "heave_acc": 1.0, "pitch_acc": 1.0 / (0.5 * v.wheelbase * k),
            "roll_acc": 1.0 / (0.5 * v.track_front * k)})
    return {**acc, **{f"susp_travel_{c}": travel for c in CORNERS}, **{f"tyre_force_dyn_{c}": tyre for c in CORNERS}}


def judge(d, roads, passives):
    """``d`` on each road against its passive run: the evaluations, the ratios per seed, their mean, the worst
    seed's travel and tyre load, whether every run is clean, and whether it meets the choice's test (module
    docstring)."""
    evs = [evaluate(d, road, passive=pas) for road, pas in zip(roads, passives)]
    per_seed = [{k: ev.ratios[k] for k in KEYS} for ev in evs]
    r = {k: sum(p[k] for p in per_seed) / len(per_seed) for k in KEYS}
    worst = {k: max(p[k] for p in per_seed) for k in LIMITS}
    clean = not any(w.startswith(("cavitation", "travel stop")) for ev in evs for w in ev.warnings)
    ok = clean and all(worst[k] <= MARGIN * lim for k, lim in LIMITS.items())
    return evs, per_seed, r, worst, clean, ok


def choice_arguments(doc: str, argv=None):
    """The choice tools' command line (``--params``, ``--duration``, ``--out``, ``--seeds``): the arguments, the
    seeds, the output file and its data so far."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--params", default=",".join(VEHICLE_SETS))
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--out", default=str(OUT))
    ap.add_argument("--seeds", default="1,3", help="road seeds the choice must hold on (default 1,3)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    return args, [int(x) for x in args.seeds.split(",")], out, json.loads(out.read_text()) if out.exists() else {"sets": {}}


def choice_roads(v, duration: float, seeds):
    """The two-track class C roads at 60 km/h of the choice, one per seed, and the passive car's runs on them."""
    roads = [two_track("C", speed=60 / 3.6, duration=duration, seed=sd, track=v.track_front, wheelbase=v.wheelbase)
             for sd in seeds]
    return roads, [passive_run(v, road) for road in roads]


def write_choices(out: Path, data: dict, *, tool: str, prefix: str = "") -> None:
    """Write the vehicle choices ``data`` to ``out``, stamped with the ``tool`` that made the part it changed, the
    date and the commit (keys ``{prefix}generated_by``, ``{prefix}date``, ``{prefix}commit``)."""
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    data.update({f"{prefix}generated_by": tool, f"{prefix}date": datetime.date.today().isoformat(),
                 f"{prefix}commit": commit})
    out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {out}", file=sys.stderr)


def main(argv=None):
    args, seeds, out, data = choice_arguments(__doc__, argv)
    for name in args.params.split(","):
        v = named_vehicle(name)
        roads, passives = choice_roads(v, args.duration, seeds)
        rows, t0 = [], time.time()
        for body, travel, tyre, cmd in itertools.product(BODY, TRAVEL, TYRE, COMMAND):
            d = vehicle_lqr(v, limits=limits_of(v, travel, tyre, body), command_limit=cmd)
            evs, per_seed, r, worst, clean, ok = judge(d, roads, passives)
            rows.append({"body": body, "susp_travel": travel, "tyre_force_dyn": tyre, "command_limit": cmd, "ratios": r,
                         "worst": worst, "per_seed": per_seed, "clean": clean, "feasible": ok,
                         "pump_power_mean": sum(ev.metrics["pump_power_mean"] for ev in evs) / len(evs)})
            print(f"{name}: {body} travel {travel:g} tyre {tyre:g} command {cmd:g}: seat {r['seat_acc_rms']:.3f}, "
                  f"worst travel {worst['susp_travel_rms']:.3f}, worst tyre {worst['tyre_load_rms_rel']:.3f}"
                  f"{'' if clean else ' (not clean)'}{' *' if ok else ''}", file=sys.stderr)
        decs = [evaluate(vehicle_design("lqr-decentralised", v), road, passive=pas) for road, pas in zip(roads, passives)]
        feasible = [r for r in rows if r["feasible"]]
        best = min(feasible or rows, key=lambda r: r["ratios"]["seat_acc_rms"])
        data["sets"].setdefault(name, {}).update({"lqr-vehicle": {
            "limits": limits_of(v, best["susp_travel"], best["tyre_force_dyn"], best["body"]),
            "command_limit": best["command_limit"],
            "ratios": best["ratios"], "worst": best["worst"], "feasible": bool(feasible),
            "road": f"two-track iso8608:C, 60 km/h, {args.duration:g} s, seeds {', '.join(map(str, seeds))}",
            "candidates": rows, "seconds": round(time.time() - t0, 1)},
            "lqr-decentralised": {"ratios": {k: sum(e.ratios[k] for e in decs) / len(decs) for k in KEYS}}})
    write_choices(out, data, tool="tools/vehicle_lqr.py")


if __name__ == "__main__":
    main()
