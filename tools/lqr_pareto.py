"""Choose the Bryson weights of the catalogue's LQ-family designs and skyhook, and the ideal-force LQ bound.

Run:  python tools/lqr_pareto.py [--params SET[,SET...]] [--designs A,B] [--out FILE]

Writes ``hasctl/data/designs.json`` (about half an hour per parameter set on one core).  ``--params``
names the sets to regenerate (default: every named set, ``thesis,upgraded,large-accumulator``); the other
sets' entries already in the file are kept as they are.  The ideal-force bound is computed on the thesis
car, so it is regenerated when ``thesis`` is among them.  ``--designs`` chooses only those designs' weights
(a set's other choices in the file are kept).  ``--out`` writes elsewhere (e.g. to compare with the shipped
file).

For each set: the Pareto sweeps of :mod:`hasctl.synthesis.tuning` on the linear closed loop (ISO 8608
class C at 60 km/h, spectral), then, for each design of ``GRID_DESIGNS`` (``lqr``, ``lqg``, ``mpc``,
``mpc-preview``, ``nmpc``, ``nmpc-preview``) and ``skyhook``, :func:`hasctl.studies.selection.select_on_grid` with that
design's own closed loop on the nonlinear plant: the acceptance grid (ISO 8608 classes A-D at 30, 60 and
100 km/h, 20 s each, and the bump) on road seeds of its own (``SELECTION_GRID``, seeds 1..12, where the
report and the tests judge on 101..112), the lowest mean body acceleration with travel and tyre load
within 0.98 x the limits in every cell.  A car drives on every class, so a design is chosen where it
holds everywhere, not on class C alone: the class C optimum breaks the tyre-load limit on classes A and
B, where the hydraulics do not soften it.  The designs of ``REFINED`` (``mpc-preview``) are then refined
around that choice where it holds the grid: the travel and tyre-load limits a quarter decade either side, each on the grid, the best
that holds it kept (the refined sweep stored as ``<design>_refined_sweep``).

For the sets in ``SCHEDULED_SETS``, the road-scheduled LQR (:mod:`hasctl.synthesis.scheduled`): the
catalogue's LQR is the smooth-road gain, the class C choice (:func:`hasctl.studies.selection.select`, 20 s,
seed 1, kept as ``lqr-class-c``) the rough-road gain, and the blend's travel thresholds are searched on
the same grid; ``nmpc-scheduled`` is the NMPC's cost scheduled the same way (its gentle cost the catalogue
NMPC's, the rough-road cost the class C LQR's weights, the thresholds searched on the grid; only with
``--designs nmpc-scheduled`` named, after the NMPC's choice).  The large-accumulator set exists to meet
the bump criterion (``ACCEPTANCE["bump"]``: peak body acceleration on Alleyne's 5 cm bump at most 0.6 x passive), so its class C LQR and its schedule are
selected with that limit too (no fixed LQR on it holds the grid and the bump limit together: the grid
choices hold the grid).  The ideal-force bound is the sweep's best on the seed 5.3 car within the ISO travel and
tyre-load limits (it is linear, so the spectral ratios are exact).  The catalogue (:mod:`hasctl.registry`)
reads the choices from the JSON; the report plots the sweeps.
"""

