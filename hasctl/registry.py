"""The design catalogue: named factories over the synthesis procedures, with the weights chosen for each
named parameter set.

``design(name, params)`` returns the :class:`~hasctl.synthesis.design.Design` the catalogue holds for
that name, built for ``params``.  Weights come from ``hasctl/data/designs.json`` (LQR family and skyhook,
chosen by ``tools/lqr_pareto.py``) and ``hasctl/data/hinf_ls.json`` (``tools/hinf_ls.py``), keyed by the
parameter set they were chosen for.  A car the catalogue holds no weights for (a set it has not seen, or
a named set with fields changed) gets a one-line error saying how to choose them: weights chosen for
another car are never used silently.

Examples
--------
>>> from hasctl.parameters import thesis
>>> d = design("passive", thesis())
>>> d.plant, d.controller is None
('passive', True)
>>> import dataclasses
>>> try:
...     design("lqr", dataclasses.replace(thesis(), name="my-car"))
... except ValueError as e:
...     print(str(e)[:58])
no lqr weights for the parameter set 'my-car' in the catal
"""

from __future__ import annotations

import dataclasses
import functools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from .model.parameters import SETS, Parameters
from .synthesis import designs as syn
from .synthesis.design import Design, ParetoSweep

__all__ = ["design", "names", "get", "register", "Entry", "CATALOGUE", "choices", "has_weights", "resolve", "load",
           "preview_kwargs",
           "load_script", "is_script", "WeightsMissing", "with_weights", "VEHICLE_CATALOGUE", "vehicle_design",
           "vehicle_choices", "nmpc_scheduled_settings"]

DATA = Path(__file__).with_name("data") / "designs.json"


@dataclass(frozen=True)
class Entry:
    """A catalogue entry: ``factory(params, dt) -> Design`` and a one-line summary."""

    name: str
    summary: str
    factory: Callable
    plant: str = "hydraulic"
    #: the chosen weights it needs (a key of :data:`_SOURCES`), or None
    weights: str | None = None


CATALOGUE: dict[str, Entry] = {}


@functools.lru_cache(maxsize=1)
def choices() -> dict:
    """The weights chosen by ``tools/lqr_pareto.py`` (``hasctl/data/designs.json``)."""
    return json.loads(DATA.read_text())


@functools.lru_cache(maxsize=1)
def hinf_choice() -> dict:
    """The loop-shaping weights chosen by ``tools/hinf_ls.py`` (``hasctl/data/hinf_ls.json``)."""
    return json.loads(DATA.with_name("hinf_ls.json").read_text())


def _is_named_set(params: Parameters, set_name: str) -> bool:
    """True when ``params`` is exactly the named set ``set_name`` (no field changed)."""
    return set_name in SETS and params == SETS[set_name]()


def has_weights(name: str, params: Parameters) -> bool:
    """True when the catalogue holds weights for design ``name`` on exactly this car (without building it)."""
    if get(name).weights is None:
        return True
    try:
        _weights(params, name)
    except WeightsMissing:
        return False
    return True


#: the chosen weights: key -> (the tool that chose them, what to call with weights of one's own); "hinf" is
#: hasctl/data/hinf_ls.json, the others are keys of hasctl/data/designs.json's sets (each LQ-family design has
#: Bryson weights of its own, chosen on the acceptance grid with its own closed loop)
_SOURCES = {**{k: ("tools/lqr_pareto.py", f"hasctl.synthesis.{fn}(params, limits={{...}}) and weights of your own")
               for k, fn in (("lqr", "lqr"), ("lqg", "lqg"), ("mpc", "mpc"), ("mpc-preview", "mpc"), ("nmpc", "nmpc"),
                             ("nmpc-preview", "nmpc"))},
            "skyhook": ("tools/lqr_pareto.py", "hasctl.synthesis.skyhook(params, c_sky=..., force_gain=...)"),
            "lqr-scheduled": ("tools/lqr_pareto.py",
                              ("hasctl.synthesis.scheduled_lqr(params, smooth={...}, rough={...}, travel_lo=..., "
                               "travel_hi=...)")),
            "nmpc-scheduled": ("tools/lqr_pareto.py --designs nmpc-scheduled",
                               ("hasctl.synthesis.nmpc(params, limits={...}, schedule=CostSchedule(limits={...}, "
                                "command_limit=..., travel_lo=..., travel_hi=...))")),
            "hinf": ("tools/hinf_ls.py", "hasctl.synthesis.hinf_ls(params, settings=HinfLSSettings(...))")}


