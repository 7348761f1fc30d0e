"""Generate ``docs/results.md``: the project's measured figures, from the project's own runs.

Every number on that page comes from this script, run on the machine named in its header:

* the acceptance table: every catalogue design on the ``upgraded`` set (and a few on ``thesis`` and
  ``large-accumulator``) evaluated with :func:`hasctl.evaluate` on the standard scenarios ``iso-c-60``
  and ``bump5``, its ratios to the passive car and the verdicts of :data:`hasctl.ACCEPTANCE`; a design the
  catalogue has no weights for on a set (:class:`hasctl.registry.WeightsMissing`) is listed as skipped;
* the linear model figures (what ``hasctl linearize --reduce 8 --json`` prints): condition numbers of
  ``A`` in SI, engineering units and balanced, the named modes, the balanced-truncation bound and error;
* the fault study (:func:`hasctl.studies.faults.fault_study`) of ``lqr``, ``lqg``, ``skyhook`` and ``mpc``.

Run from the repository root (a few minutes; progress on stderr)::

    python tools/make_results.py               # writes docs/results.md
    python tools/make_results.py --out /tmp/results.md --fault-duration 6
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import subprocess
import sys
import time

import numpy as np
import warnings
from pathlib import Path

import hasctl
from hasctl.studies.bench import format_bench, run_bench
from hasctl import registry
from hasctl.linear.modes import modal_analysis
from hasctl.linear.reduction import reduce_model
from hasctl.linear.scaling import scale_model
from hasctl.studies.evaluate import SCENARIOS, passive_run, scenario_road
from hasctl.studies.faults import STUDY_FAULTS, TARGET_ACC_VS_PASSIVE, fault_study
from hasctl.studies.robustness import ROBUSTNESS_CASES, robustness

ROOT = Path(__file__).resolve().parents[1]

#: (parameter set, catalogue designs) of the acceptance table, in order
ACCEPTANCE_RUNS = (
    ("upgraded", registry.names()),
    ("large-accumulator", ("lqr", "lqg", "hinf-ls")),
    ("thesis", ("lqr",)),
    ("low-power", ("lqr", "lqr-class-c", "lqr-scheduled", "lqg", "skyhook")),
)
#: design -> the design-specific criterion checked besides iso-comfort and bump
OWN_CRITERION = {"hinf-ls": "hinf-ls", "mpc-preview": "preview", "nmpc-preview": "preview"}
SCENARIO_NAMES = ("iso-c-60", "bump5")
FAULT_DESIGNS = ("skyhook", "lqr", "lqg", "hinf-ls", "mpc", "mpc-preview", "nmpc")
LINEAR_SETS = ("thesis", "upgraded")
ROBUSTNESS_DESIGNS = ("hinf-ls", "lqr")


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def machine() -> dict:
    """Date, machine, versions and the git commit the figures were measured on."""
    import casadi
    import control
    import numpy

    commit = _git("rev-parse", "HEAD") or "unknown"
    dirty = bool(_git("status", "--porcelain", "--untracked-files=no"))
    return {"date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
            "platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "python": platform.python_version(), "casadi": casadi.__version__,
            "control": control.__version__, "numpy": numpy.__version__, "hasctl": hasctl.__version__,
            "commit": commit + (" with uncommitted changes" if dirty else ""),
            "load": os.getloadavg()[0] if hasattr(os, "getloadavg") else None}


def _load(v) -> str:
    return "unknown" if v is None else f"{v:.1f}"


def f3(v) -> str:
    return "–" if v is None or math.isnan(v) else f"{v:.3f}"


# --- (a) acceptance --------------------------------------------------------------------------------

def acceptance_table() -> tuple[list[dict], list[str]]:
    rows, skipped = [], []
    passive = {}
    for set_name, names in ACCEPTANCE_RUNS:
        params = hasctl.parameters.named(set_name)
        for sc in SCENARIO_NAMES:
            passive[(set_name, sc)] = passive_run(params, scenario_road(sc))
        for name in names:
            if name == "passive":
                continue
            try:
                if name == "lqr-class-c":       # the LQR chosen on class C alone (lqr-scheduled's rough gain)
                    c = registry.choices()["sets"][set_name]["lqr-class-c"]
                    design = registry.with_weights("lqr", params, limits=c["limits"],
                                                   command_limit=c["command_limit"]).with_(name="lqr-class-c")
                else:
                    design = registry.design(name, params)
            except registry.WeightsMissing as exc:
                skipped.append(f"`{name}` on `{set_name}`: {exc}")
                log(f"acceptance: {name} on {set_name} skipped (no weights)")
                continue
            t0 = time.perf_counter()
            evs = {sc: hasctl.evaluate(design, sc, passive=passive[(set_name, sc)]) for sc in SCENARIO_NAMES}
            wall = time.perf_counter() - t0
            iso, bump = evs["iso-c-60"], evs["bump5"]
            verdicts = {a: hasctl.ACCEPTANCE[a].check(evs) for a in ("iso-comfort", "bump")}
            own = OWN_CRITERION.get(name)
            if own is not None:
                verdicts[own] = hasctl.ACCEPTANCE[own].check(evs)
            rows.append({"design": name, "set": set_name, "acc": iso.ratios["body_acc_rms"],
                         "travel": iso.ratios["susp_travel_rms"], "tyre": iso.ratios["tyre_load_rms_rel"],
                         "bump": bump.ratios["body_acc_peak"], "verdicts": verdicts,
                         "realtime": iso.result.info.get("realtime_factor"), "engine": iso.result.info.get("engine"),
                         "warnings": {sc: ev.warnings for sc, ev in evs.items()}, "wall": wall,
                         "fallbacks": _fallbacks(design, evs), "pump_kw": iso.metrics["pump_power_mean"] / 1e3,
                         "valve_kw": iso.metrics["valve_loss_mean"] / 1e3})
            log(f"acceptance: {name} on {set_name}: acc {iso.ratios['body_acc_rms']:.3f}, "
                f"bump {bump.ratios['body_acc_peak']:.3f} ({wall:.1f} s)")
    return rows, skipped


def _fallbacks(design, evs) -> str:
    """Solver fallbacks of an optimising controller over its runs ("" for the others)."""
    runs = [ev.result.info for ev in evs.values()]
    if not all("mpc_solves" in i for i in runs):
        return ""
    return f"{sum(i['mpc_fallbacks'] for i in runs)} of {sum(i['mpc_solves'] for i in runs)}"


def _verdict(v) -> str:
    return "pass" if v.passed else "fail"


def acceptance_md(rows: list[dict], skipped: list[str]) -> list[str]:
    crit = hasctl.ACCEPTANCE
    lim = {lim.metric: lim.bound for a in ("iso-comfort", "bump") for lim in crit[a].limits}
    out = ["## Acceptance on the nonlinear plant", "",
           ("Each design with the catalogue's weights for the set, on the full nonlinear plant with its stated "
           "sensor noise, against the passive car with the same parameters on the same road "
           f"(`hasctl.evaluate`). Scenarios: `iso-c-60` ({SCENARIOS['iso-c-60'].description}) and "
           f"`bump5` ({SCENARIOS['bump5'].description}). Ratios to passive; verdicts of "
           "`hasctl.ACCEPTANCE[\"iso-comfort\"]` and `[\"bump\"]`, and for `hinf-ls` and `mpc-preview` their own "
           "criterion (`\"hinf-ls\"`, `\"preview\"`). Pump power: the pump's mean shaft power on `iso-c-60`, what "
           "the relief dumps included; valve loss: the metering edges' mean throttling there (`hasctl.model.power`)."), "",
           ("| design | set | body acc RMS | travel RMS | tyre load RMS | bump peak acc | pump power [kW] | valve loss "
           "[kW] | iso-comfort | bump | own criterion | solver fallbacks | × real time (iso-c-60) |"),
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
           (f"| limits | | ≤ {lim['body_acc_rms']:g} | ≤ {lim['susp_travel_rms']:g} | ≤ {lim['tyre_load_rms_rel']:g} "
           f"| ≤ {lim['body_acc_peak']:g} | | | | | | | |")]
    for r in rows:
        v = r["verdicts"]
        own = next((f"{k}: {_verdict(x)}" for k, x in v.items() if k not in ("iso-comfort", "bump")), "")
        rt = f"{r['realtime']:.1f} ({r['engine']})" if r["realtime"] else ""
        out.append(f"| `{r['design']}` | {r['set']} | {f3(r['acc'])} | {f3(r['travel'])} | {f3(r['tyre'])} | "
                   f"{f3(r['bump'])} | {r['pump_kw']:.2f} | {r['valve_kw']:.2f} | {_verdict(v['iso-comfort'])} | "
                   f"{_verdict(v['bump'])} | {own} | {r['fallbacks']} | {rt} |")
    out.append("")
    if skipped:
        out += ["Skipped (the catalogue refuses weights chosen for another car):", ""]
        out += [f"* {s}" for s in skipped]
        out.append("")
    warned = [(r, sc, w) for r in rows for sc, ws in r["warnings"].items() for w in ws]
    if warned:
        out += ["Warnings of these runs:", ""]
        out += [f"* `{r['design']}` on {r['set']}, {sc}: {w}" for r, sc, w in warned]
        out.append("")
    return out


# --- (a2) power and sizing ------------------------------------------------------------------------------

SIZING = ROOT / "hasctl" / "data" / "sizing.json"
#: how the sizing tables show the hardware: column -> (label, scale)
_HW = {"piston_diameter": ("bore [mm]", 1e3), "supply_pressure": ("supply [MPa]", 1e-6),
       "pump_displacement": ("pump [cm³/rev]", 2e6 * 3.141592653589793)}


def sizing_md(rows: list[dict]) -> list[str]:
    """The sizing study of ``hasctl/data/sizing.json`` (``tools/size_study.py``) against the upgraded car's LQR
    of the acceptance table (its pump power is the reference)."""
    if not SIZING.is_file():
        return []
    data = json.loads(SIZING.read_text())
    ref = next((r for r in rows if r["design"] == "lqr" and r["set"] == "upgraded"), None)
    out = ["## Power and hardware sizing", "",
           (f"`python tools/size_study.py` (date {data['date']}, commit {data['commit']}): `hasctl.size` of the "
            f"`{data['design']}` on the `{data['base']}` car, each candidate's weights chosen again for its car on class C "
            f"({data['screen']} screened), `{', '.join(data['limits'])}` checked on the nonlinear plant, the objective the "
            "pump's mean shaft power on `iso-c-60` (the relief's dump included). The reference is the catalogue's "
            "LQR on the `upgraded` car in the acceptance table above"
            + (f": {ref['pump_kw']:.2f} kW at body acceleration {ref['acc']:.3f} × passive." if ref else ".")), ""]
    for name, run in data["runs"].items():
        rs = run["rows"]
        met = [r for r in rs if r["meets"] == "True"]
        keys = list(run["vary"])
        out += [f"**{name}** supply: {len(rs)} candidates, {len(met)} meet the limits; the Pareto front of comfort "
                f"against pump power among them (`{run['report']}` plots it):", "",
                "| candidate | " + " | ".join(_HW[k][0] for k in keys) + " | body acc RMS | travel RMS | tyre load RMS "
                "| pump power [kW] | valve loss [kW] |" + (" × reference pump power |" if ref else ""),
                "|---" * (len(keys) + 6 + (1 if ref else 0)) + "|"]
        by = {r["case"]: r for r in rs}
        for c in run["pareto_power"]:
            r = by[c]
            kw = float(r["pump_power_mean"]) / 1e3
            mark = " (smallest)" if c == run["best"] else ""
            out.append(f"| {c}{mark} | " + " | ".join(f"{float(r[k]) * _HW[k][1]:.3g}" for k in keys)
                       + f" | {f3(float(r['body_acc_rms']))} | {f3(float(r['susp_travel_rms']))} | "
                       f"{f3(float(r['tyre_load_rms_rel']))} | {kw:.2f} | {float(r['valve_loss_mean']) / 1e3:.2f} |"
                       + (f" {kw / ref['pump_kw']:.2f} |" if ref else ""))
        out.append("")
    return out


# --- the full vehicle ------------------------------------------------------------------------------

VEHICLE_DESIGNS = ("passive", "valve-closed", "lqr-decentralised", "lqr-vehicle", "hinf-ls-modal", "lqr-wheelbase-preview",
                   "mpc-wheelbase-preview", "mpc-lookahead")
#: the designs over the large bump under both tracks (the MPCs' travel budget)
VEHICLE_BUMP_DESIGNS = ("lqr-vehicle", "lqr-wheelbase-preview", "mpc-wheelbase-preview", "mpc-lookahead")
VEHICLE_KEYS = (("seat_acc_rms", "seat acc"), ("seat_acc_wk_rms", "seat Wk"), ("heave_acc_rms", "heave"),
                ("pitch_acc_rms", "pitch"), ("roll_acc_rms", "roll"), ("susp_travel_rms", "travel (worst corner)"),
                ("tyre_load_rms_rel", "tyre load (worst corner)"))


def vehicle_figures() -> dict:
    """Every full-vehicle design on the saloon (shared supply) and the decentralised LQR with a supply per
    corner, on the two-track ``iso-c-60`` road and Alleyne's bump under the left wheels."""
    import dataclasses

    from hasctl.model.roads import parse_vehicle_road
    from hasctl.studies.evaluate import evaluate

    v = hasctl.parameters.saloon()
    out = {"params": v, "rows": [], "bump": []}
    for layout in ("shared", "per-corner"):
        car = v if layout == "shared" else dataclasses.replace(v, supply_layout=layout)
        for name in (VEHICLE_DESIGNS if layout == "shared" else ("lqr-decentralised",)):
            if layout != "shared" and name == "lqr-vehicle":
                continue
            log(f"full vehicle: {name} ({layout} supply) on iso-c-60")
            d = registry.vehicle_design(name, car)
            ev = evaluate(d, "iso-c-60")
            out["rows"].append((name, layout, ev))
    bump = parse_vehicle_road("bump-left:0.05", speed=60 / 3.6, duration=2.0, track=v.track_front,
                              wheelbase=v.wheelbase)
    for name in VEHICLE_DESIGNS[2:]:
        log(f"full vehicle: {name} over the left bump")
        out["bump"].append((name, evaluate(registry.vehicle_design(name, v), bump)))
    big = parse_vehicle_road("bump:0.12:1.0", speed=30 / 3.6, duration=2.0, track=v.track_front, wheelbase=v.wheelbase)
    out["big_bump"] = []
    for name in VEHICLE_BUMP_DESIGNS:
        log(f"full vehicle: {name} over the 12 cm bump")
        d = registry.vehicle_design(name, v)
        out["big_bump"].append((name, evaluate(d, big), dict(getattr(d.controller, "info", {}))))
    return out


