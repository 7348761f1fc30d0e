"""Command-line interface: ``hasctl COMMAND [options]``.

Bad input gives one line on stderr and exit code 2; numerical trouble one line and exit code 1.
``--json`` prints exactly one JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import textwrap
from pathlib import Path

from .files import check_writable, write_atomic
from .model.parameters import SETS, SUPPLY_LAYOUTS, VEHICLE_SETS
from .model.roads import VEHICLE_ROAD_SPELLINGS
from .simulation.result import _plain

__all__ = ["DEFAULT_PARAMS", "main", "si_unit"]

#: the parameter set every command uses without ``--params``: the car the catalogue's designs are made for
DEFAULT_PARAMS = "upgraded"
PARAMS_HELP = (f"parameter set: {', '.join(SETS)} (default {DEFAULT_PARAMS}, the car the catalogue's designs "
               f"are made for; 'hasctl params --list' says how they differ)")

def si_unit(name: str) -> str | None:
    """SI unit of a plant signal (state, input or output) by name (:data:`hasctl.model.units.SIGNALS`);
    None for a name without a known unit.

    Examples
    --------
    >>> si_unit("p_supply"), si_unit("q_line_a"), si_unit("spring_ext"), si_unit("valve_command")
    ('Pa', 'm^3/s', 'm', '-')
    """
    from .model.units import SIGNALS

    return SIGNALS[name][0] if name in SIGNALS else None


class UsageError(Exception):
    """Bad command-line input (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def _emit_json(obj) -> None:
    sys.stdout.write(json.dumps(_plain(obj), indent=None, sort_keys=False) + "\n")


#: the coarsest control interval simulate takes [s]: a tenth of the ~10 Hz wheel-hop period
MAX_DT = 0.01
#: the longest road a bound's NLP takes through the CLI [s]
MAX_BOUND_S = 10.0


def _out_dir(path: str | None) -> Path | None:
    """``--out``, checked before any work: it must be (or become) a folder a file can be written in."""
    if path is None:
        return None
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"hasctl: --out: {path!r} exists and is not a directory")
    try:
        check_writable(p)
    except OSError as exc:
        raise UsageError(f"hasctl: --out: cannot write to {path!r} ({exc.strerror or exc})") from None
    return p



# --- commands ---------------------------------------------------------------------------------------
def _cmd_reproduce_seed(args) -> int:
    from .studies.seed import format_report, plot_runs, reproduce_seed

    from .model.roads import MAX_SAMPLES

    if not 1e-3 <= args.duration <= MAX_SAMPLES * 1e-3:          # the seed's 1 ms output grid
        raise UsageError(f"hasctl reproduce-seed: --duration {args.duration:g} must be between 0.001 and "
                         f"{MAX_SAMPLES * 1e-3:g} s (1 ms output steps)")
    out_dir = _out_dir(args.out)
    out = reproduce_seed(duration=args.duration, keep=out_dir is not None)
    files = []
    if out_dir is not None:
        files = plot_runs(out, out_dir)
        out.pop("runs")
        write_atomic(out_dir / "seed.json", json.dumps(_plain(out), indent=1))
        write_atomic(out_dir / "seed.txt", format_report(out) + "\n")
        files += [str(out_dir / "seed.json"), str(out_dir / "seed.txt")]
    if args.json:
        _emit_json(out)
    else:
        print(format_report(out))
        for f in files:
            print(f"wrote {f}")
    return 0


def _cmd_linearize(args) -> int:
    import dataclasses

    import numpy as np

    from .linear.family import PLANTS
    from .linear.modes import format_modes, modal_analysis
    from .model.operating import EquilibriumError
    from .model.parameters import named
    from .linear.scaling import scale_model

    about_opts = [o for o, v in (("--road", args.road), ("--speed-kmh", args.speed_kmh), ("--duration", args.duration),
                                 ("--seed", args.seed)) if v is not None]
    if args.about is None and about_opts:
        raise UsageError(f"hasctl linearize: {', '.join(about_opts)} only apply with --about DESIGN")
    if args.vehicle == "full":
        if args.about is not None:
            raise UsageError("hasctl linearize: --about is for the quarter car (drop it, or --vehicle quarter)")
        return _linearize_vehicle(args)
    if args.supply_layout is not None:
        raise UsageError("hasctl linearize: --supply-layout needs --vehicle full")
    if args.units == "engineering" and args.states == "si":
        raise UsageError("hasctl linearize: --states si goes with --units si")
    params = named(_quarter_params(args.params, "linearize"))
    if args.sprung_mass is not None:
        params = dataclasses.replace(params, sprung_mass=args.sprung_mass)
    plant = PLANTS[args.plant](params)
    inputs = {}
    if args.valve_command is not None:
        if args.plant != "hydraulic":
            raise UsageError("hasctl linearize: --valve-command needs --plant hydraulic")
        if not -1.0 <= args.valve_command <= 1.0:
            raise UsageError(f"hasctl linearize: --valve-command {args.valve_command:g} is outside [-1, 1]")
        inputs["valve_command"] = args.valve_command
    op = plant.equilibrium(**inputs)
    if not (math.isfinite(op.residual) and np.all(np.isfinite(op.x))):     # e.g. an absurd --sprung-mass
        raise EquilibriumError(f"{plant.name}: no finite equilibrium (residual {op.residual}) with these parameters")
    about = run = None
    if args.about is not None:
        op, about, run = _quasilinear_about(args, params, plant, op)
    G = plant.linearize(op)
    shown = plant.linearize(op, units=args.units, states=args.states)          # the A, B, C, D printed
    modes = modal_analysis(G)
    scaled = {m: scale_model(G, method=m).summary() for m in ("units", "balance")}
    obj = {"plant": plant.name, "params": params.name, "state_names": list(plant.state_names),
           "input_names": list(plant.input_names), "output_names": list(plant.output_names),
           "units_system": args.units, "state_units_system": args.states, "units": shown.units,
           "A": shown.A, "B": shown.B, "C": shown.C, "D": shown.D, "operating_point": op.as_dict(),
           "modes": [m.as_dict() for m in modes],
           "condition": {"A_si": scaled["units"]["cond_A_before"],
                         "A_units": scaled["units"]["cond_A_after"],
                         "A_balanced": scaled["balance"]["cond_A_after"]}}
    obj["operating_point"].setdefault("quasilinear", False)
    if about is not None:
        obj["about"] = {"design": args.about, **run, "samples": op.samples}
    if args.reduce is not None:
        from .linear.reduction import reduce_model

        if not 0 < args.reduce <= G.nstates:
            raise UsageError(f"hasctl linearize: --reduce {args.reduce} must be in 1..{G.nstates}")
        red = reduce_model(scale_model(G).sys, order=args.reduce)
        obj["reduction"] = {"order": args.reduce, "hsv": red.hsv, "bound": red.bound, "error": red.error}
    if args.json:
        _emit_json(obj)
        return 0
    np.set_printoptions(linewidth=160, precision=4)
    where = about or ', '.join(f'{k}={v:g}' for k, v in inputs.items()) or 'the reference equilibrium'
    print(f"{plant.name} ({params.name} parameters) at {where}: "
          f"{G.nstates} states, residual {op.residual:.1e}; A, B, C, D in "
          f"{'SI units' if args.units == 'si' else 'engineering units (mm, MPa, kN, L/s)'}")
    for label, kind in (("states ", "states"), ("inputs ", "inputs"), ("outputs", "outputs")):
        print(f"{label}:", ", ".join(f"{n} [{u}]" for n, u in obj["units"][kind].items()))
    for key in ("A", "B", "C", "D"):
        print(f"{key} =\n{np.asarray(obj[key])}")
    print("\nmodes:")
    print(format_modes(modes))
    c = obj["condition"]
    print(f"\ncond(A): SI {c['A_si']:.2e}, engineering units {c['A_units']:.2e}, balanced {c['A_balanced']:.2e}")
    if "reduction" in obj:
        r = obj["reduction"]
        print(f"balanced truncation to {r['order']} states (scaled model): error bound {r['bound']:.3g}, "
              f"achieved ||G - Gr||_inf {r['error']:.3g}")
    return 0


