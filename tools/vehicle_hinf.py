"""Choose the modal H-infinity loop shaping of the full vehicle (``hinf-ls-modal``).

Run:  python tools/vehicle_hinf.py [--params saloon] [--duration 20] [--out FILE]

Writes the ``hinf-ls-modal`` entry of ``hasctl/data/vehicle.json``.  Around ``lqr-vehicle``'s inner LQR (its
weights from ``tools/vehicle_lqr.py``), each candidate shaping of heave, pitch and roll (the accelerometer
weight's gain ``k_acc`` relative to the inner loop's gain of each mode, and its band) is synthesised
(:func:`hasctl.synthesis.vehicle_hinf.hinf_ls_modal`) and run on the nonlinear full vehicle over the same
two-track ISO 8608 class C roads as ``lqr-vehicle``'s choice (60 km/h, seeds 1 and 3) against the passive
full vehicle.  The choice is the lowest RMS seat acceleration averaged over the seeds with every corner's RMS
travel and tyre load within 0.98 x the ISO comfort limits on every seed and clean runs, as for
``lqr-vehicle``.  Every candidate is kept with its margin ``eps`` and each mode's crossover (None: that mode's
outer loop never reaches gain 1).
"""

import itertools
import sys
import time

from hasctl.model.parameters import named_vehicle
from hasctl.registry import vehicle_choices
from hasctl.synthesis.vehicle_hinf import ModalLSSettings, vehicle_hinf_ls
from vehicle_lqr import choice_arguments, choice_roads, judge, write_choices  # as lqr-vehicle's choice

K_ACC = (0.3, 1.0, 2.0, 3.0)
BANDS = ((0.3, 1.5), (0.5, 3.0), (1.0, 4.0))


def main(argv=None):
    args, seeds, out, data = choice_arguments(__doc__, argv)
    for name in args.params.split(","):
        v = named_vehicle(name)
        inner = vehicle_choices()["sets"][name]["lqr-vehicle"]
        roads, passives = choice_roads(v, args.duration, seeds)
        rows, t0 = [], time.time()
        for k, (lo, hi) in itertools.product(K_ACC, BANDS):
            s = ModalLSSettings(k_acc=k, f_low=lo, f_high=hi)
            d = vehicle_hinf_ls(v, limits=inner["limits"], command_limit=inner["command_limit"], settings=s)
            _, per_seed, r, worst, clean, ok = judge(d, roads, passives)
            info = d.controller.info
            rows.append({"k_acc": k, "f_low": lo, "f_high": hi, "eps": info["eps"], "order": info["order"],
                         "crossover_hz": info["crossover_hz"], "ratios": r, "worst": worst, "per_seed": per_seed,
                         "clean": clean, "feasible": ok})
            cross = ", ".join(f"{m} {x:.2f} Hz" if x else f"{m} none" for m, x in info["crossover_hz"].items())
            print(f"{name}: k_acc {k:g} band {lo:g}-{hi:g} Hz: eps {info['eps']:.3f}, crossovers {cross}; seat "
                  f"{r['seat_acc_rms']:.3f}, worst travel {worst['susp_travel_rms']:.3f}, worst tyre "
                  f"{worst['tyre_load_rms_rel']:.3f}{'' if clean else ' (not clean)'}{' *' if ok else ''}",
                  file=sys.stderr)
        feasible = [r for r in rows if r["feasible"]]
        best = min(feasible or rows, key=lambda r: r["ratios"]["seat_acc_rms"])
        data["sets"].setdefault(name, {})["hinf-ls-modal"] = {
            "settings": {"k_acc": best["k_acc"], "f_low": best["f_low"], "f_high": best["f_high"]},
            "ratios": best["ratios"], "worst": best["worst"], "feasible": bool(feasible), "eps": best["eps"],
            "crossover_hz": best["crossover_hz"],
            "road": f"two-track iso8608:C, 60 km/h, {args.duration:g} s, seeds {', '.join(map(str, seeds))}",
            "candidates": rows, "seconds": round(time.time() - t0, 1)}
    write_choices(out, data, tool="tools/vehicle_hinf.py", prefix="hinf_")

if __name__ == "__main__":
    main()