import argparse
import datetime
import itertools
import json
import subprocess
import sys
import time
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import ACCEPTANCE, HydraulicSuspension, IdealForceSuspension, PassiveSuspension  # noqa: E402
from hasctl.model.parameters import SETS, named  # noqa: E402
from hasctl.studies.grid import SELECTION_GRID  # noqa: E402
from hasctl.studies.evaluate import scenario_road  # noqa: E402
from hasctl.studies.selection import select, select_on_grid  # noqa: E402
from hasctl.synthesis import bryson_lqr  # noqa: E402
from hasctl.synthesis.tuning import GRID, SKYHOOK_GRID, choose, refine_grid, skyhook_sweep, sweep  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "hasctl" / "data" / "designs.json"
DT = 1e-3
#: the sets given a road-scheduled LQR, and the blend thresholds searched (RMS travel [m], hi / lo, tau [s])
SCHEDULED_SETS = ("upgraded", "large-accumulator", "low-power")
SCHEDULE_LO = (0.0025, 0.003, 0.0035, 0.004, 0.005, 0.006, 0.007)
SCHEDULE_RATIO = (1.5, 2.0, 2.5)
SCHEDULE_TAU = 1.0
SCHEDULE_ATTACK = (None, 0.05)
#: the NMPC's cost schedule: the thresholds searched (attack, travel_lo, hi / lo), fewer than the LQR's (each
#: NMPC grid costs about 40 s): the attack the LQR's schedule chose on the upgraded set
NMPC_SCHEDULE = tuple(itertools.product((0.05,), SCHEDULE_LO, (2.0, 2.5)))
#: the LQ-family designs whose Bryson weights are chosen on the grid, each with its own closed loop: how many
#: of the sweep's linear-best candidates each screens (fewer where runs cost more) and how far beyond the
#: limits the candidates' linear LQR ratios may be (the preview MPC is far from its LQR: wider)
GRID_DESIGNS = {"lqr": {"screen": 24, "relax": 0.05}, "lqg": {"screen": 24, "relax": 0.05},
                "mpc": {"screen": 16, "relax": 0.05}, "mpc-preview": {"screen": 16, "relax": 0.3},
                "nmpc": {"screen": 12, "relax": 0.05}, "nmpc-preview": {"screen": 12, "relax": 0.3}}
#: the designs whose grid choice, where it holds the grid, is then refined: the travel and tyre-load limits a
#: quarter decade either side of the choice (:func:`hasctl.synthesis.tuning.refine_grid`), each run on the grid, the best that holds it
#: kept; the refined sweep is stored as ``<design>_refined_sweep``.  The preview MPC's comfort moves most between
#: the sweep's half-decade steps (its preview lets it hold the grid at a firmer cost than its LQR's ratios say)
REFINED = ("mpc-preview",)
SKYHOOK_SCREEN = 24
#: the sets whose designs must also meet the bump limit (the set was made for it: hasctl.parameters.large_accumulator)
BUMP_SELECTED = ("large-accumulator",)


def parse_sets(spec: str) -> list[str]:
    """``"thesis,upgraded"`` -> the named sets; ValueError naming an unknown one."""
    names = [s.strip() for s in spec.split(",") if s.strip()]
    bad = [s for s in names if s not in SETS]
    if bad or not names:
        raise ValueError(f"--params: unknown parameter set {', '.join(bad) or repr(spec)}; sets: {', '.join(SETS)}")
    return names


#: how far (relative) a fresh linear sweep may differ from the stored one and still be taken as the same
#: sweep (rounding from one machine to another), so that the choices a run keeps stay points of it
SWEEP_RTOL = 1e-6


def same_sweep(stored, fresh, rtol: float = SWEEP_RTOL) -> bool:
    """Whether two sweeps hold the same candidates with the same linear figures to ``rtol``."""
    if not stored or len(stored) != len(fresh):
        return False
    for a, b in zip(stored, fresh):
        if {k: v for k, v in a.items() if k not in ("ratios", "command_rms")} != \
                {k: v for k, v in b.items() if k not in ("ratios", "command_rms")} or set(a["ratios"]) != set(b["ratios"]):
            return False
        figures = [(a["command_rms"], b["command_rms"])] + [(a["ratios"][k], b["ratios"][k]) for k in b["ratios"]]
        if any(abs(x - y) > rtol * max(abs(x), abs(y), 1e-12) for x, y in figures):
            return False
    return True