def _quasilinear_about(args, params, plant, op):
    """``--about DESIGN``: the quasi-linear point of the design's closed loop on the road of ``--road`` etc.,
    a line saying what it is, and the run (road, speed, duration, seed, the defaults filled in)."""
    import numpy as np
    from .errors import SimulationError
    from .model.operating import quasilinear_point
    from .model.roads import parse_road
    from .simulation.closedloop import simulate

    if args.plant != "hydraulic" or args.valve_command is not None or args.sprung_mass is not None:
        raise UsageError("hasctl linearize: --about averages the hydraulic car's Jacobians over a design's run: it "
                         "takes --plant hydraulic, and neither --valve-command nor --sprung-mass")
    design = _one_design(args.about, params, 1e-3, "linearize")
    if design.plant != "hydraulic" or design.controller is None:
        raise UsageError(f"hasctl linearize: --about {args.about}: the design must drive the hydraulic car's valve")
    run = {"road": args.road or "iso8608:C", "speed_kmh": args.speed_kmh or 60.0, "duration": args.duration or 10.0,
           "seed": 1 if args.seed is None else args.seed}
    v, T, seed = run["speed_kmh"], run["duration"], run["seed"]
    road = parse_road(run["road"], speed=v / 3.6, duration=T, seed=seed)
    res = simulate(design.build_plant(), design.controller, road, name=design.name)
    if not (np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.u))):
        raise SimulationError(f"hasctl linearize: --about {args.about}: the run on {road.name} did not stay finite")
    q = quasilinear_point(plant, res.x, res.u, origin=op, source=f"{design.name} on {road.name} at {v:g} km/h, "
                          f"{T:g} s, seed {seed}")
    return q, f"the Jacobians averaged over {q.samples} samples of {q.source} (quasi-linear)", run


def _quarter_params(name, command) -> str:
    """The quarter car's parameter set of ``--params`` (default :data:`DEFAULT_PARAMS`)."""
    from .model.parameters import VEHICLE_SETS

    if name is None:
        return DEFAULT_PARAMS
    if name in VEHICLE_SETS:
        raise UsageError(f"hasctl {command}: --params {name} is a full-vehicle set: add --vehicle full")
    return name


def _vehicle_params(args, command):
    """The full vehicle's parameters of ``--params`` (default saloon) and ``--supply-layout``."""
    import dataclasses

    from .model.parameters import SETS, VEHICLE_SETS, named_vehicle

    name = args.params or "saloon"
    if name in SETS:
        raise UsageError(f"hasctl {command}: --params {name} is a quarter-car set; full-vehicle sets: "
                         f"{', '.join(VEHICLE_SETS)}")
    v = named_vehicle(name)
    if args.supply_layout is not None:
        v = dataclasses.replace(v, supply_layout=args.supply_layout)
    return v


def _linearize_vehicle(args) -> int:
    import numpy as np

    from .model.vehicle import FullVehicle, PassiveVehicle, warp_free

    if args.plant == "ideal-force":
        raise UsageError("hasctl linearize: --vehicle full takes --plant hydraulic or passive")
    for opt, val in (("--sprung-mass", args.sprung_mass), ("--reduce", args.reduce), ("--valve-command", args.valve_command)):
        if val is not None:
            raise UsageError(f"hasctl linearize: {opt} is for the quarter car (drop it, or --vehicle quarter)")
    if args.units != "si" or args.states != "engineering":
        raise UsageError("hasctl linearize: --vehicle full gives SI inputs and outputs and scaled states "
                         "(drop --units and --states)")
    v = _vehicle_params(args, "linearize")
    plant = (FullVehicle if args.plant == "hydraulic" else PassiveVehicle)(v)
    op = plant.reference
    G = plant.linearize(op)
    Gr, _, _ = warp_free(G, plant)
    ev = np.linalg.eigvals(Gr.A)
    osc = sorted({(round(abs(e) / (2 * np.pi), 6), round(-e.real / abs(e), 6)) for e in ev if e.imag > 1e-9})
    obj = {"plant": plant.name, "vehicle": "full", "params": v.name, "supply_layout": v.supply_layout,
           "state_names": list(plant.state_names), "input_names": list(plant.input_names),
           "output_names": list(plant.output_names), "state_coordinates": "scaled",
           "state_scale": list(plant.state_scale), "A": G.A, "B": G.B, "C": G.C, "D": G.D,
           "operating_point": op.as_dict(),
           "modes": [{"frequency_hz": f, "damping": z} for f, z in osc],
           "warp_eigenvalue": float(min(np.linalg.eigvals(G.A), key=abs).real)}
    if args.json:
        _emit_json(obj)
        return 0
    print(f"{plant.name} ({v.name}, {v.supply_layout} supply) at the reference equilibrium: {G.nstates} states "
          f"(scaled by the plant's state scales), {len(plant.input_names)} inputs, {len(plant.output_names)} outputs; "
          f"residual {op.residual:.1e}")
    print(f"the road's warp: eigenvalue {obj['warp_eigenvalue']:.1e} (no valve reaches it; designs use the warp-free "
          f"model)")
    print("oscillatory modes (warp-free model):")
    for m in obj["modes"]:
        print(f"  {m['frequency_hz']:10.3f} Hz  damping {m['damping']:.3f}")
    return 0


def _cmd_designs(args) -> int:
    from .registry import CATALOGUE, VEHICLE_CATALOGUE

    if args.vehicle == "full":
        CATALOGUE = VEHICLE_CATALOGUE          # noqa: N806 - the full vehicle's catalogue, listed the same way
    if args.json:
        _emit_json({"designs": [{"name": d.name, "plant": d.plant, "summary": d.summary} for d in CATALOGUE.values()]})
        return 0
    wn = max(14, *(len(d.name) for d in CATALOGUE.values()))
    wp = max(10, *(len(d.plant) for d in CATALOGUE.values()))
    for d in CATALOGUE.values():
        print(f"{d.name:{wn}s} {d.plant:{wp}s} {d.summary}")
    return 0


def _parse_noise(items, command: str = "simulate", *, positive: bool = False) -> dict:
    out = {}
    for item in items or []:
        name, sep, val = item.partition("=")
        if not sep:
            raise UsageError(f"hasctl {command}: --noise {item!r}: expected NAME=STD, e.g. body_acc=0.05")
        try:
            v = float(val)
        except ValueError:
            raise UsageError(f"hasctl {command}: --noise {item!r}: {val!r} is not a number") from None
        if not (math.isfinite(v) and (v > 0 if positive else v >= 0)):
            raise UsageError(f"hasctl {command}: --noise {item!r}: the std must be a "
                             f"{'positive' if positive else 'non-negative'} number")
        out[name] = v
    return out


def _one_design(spec: str, params, dt: float, command: str):
    """The one design ``spec`` names (a catalogue name or ``script.py:function``)."""
    from . import registry

    if not registry.is_script(spec):
        registry.get(spec)                          # validate the name before any work
    designs = registry.load(spec, params, dt=dt)
    if len(designs) != 1:
        raise UsageError(f"hasctl {command}: --design {spec!r} gives {len(designs)} designs "
                         f"({', '.join(d.name for d in designs)}); {command} takes one")
    return designs[0]


