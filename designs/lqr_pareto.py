"""Choose the weights of the skyhook, LQR and LQG designs and the ideal-force LQ bound.

Run:  python designs/lqr_pareto.py        (about two minutes; writes hasctl/data/designs.json)

For each named parameter set (thesis, upgraded, large-accumulator): the Pareto sweeps of
hasctl.synthesis.tuning on the linear closed loop, then hasctl.synthesis.selection.select on the nonlinear
plant (ISO 8608 class C, 60 km/h, 20 s, seed 1).  The large-accumulator set exists to meet issue 5's bump
limit, so its LQR is selected with that limit too (peak body acceleration on Alleyne's 5 cm bump at most
0.6 x passive; the bump is the acceptance road itself: there is only one).  The LQG uses the LQR's weights.  The ideal-force bound is the sweep's best
on the seed 5.3 car within the same limits (it is linear, so the spectral ratios are exact).
The registry reads the choices from the JSON; the report plots the sweeps.
"""

import datetime
import json
import subprocess
import sys
import time
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import HydraulicSuspension, IdealForceSuspension, PassiveSuspension  # noqa: E402
from hasctl.evaluation import scenario_road  # noqa: E402
from hasctl.parameters import SETS, named  # noqa: E402
from hasctl.synthesis import bryson_lqr  # noqa: E402
from hasctl.synthesis.selection import select  # noqa: E402
from hasctl.synthesis.skyhook import skyhook  # noqa: E402
from hasctl.synthesis.tuning import GRID, SKYHOOK_GRID, choose, skyhook_sweep, sweep  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "hasctl" / "data" / "designs.json"
DT = 1e-3
#: the sets whose LQR must also meet the bump limit (the set was made for it: hasctl.parameters.large_accumulator)
BUMP_SELECTED = ("large-accumulator",)


def main() -> int:
    t0 = time.time()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    data = {"generated_by": "designs/lqr_pareto.py", "date": datetime.date.today().isoformat(), "commit": commit,
            "grid": {k: list(v) for k, v in GRID.items()}, "skyhook_grid": {k: list(v) for k, v in SKYHOOK_GRID.items()},
            "sets": {}}
    for set_name in SETS:
        params = named(set_name)
        plant, passive = HydraulicSuspension(params), PassiveSuspension(params)
        lqr_sweep = sweep(plant, passive, dt=DT)
        peak = {"peak_road": scenario_road("bump5"), "peak_limit": 0.6} if set_name in BUMP_SELECTED else {}
        lqr_choice = select(lqr_sweep, lambda c: bryson_lqr(plant, dt=DT, limits=c["limits"],
                                                            command_limit=c["command_limit"]), plant, passive, **peak)
        sky_sweep = skyhook_sweep(plant, passive, dt=DT)
        sky_choice = select(sky_sweep, lambda c: skyhook(plant, dt=DT, c_sky=c["c_sky"], force_gain=c["force_gain"]),
                            plant, passive)
        data["sets"][set_name] = {"lqr": lqr_choice, "skyhook": sky_choice, "lqr_sweep": lqr_sweep,
                                  "skyhook_sweep": sky_sweep}
        print(f"{set_name}: lqr {lqr_choice['limits']} u_max {lqr_choice['command_limit']} -> linear "
              f"{lqr_choice['ratios']['body_acc']:.3f}, nonlinear {lqr_choice['nonlinear']['body_acc']:.3f} "
              f"(feasible {lqr_choice['feasible']}); skyhook c_sky {sky_choice['c_sky']} k_f {sky_choice['force_gain']}"
              f" -> nonlinear {sky_choice['nonlinear']['body_acc']:.3f} (feasible {sky_choice['feasible']})", flush=True)
    params = named("thesis")
    ideal, passive = IdealForceSuspension(params), PassiveSuspension(params)
    grid = dict(GRID, command=tuple(float(v) for v in (100.0, 316.2, 1000.0, 3162.3, 10000.0)))
    ideal_sweep = sweep(ideal, passive, dt=DT, grid=grid)
    bound = choose(ideal_sweep, travel_max=1.0, tyre_max=1.2)
    data["ideal"] = {"bound": bound, "sweep": ideal_sweep, "grid": {k: list(v) for k, v in grid.items()}}
    print(f"ideal-force LQ bound: body acc {bound['ratios']['body_acc']:.3f} x passive with {bound['limits']}, "
          f"force limit {bound['command_limit']} N")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(data, indent=1))
    print(f"wrote {OUT} in {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