def _stored_sweep(set_name: str, key: str, stored: dict | None, fresh: list, kept: list) -> list:
    """The stored copy of a sweep where the fresh one is the same (:func:`same_sweep`), else the fresh one,
    saying so when choices this run keeps (``kept``) were made on the stored one."""
    old = (stored or {}).get(key)
    if same_sweep(old, fresh):
        return old
    if old is not None and kept:
        print(f"{set_name}: the {key} differs from the stored one beyond {SWEEP_RTOL:g}; the choices this run keeps "
              f"({', '.join(kept)}) were made on the stored one: choose them again", flush=True)
    return fresh


def choose_set(set_name: str, designs=(*GRID_DESIGNS, "skyhook"), *, stored: dict | None = None) -> dict:
    """The LQR and skyhook sweeps and each design's choice on the grid for one named set (``designs``: the
    LQ-family names of :data:`GRID_DESIGNS` and ``"skyhook"``).  ``stored``: the set's entry in the file;
    where its sweep is the fresh one to :data:`SWEEP_RTOL`, the stored copy is used, so that the choices
    this run keeps and those it makes are points of one sweep."""
    from hasctl.registry import with_weights
    from hasctl.synthesis.designs import skyhook

    params = named(set_name)
    plant, passive = HydraulicSuspension(params), PassiveSuspension(params)
    lqr_sweep = sweep(plant, passive, dt=DT)
    kept = [k for k in (stored or {}) if not k.endswith("_sweep") and k not in designs]
    lqr_sweep = _stored_sweep(set_name, "lqr_sweep", stored, lqr_sweep, kept)
    out = {"lqr_sweep": lqr_sweep}
    for name in (d for d in designs if d in GRID_DESIGNS):
        t = time.time()
        build = lambda c, name=name: with_weights(name, params, limits=c["limits"],  # noqa: E731
                                                   command_limit=c["command_limit"], dt=DT)
        out[name] = select_on_grid(lqr_sweep, build, plant, grid=SELECTION_GRID, **GRID_DESIGNS[name])
        if name in REFINED and out[name]["feasible"]:
            local = sweep(plant, passive, dt=DT, grid=refine_grid(out[name]))
            coarse = out[name]
            out[name] = select_on_grid(local, build, plant, grid=SELECTION_GRID, screen=len(local), relax=float("inf"))
            out[name]["screened"] += coarse["screened"]
            out[f"{name}_refined_sweep"] = local
        _report(set_name, name, out[name], time.time() - t)
    if "skyhook" in designs:
        sky_sweep = _stored_sweep(set_name, "skyhook_sweep", stored, skyhook_sweep(plant, passive, dt=DT), kept)
        out["skyhook"] = select_on_grid(sky_sweep, lambda c: skyhook(params, dt=DT, c_sky=c["c_sky"],
                                                                      force_gain=c["force_gain"]),
                                        plant, grid=SELECTION_GRID, screen=SKYHOOK_SCREEN)
        out["skyhook_sweep"] = sky_sweep
        _report(set_name, "skyhook", out["skyhook"], 0.0)
    if set_name in SCHEDULED_SETS and "lqr" in designs:
        build = lambda c: bryson_lqr(plant, dt=DT, limits=c["limits"], command_limit=c["command_limit"])  # noqa: E731
        (lim,) = ACCEPTANCE["bump"].limits
        bump = {"peak_road": scenario_road(lim.scenario), "peak_limit": lim.bound} if set_name in BUMP_SELECTED else {}
        rough = select(lqr_sweep, build, plant, passive, **bump)
        out["lqr-class-c"] = rough
        out["lqr-scheduled"] = schedule_set(set_name, plant, out["lqr"], rough, bump.get("peak_limit"))
    if "nmpc-scheduled" in designs:
        from hasctl.registry import choices

        prev = choices()["sets"].get(set_name, {})
        smooth, rough = out.get("nmpc", prev.get("nmpc")), out.get("lqr-class-c", prev.get("lqr-class-c"))
        if smooth is None or rough is None:
            raise SystemExit(f"{set_name}: nmpc-scheduled needs the set's nmpc and lqr-class-c choices first")
        out["nmpc-scheduled"] = schedule_set(set_name, plant, smooth, rough, None, design="nmpc-scheduled",
                                             candidates=NMPC_SCHEDULE)
    return out