class WeightsMissing(ValueError):
    """The catalogue holds no weights for this design on this car."""


def _weights(params: Parameters, design_name: str) -> dict:
    """The weights the catalogue entry ``design_name`` needs, chosen for exactly this car; WeightsMissing
    saying how to choose them otherwise."""
    key = get(design_name).weights
    tool, procedure = _SOURCES[key]
    sets = choices()["sets"] if key != "hinf" else {s: {"hinf": hinf_choice()["choice"]} for s in
                                                     hinf_choice().get("sets", ["upgraded"])}
    if params.name in sets and _is_named_set(params, params.name) and key in sets[params.name]:
        return sets[params.name][key]
    why = ("in the catalogue" if params.name not in sets or key not in sets.get(params.name, {})
           else "(its fields differ from the named set's)")
    raise WeightsMissing(f"no {design_name} weights for the parameter set {params.name!r} {why}; choose them with "
                         f"`python {tool} --params SET` or design with {procedure}")


def register(name: str, *, summary: str, plant: str = "hydraulic", weights: str | None = None):
    """Decorator registering ``factory(params, dt) -> Design`` under ``name``; ``weights`` names the chosen
    weights it reads (a key of :data:`_SOURCES`)."""
    if weights is not None and weights not in _SOURCES:
        raise ValueError(f"weights {weights!r} is not one of {', '.join(_SOURCES)}")

    def deco(factory):
        CATALOGUE[name] = Entry(name=name, summary=summary, factory=factory, plant=plant, weights=weights)
        return factory
    return deco


def names() -> tuple[str, ...]:
    """Catalogue names, in registration order."""
    return tuple(CATALOGUE)