def vehicle_md(figs: dict) -> list[str]:
    v = figs["params"]
    choice = registry.vehicle_choices()["sets"].get(v.name, {}).get("lqr-vehicle", {})
    out = ["## Full vehicle", "",
           (f"The `{v.name}` set (docs/vehicle.md): {v.body_mass:g} kg body, wheelbase {v.wheelbase:g} m, CG "
            f"{v.cg_to_front_axle:g} m behind the front axle, the `{v.corner.name}` corner at each wheel, one shared "
            f"supply of {v.supply_flow_factor:g} corners' pump flow and gas. Each design with `hasctl.evaluate` on the "
            "two-track `iso-c-60` road (ISO 8608 class C at 60 km/h, 60 s, seed 2; the right track by the "
            "isotropic coherence, the rear wheels the wheelbase behind), ratios to the passive full vehicle on the "
            "same road; travel and tyre load are the worst corner's."), "",
           "| design | supply | " + " | ".join(lab for _, lab in VEHICLE_KEYS) + " | pump power [kW] | × real time | warnings |",
           "|---" * (len(VEHICLE_KEYS) + 5) + "|"]
    for name, layout, ev in figs["rows"]:
        r = ev.ratios
        out.append(f"| `{name}` | {layout} | " + " | ".join(f3(r[k]) for k, _ in VEHICLE_KEYS)
                   + f" | {ev.metrics['pump_power_mean'] / 1e3:.1f} | {ev.result.info['realtime_factor']:.0f} | "
                   + ("; ".join(ev.warnings) or "none") + " |")
    out += ["", "Per corner (ratios to passive at the same corner):", "",
            "| design | " + " | ".join(f"travel {c}" for c in ("fl", "fr", "rl", "rr"))
            + " | " + " | ".join(f"tyre {c}" for c in ("fl", "fr", "rl", "rr")) + " |", "|---" * 9 + "|"]
    for name, layout, ev in figs["rows"]:
        if layout != "shared" or name == "passive":
            continue
        r = ev.ratios
        out.append(f"| `{name}` | " + " | ".join(f3(r[f"susp_travel_rms_{c}"]) for c in ("fl", "fr", "rl", "rr"))
                   + " | " + " | ".join(f3(r[f"tyre_load_rms_rel_{c}"]) for c in ("fl", "fr", "rl", "rr")) + " |")
    out += ["", "Alleyne's 5 cm bump under the left wheels only (at 60 km/h: it rolls the car):", "",
            "| design | seat acc peak | roll acc | travel fl | travel fr | warnings |", "|---|---|---|---|---|---|"]
    for name, ev in figs["bump"]:
        r = ev.ratios
        out.append(f"| `{name}` | {f3(r['body_acc_peak'])} | {f3(r['roll_acc_rms'])} | {f3(r['susp_travel_rms_fl'])} | "
                   f"{f3(r['susp_travel_rms_fr'])} | " + ("; ".join(ev.warnings) or "none") + " |")
    rows = {name: ev for name, _, ev in figs["rows"]}
    if "lqr-wheelbase-preview" in rows and "lqr-vehicle" in rows:
        g = lambda a, b, k="seat_acc_rms": f3(rows[a].ratios[k] / rows[b].ratios[k])     # noqa: E731
        ts = rows["mpc-wheelbase-preview"].design.controller.settings.ts
        dt = rows["lqr-vehicle"].design.controller.dt
        out += ["", (f"Preview against none, seat acceleration: the wheelbase preview LQR {g('lqr-wheelbase-preview', 'lqr-vehicle')} "
                     f"× `lqr-vehicle`; the constrained MPC with wheelbase preview {g('mpc-wheelbase-preview', 'lqr-vehicle')} "
                     f"× (it moves every {ts * 1e3:g} ms, the LQR every {dt * 1e3:g} ms); a look-ahead sensor on top "
                     f"{g('mpc-lookahead', 'mpc-wheelbase-preview')} × the wheelbase preview MPC.")]
    budget = 0.8 * 0.5 * v.corner.stroke
    out += ["", (f"A 12 cm bump (1 m long) under both tracks at 30 km/h, 2 s: the MPCs keep each corner's travel "
                 f"within {budget * 1e3:.0f} mm (80 % of the half stroke, soft), the LQRs of the same weights have no "
                 "such limit. QP moves: the moves that needed the QP solver (the others' unconstrained moves met every "
                 "constraint, and are then the QP's solution), those with a travel slack, and the fallbacks to the "
                 "unconstrained move."), "",
            "| design | peak travel [mm] | seat acc | travel (worst corner) | tyre load (worst corner) | QP solves | with travel slack | fallbacks | median solve [ms] | warnings |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for name, ev, info in figs.get("big_bump", []):
        r = ev.ratios
        qp = ((str(info["solves"]), str(info["active"]), str(info["fallbacks"]),
               f"{1e3 * float(np.median(info['solve_times'])):.2f}" if info.get("solve_times") else "–")
              if "solves" in info else ("–",) * 4)
        out.append(f"| `{name}` | {ev.metrics['susp_travel_peak'] * 1e3:.1f} | {f3(r['seat_acc_rms'])} | "
                   f"{f3(r['susp_travel_rms'])} | {f3(r['tyre_load_rms_rel'])} | " + " | ".join(qp) + " | "
                   + ("; ".join(ev.warnings) or "none") + " |")
    hc = registry.vehicle_choices()["sets"].get(v.name, {}).get("hinf-ls-modal")
    if hc:
        fmt = lambda x: "none" if x is None else f"{x:.2f}"      # noqa: E731
        out += ["", (f"`hinf-ls-modal`'s shaping: `python tools/vehicle_hinf.py` ran {len(hc['candidates'])} shapings of "
                     f"heave, pitch and roll around `lqr-vehicle`'s LQR on {hc['road']}; the choice is the lowest seat "
                     "acceleration within 0.98 × the limits on every seed. Crossover: where each mode's own loop gain "
                     "falls through 1 above the band's lower corner (none: never reaches 1)."), "",
                "| k_acc | band [Hz] | eps | crossover heave / pitch / roll [Hz] | seat acc | travel (worst) | tyre load (worst) | within the limits |",
                "|---|---|---|---|---|---|---|---|"]
        for c in hc["candidates"]:
            x = c["crossover_hz"]
            chosen = c["k_acc"] == hc["settings"]["k_acc"] and c["f_low"] == hc["settings"]["f_low"] \
                and c["f_high"] == hc["settings"]["f_high"]
            out.append(f"| {c['k_acc']:g}{' (chosen)' if chosen else ''} | {c['f_low']:g}–{c['f_high']:g} | "
                       f"{c['eps']:.3f} | {fmt(x['heave'])} / {fmt(x['pitch'])} / {fmt(x['roll'])} | "
                       f"{f3(c['ratios']['seat_acc_rms'])} | {f3(c['worst']['susp_travel_rms'])} | "
                       f"{f3(c['worst']['tyre_load_rms_rel'])} | {'yes' if c['feasible'] else 'no'} |")
    if choice:
        n = len(choice.get("candidates", []))
        feas = sum(1 for c in choice.get("candidates", []) if c["feasible"])
        out += ["", (f"`lqr-vehicle`'s weights: `python tools/vehicle_lqr.py` (`hasctl/data/vehicle.json`) ran {n} "
                     f"candidates on the two-track class C road ({choice['road'].split('60 km/h, ')[-1]}), {feas} within "
                     f"0.98 × the limits on every seed; the choice has seat acceleration "
                     f"{f3(choice['ratios']['seat_acc_rms'])} × passive there (mean over the seeds), the "
                     f"decentralised LQR "
                     f"{f3(registry.vehicle_choices()['sets'][v.name]['lqr-decentralised']['ratios']['seat_acc_rms'])}.")]
    sz = registry.vehicle_choices()["sets"].get(v.name, {}).get("sizing")
    if sz:
        q = v.corner.pump_flow
        out += ["", (f"The supply's size (`python tools/vehicle_sizing.py`, {sz['road']}): `lqr-vehicle`'s weights "
                     f"synthesised again for each candidate; it meets when every corner holds 0.98 × the travel and "
                     f"tyre-load limits in a clean run and the ride is within {sz['ride_margin']:g} × the largest shared "
                     f"supply's (seat acceleration {f3(sz['ride_reference'])} × passive). Pump flow in corners' pumps "
                     f"({q * 6e4:.1f} L/min each), gas in corners' accumulators ({v.corner.accumulator_volume * 1e3:g} L "
                     f"each); the pump is a fixed pump at the relief."), "",
                "| supply | pump flow [× corner] | gas [× corner] | seat acc | travel (worst corner) | tyre load (worst corner) | pump power [kW] | meets |",
                "|---|---|---|---|---|---|---|---|"]
        for r in sz["rows"]:
            out.append(f"| {r['layout']} | {r['pump_flow'] / q:g} | {r['gas'] / v.corner.accumulator_volume:g} | "
                       f"{f3(r['seat_acc_rms'])} | {f3(r['susp_travel_rms'])} | {f3(r['tyre_load_rms_rel'])} | "
                       f"{r['pump_power_mean'] / 1e3:.1f} | {'yes' if r['meets'] else 'no'} |")
        b = sz["best"]
        if b.get("shared") and b.get("per-corner"):
            out += ["", (f"The smallest shared supply that meets: {b['shared']['pump_flow'] / q:g} corners' pump flow "
                         f"and {b['shared']['gas'] / v.corner.accumulator_volume:g} corners' gas, "
                         f"{b['shared']['pump_power_mean'] / 1e3:.1f} kW; with a supply per corner: "
                         f"{b['per-corner']['pump_flow'] / q:g} corners' pump flow in all, "
                         f"{b['per-corner']['pump_power_mean'] / 1e3:.1f} kW.")]
    return out + [""]


# --- (b) linear models -----------------------------------------------------------------------------

def linear_figures() -> list[dict]:
    out = []
    for set_name in LINEAR_SETS:
        plant = hasctl.HydraulicSuspension(hasctl.parameters.named(set_name))
        G = plant.linearize(plant.equilibrium())
        units, bal = scale_model(G, method="units").summary(), scale_model(G, method="balance").summary()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            red = reduce_model(scale_model(G).sys, order=8)
        out.append({"set": set_name, "cond_si": units["cond_A_before"], "cond_units": units["cond_A_after"],
                    "cond_bal": bal["cond_A_after"], "modes": modal_analysis(G), "bound": red.bound,
                    "error": red.error, "nstates": G.nstates})
        log(f"linear: {set_name} done")
    return out


def linear_md(figs: list[dict]) -> list[str]:
    out = ["## Linear models", "",
           ("The hydraulic plant linearised at its static equilibrium, valve centred (what "
           "`hasctl linearize --params SET --reduce 8 --json` prints). Condition numbers of A in SI units, "
           "in engineering units (MPa, mm, kN, L/s) and after LAPACK balancing; the balanced truncation of the "
           "unit-scaled model to 8 states with its bound 2·Σ(discarded Hankel singular values) and the "
           "achieved H∞ error."), "",
           "| set | states | cond(A) SI | cond(A) units | cond(A) balanced | truncation to 8: bound | achieved |",
           "|---|---|---|---|---|---|---|"]
    for f in figs:
        out.append(f"| {f['set']} | {f['nstates']} | {f['cond_si']:.2e} | {f['cond_units']:.2e} | {f['cond_bal']:.2e} "
                   f"| {f['bound']:.3g} | {f['error']:.3g} |")
    out.append("")
    for f in figs:
        out += [f"Modes, {f['set']} set (complex pairs once):", "", "| mode | f_n [Hz] | ζ | largest participation |",
                "|---|---|---|---|"]
        for m in f["modes"]:
            if m.imag < 0:
                continue
            part = max(m.participation.items(), key=lambda kv: kv[1])
            out.append(f"| {m.name} | {m.wn_hz:.3g} | {m.zeta:.3g} | {part[0]} {part[1]:.2f} |")
        out.append("")
    return out


# --- (c) robustness -------------------------------------------------------------------------------

def robustness_figures() -> dict:
    params = hasctl.parameters.upgraded()
    out = {}
    for name in ROBUSTNESS_DESIGNS:
        out[name] = robustness(registry.design(name, params))
        log(f"robustness: {name} done")
    return out


def robustness_md(figs: dict) -> list[str]:
    out = ["## Robustness", "",
           ("`hasctl.studies.robustness.robustness` on the upgraded set: the nominal controller on the perturbed "
           "cars of `ROBUSTNESS_CASES`, each against the equally perturbed passive car on `iso-c-60`; travel by its "
           "dynamic part (standard deviation), and the mean travel offset from the passive car's."), "",
           "| design | case | body acc RMS | dynamic travel | tyre load RMS | travel offset [mm] | stable, no stop |",
           "|---|---|---|---|---|---|---|"]
    for name, cases in figs.items():
        for case in ROBUSTNESS_CASES:
            r = cases[case]
            out.append(f"| `{name}` | {case} | {f3(r['body_acc_rms'])} | {f3(r['susp_travel_dyn'])} | "
                       f"{f3(r['tyre_load_rms_rel'])} | {r['travel_offset_mm']:+.1f} | {'yes' if r['stable'] else 'no'} |")
    out.append("")
    return out


# --- (d) faults ------------------------------------------------------------------------------------

def grid_figures() -> list:
    """Every valve design and the ideal-force LQR on the acceptance grid (upgraded set)."""
    from hasctl.studies.grid import evaluate_grid

    params = hasctl.parameters.upgraded()
    out = []
    for name in ("skyhook", "lqr", "lqr-scheduled") + FAULT_DESIGNS[2:] + ("nmpc-scheduled", "nmpc-preview", "ideal-lqr"):
        log(f"acceptance grid: {name}")
        out.append(evaluate_grid(registry.design(name, params)))
    log("acceptance grid: lqr on low-power")
    out.append(evaluate_grid(registry.design("lqr", hasctl.parameters.low_power())))
    return out


def _label(ev) -> str:
    """A grid row's design, with its car when it is not the upgraded one."""
    p = ev.design.params.name
    return f"`{ev.design.name}`" + ("" if p == "upgraded" else f" ({p})")


def grid_md(evs: list) -> list[str]:
    from hasctl.studies.grid import DEFAULT_GRID, GRID_LIMITS

    g = DEFAULT_GRID
    out = ["## The acceptance grid", "",
           (f"Each design on ISO 8608 classes {', '.join(g.classes)} at {', '.join(f'{v:g}' for v in g.speeds_kmh)} km/h "
            f"({g.duration:g} s each, road seeds {g.seed}..{g.seed + len(g.classes) * len(g.speeds_kmh) - 1}) and "
            f"Alleyne's 5 cm bump, against the passive car (same body mass) on the same road, upgraded set "
            f"(`hasctl grid --design NAME --params upgraded`) unless the row names another. The limits hold in every "
            f"cell: travel <= {GRID_LIMITS['susp_travel_rms']:g}, tyre load <= {GRID_LIMITS['tyre_load_rms_rel']:g} x "
            f"passive, no travel stop; comfort is the mean body-acceleration ratio over the ISO cells; pump power the "
            f"mean over them of the pump's mean shaft power."), "",
           ("| design | comfort | comfort (Wk) | worst travel | worst tyre load | cells within the limits | bump peak acc "
            "| pump power [kW] |"),
           "|---|---|---|---|---|---|---|---|"]
    for ev in evs:
        (ct, t), (cf, f) = ev.worst("susp_travel_rms"), ev.worst("tyre_load_rms_rel")
        ok = ev.cells_held
        out.append(f"| {_label(ev)} | {f3(ev.comfort)} | {f3(ev.comfort_wk)} | {f3(t)} ({ct}) | {f3(f)} ({cf}) | "
                   f"{ok} of {len(ev.cells)} | {f3(ev.ratio('bump', 'body_acc_peak'))} | {ev.pump_power / 1e3:.2f} |")
    cells = list(evs[0].cells)
    out += ["", "Per cell, body acceleration / travel / tyre load against passive:", "",
            "| cell | " + " | ".join(_label(ev) for ev in evs) + " |",
            "|---|" + "---|" * len(evs)]
    for c in cells:
        out.append(f"| {c} | " + " | ".join(
            f"{ev.ratio(c, 'body_acc_rms'):.2f} / {ev.ratio(c, 'susp_travel_rms'):.2f} / "
            f"{ev.ratio(c, 'tyre_load_rms_rel'):.2f}" for ev in evs) + " |")
    return out + [""]


def targets_md(evs: list) -> list[str]:
    """The model-based designs against their targets on the grid (upgraded set)."""
    from hasctl.studies.bound import bound_efficiency, stored_bounds, stored_design_bounds, tradeoff_efficiency
    from hasctl.synthesis.hinfls import outer_loop_acts

    by = {ev.design.name: ev for ev in evs if ev.design.params.name == "upgraded"}
    lqr = by["lqr"].comfort
    held = lambda ev: f"{ev.cells_held} of {len(ev.cells)} cells within the limits"  # noqa: E731
    rows = []
    for name, target, factor in (("nmpc", "grid comfort <= 0.95 x `lqr`'s, limits held in every cell", 0.95),
                                 ("nmpc-scheduled", "grid comfort <= 0.95 x `lqr`'s, limits held in every cell", 0.95),
                                 ("lqg", "grid comfort <= 1.05 x `lqr`'s, limits held in every cell", 1.05)):
        ev = by[name]
        rows.append((name, target, f"{ev.comfort / lqr:.3f} x `lqr` ({f3(ev.comfort)} / {f3(lqr)}); {held(ev)}",
                     ev.comfort <= factor * lqr and ev.passed))
    for name in ("mpc-preview", "nmpc-preview"):
        mp = by[name]
        stored = stored_bounds(mp.design.params)
        if stored is None:
            continue
        runs = [hasctl.evaluate(mp.design, b["road"]).ratios for b in stored["bounds"]]
        eff = bound_efficiency(mp.design, runs=runs)
        length, window = stored["bounds"][0]["road_spec"]["duration"], stored["settings"]["window"]
        windows = "one NLP each" if window is None else f"windows of {window:g} s"
        own_study = stored_design_bounds(mp.design.params, name)
        same_roads = own_study is not None and ([b["road_spec"] for b in own_study["bounds"]]
                                                == [b["road_spec"] for b in stored["bounds"]])
        own = tradeoff_efficiency(mp.design, runs=runs if same_roads else None)   # the same runs where it can
        if own is None:
            at_own = ""
        elif own["stale"]:
            at_own = (f"; the bound at its own trade-off is stale (the design's ratios moved {own['moved']:.1%}: "
                      f"`python tools/bound_study.py --at-design {name}`)")
        else:
            lim = own["limits"]
            own_window = own_study["settings"]["window"]
            where = "there" if same_roads else "on its own study's roads"
            where += "" if own_window is None else f", windows of {own_window:g} s"
            at_own = (f"; at its own travel and tyre load ({where}: {lim['susp_travel_rms']:.2f} / "
                      f"{lim['tyre_load_rms_rel']:.2f} x passive, mean), {own['acc'] / own['bound']:.2f} x the bound "
                      f"at those limits ({f3(own['acc'])} / {f3(own['bound'])}; below the design on {own['below']} "
                      f"of {own['roads']} roads"
                      + ("" if own["converged"] == own["roads"] else
                         f"; the NLPs met ipopt's tolerance on {own['converged']} of them, a window on the others "
                         f"stopped at its iteration limit") + ")")
        rows.append((name, "body acc <= 1.15 x the physical limit on the same roads, limits held",
                     (f"{eff['acc'] / eff['bound']:.2f} x the bound at the acceptance limits ({f3(eff['acc'])} / "
                      f"{f3(eff['bound'])} on the study's {eff['roads']} roads of {length:g} s, {windows}){at_own}; {held(mp)}"),
                     eff["acc"] <= 1.15 * eff["bound"] and mp.passed))
    hl = by["hinf-ls"]
    d = hl.design.details
    acts = outer_loop_acts(d, hl.design.controller.info["settings"])
    fc = "none" if d["crossover_hz"] is None else f"{d['crossover_hz']:.2f} Hz"
    fs = "none" if d["shaped_crossover_hz"] is None else f"{d['shaped_crossover_hz']:.2f} Hz"
    idle = registry.hinf_choice().get("best_not_acting")
    price = ("" if idle is None or not acts else
             f"; grid comfort {f3(hl.comfort)} (W_k-weighted {f3(hl.comfort_wk)}), the best candidate of "
             f"`tools/hinf_ls.py` whose loop does not act {f3(idle['grid']['body_acc'])} "
             f"({f3(idle['grid']['body_acc_wk'])})")
    rows.append(("hinf-ls", "limits held in every cell, eps >= 0.25, the outer loop crossing 1 where the shaping puts it",
                 f"{held(hl)}; eps {d['eps']:.3f}; crossover {fc} (shaped plant {fs}){price}",
                 hl.passed and d["eps"] >= 0.25 and acts))
    out = ["### The model-based designs against their targets", "",
           "From the grid runs above (and, for the preview designs, the stored physical-limit study, as on the report's index).", "",
           ("The preview designs are judged against the bound at the acceptance limits (travel <= 1, tyre load <= 1.2 x "
            "passive on each road): the least body acceleration the hardware reaches with the whole allowance. Where "
            "`tools/bound_study.py --at-design NAME` has stored it, the row also gives the bound with the design's own "
            "RMS travel and tyre load on each road as the limits: how far the design is from the best ride at the "
            "allowance it uses. A study solved in windows (`hasctl.studies.bound`; the row says where), each seeing "
            "only its stretch of road and held to the budgets at its end, is an upper estimate of the bound, so a "
            "ratio to it understates how far a design is from the limit. At a design's own trade-off each window is held to the "
            "design's own running budgets, which the design's own history meets; the estimate is still not sure to "
            "ride better than the design, and the row counts the roads where it does."), "",
           "| design | target | measured | met |", "|---|---|---|---|"]
    out += [f"| `{n}` | {t} | {m} | {'yes' if ok else 'no'} |" for n, t, m, ok in rows]
    return out + [""] + prediction_md(by)


def prediction_md(by: dict) -> list[str]:
    """``mpc-preview``'s weights on three prediction models: the equilibrium's, the quasi-linear one, and the
    equilibrium's with the valve flow-linearised (the catalogue's): what each predicts for itself and what the
    plant does, on the physical-limit study's roads and on the judging grid."""
    from hasctl.studies.bound import stored_bounds
    from hasctl.studies.evaluate import evaluate
    from hasctl.studies.grid import evaluate_grid
    from hasctl.studies.quasilinear import fitting_roads, least_damped_mode, linear_prediction, quasilinear_mpc
    from hasctl.synthesis import designs as syn

    fl = by["mpc-preview"]
    params = fl.design.params
    study = stored_bounds(params)
    if study is None or fl.design.controller.inner.problem.flow is None:
        return []
    w = {k: fl.design.details[k] for k in ("limits", "command_limit")}
    kw = registry.preview_kwargs("mpc-preview", w)
    eq = syn.mpc(params, **kw)
    ql, op = quasilinear_mpc(params, roads=fitting_roads(), mpc=kw, iterations=2, every=5)
    roads = [b["road"] for b in study["bounds"]]
    keys = ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel")
    out = ["### The preview MPC's prediction model", "",
           (f"`mpc-preview`'s weights on three prediction models (`docs/designs.md`): the plant linearised at its "
            f"equilibrium; the Jacobians averaged over its own closed loop on ISO 8608 classes A-D "
            f"(`hasctl.studies.quasilinear.quasilinear_mpc`, two iterations, {op.samples} samples); and the "
            f"equilibrium's model with the valve flow-linearised through the measured supply and port pressures "
            f"(`hasctl.synthesis.flowlin`: the catalogue's). Predicted: its unconstrained move closed around its own "
            f"model (`hasctl.studies.quasilinear.linear_prediction`); plant: the closed loop on the nonlinear plant; "
            f"both on the physical-limit study's {len(roads)} roads (mean), ratios to passive. Grid: the judging "
            f"grid's mean comfort and the cells within the limits."), "",
           ("Least damped mode: the design's unconstrained law closed around the plant's model at the equilibrium "
            "(the valve centred, as on a road so smooth that it hardly opens) and around its own model "
            "(`hasctl.studies.quasilinear.least_damped_mode`): damping ratio at its frequency."), "",
           "| model | predicted body acc / travel / tyre | plant body acc / travel / tyre | plant / predicted (body acc) "
           "| grid comfort | cells within the limits | least damped mode, at the equilibrium | on its own model |",
           "|---|---|---|---|---|---|---|---|"]
    pas = [passive_run(params, r) for r in roads]
    for label, d, g, own in (("linearised at the equilibrium", eq, None, None), ("quasi-linear", ql, None, op),
                             ("flow-linearised valve (the catalogue's)", fl.design, fl, None)):
        pred = [linear_prediction(d, r, passive=pp) for r, pp in zip(roads, pas)]
        real = [evaluate(d, r, passive=pp).ratios for r, pp in zip(roads, pas)]
        mp, mr = ({k: float(np.mean([x[k] for x in xs])) for k in keys} for xs in (pred, real))
        g = evaluate_grid(d) if g is None else g
        modes = [least_damped_mode(d, x) for x in (None, own)]
        out.append(f"| {label} | {' / '.join(f3(mp[k]) for k in keys)} | {' / '.join(f3(mr[k]) for k in keys)} | "
                   f"{mr['body_acc_rms'] / mp['body_acc_rms']:.2f} | {f3(g.comfort)} | {g.cells_held} of {len(g.cells)} | "
                   + " | ".join(f"{m['damping']:.3f} at {m['hz']:.2f} Hz" for m in modes) + " |")
    return out + [""]


def faults(duration: float) -> dict:
    params = hasctl.parameters.upgraded()
    designs = [registry.design(n, params) for n in FAULT_DESIGNS]
    t0 = time.perf_counter()
    study = fault_study(designs, duration=duration)
    log(f"faults: {len(study['rows'])} faulted runs in {time.perf_counter() - t0:.1f} s")
    return study


def faults_md(study: dict, duration: float) -> list[str]:
    tail = study["tail"]
    rows = study["rows"]
    met = sum(r["meets_target"] for r in rows)
    out = ["## Fault study", "",
           (f"`hasctl.studies.faults.fault_study` on the upgraded set: ISO 8608 class C at 60 km/h, {duration:g} s "
            f"(road seed 3), each fault of `{', '.join(STUDY_FAULTS)}` from 2 s on. For each run: when the "
            "supervisor tripped after the fault and why, the whole run's RMS body acceleration against the passive "
            f"car on the same road (the target: at most {TARGET_ACC_VS_PASSIVE:g}, no travel stop) and against the "
            f"healthy run, and the last {tail:g} s against the passive car (see docs/faults.md)."), "",
           f"{met} of {len(rows)} runs meet the target.", "",
           ("| design | fault | tripped after [ms] | cause | acc / passive | travel stop | acc / healthy | "
            "acc / passive (tail) | travel / passive (tail) |"), "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lat = "–" if r["trip_latency"] is None else f"{1e3 * r['trip_latency']:.0f}"
        cause = "–" if not r["trip_cause"] else r["trip_cause"] + (f" ({r['trip_signal']})" if r["trip_signal"] else "")
        out.append(f"| `{r['design']}` | {r['fault']} | {lat} | {cause} | {f3(r['acc_vs_passive'])} | "
                   f"{'yes' if r['travel_stop'] else 'no'} | {f3(r['acc_vs_healthy'])} | "
                   f"{f3(r['acc_vs_passive_tail'])} | {f3(r['travel_vs_passive_tail'])} |")
    out.append("")
    warned = [(r, w) for r in rows for w in r["warnings"]]
    if warned:
        out += ["Warnings of the faulted runs:", ""]
        out += [f"* `{r['design']}`, {r['fault']}: {w}" for r, w in warned]
        out.append("")
    return out


# --- the page --------------------------------------------------------------------------------------

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="generate docs/results.md from the project's own runs")
    ap.add_argument("--out", default=str(ROOT / "docs" / "results.md"), help="output file (default docs/results.md)")
    ap.add_argument("--fault-duration", type=float, default=8.0, help="simulated time of each fault-study run [s]")
    args = ap.parse_args(argv)
    if not args.fault_duration > 3.0:
        ap.error(f"--fault-duration {args.fault_duration:g} must exceed 3 s (faults at 2 s, a 3 s tail)")
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    t0 = time.perf_counter()
    m = machine()
    log(f"measuring on {m['platform']}, {m['cpus']} CPUs, commit {m['commit']}")
    rows, skipped = acceptance_table()
    grid = grid_figures()
    vehicle = vehicle_figures()
    lin = linear_figures()
    rob = robustness_figures()
    study = faults(args.fault_duration)
    log("hasctl bench (every design's loop, the Python loop, sweeps, batches, against scipy and python-control)")
    bench = run_bench(duration=10.0, repeats=3)
    wall = time.perf_counter() - t0
    lines = ["# Measured results", "",
             "Generated by `python tools/make_results.py`; do not edit by hand (run the script again instead).", "",
             f"* date: {m['date']}",
             f"* machine: {m['platform']}, {m['processor']}, {m['cpus']} CPUs",
             (f"* versions: Python {m['python']}, casadi {m['casadi']}, control {m['control']}, numpy {m['numpy']}, "
             f"hasctl {m['hasctl']}"),
             f"* commit: {m['commit']}",
             (f"* the script took {wall / 60:.1f} min; load average {_load(m['load'])} at the start, "
             f"{_load(machine()['load'])} at the end (wall-clock figures such as × real time depend on it)"), ""]
    lines += acceptance_md(rows, skipped) + sizing_md(rows) + grid_md(grid) + targets_md(grid) + vehicle_md(vehicle) + linear_md(lin) + robustness_md(rob) + faults_md(study, args.fault_duration)
    lines += ["## Speed", "",
              ("`hasctl bench` on this machine (wall-clock medians; the peers run shorter records because they are "
               "slow, and every figure is per simulated second): the catalogue LQR's route through each engine, "
               "scipy's `solve_ivp` and python-control's `input_output_response` on the same loop, then every "
               "catalogue design on the engine it runs on, a controller written in Python, a sweep's perturbed "
               "cars and a batch of roads."), "", "```", format_bench(bench), "```", ""]
    lines += ["## Other measurements", "",
              ("Timings and solver comparisons are measured by the benchmarks, each printing its own table: "
              "`python benchmarks/plant_figures.py` (equilibrium residual, drift, power balance, open-loop speed), "
              "`python benchmarks/long_run.py` (an hour of road: wall time and peak memory), "
              "`python benchmarks/mpc_speed.py` (QP solve times and peer MPC tools), "
              "`python benchmarks/mpc_realtime.py` (MPC loops against real time), "
              "`python benchmarks/sweep_scaling.py` (sweep throughput per worker), "
              "`python benchmarks/export_step.py` (time per step of the C exports), "
              "`python benchmarks/report_time.py` (the report's wall time). The design studies are in `tools/` "
              "(docs/designs.md)."), ""]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines))
    log(f"wrote {out} in {wall:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
