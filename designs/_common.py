"""Shared printing for the design scripts (each script is a few lines on top of hasctl.evaluation)."""

import sys

from hasctl.evaluation import evaluate
from hasctl.parameters import named


def report(design: str, scenarios=("iso-c-60", "bump5")) -> None:
    sets = sys.argv[1:] or ["thesis", "upgraded"]
    for set_name in sets:
        for sc in scenarios:
            r = evaluate(design, named(set_name), sc)
            rat = r["ratios"]
            print(f"{design:10s} {set_name:9s} {sc:10s} body acc RMS x{rat['body_acc_rms']:.3f}  peak x{rat['body_acc_peak']:.3f}"
                  f"  travel RMS x{rat['susp_travel_rms']:.3f}  tyre load RMS x{rat['tyre_load_rms_rel']:.3f}"
                  + (f"  warnings: {'; '.join(r['warnings'])}" if r["warnings"] else ""))
