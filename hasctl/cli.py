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
import tempfile
from pathlib import Path

__all__ = ["main"]


class UsageError(Exception):
    """Bad command-line input (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        raise UsageError(f"{self.prog}: {message}")


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):
        return _jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _emit_json(obj) -> None:
    sys.stdout.write(json.dumps(_jsonable(obj), indent=None, sort_keys=False) + "\n")


def _out_dir(path: str | None) -> Path | None:
    if path is None:
        return None
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise UsageError(f"--out: {path!r} exists and is not a directory")
    return p


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


# --- commands ---------------------------------------------------------------------------------------
def _cmd_reproduce_seed(args) -> int:
    from .seed import format_report, plot_runs, reproduce_seed

    out_dir = _out_dir(args.out)
    out = reproduce_seed(duration=args.duration, keep=out_dir is not None)
    files = []
    if out_dir is not None:
        files = plot_runs(out, out_dir)
        out.pop("runs")
        _write_atomic(out_dir / "seed.json", json.dumps(_jsonable(out), indent=1))
        _write_atomic(out_dir / "seed.txt", format_report(out) + "\n")
        files += [str(out_dir / "seed.json"), str(out_dir / "seed.txt")]
    if args.json:
        _emit_json(out)
    else:
        print(format_report(out))
        for f in files:
            print(f"wrote {f}")
    return 0


def _plant(name: str, tyre: str):
    from . import HydraulicSuspension, IdealForceSuspension, PassiveSuspension
    from .parameters import thesis

    cls = {"hydraulic": HydraulicSuspension, "passive": PassiveSuspension,
           "ideal-force": IdealForceSuspension}[name]
    return cls(thesis(), tyre_contact=tyre)


def _cmd_linearize(args) -> int:
    import numpy as np

    plant = _plant(args.plant, "unilateral")
    op = plant.equilibrium()
    G = plant.linearize(op)
    poles = np.linalg.eigvals(G.A)
    obj = {"plant": plant.name, "state_names": list(plant.state_names),
           "input_names": list(plant.input_names), "output_names": list(plant.output_names),
           "A": G.A, "B": G.B, "C": G.C, "D": G.D, "operating_point": op.as_dict(),
           "poles": [{"real": float(p.real), "imag": float(p.imag), "wn_hz": float(abs(p) / (2 * np.pi)),
                      "zeta": float(-p.real / abs(p)) if abs(p) > 0 else 1.0} for p in poles]}
    if args.json:
        _emit_json(obj)
        return 0
    np.set_printoptions(linewidth=160, precision=4)
    print(f"{plant.name}: {G.nstates} states, inputs {plant.input_names}")
    print("states :", ", ".join(plant.state_names))
    print("outputs:", ", ".join(plant.output_names))
    for key in ("A", "B", "C", "D"):
        print(f"{key} =\n{np.asarray(obj[key])}")
    print("poles (Hz, damping):")
    for p in sorted(obj["poles"], key=lambda p: p["wn_hz"]):
        print(f"  {p['real']:12.4g} {p['imag']:+12.4g}j   {p['wn_hz']:10.4g} Hz   zeta {p['zeta']:.3f}")
    return 0


def _cmd_params(args) -> int:
    import dataclasses

    from .parameters import derived, field_info, thesis

    p = thesis()
    implied = {k: {"value": v, "unit": u, "formula": f} for k, (v, u, f) in derived(p).items()}
    rows = []
    for f in dataclasses.fields(p):
        info = field_info(f.name)
        rows.append({"name": f.name, "value": getattr(p, f.name), "unit": info["unit"],
                     "source": info["source"], "note": info["note"]})
    if args.json:
        _emit_json({"set": p.name, "fields": rows, "derived": implied})
        return 0
    for r in rows:
        val = r["value"] if isinstance(r["value"], str) else f"{r['value']:.6g}"
        print(f"{r['name']:30s} {val:>14s} {r['unit']:12s} {r['source']}")
        if r["note"]:
            print(f"{'':58s} note: {r['note']}")
    print("\nderived:")
    for k, d in implied.items():
        print(f"{k:36s} {d['value']:>12.4g} {d['unit']:12s} {d['formula']}")
    return 0


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hasctl", description="Control design for a hydraulic active suspension.",
                     formatter_class=argparse.RawDescriptionHelpFormatter,
                     epilog="Run 'hasctl COMMAND --help' for a command's options and an example.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    def add(name, help_, example):
        return sub.add_parser(name, help=help_, description=help_, epilog=f"example:\n  {example}",
                              formatter_class=argparse.RawDescriptionHelpFormatter)

    p = add("reproduce-seed", "reproduce the seed thesis' gravity-release transients",
            "hasctl reproduce-seed --out reports/seed")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--out", metavar="DIR", help="write figures, JSON and text here")
    p.add_argument("--duration", type=_positive_float, default=10.0, metavar="T",
                   help="simulated time [s] (default 10)")
    p.set_defaults(func=_cmd_reproduce_seed)

    p = add("linearize", "exact linear model (A, B, C, D) at the static equilibrium",
            "hasctl linearize --plant hydraulic --json")
    p.add_argument("--plant", choices=("hydraulic", "passive", "ideal-force"), default="hydraulic")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=_cmd_linearize)

    p = add("params", "the thesis parameter set with units and sources", "hasctl params --json")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=_cmd_params)
    return parser


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive finite number")
    return v


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hasctl`` console script; returns the exit code."""
    from .errors import SimulationError
    from .operating import EquilibriumError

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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