def _cmd_simulate(args) -> int:
    from .simulation.closedloop import simulate
    from .simulation.metrics import METRIC_UNITS
    from .model.parameters import named
    from .model.roads import parse_road

    if args.dt > MAX_DT:
        raise UsageError(f"hasctl simulate: --dt {args.dt:g} s is too coarse: the control interval must resolve the "
                         f"wheel-hop mode near 10 Hz, at most {MAX_DT:g} s")
    out_dir = _out_dir(args.out)
    if args.delay > args.duration:                  # the delay line would outgrow the run (and memory)
        raise UsageError(f"hasctl simulate: --delay {args.delay:g} s is longer than --duration {args.duration:g} s")
    if args.vehicle == "full":
        return _simulate_vehicle(args, out_dir)
    if args.supply_layout is not None:
        raise UsageError("hasctl simulate: --supply-layout needs --vehicle full")
    params = named(_quarter_params(args.params, "simulate"))
    noise = _parse_noise(args.noise)
    road = parse_road(args.road, speed=args.speed_kmh / 3.6, duration=args.duration, seed=args.seed, dt=args.dt)
    design = _one_design(args.design, params, args.dt, "simulate")
    plant, controller = design.build_plant(), design.controller
    if args.noise is None:
        noise = dict(design.sensor_noise)           # the design's stated sensors
    fault = None
    if args.fault is not None:
        from .model.faults import parse_fault

        try:
            fault = parse_fault(args.fault)
        except ValueError as exc:
            raise UsageError(f"hasctl simulate: --fault: {exc}") from None
        if fault.time > args.duration:
            raise UsageError(f"hasctl simulate: --fault at {fault.time:g} s is after the end of the run "
                             f"(--duration {args.duration:g} s)")
    run = dict(noise=noise, delay=args.delay, seed=args.seed, engine=args.engine,
               progress=None if not args.json else sys.stderr.isatty(), name=design.name)
    res = simulate(plant, controller, road, fault=fault, **run)
    summary = res.summary()
    summary.update({"seed": args.seed, "speed_kmh": args.speed_kmh, "params": params.name})
    summary["units"] = {k: METRIC_UNITS[k] for k in res.metrics}    # a KeyError here is a metric without a unit
    healthy = None
    if fault is not None:             # the degradation against the healthy run on the same road
        healthy = simulate(plant, controller, road, **run).metrics
        summary["healthy_metrics"] = healthy
        summary["degradation"] = {k: (v / healthy[k] if isinstance(v, float) and healthy.get(k) else None)
                                  for k, v in res.metrics.items() if not isinstance(v, str)}
    files = res.save(out_dir, stem=design.name) if out_dir is not None else []
    if args.json:
        _emit_json(summary)
        return 0
    print(f"{design.name} ({params.name} parameters) on {road.name} at {args.speed_kmh:g} km/h, "
          f"{args.duration:g} s, seed {args.seed}" + (f", sensor noise {noise}" if noise else ""))
    if healthy is not None:
        print(f"fault {fault}; columns: faulted, healthy, ratio")
    for k, v in res.metrics.items():
        val = v if isinstance(v, str) else f"{v:.5g}"
        tail = ""
        if healthy is not None and not isinstance(v, str):
            h = healthy[k]
            tail = f" {h:14.5g} " + (f"{v / h:8.3f}" if h else f"{'-':>8s}")
        print(f"  {k:28s} {val:>14s}{tail} {METRIC_UNITS.get(k, '')}")
    for w in res.warnings:
        print(f"  warning: {w}")
    i = res.info
    print(f"  engine {i['engine']}, {i['wall_s']:.3f} s wall = {i['realtime_factor']:.0f}x real time"
          f" (build {i['build_s']:.2f} s, cached compile: {i['cache_hit']})")
    for f in files:
        print(f"wrote {f}")
    return 0


def _simulate_vehicle(args, out_dir) -> int:
    """``hasctl simulate --vehicle full``: a full-vehicle design and the passive full vehicle on a two-track road."""
    from .model.roads import parse_vehicle_road
    from .registry import VEHICLE_CATALOGUE, vehicle_design
    from .simulation.metrics import METRIC_UNITS
    from .studies.evaluate import evaluate

    if args.fault is not None:
        raise UsageError("hasctl simulate: --fault is modelled on the quarter car; drop it with --vehicle full")
    if args.design not in VEHICLE_CATALOGUE:
        raise UsageError(f"hasctl simulate: --design {args.design!r} is no full-vehicle design; full-vehicle designs: "
                         f"{', '.join(VEHICLE_CATALOGUE)}")
    v = _vehicle_params(args, "simulate")
    road = parse_vehicle_road(args.road, speed=args.speed_kmh / 3.6, duration=args.duration, seed=args.seed,
                              dt=args.dt, track=v.track_front, wheelbase=v.wheelbase)
    design = vehicle_design(args.design, v, dt=args.dt)
    noise = _parse_noise(args.noise) if args.noise is not None else None
    ev = evaluate(design, road, noise=noise, seed=args.seed, engine=args.engine)
    res = ev.result
    summary = res.summary()
    summary.update({"vehicle": "full", "seed": args.seed, "speed_kmh": args.speed_kmh, "params": v.name,
                    "supply_layout": v.supply_layout, "ratios": ev.ratios,
                    "units": {k: METRIC_UNITS[k] for k in res.metrics}})
    files = res.save(out_dir, stem=design.name) if out_dir is not None else []
    if args.json:
        _emit_json(summary)
        return 0
    print(f"{design.name} on the full vehicle ({v.name}, {v.supply_layout} supply) on {road.name} at "
          f"{args.speed_kmh:g} km/h, {args.duration:g} s, seed {args.seed}; columns: value, ratio to passive")
    for k, val in res.metrics.items():
        r = ev.ratios.get(k)
        shown = val if isinstance(val, str) else f"{val:.5g}"
        print(f"  {k:28s} {shown:>14s} {'' if r is None else f'{r:8.3f}'} {METRIC_UNITS.get(k, '')}")
    for w in res.warnings:
        print(f"  warning: {w}")
    i = res.info
    print(f"  engine {i['engine']}, {i['wall_s']:.3f} s wall = {i['realtime_factor']:.0f}x real time")
    for f in files:
        print(f"wrote {f}")
    return 0


def _cmd_bound(args) -> int:
    from .model.parameters import named
    from .model.roads import parse_road
    from .studies.bound import RATIO_KEYS, BoundSettings, bound

    if args.duration > MAX_BOUND_S:
        raise UsageError(f"hasctl bound: --duration {args.duration:g} s: a bound takes at most {MAX_BOUND_S:g} s of "
                         f"road (its NLP grows with the road; use several seeds)")
    if args.commit is not None and args.window is None:
        raise UsageError("hasctl bound: --commit needs --window (the seconds each window keeps)")
    if args.power_budget is not None and args.window is not None:
        raise UsageError("hasctl bound: --power-budget holds over the whole road: give it without --window")
    params = named(args.params)
    if args.at_design is not None:
        from .studies.bound import check_at_design

        try:
            check_at_design(args.at_design, params, option="--at-design")
        except ValueError as exc:
            raise UsageError(f"hasctl bound: {exc}") from None
    road = parse_road(args.road, speed=args.speed_kmh / 3.6, duration=args.duration, seed=args.seed)
    try:
        settings = BoundSettings(max_iter=args.max_iter, slew=args.slew, transcription=args.transcription,
                                 window=args.window, commit=args.commit)
    except ValueError as exc:
        raise UsageError(f"hasctl bound: {exc}") from None
    b = bound(params, road, settings=settings, power_budget=args.power_budget, at_design=args.at_design)
    obj = b.to_json()
    obj.update({"params": params.name, "seed": args.seed, "speed_kmh": args.speed_kmh, "success": b.success})
    if args.json:
        _emit_json(obj)
        return 0
    print(f"physical limit of the {params.name} hardware on {road.name} at {args.speed_kmh:g} km/h, "
          f"{args.duration:g} s, seed {args.seed} (the whole road known; travel <= "
          f"{b.limits['susp_travel_rms']:.4g} and tyre load <= {b.limits['tyre_load_rms_rel']:.4g} x passive)")
    win = (f" in {b.info['windows']} windows of {b.info['window']:g} s committing {b.info['commit']:g} s"
           if "windows" in b.info else "")
    if args.at_design is not None:
        own = b.info["design_ratios"]
        print(f"  at {args.at_design}'s own trade-off: its travel and tyre load on this road are the limits; it rides "
              f"body acc {own['body_acc_rms']:.4f} x passive")
    print(f"  ipopt: {b.status} after {b.iterations} iterations{win}, {b.solve_s:.1f} s")
    print(f"  {'ratio to passive':28s} {'NLP':>10s} {'replay':>10s}")
    for k in RATIO_KEYS:
        print(f"  {k:28s} {b.ratios[k]:10.4f} {b.replay_ratios[k]:10.4f}")
    if args.power_budget is not None:
        print(f"  {'pump power [W] (budget ' + format(args.power_budget, 'g') + ')':28s} "
              f"{b.metrics['pump_power_mean']:10.1f} {b.replay.metrics['pump_power_mean']:10.1f}")
    for w in b.warnings:
        print(f"  warning: {w}")
    return 0


