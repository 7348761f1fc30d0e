"""Size the full vehicle's supply: the smallest shared pump and accumulator, against four corner supplies.

Run:  python tools/vehicle_sizing.py [--params saloon] [--duration 20]

Writes the ``sizing`` entry of ``hasctl/data/vehicle.json``.  With the centralised LQR (``lqr-vehicle``'s
weights, synthesised again for each candidate car), on the two-track ISO 8608 class C road at 60 km/h (seed
1) against the passive full vehicle:

* shared supply: the pump's full flow ``supply_flow_factor`` x a corner's (``FLOW``) and the accumulator's gas
  ``supply_gas_factor`` x a corner's (``GAS``);
* a supply per corner: each corner's pump at ``CORNER_FLOW`` x its own, the same gas.

A candidate meets the limits when every corner's RMS travel and tyre load are within 0.98 x the ISO comfort
limits (1.0 and 1.2 x passive), its run is clean (no cavitation, no travel stop, the supply above half its
setting) and the supply costs the ride at most 2 %: its RMS seat acceleration within 1.02 x the largest shared
supply's (4 corners' pump and 16 corners' gas), so the supply is not what limits the ride.  The smallest of
each layout is the least installed pump flow that meets them (then the least gas).  The pump of this car is a
fixed pump, so its shaft power is about its full flow times the relief pressure.
"""

import argparse
import dataclasses
import itertools
import json
import sys
import time
from pathlib import Path

from hasctl.model.parameters import VEHICLE_SETS, named_vehicle
from hasctl.model.roads import two_track
from hasctl.registry import vehicle_choices
from hasctl.studies.evaluate import evaluate, passive_run
from hasctl.synthesis.vehicle import vehicle_lqr
from vehicle_lqr import write_choices  # the choice file's stamp and write-out

OUT = Path(__file__).resolve().parents[1] / "hasctl" / "data" / "vehicle.json"
FLOW = (1.0, 1.5, 2.0, 3.0, 4.0)
GAS = (1.0, 4.0, 16.0)
CORNER_FLOW = (0.25, 0.375, 0.5, 0.75, 1.0)
MARGIN = 0.98
LIMITS = {"susp_travel_rms": 1.0, "tyre_load_rms_rel": 1.2}
BAD = ("cavitation", "travel stop", "supply pressure fell")


RIDE = 1.02


def run(v, road, pas, weights) -> dict:
    d = vehicle_lqr(v, limits=weights["limits"], command_limit=weights["command_limit"])
    ev = evaluate(d, road, passive=pas)
    r = ev.ratios
    clean = not any(w.startswith(BAD) for w in ev.warnings)
    limits = clean and all(r[k] <= MARGIN * lim for k, lim in LIMITS.items())
    return {"seat_acc_rms": r["seat_acc_rms"], "susp_travel_rms": r["susp_travel_rms"],
            "tyre_load_rms_rel": r["tyre_load_rms_rel"], "pump_power_mean": ev.metrics["pump_power_mean"],
            "clean": clean, "limits": limits, "warnings": ev.warnings}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=",".join(VEHICLE_SETS))
    ap.add_argument("--duration", type=float, default=20.0)
    args = ap.parse_args(argv)
    data = json.loads(OUT.read_text())
    for name in args.params.split(","):
        v = named_vehicle(name)
        weights = vehicle_choices()["sets"][name]["lqr-vehicle"]
        road = two_track("C", speed=60 / 3.6, duration=args.duration, seed=1, track=v.track_front,
                         wheelbase=v.wheelbase)
        pas = passive_run(v, road)
        q = v.corner.pump_flow
        rows, t0 = [], time.time()
        for flow, gas in sorted(itertools.product(FLOW, GAS), reverse=True):      # the largest first: the reference
            car = dataclasses.replace(v, supply_layout="shared", supply_flow_factor=flow, supply_gas_factor=gas)
            r = run(car, road, pas, weights)
            rows.append({"layout": "shared", "pump_flow": flow * q, "gas": gas * v.corner.accumulator_volume, **r})
            print(f"{name}: shared, pump {flow:g} x, gas {gas:g} x: seat {r['seat_acc_rms']:.3f}, travel "
                  f"{r['susp_travel_rms']:.3f}, tyre {r['tyre_load_rms_rel']:.3f}, {r['pump_power_mean'] / 1e3:.1f} kW"
                  f"{' within the limits' if r['limits'] else ''}", file=sys.stderr)
        for f in CORNER_FLOW:
            corner = dataclasses.replace(v.corner, pump_displacement=v.corner.pump_displacement * f)
            car = dataclasses.replace(v, supply_layout="per-corner", corner=corner)
            r = run(car, road, pas, weights)
            rows.append({"layout": "per-corner", "pump_flow": 4 * f * q, "gas": 4 * v.corner.accumulator_volume, **r})
            print(f"{name}: per corner, pumps {f:g} x: seat {r['seat_acc_rms']:.3f}, travel {r['susp_travel_rms']:.3f}, "
                  f"tyre {r['tyre_load_rms_rel']:.3f}, {r['pump_power_mean'] / 1e3:.1f} kW"
                  f"{' within the limits' if r['limits'] else ''}", file=sys.stderr)
        ride = rows[0]["seat_acc_rms"]
        for r in rows:
            r["meets"] = bool(r["limits"] and r["seat_acc_rms"] <= RIDE * ride)
        best = {}
        for layout in ("shared", "per-corner"):
            ok = [r for r in rows if r["layout"] == layout and r["meets"]]
            best[layout] = min(ok, key=lambda r: (r["pump_flow"], r["gas"])) if ok else None
        data["sets"].setdefault(name, {})["sizing"] = {
            "rows": rows, "best": best, "ride_reference": ride, "ride_margin": RIDE, "road": f"two-track iso8608:C, 60 km/h, {args.duration:g} s, seed 1",
            "seconds": round(time.time() - t0, 1)}
    write_choices(OUT, data, tool="tools/vehicle_sizing.py", prefix="sizing_")

if __name__ == "__main__":
    main()