def get(name: str) -> Entry:
    """The catalogue entry ``name``; ValueError listing the names otherwise."""
    try:
        return CATALOGUE[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown design {name!r}; designs: {', '.join(CATALOGUE)}") from None


def design(name: str, params: Parameters, *, dt: float = 1e-3) -> Design:
    """The catalogue design ``name`` built for ``params`` (controller sample time ``dt``), as a Design."""
    entry = get(name)
    if not isinstance(params, Parameters):
        raise ValueError(f"params must be hasctl.Parameters, not {type(params).__name__}")
    d = entry.factory(params, dt)
    return dataclasses.replace(d, rebuild=(_rebuild, (name, params, dt)))


def _rebuild(name: str, params: Parameters, dt: float) -> Design:
    return design(name, params, dt=dt)


def resolve(designs, params: Parameters | None) -> list[Design]:
    """Names and Design values mixed -> Designs (names built for ``params``)."""
    out = []
    for d in ([designs] if isinstance(designs, (str, Design)) else list(designs)):
        if isinstance(d, Design):
            out.append(d)
        elif isinstance(d, str):
            if params is None:
                raise ValueError(f"design {d!r} is a catalogue name: give params= to build it for a car")
            out.append(design(d, params))
        else:
            raise ValueError(f"a design is a catalogue name or a hasctl.Design, not {type(d).__name__}")
    seen = set()
    for d in out:
        if d.name in seen:
            raise ValueError(f"two designs are called {d.name!r}: give each a distinct name")
        seen.add(d.name)
    return out


# --- the catalogue --------------------------------------------------------------------------------

def _lqr_weights(params, name):
    c = _weights(params, name)
    return {"limits": c["limits"], "command_limit": c["command_limit"]}


@register("passive", summary="the seed's spring and damper, no actuator (seed 5.2)", plant="passive")
def _passive(params, dt):
    return syn.passive(params)


@register("valve-closed", summary="hydraulic plant with the valve held centred: a hydraulic lock, open loop")
def _valve_closed(params, dt):
    return syn.valve_closed(params, dt=dt)


@register("skyhook", summary="skyhook damping to the sky through the valve: force loop and flow feed-forward "
                             "(Karnopp 1974), gains from a Pareto sweep", weights="skyhook")
def _skyhook(params, dt):
    c = _weights(params, "skyhook")
    return syn.skyhook(params, dt=dt, c_sky=c["c_sky"], force_gain=c["force_gain"], name="skyhook",
                       summary=CATALOGUE["skyhook"].summary)


#: the LQ-family designs: name -> build(params, dt, weights, data) with weights {"limits", "command_limit"}
_LQ_FAMILY: dict[str, Callable] = {}


def _lq_entry(name: str, *, summary: str, pareto: bool = False, stored=None):
    """Register an LQ-family design: its catalogue factory reads its own chosen weights (and, with
    ``pareto``, hands the design the sweep they were screened from; with ``stored``, a function
    ``stored(params, name, weights)`` reading what ``tools/quasilinear.py`` stored for it, as ``stored=``)."""
    def deco(build):
        _LQ_FAMILY[name] = build

        def factory(params, dt):
            w = _lqr_weights(params, name)
            extra = {"stored": stored(params, name, w)} if stored is not None else {}
            return build(params, dt, w, _pareto(params, name) if pareto else (), **extra)

        register(name, summary=summary, weights=name)(factory)
        return build
    return deco


def _pareto(params, name) -> tuple:
    """The linear Pareto sweep the design's weights were screened from, with its choice marked."""
    c = choices()["sets"][params.name]
    return (ParetoSweep(points=tuple(c["lqr_sweep"]), chosen=c[name],
                        title=f"{len(c['lqr_sweep'])} Bryson designs, ISO 8608 C, 60 km/h"),)


def with_weights(name: str, params: Parameters, *, limits: dict, command_limit: float = 1.0,
                 dt: float = 1e-3) -> Design:
    """The LQ-family catalogue design ``name`` built with Bryson weights of one's own (what
    ``tools/lqr_pareto.py`` screens on the acceptance grid for each of them).  A design the catalogue gives a
    stored setting computed for its own weights (``nmpc-preview``'s frozen supply) is built here without it,
    whatever the weights, so that every candidate of a selection is built alike.

    >>> from hasctl.parameters import upgraded
    >>> d = with_weights("lqg", upgraded(), limits={"body_acc": 1.0, "susp_travel": 0.01, "tyre_force_dyn": 1e3})
    >>> d.name, d.details["limits"]["susp_travel"]
    ('lqg', 0.01)
    """
    if name not in _LQ_FAMILY:
        raise ValueError(f"with_weights: {name!r} is not an LQ-family design; those are {', '.join(_LQ_FAMILY)}")
    if not isinstance(params, Parameters):
        raise ValueError(f"params must be hasctl.Parameters, not {type(params).__name__}")
    return _LQ_FAMILY[name](params, dt, {"limits": limits, "command_limit": command_limit}, ())


_SELECTED = "Bryson weights chosen on the acceptance grid with this design's own closed loop"


@_lq_entry("lqr", summary=f"full-state discrete LQR on the residualised hydraulic model; {_SELECTED}", pareto=True)
def _lqr(params, dt, w, data):
    return syn.lqr(params, dt=dt, **w, name="lqr", summary=CATALOGUE["lqr"].summary, data=data)


@register("lqr-scheduled", summary="two LQRs blended on the measured RMS suspension travel: the catalogue's LQR "
                                   "(chosen on the acceptance grid) on smooth roads, the class C LQR on rough ones",
          weights="lqr-scheduled")
def _lqr_scheduled(params, dt):
    c = _weights(params, "lqr-scheduled")
    return syn.scheduled_lqr(params, dt=dt, smooth=c["smooth"], rough=c["rough"], travel_lo=c["travel_lo"],
                             travel_hi=c["travel_hi"], tau=c["tau"], attack=c.get("attack"), name="lqr-scheduled",
                             summary=CATALOGUE["lqr-scheduled"].summary)


@_lq_entry("lqg", summary="an LQR with a Kalman filter on accelerometer, travel, two pressures and spool position; "
                          + _SELECTED)
def _lqg(params, dt, w, data):
    return syn.lqg(params, dt=dt, **w, name="lqg", summary=CATALOGUE["lqg"].summary)


def _ideal_weights(params, dt) -> dict:
    """The ideal-force bound's weights: stored for the thesis car's mechanics (the same in every named set,
    which change only the hydraulics); for another mechanical car chosen by the same procedure, the
    linear Pareto sweep of :func:`hasctl.synthesis.tuning.sweep` (a few seconds)."""
    from .model.parameters import thesis
    from .synthesis import tuning
    from .synthesis.design import PLANTS

    ideal = choices()["ideal"]
    G, G0 = PLANTS["ideal-force"](params).linearize(), PLANTS["ideal-force"](thesis()).linearize()
    if all(np.array_equal(np.asarray(a), np.asarray(b)) for a, b in zip((G.A, G.B, G.C, G.D), (G0.A, G0.B, G0.C, G0.D))):
        return ideal["bound"]
    grid = {k: tuple(v) for k, v in ideal["grid"].items()}
    sweep = tuning.sweep(PLANTS["ideal-force"](params), PLANTS["passive"](params), dt=dt, grid=grid)
    return tuning.choose(sweep, travel_max=1.0, tyre_max=1.2)


@register("ideal-lqr", summary="ideal-force LQ bound: full-state LQR on the seed 5.3 car with an ideal actuator",
          plant="ideal-force")
def _ideal_lqr(params, dt):
    b = _ideal_weights(params, dt)
    return syn.ideal_lqr(params, dt=dt, limits=b["limits"], command_limit=b["command_limit"], name="ideal-lqr",
                         summary=CATALOGUE["ideal-lqr"].summary)


@register("hinf-ls", summary="Glover-McFarlane H-infinity loop shaping of the body acceleration (and, if weighted, "
                             "the travel; w-plane, 1 kHz) around an inner LQR; eps >= 0.25; weights chosen on the "
                             "acceptance grid, an outer loop that crosses 1 where the shaping puts it preferred", weights="hinf")
def _hinf_ls(params, dt):
    from .synthesis.hinfls import HinfLSSettings

    c = _weights(params, "hinf-ls")
    return syn.hinf_ls(params, dt=dt, settings=HinfLSSettings(**c["settings"]), name="hinf-ls",
                       summary=CATALOGUE["hinf-ls"].summary)


@_lq_entry("nmpc", summary="nonlinear MPC (2 ms, horizon 20) on a reduced model that keeps the orifice law; an LQ "
                           "cost and a DARE terminal cost; one real-time iteration (Gauss-Newton SQP step) per move; "
                           + _SELECTED)
def _nmpc(params, dt, w, data):
    return syn.nmpc(params, dt=dt, **w, name="nmpc", summary=CATALOGUE["nmpc"].summary)


def nmpc_scheduled_settings():
    """The scheduled NMPC's settings: the NMPC's, with a move every 1 ms (one RK4 step each) where the NMPC
    moves every 2 ms.  On the selection grid the 2 ms hold cost the scheduled NMPC comfort (``tools/lqr_pareto.py
    --designs nmpc-scheduled`` chooses its thresholds with these settings); its compiled move fits in 1 ms
    (``benchmarks/mpc_realtime.py``)."""
    from .synthesis.nonlinear_mpc import NMPCSettings

    return NMPCSettings(ts=1e-3, substeps=1)


@register("nmpc-scheduled", summary="the NMPC with its cost scheduled on the measured RMS suspension travel: the "
                                    "catalogue NMPC's cost on smooth roads, the class C LQR's on rough ones, blended "
                                    "as lqr-scheduled's gains, a move every 1 ms; thresholds chosen on the acceptance "
                                    "grid",
          weights="nmpc-scheduled")
def _nmpc_scheduled(params, dt):
    from .synthesis.nonlinear_mpc import CostSchedule

    c = _weights(params, "nmpc-scheduled")
    sc = CostSchedule(**c["rough"], travel_lo=c["travel_lo"], travel_hi=c["travel_hi"], tau=c["tau"],
                      attack=c.get("attack"))
    return syn.nmpc(params, dt=dt, **c["smooth"], schedule=sc, name="nmpc-scheduled", settings=nmpc_scheduled_settings(),
                    summary=CATALOGUE["nmpc-scheduled"].summary)


@_lq_entry("mpc", summary="linear MPC (2 ms, horizon 20, qpOASES) with an LQ cost, a DARE terminal cost, the valve "
                          "stroke hard and travel, tyre contact and pressures soft; no road preview; " + _SELECTED)
def _mpc(params, dt, w, data):
    return syn.mpc(params, dt=dt, **w, name="mpc", summary=CATALOGUE["mpc"].summary)


#: the preview MPCs' travel budget [m]: with the road ahead known they would spend more travel than the
#: passive car on class D at 100 km/h (RMS 1.09 x passive with the default 140 mm, ``docs/designs.md``);
#: 40 mm keeps them within the grid's travel limit there
PREVIEW_TRAVEL_BUDGET = 0.04
#: the road the preview MPC sees ahead [s]
PREVIEW_S = 0.5


def preview_kwargs(name: str, w: dict) -> dict:
    """The keyword arguments of :func:`hasctl.synthesis.mpc` / :func:`~hasctl.synthesis.nmpc` the catalogue's
    preview design ``name`` is built with for the weights ``w`` (``limits``, ``command_limit``): its preview,
    travel budget and name, without what the catalogue adds for its own weights (the flow-linearised valve,
    a frozen supply).

    >>> preview_kwargs("mpc-preview", {"limits": {}, "command_limit": 1.0})["preview"] == PREVIEW_S
    True
    """
    return {"limits": w["limits"], "command_limit": w["command_limit"], "preview": PREVIEW_S,
            "travel_budget": PREVIEW_TRAVEL_BUDGET, "name": name}


#: what ``tools/quasilinear.py`` fitted to the catalogue's ``nmpc-preview``'s own closed loop (its frozen supply)
QUASILINEAR_DATA = DATA.with_name("quasilinear.json")


@functools.lru_cache(maxsize=1)
def _quasilinear_data() -> dict:
    return json.loads(QUASILINEAR_DATA.read_text()) if QUASILINEAR_DATA.exists() else {"sets": {}}


def quasilinear_fingerprint(params: Parameters, name: str) -> dict:
    """What a stored quasi-linear model of design ``name`` was computed for, beyond its weights: the plant's
    names, a digest of its exact Jacobians at the reference (a changed set or changed equations change it),
    and the design's settings (preview, travel budget, move time, horizon)."""
    import hashlib

    from .synthesis.design import PLANTS
    from .synthesis.designs import MPC_TS

    plant = PLANTS["hydraulic"](params)
    ref = plant.reference
    digest = hashlib.sha256()
    for M in plant.jacobians(ref.x, ref.u):
        # 9 significant digits, and entries below 1e-10 of their row's largest taken as zero: robust to the
        # last bits of the arithmetic
        M = np.asarray(M, float)
        M = np.where(np.abs(M) < 1e-10 * np.abs(M).max(axis=1, keepdims=True), 0.0, M)
        digest.update(" ".join(f"{v:.9e}" for v in M.ravel()).encode())
    return {"states": list(plant.state_names), "inputs": list(plant.input_names), "outputs": list(plant.output_names),
            "reference_jacobians_sha256": digest.hexdigest(), "preview_s": PREVIEW_S,
            "travel_budget": PREVIEW_TRAVEL_BUDGET, "ts": MPC_TS, "horizon": 20}


class StaleModel(ValueError):
    """A stored quasi-linear model no longer fits the car or the design it is read for."""


def _stored_entry(params: Parameters, name: str, w: dict) -> dict | None:
    """What ``tools/quasilinear.py`` stored for design ``name`` on exactly this named car with exactly the
    weights ``w`` (None: nothing); :class:`StaleModel` when it was computed for another plant or design
    setting (:func:`quasilinear_fingerprint`)."""
    entry = _quasilinear_data()["sets"].get(params.name, {}).get(name)
    if entry is None or not _is_named_set(params, params.name) \
            or (entry["limits"], entry["command_limit"]) != (w["limits"], w["command_limit"]):
        return None
    if entry.get("fingerprint") != quasilinear_fingerprint(params, name):
        raise StaleModel(f"the stored prediction model of {name} on {params.name!r} was computed for another plant "
                         f"or design setting; compute it again with `python tools/quasilinear.py --params {params.name}`")
    return entry


def frozen_supply(params: Parameters, name: str, w: dict) -> float | None:
    """The supply pressure [Pa] the catalogue's NMPC ``name`` freezes in its reduced model on exactly this
    named car with exactly the weights ``w`` (``tools/quasilinear.py``); None: the reference's."""
    entry = _stored_entry(params, name, w)
    return None if entry is None else float(entry["supply_pressure"])


@_lq_entry("mpc-preview", summary="the MPC with 0.5 s of road preview (a preview sensor at the vehicle's speed), "
                                  "moving every 2 ms: 20 moves (0.04 s) in the constrained prediction, 0.46 s more in "
                                  "the terminal cost (LQ preview); a 40 mm travel budget; its valve flow-linearised "
                                  "through the measured supply and port pressures, so the plant at rest is its "
                                  "prediction model; "
                                  + _SELECTED)
def _mpc_preview(params, dt, w, data):
    return syn.mpc(params, dt=dt, **preview_kwargs("mpc-preview", w), flow_linearised=True,
                   summary=CATALOGUE["mpc-preview"].summary)


@_lq_entry("nmpc-preview", summary="the NMPC with 0.5 s of road preview (a preview sensor at the vehicle's speed): "
                                   "20 moves (0.04 s) in the nonlinear prediction, 0.46 s more in the terminal "
                                   "cost (LQ preview of the reduced model); a 40 mm travel budget; its reduced "
                                   "model's supply frozen at the mean its own closed loop holds on classes A-D "
                                   "(tools/quasilinear.py) where the catalogue holds one; " + _SELECTED,
           stored=frozen_supply)
def _nmpc_preview(params, dt, w, data, stored=None):
    return syn.nmpc(params, dt=dt, **preview_kwargs("nmpc-preview", w), supply_pressure=stored,
                    summary=CATALOGUE["nmpc-preview"].summary)


# --- designs from a user's script -----------------------------------------------------------------

def load_script(path: str, function: str, params: Parameters) -> list[Design]:
    """The designs ``function(params)`` in the Python file ``path`` returns (one Design or an iterable of
    them; a function without parameters is called without).  Each design remembers how to rebuild
    itself, so report and sweep workers in other processes get the same design."""
    import importlib.util
    import inspect
    import sys

    file = Path(path)
    if not file.is_file():
        raise ValueError(f"design script {path!r} does not exist")
    mod_name = "hasctl_script_" + "".join(c if c.isalnum() else "_" for c in str(file.resolve()))
    module = sys.modules.get(mod_name)
    if module is None:
        spec = importlib.util.spec_from_file_location(mod_name, file)
        module = importlib.util.module_from_spec(spec)
        sys.modules[mod_name] = module          # classes defined there pickle by this name in this process
        try:
            spec.loader.exec_module(module)
        except Exception as exc:
            del sys.modules[mod_name]
            raise ValueError(f"design script {path!r} failed to load: {type(exc).__name__}: "
                             f"{str(exc).splitlines()[0] if str(exc) else ''}") from None
    fn = getattr(module, function, None)
    if not callable(fn):
        raise ValueError(f"design script {path!r} has no function {function!r}")
    takes = len(inspect.signature(fn).parameters) > 0
    got = fn(params) if takes else fn()
    got = [got] if isinstance(got, Design) else list(got or ())
    if not got or not all(isinstance(d, Design) for d in got):
        raise ValueError(f"{path}:{function} must return a hasctl.Design or a list of them")
    return [dataclasses.replace(d, rebuild=(_script_design, (str(file.resolve()), function, d.name, params)))
            for d in got]


def _script_design(path: str, function: str, name: str, params: Parameters) -> Design:
    for d in load_script(path, function, params):
        if d.name == name:
            return d
    raise ValueError(f"{path}:{function} no longer returns a design called {name!r}")


def is_script(item: str) -> bool:
    """True when a design spelling names a script's function (``path.py:function``), not a catalogue name."""
    path, sep, _ = str(item).rpartition(":")
    return bool(sep) and path.endswith(".py")


def load(spec: str, params: Parameters, *, dt: float = 1e-3) -> list[Design]:
    """``"lqr,designs/groundhook.py:make_designs"`` -> Designs: catalogue names built for ``params`` and the
    designs script functions return, in order."""
    out = []
    for item in (s.strip() for s in str(spec).split(",")):
        if not item:
            continue
        if is_script(item):
            path, _, fn = item.rpartition(":")
            out += load_script(path, fn, params)
        elif item.endswith(".py"):
            raise ValueError(f"design {item!r}: name the function too, e.g. {item}:make_designs")
        else:
            out.append(design(item, params, dt=dt))
    if not out:
        raise ValueError("no designs given")
    return resolve(out, None)


# --- the full vehicle's catalogue -----------------------------------------------------------------------------

#: the full vehicle's designs (``hasctl simulate --vehicle full --design NAME``), by name
VEHICLE_CATALOGUE: dict[str, Entry] = {}
VEHICLE_DATA = DATA.with_name("vehicle.json")


@functools.lru_cache(maxsize=1)
def vehicle_choices() -> dict:
    """The full vehicle's weights chosen by ``tools/vehicle_lqr.py`` (``hasctl/data/vehicle.json``)."""
    return json.loads(VEHICLE_DATA.read_text())


def _vehicle_register(name: str, *, summary: str, plant: str = "full-vehicle"):
    def deco(factory):
        VEHICLE_CATALOGUE[name] = Entry(name=name, summary=summary, factory=factory, plant=plant)
        return factory
    return deco


def vehicle_design(name: str, params, *, dt: float = 1e-3) -> Design:
    """The full vehicle's catalogue design ``name`` built for ``params`` (:class:`VehicleParameters`)."""
    from .model.parameters import VehicleParameters

    if name not in VEHICLE_CATALOGUE:
        raise ValueError(f"unknown full-vehicle design {name!r}; designs: {', '.join(VEHICLE_CATALOGUE)}")
    if not isinstance(params, VehicleParameters):
        raise ValueError(f"params must be hasctl.parameters.VehicleParameters, not {type(params).__name__}")
    return VEHICLE_CATALOGUE[name].factory(params, dt)


#: the tool that chooses each full-vehicle entry of ``hasctl/data/vehicle.json``
_VEHICLE_SOURCES = {"lqr-vehicle": "tools/vehicle_lqr.py",
                    "hinf-ls-modal": "tools/vehicle_hinf.py"}


def _vehicle_weights(params, key: str) -> dict:
    from .model.parameters import VEHICLE_SETS

    sets = vehicle_choices().get("sets", {})
    if params.name in VEHICLE_SETS and params == VEHICLE_SETS[params.name]() and key in sets.get(params.name, {}):
        return sets[params.name][key]
    tool = _VEHICLE_SOURCES[key]
    raise WeightsMissing(f"no {key} weights for the full-vehicle set {params.name!r} in the catalogue (or its fields "
                         f"differ from the named set's); choose them with `python {tool} --params SET` "
                         f"or design with hasctl.synthesis.vehicle.vehicle_lqr(params, limits={{...}})")


@_vehicle_register("passive", summary="the four corners' springs and dampers, no actuator", plant="passive-vehicle")
def _v_passive(params, dt):
    from .synthesis.vehicle import vehicle_passive

    return vehicle_passive(params)


@_vehicle_register("valve-closed", summary="the four valves held centred: hydraulic locks, open loop")
def _v_valve_closed(params, dt):
    from .synthesis.vehicle import vehicle_valve_closed

    return vehicle_valve_closed(params, dt=dt)


@_vehicle_register("lqr-decentralised", summary="each corner its quarter car's LQR, with the weights the catalogue "
                   "chose for the corners' hardware set")
def _v_lqr_decentralised(params, dt):
    from .synthesis.vehicle import vehicle_lqr_decentralised

    w = _lqr_weights(params.corner, "lqr")
    return vehicle_lqr_decentralised(params, dt=dt, summary=(
        f"each corner its quarter car's full-state LQR, the weights the catalogue chose for the quarter car "
        f"'{params.corner.name}' (the corners carry their own body share)"), **w)


@_vehicle_register("lqr-vehicle", summary="one full-state LQR from every state to the four valves (tools/vehicle_lqr.py)")
def _v_lqr(params, dt):
    from .synthesis.vehicle import vehicle_lqr

    w = _vehicle_weights(params, "lqr-vehicle")
    return vehicle_lqr(params, limits=w["limits"], command_limit=w["command_limit"], dt=dt)


@_vehicle_register("lqr-wheelbase-preview", summary="lqr-vehicle with wheelbase preview at 60 km/h: the rear wheels "
                   "fed the road the front wheels met")
def _v_lqr_preview(params, dt):
    from .synthesis.vehicle import vehicle_lqr_preview

    w = _vehicle_weights(params, "lqr-vehicle")
    return vehicle_lqr_preview(params, limits=w["limits"], command_limit=w["command_limit"], dt=dt,
                               name="lqr-wheelbase-preview")


@_vehicle_register("mpc-wheelbase-preview", summary="constrained linear MPC on the whole car with lqr-vehicle's weights "
                   "and wheelbase preview at any speed: the rear wheels' road from the front wheels' measurements")
def _v_mpc_wheelbase(params, dt):
    from .synthesis.vehicle_mpc import VehicleMPCSettings, vehicle_mpc

    w = _vehicle_weights(params, "lqr-vehicle")
    return vehicle_mpc(params, limits=w["limits"], command_limit=w["command_limit"], dt=dt,
                       settings=VehicleMPCSettings(preview="wheelbase"), name="mpc-wheelbase-preview")


@_vehicle_register("mpc-lookahead", summary="mpc-wheelbase-preview with a look-ahead sensor seeing 0.5 s of the road "
                   "ahead of the front wheels")
def _v_mpc_lookahead(params, dt):
    from .synthesis.vehicle_mpc import VehicleMPCSettings, vehicle_mpc

    w = _vehicle_weights(params, "lqr-vehicle")
    return vehicle_mpc(params, limits=w["limits"], command_limit=w["command_limit"], dt=dt,
                       settings=VehicleMPCSettings(preview="sensor", sensor_range=0.5), name="mpc-lookahead")


@_vehicle_register("hinf-ls-modal", summary="H-infinity loop shaping of heave, pitch and roll around lqr-vehicle's LQR "
                   "(tools/vehicle_hinf.py)")
def _v_hinf_modal(params, dt):
    from .synthesis.vehicle_hinf import ModalLSSettings, vehicle_hinf_ls

    w = _vehicle_weights(params, "lqr-vehicle")
    s = _vehicle_weights(params, "hinf-ls-modal")
    return vehicle_hinf_ls(params, limits=w["limits"], command_limit=w["command_limit"], dt=dt,
                           settings=ModalLSSettings(**s["settings"]), name="hinf-ls-modal")