def _cmd_identify(args) -> int:
    from .identification import identify, load_record
    from .model.parameters import named
    from .report.identify_page import write_identification

    params = named(args.params)
    files = [f.strip() for f in args.data.split(",") if f.strip()]
    if not files:
        raise UsageError("hasctl identify: --data names no file; give FILE[,FILE] (CSV or NPZ records)")
    noise = _parse_noise(args.noise, "identify", positive=True) if args.noise else None
    records = [load_record(f) for f in files]
    fit = [f.strip() for f in args.fit.split(",") if f.strip()]
    out = _out_dir(args.out)
    offsets = None if args.offsets is None else tuple(o.strip() for o in args.offsets.split(",") if o.strip())
    ident = identify(records, params, fit, noise=noise, offsets=offsets, max_iter=args.max_iter)
    obj = ident.to_json()
    written = write_identification(ident, out) if out is not None else []
    if args.json:
        _emit_json(obj)
        return 0
    print(f"identification of {', '.join(ident.fit)} on the {params.name} set from {len(records)} record(s) "
          f"({', '.join(r.name for r in records)}: {', '.join(records[0].measured)} every "
          f"{records[0].dt * 1e3:g} ms); ipopt {ident.status} after {ident.iterations} iterations, "
          f"{ident.seconds:.1f} s; reduced chi-square {ident.chi2:.3f}")
    print(f"  {'field':26s} {'prior':>11s} {'fitted':>11s} {'95 % interval':>25s}  unit")
    for f in ident.fit:
        lo, hi = ident.ci95[f]
        iv = "not identifiable" if not math.isfinite(lo) else f"[{lo:.5g}, {hi:.5g}]"
        print(f"  {f:26s} {getattr(params, f):11.5g} {ident.estimate[f]:11.5g} {iv:>25s}  "
              f"{obj['units'][f]}")
    for w in ident.warnings:
        print(f"  warning: {w}")
    for f in written:
        print(f"wrote {f}")
    return 0


def _cmd_experiment(args) -> int:
    from .identification import experiments
    from .model.parameters import named

    params = named(args.params)
    if args.out and Path(args.out).suffix.lower() not in (".csv", ".npz"):
        raise UsageError(f"hasctl experiment: --out {args.out!r}: the file must end in .csv or .npz")
    kw = {"duration": args.duration, "amplitude": args.amplitude, "dt": args.dt}
    if args.kind == "multisine":
        ex = experiments.multisine(seed=args.seed, f_low=args.f_low, f_high=args.f_high, **kw)
    elif args.kind == "sine-sweep":
        ex = experiments.sine_sweep(f_low=args.f_low, f_high=args.f_high, **kw)
    else:
        ex = experiments.steps(amplitude=args.amplitude, hold=args.hold, repeats=args.repeats, dt=args.dt)
    fields = [f.strip() for f in args.fit.split(",") if f.strip()]
    peaks = experiments.check(params, ex)
    ranks = experiments.sensitivity(params, ex, fields)
    if args.out:
        out = Path(args.out)
        _out_dir(str(out.parent) if str(out.parent) else ".")
        experiments.write(ex, out)
    if args.json:
        _emit_json({"excitation": ex.name, "duration": float(ex.t[-1]), "dt": ex.dt, "check": peaks,
                    "sensitivity": ranks, "file": args.out})
        return 0
    print(f"{ex.name}, {ex.t[-1]:g} s at {ex.dt * 1e3:g} ms, peak command {abs(ex.command).max():.3g}, on the "
          f"{params.name} set: travel peak {peaks['travel_peak'] * 1e3:.2f} mm, spool peak {peaks['spool_peak']:.3f}")
    print(f"  {'rank':>4s} {'field':26s} {'sensitivity':>12s} {'rel. stderr':>12s} {'collinearity':>13s}")
    for r in ranks:
        print(f"  {r['rank']:4d} {r['field']:26s} {r['sensitivity']:12.4g} {r['stderr_rel']:12.3g} "
              f"{r['collinearity']:13.3g}")
    print("  sensitivity: noise standard deviations per sample a 100 % change moves the recorded outputs (RMS); "
          "collinearity above about 15: the fields up to that rank are not identifiable together")
    if args.out:
        print(f"wrote {args.out}")
    return 0


def _cmd_grid(args) -> int:
    from .model.parameters import named
    from .studies.grid import RoadGrid, evaluate_grid

    params = named(args.params)
    design = _one_design(args.design, params, 1e-3, "grid")
    try:
        grid = RoadGrid(duration=args.duration, seed=args.seed)
    except ValueError as exc:
        raise UsageError(f"hasctl grid: {exc}") from None
    g = evaluate_grid(design, grid)
    if args.json:
        _emit_json(g.summary())
        return 0
    print(f"{design.name} ({params.name} parameters) on the acceptance grid: ISO 8608 classes "
          f"{', '.join(grid.classes)} at {', '.join(f'{v:g}' for v in grid.speeds_kmh)} km/h ({grid.duration:g} s "
          f"each), and the bump; ratios to the passive car on the same road")
    print(f"  {'cell':6s} {'body acc':>9s} {'Wk acc':>9s} {'travel':>9s} {'tyre':>9s} {'peak acc':>9s}")
    for r in g.table():
        print(f"  {r['cell']:6s} {r['body_acc_rms']:9.3f} {r['body_acc_wk_rms']:9.3f} {r['susp_travel_rms']:9.3f} "
              f"{r['tyre_load_rms_rel']:9.3f} {r['body_acc_peak']:9.3f}" + ("" if r["meets"] else "  breaks a limit"))
    print(f"  comfort (mean body acc over the ISO cells) {g.comfort:.3f}, weighted {g.comfort_wk:.3f}")
    print("  meets travel <= 1.0 and tyre load <= 1.2 x passive in every cell" if g.passed else
          "  breaks: " + "; ".join(g.failures))
    return 0


def _cmd_bench(args) -> int:
    from .studies.bench import format_bench, run_bench

    b = run_bench(duration=args.duration, repeats=args.repeats, peer_duration=args.peer_duration,
                  peers=not args.no_peers)
    if args.json:
        _emit_json(b)
    else:
        print(format_bench(b))
    return 0


def _designs_arg(text: str, params) -> list:
    """``--designs A,B,script.py:fn`` -> catalogue names (validated, built later) and script designs."""
    from . import registry

    out = []
    for item in (s.strip() for s in text.split(",") if s.strip()):
        if registry.is_script(item):
            out += registry.load(item, params)
        else:
            registry.get(item)
            out.append(item)
    if not out:
        raise UsageError("hasctl: --designs: give at least one design")
    return out


def _cmd_report(args) -> int:
    from .model.parameters import named
    from .report import DEFAULT_DESIGNS, report

    if args.vehicle == "full":
        from .report.vehicle_page import VEHICLE_DESIGNS, vehicle_report

        v = _vehicle_params(args, "report")
        from .registry import VEHICLE_CATALOGUE

        names = [d.strip() for d in args.designs.split(",") if d.strip()] if args.designs else list(VEHICLE_DESIGNS)
        unknown = [n for n in names if n not in VEHICLE_CATALOGUE]
        if unknown or not names:
            raise UsageError(f"hasctl report: unknown full-vehicle design {(unknown or [''])[0]!r}; full-vehicle "
                             f"designs: {', '.join(VEHICLE_CATALOGUE)}")
        try:
            page = vehicle_report(names, params=v, out=_out_dir(args.out))
        except ValueError as exc:
            raise UsageError(f"hasctl report: {exc}") from None
        print(f"wrote {page}")
        return 0
    if args.supply_layout is not None:
        raise UsageError("hasctl report: --supply-layout needs --vehicle full")
    params = named(_quarter_params(args.params, "report"))
    out = _out_dir(args.out)
    designs = _designs_arg(args.designs, params) if args.designs else list(DEFAULT_DESIGNS)
    if args.designs and "passive" not in designs:
        designs = ["passive"] + designs
    files = report(designs, params=params, out=out, workers=args.jobs, identification=not args.no_identification)
    print(f"wrote {len(files)} pages; open {files[0]}")
    return 0