def _report(set_name, name, c, seconds):
    n = c["nonlinear"]
    print(f"{set_name}: {name} {c.get('limits', '')} u_max {c.get('command_limit', '')} -> grid comfort "
          f"{n['body_acc']:.3f}, worst travel {n['susp_travel']:.3f} ({n['susp_travel_cell']}), worst tyre "
          f"{n['tyre_force_dyn']:.3f} ({n['tyre_force_dyn_cell']}); feasible {c['feasible']} ({c['screened']} "
          f"screened, {seconds:.0f} s)", flush=True)


def schedule_set(set_name, plant, smooth, rough, peak_limit, *, design="lqr-scheduled", candidates=None) -> dict:
    """The road-scheduled LQR of a set: the gentle gain is the catalogue's LQR (the best fixed LQR on the
    acceptance grid), the rough-road gain the class C choice; the travel thresholds of the blend searched
    on the grid (lowest comfort with every cell within 0.98 x the limits).  ``design="nmpc-scheduled"``: the
    same search for the NMPC's cost schedule (:class:`hasctl.synthesis.nonlinear_mpc.CostSchedule`), the
    gentle cost the catalogue NMPC's; ``candidates`` the ``(attack, travel_lo, ratio)`` to try."""
    from hasctl.studies.grid import GRID_LIMITS, evaluate_grid
    from hasctl.synthesis import nmpc, scheduled_lqr
    from hasctl.registry import nmpc_scheduled_settings
    from hasctl.synthesis.nonlinear_mpc import CostSchedule

    pick = lambda c: {"limits": c["limits"], "command_limit": c["command_limit"]}  # noqa: E731

    def build(lo, hi, attack):
        if design == "nmpc-scheduled":
            sc = CostSchedule(**pick(rough), travel_lo=lo, travel_hi=hi, tau=SCHEDULE_TAU, attack=attack)
            return nmpc(plant.params, **pick(smooth), schedule=sc, dt=DT, settings=nmpc_scheduled_settings())
        return scheduled_lqr(plant.params, smooth=pick(smooth), rough=pick(rough), travel_lo=lo, travel_hi=hi,
                             tau=SCHEDULE_TAU, attack=attack, dt=DT)

    tried = []
    for attack, lo, ratio in candidates or itertools.product(SCHEDULE_ATTACK, SCHEDULE_LO, SCHEDULE_RATIO):
        d = build(lo, lo * ratio, attack)
        g = evaluate_grid(d, SELECTION_GRID)
        worst = max(g.ratio(c, m) / b for c in g.cells for m, b in GRID_LIMITS.items())
        ok = worst <= 0.98 and not any("stop" in f for f in g.failures) and (
            peak_limit is None or g.ratio("bump", "body_acc_peak") <= peak_limit)
        tried.append({"travel_lo": lo, "travel_hi": lo * ratio, "attack": attack, "comfort": g.comfort,
                      "worst": worst, "bump_peak": g.ratio("bump", "body_acc_peak"), "ok": ok})
        print(f"  {set_name} schedule {lo * 1e3:.1f}..{lo * ratio * 1e3:.1f} mm, attack {attack}: comfort "
              f"{g.comfort:.3f}, worst limit use {worst:.3f}, bump peak {tried[-1]['bump_peak']:.3f}", flush=True)
    feasible = [t for t in tried if t["ok"]]
    best = min(feasible, key=lambda t: t["comfort"]) if feasible else min(tried, key=lambda t: t["worst"])
    print(f"{set_name}: {design} {best['travel_lo'] * 1e3:.1f}..{best['travel_hi'] * 1e3:.1f} mm, grid comfort "
          f"{best['comfort']:.3f} (fixed on the grid {smooth['nonlinear']['body_acc']:.3f}); feasible {bool(feasible)}",
          flush=True)
    return {"smooth": pick(smooth), "rough": pick(rough), "travel_lo": best["travel_lo"], "travel_hi": best["travel_hi"],
            "tau": SCHEDULE_TAU, "attack": best["attack"], "comfort": best["comfort"], "feasible": bool(feasible),
            "tried": tried, "grid": smooth["grid"]}