def _cmd_sweep(args) -> int:
    from .model.parameters import named
    from .registry import resolve
    from .report.sweep_page import write_report
    from .studies.sweep import SweepSpec, parse_vary, run_sweep, summarise

    try:
        vary = parse_vary(args.vary)
        params = named(args.params)
        spec = SweepSpec(designs=tuple(resolve(_designs_arg(args.designs, params), params)),
                         vary=vary, road_classes=tuple(c.strip().upper() for c in args.road_class.split(",")),
                         speeds_kmh=tuple(_finite_float(v) for v in args.speed_kmh.split(",")),
                         road_seeds=tuple(int(v) for v in args.road_seeds.split(",")), samples=args.samples,
                         seed=args.seed, duration=args.duration)
    except (ValueError, argparse.ArgumentTypeError, KeyError) as exc:
        text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
        raise UsageError(f"hasctl sweep: {str(text).removeprefix('sweep: ')}") from None
    out = _out_dir(args.out)
    res = run_sweep(spec, out=out, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                    progress=sys.stderr.isatty())
    page = write_report(res["rows"], spec, out)
    summ = summarise(res["rows"], spec)
    if args.json:
        _emit_json({"ran": res["ran"], "skipped": res["skipped"], "failed": res["failed"], "wall_s": res["wall_s"],
                    "results": res["path"], "report": page, "summary": summ, "units": _sweep_units(spec)})
        return 0
    print(f"{res['ran']} runs ({res['skipped']} resumed, {res['failed']} failed) in {res['wall_s']:.1f} s; "
          f"{res['path']}, {page}")
    for d, s in summ.items():
        print(f"  {d:10s} meets the limits in {100 * s['meets_fraction']:.0f} % of {s['runs'] - s['failed']} runs"
              + "".join(f"; worst {m} x{w['ratio']:.3f} ({w['case']})" for m, w in s["worst"].items()))
    return 0


def _cmd_size(args) -> int:
    from .model.parameters import named
    from .report.size_page import conclude
    from .studies.sizing import SizeSpec, parse_ranges, run_size

    try:
        if not args.vary:
            raise ValueError("give at least one --vary VARIABLE=LO:HI")
        if args.points < 2:
            raise ValueError(f"--points {args.points} must be at least 2")
        spec = SizeSpec(design=args.design, vary=parse_ranges(args.vary, points=args.points), params=named(args.params),
                        supply=args.supply, limits=args.limits, objective=args.objective, screen=args.screen,
                        points=args.points, margin=args.margin, power_limit=args.power_limit)
    except ValueError as exc:
        raise UsageError(f"hasctl size: {str(exc).removeprefix('size: ')}") from None
    out = _out_dir(args.out)
    try:
        res = run_size(spec, out=out, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                       progress=sys.stderr.isatty())
    except ValueError as exc:
        raise UsageError(f"hasctl size: {str(exc).removeprefix('size: ')}") from None
    page = conclude(res, spec, out)["report"]
    met = sum(str(r.get("meets")) == "True" for r in res["rows"])
    text = ("case", "weights", "failures", "warnings", "error")
    keep = lambda r: {k: (None if v in ("", None) else v if k in text else v == "True" if k == "meets"  # noqa: E731
                          else float(v)) for k, v in r.items() if k != "trace"}
    if args.json:
        _emit_json({"candidates": len(res["rows"]), "ran": res["ran"], "skipped": res["skipped"],
                    "failed": res["failed"], "met": met, "wall_s": res["wall_s"], "objective": spec.objective,
                    "best": keep(res["best"]) if res["best"] else None,
                    "pareto_power": [r["case"] for r in res["pareto_power"]],
                    "pareto_size": [r["case"] for r in res["pareto_size"]],
                    "results": res["path"], "report": page})
        return 0
    print(f"{len(res['rows'])} candidates ({res['ran']} run, {res['skipped']} resumed, {res['failed']} failed) in "
          f"{res['wall_s']:.0f} s; {met} meet {', '.join(spec.limits)}; {res['path']}, {page}")
    b = res["best"]
    if b is None:
        print("  none meets every limit in these ranges")
    else:
        vals = ", ".join(f"{k}={float(b[k]):.4g}" for k in spec.vary)
        print(f"  smallest by {spec.objective}: candidate {b['case']} ({vals}): body acc x{float(b['body_acc_rms']):.3f}, "
              f"pump power {float(b['pump_power_mean']) / 1e3:.2f} kW, valve loss {float(b['valve_loss_mean']) / 1e3:.2f} kW")
    return 0


def _sweep_units(spec) -> dict:
    """Units of the sweep's numeric columns (``results.csv`` and the summary): metric -> its unit,
    ``METRIC_ratio`` and ``ratio`` (to the equally perturbed passive car) ``-``, varied fields ``-``
    (multipliers of the nominal value)."""
    from .simulation.metrics import METRIC_UNITS
    from .studies.sweep import COLUMNS_TAIL

    units = {k: "-" for k in spec.vary}
    units.update({"speed_kmh": "km/h", "road_seed": "-", "wall_s": "s", "ratio": "-", "meets_fraction": "-"})
    for col in COLUMNS_TAIL:
        metric = col.removesuffix("_ratio")
        if metric in METRIC_UNITS:
            units[col] = "-" if col.endswith("_ratio") else METRIC_UNITS[metric]
    return units


def _cmd_export(args) -> int:
    from .export import export
    from .model.parameters import named

    out = _out_dir(args.out)
    design = _one_design(args.design, named(args.params), 1e-3, "export")
    try:
        files = export(design, out=out)
    except ValueError as exc:
        raise UsageError(f"hasctl export: {exc}") from None
    build = (f"make -C {out}" if any(f.endswith("Makefile") for f in files)
             else f"gcc -std=c99 -O2 {out}/*.c -o {out}/harness -lm")
    print("wrote " + ", ".join(files) + f"; build the harness: {build}")
    return 0


def _set_reasons(name: str) -> dict[str, str]:
    """Why each field of the named set differs from the thesis set (:func:`hasctl.model.parameters.set_reasons`)."""
    from .model.parameters import set_reasons

    return set_reasons(name)


def _set_summary(name: str) -> str:
    """The first sentence of the named set's docstring, without Sphinx roles."""
    import re

    doc = (SETS[name].__doc__ or "").strip().splitlines()[0].rstrip(".")
    doc = re.sub(r"\s*\((see )?:data:`[^`]*`\)", "", doc)          # the reasons follow in the listing
    return re.sub(r":\w+:`([^`]*)`", r"\1", doc)


def _short(reason: str) -> str:
    """The head of a reason (before its explanation)."""
    import re

    return re.split(r":|, so that", reason, maxsplit=1)[0].strip()


def _cmd_params(args) -> int:
    import dataclasses

    from .model.parameters import changed_fields, derived, field_info, named, show_value

    if args.list:
        sets = []
        for name in SETS:
            reasons = _set_reasons(name)
            changes = {k: {"thesis": a, "value": b, "unit": field_info(k)["unit"], "reason": reasons.get(k, "")}
                       for k, (a, b) in changed_fields(named(name)).items()}
            sets.append({"name": name, "default": name == DEFAULT_PARAMS, "summary": _set_summary(name),
                         "changes": changes})
        if args.json:
            _emit_json({"default": DEFAULT_PARAMS, "sets": sets})
            return 0
        for s in sets:
            why = "; ".join(dict.fromkeys(_short(c["reason"]) or f"{k} changed" for k, c in s["changes"].items()))
            print(f"{s['name']:18s} {'(default) ' if s['default'] else ''}{s['summary']}" + (f": {why}" if why else ""))
        return 0
    p = named(args.params)
    changed, reasons = changed_fields(p), _set_reasons(p.name)
    implied = {k: {"value": v, "unit": u, "formula": f} for k, (v, u, f) in derived(p).items()}
    rows = []
    for f in dataclasses.fields(p):
        info = field_info(f.name)
        rows.append({"name": f.name, "value": getattr(p, f.name), "unit": info["unit"],
                     "source": info["source"], "note": info["note"], "changed": f.name in changed,
                     "thesis_value": changed[f.name][0] if f.name in changed else None,
                     "reason": reasons.get(f.name, "") if f.name in changed else ""})
    if args.json:
        _emit_json({"set": p.name, "summary": _set_summary(p.name), "fields": rows, "derived": implied})
        return 0
    print(f"{p.name}: {_set_summary(p.name)}" + ("; * = changed from the thesis set" if changed else ""))
    for r in rows:
        val = r["value"] if isinstance(r["value"], str) else f"{r['value']:.6g}"
        mark = "*" if r["changed"] else " "
        print(f"{mark}{r['name']:29s} {val:>14s} {r['unit']:12s} {r['source']}")
        if r["changed"]:
            print(f"{'':58s} changed from {show_value(r['thesis_value'])} (thesis): {r['reason'] or 'see the set'}")
        if r["note"]:
            print(f"{'':58s} note: {r['note']}")
    print("\nderived:")
    for k, d in implied.items():
        print(f"{k:36s} {d['value']:>12.4g} {d['unit']:12s} {d['formula']}")
    return 0


#: what ``hasctl export`` does with each catalogue design (tests/test_cli.py holds this to hasctl.export.exportable)
EXPORT_LTI = ("skyhook", "lqr", "lqg", "hinf-ls", "ideal-lqr")
EXPORT_MPC = ("mpc", "mpc-preview")
EXPORT_NONE = ("passive", "valve-closed", "nmpc", "nmpc-scheduled", "nmpc-preview", "lqr-scheduled")


def _version() -> str:
    """The installed distribution's version (pyproject.toml's, which tests/test_setup.py holds to
    ``hasctl.__version__``)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("hasctl")
    except PackageNotFoundError:             # run from a source tree that was never installed
        return "(not installed)"


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hasctl", description=textwrap.fill(
                         "Control design for a hydraulic active suspension (quarter car).  The commands that take "
                         f"--params (linearize, simulate, bound, grid, report, sweep, size, export, params) default to the "
                         f"{DEFAULT_PARAMS!r} set; reproduce-seed and bench run the thesis car they are about.", 100),
                     formatter_class=argparse.RawDescriptionHelpFormatter,
                     epilog="Run 'hasctl COMMAND --help' for a command's options and an example.")
    parser.add_argument("--version", action="version", version=f"hasctl {_version()}",
                        help="print 'hasctl VERSION' and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    def add(name, help_, example, description=None):
        return sub.add_parser(name, help=help_, description=textwrap.fill(description or help_, 100),
                              epilog=f"example:\n  {example}", formatter_class=argparse.RawDescriptionHelpFormatter)

    def add_params(p, vehicle=False):
        if vehicle:          # the default depends on --vehicle
            p.add_argument("--params", choices=(*SETS, *VEHICLE_SETS), default=None,
                           help=PARAMS_HELP + f"; with --vehicle full: {', '.join(VEHICLE_SETS)} (default saloon)")
        else:
            p.add_argument("--params", choices=tuple(SETS), default=DEFAULT_PARAMS, help=PARAMS_HELP)

    def add_vehicle(p):
        p.add_argument("--vehicle", choices=("quarter", "full"), default="quarter",
                       help="quarter (default): the quarter car; full: the full vehicle, four corners on one supply "
                            "(--params saloon by default; its roads: " + VEHICLE_ROAD_SPELLINGS + ")")
        p.add_argument("--supply-layout", choices=SUPPLY_LAYOUTS, default=None,
                       help="the full vehicle's supply: shared (one pump for the four corners; the saloon's) or "
                            "per-corner")

    def add_json(p):
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout and nothing else")

    p = add("reproduce-seed", "reproduce the seed thesis' gravity-release transients and compare them with the thesis",
            "hasctl reproduce-seed --out reports/seed",
            "Reproduce the seed thesis' gravity-release transients (passive and hydraulic car, the thesis' own "
            "parameters) and compare them number by number with the values the thesis reports.")
    add_json(p)
    p.add_argument("--out", metavar="DIR", help="also write the figures, seed.json and seed.txt here")
    p.add_argument("--duration", type=_positive_float, default=10.0, metavar="T",
                   help="simulated time [s] (default 10)")
    p.set_defaults(func=_cmd_reproduce_seed)

    p = add("linearize", "exact linear model (A, B, C, D) at a static equilibrium, its modes and cond(A)",
            "hasctl linearize --plant hydraulic --json",
            "The exact linear model (A, B, C, D; SI units, or engineering units with --units engineering) of a "
            "plant at its static equilibrium, the operating point, the named modes and cond(A) in SI, "
            "engineering units and balanced; optionally a balanced truncation with its error bound.  --json "
            "gives the units of the states, inputs and outputs.")
    p.add_argument("--plant", choices=("hydraulic", "passive", "ideal-force"), default="hydraulic",
                   help="hydraulic (the active car), passive, or ideal-force (a force actuator; default hydraulic)")
    p.add_argument("--valve-command", type=_finite_float, metavar="U",
                   help="held spool command of the operating point (-1..1, hydraulic only; default 0)")
    p.add_argument("--sprung-mass", type=_positive_float, metavar="KG",
                   help="load [kg] (default the parameter set's, 290 kg in every named set)")
    add_params(p, vehicle=True)
    p.add_argument("--units", choices=("si", "engineering"), default="si",
                   help="units of the inputs and outputs: si (default) or engineering (mm, MPa, kN, L/s)")
    p.add_argument("--states", choices=("engineering", "si"), default="engineering",
                   help="units of the states: engineering (default; mm, MPa, L/s, the well-conditioned "
                        "realisation python-control's tools get right) or si (the raw Jacobians, cond(A) ~1e20; "
                        "needs --units si)")
    p.add_argument("--reduce", type=int, metavar="N",
                   help="also reduce the scaled model to N states by balanced truncation and report the error bound")
    p.add_argument("--about", metavar="DESIGN",
                   help="the quasi-linear model instead: the Jacobians averaged over DESIGN's closed-loop run on "
                        "--road (statistical linearisation; a catalogue name or script.py:function)")
    p.add_argument("--road", help=f"with --about: road spec: {ROAD_HELP} (default iso8608:C)")
    p.add_argument("--speed-kmh", type=_positive_float, metavar="V", help="with --about: vehicle speed (default 60)")
    p.add_argument("--duration", type=_positive_float, metavar="T",
                   help="with --about: simulated time [s] (default 10)")
    p.add_argument("--seed", type=_nonneg_int, metavar="S", help="with --about: road seed (default 1)")
    add_vehicle(p)
    add_json(p)
    p.set_defaults(func=_cmd_linearize)

    p = add("designs", "list the catalogue's designs, one line each (name, plant, summary)", "hasctl designs")
    p.add_argument("--vehicle", choices=("quarter", "full"), default="quarter",
                   help="quarter (default): the quarter car's catalogue; full: the full vehicle's")
    add_json(p)
    p.set_defaults(func=_cmd_designs)

    p = add("simulate", "one closed loop on the full nonlinear plant over a road, with metrics and warnings",
            "hasctl simulate --design passive --road iso8608:C --speed-kmh 60 --duration 20 --seed 1 --json",
            "One closed loop of a design on the full nonlinear plant over a road: its metrics (--json: with a "
            "units object beside them) and warnings.  With --fault it also runs the healthy car on the same "
            "road and prints the degradation.")
    p.add_argument("--design", required=True,
                   help="a name from 'hasctl designs', or script.py:function (a function of the parameters "
                        "returning exactly one design)")
    p.add_argument("--road", default="iso8608:C", help=f"road spec: {ROAD_HELP} (default iso8608:C)")
    p.add_argument("--speed-kmh", type=_positive_float, default=60.0, metavar="V", help="vehicle speed (default 60)")
    p.add_argument("--duration", type=_positive_float, default=20.0, metavar="T", help="simulated time [s] (default 20)")
    p.add_argument("--seed", type=_nonneg_int, default=1, metavar="S", help="seed of road and noise (default 1)")
    p.add_argument("--dt", type=_positive_float, default=1e-3, metavar="DT",
                   help="control interval and road sample time [s] (default 1e-3)")
    p.add_argument("--noise", action="append", metavar="NAME=STD",
                   help="white measurement noise, SI std of a measured signal (repeatable; default: the design's "
                        "stated sensor noise)")
    p.add_argument("--delay", type=_nonneg_float, default=0.0, metavar="S",
                   help="measurement delay [s], a multiple of --dt (default 0)")
    p.add_argument("--engine", choices=("auto", "fused", "python", "reference"), default="auto",
                   help="fused: controller and plant in one CasADi loop (linear controllers); python: any "
                        "controller; reference: CVODES at rtol 1e-10, slow; auto (default): fused when it can")
    add_params(p, vehicle=True)
    add_vehicle(p)
    p.add_argument("--fault", metavar="KIND@T[:ARG]",
                   help="a fault from time T on: pump-loss@T[:fraction], supply-leak@T[:flow/pump], valve-stuck@T, "
                        "sensor-dropout@T[:measurement]; also runs the healthy car and prints the degradation")
    add_json(p)
    p.add_argument("--out", metavar="DIR", help="write CSV, NPZ and JSON of the run here")
    p.set_defaults(func=_cmd_simulate)

    p = add("identify", "fit the nonlinear model's parameters to rig records (grey-box identification)",
            "hasctl identify --data rig.csv --fit valve_area_gradient,oil_bulk_modulus --params upgraded --out fit",
            "Fit fields of a parameter set to measured records by multiple shooting on the full nonlinear plant "
            "(ipopt): the fitted values with standard errors and 95 % intervals, their correlation, and warnings "
            "for fields the records do not identify.  A record is a CSV (or NPZ) whose first line names its "
            "columns 'name [unit]', e.g. 'time [s],valve_command [-],p_a [bar],susp_travel [mm],body_acc [m/s^2]'; "
            "a signal not recorded (road_velocity) is taken as zero.  --json: one object with fitted and ci95 "
            "(SI, [low, high]) beside stderr, correlation and warnings.  --out: identification.json, "
            "params.json and identification.html.")
    add_params(p)
    p.add_argument("--data", required=True, metavar="FILE[,FILE]", help="the records (CSV or NPZ), comma-separated")
    p.add_argument("--fit", required=True, metavar="FIELD[,FIELD]",
                   help="the Parameters fields to fit, comma-separated (at most 8; 'hasctl params' lists them)")
    p.add_argument("--noise", action="append", metavar="NAME=STD",
                   help="a measured signal's noise standard deviation [SI]; repeat for each (default: estimated)")
    p.add_argument("--offsets", metavar="NAME[,NAME]", default=None,
                   help="measured signals whose zero is fitted (default: the deviation outputs; '' for none)")
    p.add_argument("--max-iter", type=_positive_int, default=100, metavar="K", help="ipopt iterations (default 100)")
    add_json(p)
    p.add_argument("--out", metavar="DIR", help="write identification.json, params.json and identification.html here")
    p.set_defaults(func=_cmd_identify)

    p = add("experiment", "write an identification excitation for a rig and say which parameters it identifies",
            "hasctl experiment --kind multisine --duration 2 --amplitude 0.2 --fit damping,oil_bulk_modulus "
            "--out multisine.csv",
            "Write the valve command a rig plays (time [s], valve_command [-]), after simulating the prior model "
            "under it (it must keep the travel within half the distance to the stops and the spool off its "
            "stops), and rank the fields named by --fit by how well it identifies them.")
    add_params(p)
    p.add_argument("--kind", choices=("multisine", "sine-sweep", "steps"), default="multisine",
                   help="multisine (Schroeder phases, default), sine-sweep (logarithmic chirp) or steps (doublets)")
    p.add_argument("--duration", type=_positive_float, default=2.0, metavar="T", help="length [s] (default 2)")
    p.add_argument("--amplitude", type=_positive_float, default=0.2, metavar="A",
                   help="peak command, a fraction of the spool stroke (default 0.2)")
    p.add_argument("--f-low", type=_positive_float, default=0.5, metavar="HZ", help="lowest frequency (default 0.5)")
    p.add_argument("--f-high", type=_positive_float, default=30.0, metavar="HZ", help="highest frequency (default 30)")
    p.add_argument("--hold", type=_positive_float, default=0.1, metavar="S", help="steps: each step's hold (default 0.1)")
    p.add_argument("--repeats", type=_positive_int, default=3, metavar="K", help="steps: doublets (default 3)")
    p.add_argument("--dt", type=_positive_float, default=1e-3, metavar="DT", help="sample time [s] (default 0.001)")
    p.add_argument("--seed", type=_nonneg_int, default=0, metavar="S", help="multisine: phase seed (default 0)")
    p.add_argument("--fit", default="valve_area_gradient,piston_clearance,oil_bulk_modulus,damping,spool_time_constant",
                   metavar="FIELD[,FIELD]", help="the fields to rank (default: valve, leakage, bulk modulus, damping, "
                                                  "spool)")
    add_json(p)
    p.add_argument("--out", metavar="FILE", help="write the excitation here (.csv or .npz)")
    p.set_defaults(func=_cmd_experiment)

    p = add("bound", "the physical limit: the least body acceleration any valve command history achieves on a road",
            "hasctl bound --params upgraded --road iso8608:C --speed-kmh 60 --duration 1 --seed 1 --json",
            "The physical limit of the hardware: the least RMS body acceleration any valve command history "
            "achieves on the full nonlinear plant over the road, known in advance, within RMS travel <= 1.0 and "
            "tyre load <= 1.2 x the passive car's, the valve stroke and slew, no travel stop and no cavitation "
            "(an NLP solved by ipopt, multiple shooting or collocation, whole or in windows), and its command history replayed "
            "through the reference simulation.  --json: ratios (the NLP's) and replay_ratios against passive, beside metrics.  A "
            "second of road takes minutes.")
    add_params(p)
    p.add_argument("--road", default="iso8608:C", help=f"road spec: {ROAD_HELP} (default iso8608:C)")
    p.add_argument("--speed-kmh", type=_positive_float, default=60.0, metavar="V", help="vehicle speed (default 60)")
    p.add_argument("--duration", type=_positive_float, default=1.0, metavar="T",
                   help=f"road length [s] (default 1, at most {MAX_BOUND_S:g})")
    p.add_argument("--seed", type=_nonneg_int, default=1, metavar="S", help="seed of the road (default 1)")
    p.add_argument("--max-iter", type=_positive_int, default=400, metavar="K", help="ipopt iterations (default 400)")
    p.add_argument("--slew", type=_positive_float, default=0.2, metavar="DU",
                   help="largest change of the valve command per 1 ms sample (default 0.2 of the stroke)")
    p.add_argument("--transcription", choices=("shooting", "collocation"), default="shooting",
                   help="multiple shooting on the simulator's step (default) or Radau collocation")
    p.add_argument("--window", type=_positive_float, default=None, metavar="W",
                   help="solve in overlapping windows of W s (each knowing its W s of road; the budgets held on "
                        "the RMS so far at each window's end), for roads of several seconds, where one NLP is "
                        "slow to converge (default: one NLP)")
    p.add_argument("--commit", type=_positive_float, default=None, metavar="C",
                   help="seconds each window keeps before the next starts (default W/2)")
    p.add_argument("--power-budget", type=_positive_float, default=None, metavar="W",
                   help="the pump's mean shaft power over the road at most W [W] (a variable supply's follows the "
                        "commands: --params low-power); not with --window")
    p.add_argument("--at-design", default=None, metavar="NAME",
                   help="the bound at catalogue design NAME's own trade-off: its RMS travel and tyre load on this "
                        "road are the limits, its run starts the solver (default: the acceptance limits)")
    add_json(p)
    p.set_defaults(func=_cmd_bound)

    p = add("grid", "a design on the acceptance grid: ISO 8608 classes A-D at 30, 60 and 100 km/h and the bump",
            "hasctl grid --design lqr --params upgraded --json",
            "A design and the passive car on every cell of the acceptance grid (ISO 8608 classes A-D at 30, 60 "
            "and 100 km/h, and Alleyne's 5 cm bump): the ratios to passive per cell, the comfort (mean body "
            "acceleration ratio over the ISO cells), and whether travel <= 1.0 and tyre load <= 1.2 x passive "
            "hold in every cell.")
    p.add_argument("--design", required=True,
                   help="a name from 'hasctl designs', or script.py:function (returning exactly one design)")
    add_params(p)
    p.add_argument("--duration", type=_positive_float, default=20.0, metavar="T", help="seconds per cell (default 20)")
    p.add_argument("--seed", type=_nonneg_int, default=101, metavar="S",
                   help="road seed of the first cell, the others the next ones (default 101)")
    add_json(p)
    p.set_defaults(func=_cmd_grid)

    p = add("bench", "closed-loop speed against scipy solve_ivp and python-control, as ratios",
            "hasctl bench --duration 10 --repeats 5",
            "Closed-loop speed of an LQR on the nonlinear hydraulic plant (thesis parameters, class C at "
            "60 km/h): hasctl's fused and python engines against scipy solve_ivp and python-control, as ratios "
            "of wall time per simulated second; compilation is timed separately.")
    p.add_argument("--duration", type=_positive_float, default=10.0, metavar="T",
                   help="simulated time per hasctl run [s] (default 10)")
    p.add_argument("--repeats", type=_positive_int, default=5, metavar="R", help="runs per route, median (default 5)")
    p.add_argument("--peer-duration", type=_positive_float, default=0.5, metavar="T",
                   help="simulated time of the (slow) peer routes [s] (default 0.5)")
    p.add_argument("--no-peers", action="store_true", help="measure hasctl only")
    add_json(p)
    p.set_defaults(func=_cmd_bench)

    p = add("report", "HTML report: a page per design against passive, an index comparing them, the fault page and "
                      "the identification example",
            "hasctl report --designs lqr,hinf-ls --out reports/")
    p.add_argument("--designs", metavar="A,B", help="comma-separated designs: catalogue names and script.py:function "
                                                    "(a function returning designs); passive is always added; "
                                                    "default: the whole catalogue")
    add_params(p, vehicle=True)
    add_vehicle(p)
    p.add_argument("--out", metavar="DIR", default="reports", help="output folder (default reports/)")
    p.add_argument("--jobs", type=_positive_int, default=None, metavar="N",
                   help="worker processes building the pages (default: the CPU count)")
    p.add_argument("--no-identification", action="store_true",
                   help="leave out identification.html, the worked identification example (about 15 s of work)")
    p.set_defaults(func=_cmd_report)

    p = add("sweep", "robustness sweep: many nonlinear closed-loop runs over parameter spread x designs x roads",
            "hasctl sweep --designs lqr,hinf-ls --vary sprung_mass=0.7:1.3 --vary oil_bulk_modulus=0.5:1 "
            "--samples 20 --duration 5 --out sweeps/",
            "Robustness sweep: the nominal controllers on perturbed cars (Monte Carlo or grid) x ISO 8608 roads, "
            "each run against the equally perturbed passive car and checked against the hinf-ls acceptance "
            "limits; writes results.csv, results.npz and sweep.html (--json: with the columns' units).")
    p.add_argument("--designs", default="lqr", metavar="A,B",
                   help="comma-separated designs: catalogue names and script.py:function (default lqr)")
    add_params(p)
    p.add_argument("--vary", action="append", metavar="FIELD=LO:HI|V1,V2",
                   help="multipliers of a Parameters field (or speed_kmh): a range (Monte Carlo) or a list (grid); "
                        "repeatable")
    p.add_argument("--samples", type=_positive_int, default=20, metavar="N", help="Monte Carlo draws (default 20)")
    p.add_argument("--seed", type=_nonneg_int, default=0, metavar="S", help="seed of the draws (default 0)")
    p.add_argument("--road-class", default="C", metavar="C[,D]", help="ISO 8608 classes (default C)")
    p.add_argument("--speed-kmh", default="60", metavar="V[,V]", help="speeds [km/h] (default 60)")
    p.add_argument("--road-seeds", default="1", metavar="S[,S]", help="road seeds (default 1)")
    p.add_argument("--duration", type=_positive_float, default=10.0, metavar="T",
                   help="simulated time per run [s] (default 10)")
    p.add_argument("--workers", type=_positive_int, default=None, metavar="N", help="local processes (default: one per CPU; one for a short sweep of LTI designs, its batches on a thread per CPU)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on a Dask distributed scheduler instead")
    p.add_argument("--resume", action="store_true", help="skip the cases already in OUT/results.csv")
    p.add_argument("--out", metavar="DIR", default="sweeps", help="output folder (default sweeps/)")
    add_json(p)
    p.set_defaults(func=_cmd_sweep)

    p = add("size", "hardware sizing: the smallest hardware, at what pump power, that meets the limits with a "
            "re-chosen controller", "hasctl size --design lqr --supply pressure-compensated --vary "
            "piston_diameter=0.035:0.06 --vary supply_pressure=5e6:10e6 --limits iso-comfort --objective pump-power "
            "--out sizing/",
            "Hardware sizing: every combination of the --vary ranges (LO:HI gives --points geometric values; "
            "V1,V2 a list; SI units), the design's weights chosen again for each car by the registry's procedure, "
            "the limits checked on the nonlinear plant, comfort and pump power on ISO class C at 60 km/h; writes "
            "results.csv (resumable) and size.html (the Pareto fronts of comfort against pump power and against "
            "the hardware's size, the smallest candidate that meets the limits).")
    p.add_argument("--design", default="lqr", metavar="NAME", help="an LQ-family catalogue design: "
                   "lqr, lqg, mpc, mpc-preview, nmpc (default lqr)")
    add_params(p)
    p.add_argument("--supply", default=None, metavar="KIND", help="the supply: fixed-pump, pressure-compensated, "
                   "load-sensing (default: the set's own)")
    p.add_argument("--vary", action="append", metavar="VAR=LO:HI|V1,V2",
                   help="a hardware variable: piston_diameter [m], supply_pressure [Pa], pump_displacement "
                        "[m^3/rad], accumulator_volume [m^3], valve_area_gradient [m], load_sensing_margin [Pa]; "
                        "repeatable")
    p.add_argument("--points", type=_positive_int, default=3, metavar="N",
                   help="values per LO:HI range, geometrically spaced (default 3)")
    p.add_argument("--limits", default="iso-comfort", metavar="A[,B]",
                   help="acceptance criteria to meet: iso-comfort, bump, iso-grid, ... (default iso-comfort)")
    p.add_argument("--objective", default="pump-power", metavar="NAME",
                   help="what the chosen candidate minimises: pump-power, valve-loss, accumulator-volume, "
                        "piston-area, pump-flow, supply-pressure, comfort (default pump-power)")
    p.add_argument("--screen", type=_positive_int, default=8, metavar="N",
                   help="weight candidates run on the nonlinear plant per car (default 8)")
    p.add_argument("--power-limit", type=_positive_float, default=None, metavar="W",
                   help="the re-chosen weights' mean pump shaft power at most W [W] on the selection's road")
    p.add_argument("--margin", type=_positive_float, default=0.98, metavar="M",
                   help="the re-chosen weights' travel and tyre load within M x the limits on the selection's road "
                        "(default 0.98)")
    p.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                   help="local processes (default: one per CPU)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on a Dask distributed scheduler instead")
    p.add_argument("--resume", action="store_true", help="skip the candidates already in OUT/results.csv")
    p.add_argument("--out", metavar="DIR", default="sizing", help="output folder (default sizing/)")
    add_json(p)
    p.set_defaults(func=_cmd_size)

    p = add("export", "a design's controller as C99: plain C for the LTI designs, CasADi-generated code around "
            "DAQP for the linear MPCs", "hasctl export --design mpc --out export/",
            f"A design's controller as C99.  The LTI designs ({', '.join(EXPORT_LTI)}) give NAME.h, NAME.c and "
            f"harness.c (plain C); the linear MPCs ({', '.join(EXPORT_MPC)}) give CasADi-generated QP code, "
            f"NAME.c around the DAQP solver, harness.c and a Makefile.  {', '.join(EXPORT_NONE)} have no C "
            f"export (no controller, a nonlinear MPC, or a gain schedule) and are refused.")
    p.add_argument("--design", required=True,
                   help=f"{', '.join(EXPORT_LTI + EXPORT_MPC)}, or script.py:function (a function of the "
                        f"parameters returning one design with a discrete LTI controller or a linear MPC)")
    add_params(p)
    p.add_argument("--out", metavar="DIR", default="export", help="output folder (default export/)")
    p.set_defaults(func=_cmd_export)

    p = add("params", "a parameter set with units and sources, changed fields marked; --list: the named sets",
            "hasctl params --params thesis --json",
            "A parameter set, field by field, with units, sources and notes and the derived quantities; the "
            "fields that differ from the thesis set are marked with the reason.  --list gives the named sets, "
            "one line each.")
    add_params(p)
    p.add_argument("--list", action="store_true", help="list the named parameter sets, one line each")
    add_json(p)
    p.set_defaults(func=_cmd_params)
    return parser


ROAD_HELP = "iso8608:CLASS, bump:H[:L], step:H, pothole:D[:L], sweep:A[:F0:F1], flat"


def _int_at_least(low: int):
    """An argparse type: an integer >= ``low``."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"{text!r} must be >= {low}")
        return v
    return parse


_nonneg_int, _positive_int = _int_at_least(0), _int_at_least(1)


def _nonneg_float(text: str) -> float:
    v = _finite_float(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return v


def _finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} must be finite")
    return v


def _positive_float(text: str) -> float:
    v = _finite_float(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive finite number")
    return v


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hasctl`` console script; returns the exit code."""
    from .errors import SimulationError
    from .model.operating import EquilibriumError

    parser = _build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        return args.func(args)
    except UsageError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"hasctl: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    except (SimulationError, EquilibriumError) as exc:
        print(f"hasctl: numerical failure: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("hasctl: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:                 # e.g. 'hasctl params | head': the reader left, nothing to say
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115  (no second error when Python flushes stdout at exit)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