def ideal_bound() -> dict:
    """The ideal-force LQ bound on the thesis car (the mechanical car is the same in every set)."""
    params = named("thesis")
    ideal, passive = IdealForceSuspension(params), PassiveSuspension(params)
    grid = dict(GRID, command=tuple(float(v) for v in (100.0, 316.2, 1000.0, 3162.3, 10000.0)))
    ideal_sweep = sweep(ideal, passive, dt=DT, grid=grid)
    bound = choose(ideal_sweep, travel_max=1.0, tyre_max=1.2)
    print(f"ideal-force LQ bound: body acc {bound['ratios']['body_acc']:.3f} x passive with {bound['limits']}, "
          f"force limit {bound['command_limit']} N")
    return {"bound": bound, "sweep": ideal_sweep, "grid": {k: list(v) for k, v in grid.items()}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default=",".join(SETS), help=f"sets to regenerate, comma-separated ({', '.join(SETS)})")
    ap.add_argument("--out", type=Path, default=OUT, help="the JSON to update (default hasctl/data/designs.json)")
    ap.add_argument("--designs", default=",".join((*GRID_DESIGNS, "skyhook", "nmpc-scheduled")),
                    help="the designs to choose, comma-separated (default all: "
                         + ", ".join((*GRID_DESIGNS, "skyhook", "nmpc-scheduled")) + "); a set's other choices are kept")
    a = ap.parse_args(argv)
    designs = tuple(d.strip() for d in a.designs.split(",") if d.strip())
    known = (*GRID_DESIGNS, "skyhook", "nmpc-scheduled")
    bad = [d for d in designs if d not in known]
    if bad or not designs:
        ap.error(f"--designs: {', '.join(bad) or repr(a.designs)} not among {', '.join(known)}")
    try:
        sets = parse_sets(a.params)
    except ValueError as exc:
        ap.error(str(exc))
    t0 = time.time()
    old = json.loads(a.out.read_text()) if a.out.is_file() else (json.loads(OUT.read_text()) if OUT.is_file() else {})
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    data = {"generated_by": "tools/lqr_pareto.py", "date": datetime.date.today().isoformat(), "commit": commit,
            "grid": {k: list(v) for k, v in GRID.items()}, "skyhook_grid": {k: list(v) for k, v in SKYHOOK_GRID.items()},
            "sets": dict(old.get("sets", {}))}
    fresh = {set_name: choose_set(set_name, designs, stored=old.get("sets", {}).get(set_name)) for set_name in sets}
    ideal = ideal_bound() if "thesis" in sets or "ideal" not in old else None
    if ideal is not None and "ideal" in old and same_sweep(old["ideal"].get("sweep"), ideal["sweep"]):
        ideal = old["ideal"]            # the same sweep to rounding: keep the stored one and the bound read from it
    # read the file again: a run for other sets may have written it meanwhile, and keeps its sets
    now = json.loads(a.out.read_text()) if a.out.is_file() else old
    data["sets"] = dict(now.get("sets", {}))
    for set_name, chosen in fresh.items():
        # a design chosen now without refinement drops the refined sweep an earlier choice was a point of
        stale = {f"{d}_refined_sweep" for d in designs} - set(chosen)
        data["sets"][set_name] = {k: v for k, v in {**data["sets"].get(set_name, {}), **chosen}.items() if k not in stale}
    data["ideal"] = ideal if ideal is not None else now.get("ideal", old.get("ideal"))
    a.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = a.out.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    tmp.replace(a.out)
    print(f"wrote {a.out} ({', '.join(sets)} regenerated) in {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
