"""Property-based tests, with hypothesis on a fixed, derandomised profile.

1. Parameters: any value outside a field's documented bounds (``field_info(name)["bounds"]``), any
   non-finite value, any int beyond the float range and any non-number is rejected by
   ``dataclasses.replace`` with a one-line ``ValueError`` that names the field and says what is allowed;
   so is a value that breaks a cross-field check (chamber volumes against stroke and piston diameter,
   clearance against the diameter), naming the field that was set.
2. Valid sets: up to 12 fields at once drawn inside the bounds, within an envelope of x1/3..x3 around the
   ``thesis`` and ``upgraded`` sets (the bounds are mostly (0, inf), which is no range to draw a car
   from), give an equilibrium of the passive car (residual, static deflection m g / k, every pole in the
   left half-plane) and of the hydraulic plant with the valve centred (residual, positive oil volumes,
   pressures between tank and supply, the spring carrying the load); at a held valve command, an
   equilibrium or a clear ``EquilibriumError``.  Each field alone across twelve decades either side of
   its value gives an equilibrium or ``EquilibriumError``, never another exception.  Six defects found
   here (a NaN residual accepted, a piston through its stop, a stopped pump, a relief ramp wider than
   its setting, Newton stalling near the relief knee, CasADi warnings on stderr) are fixed and guarded
   by the tests after ``test_hydraulic_plant_with_pump_stopped``.
3. Random road specs (``parse_road``) and command lines (``hasctl.cli.main`` in process): never a
   traceback or a warning; a road is finite and consistent, or a one-line ``ValueError`` about the road;
   the CLI exits 0, or 2 (bad input) / 1 (numerical failure) with one line on stderr, which for a
   library ``ValueError`` names something on the command line.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, note, settings
from hypothesis import strategies as st

from hasctl import EquilibriumError, HydraulicSuspension, Parameters, PassiveSuspension
from hasctl.cli import main
from hasctl.model.parameters import field_info, named, thesis
from hasctl.model.roads import Road, parse_road

settings.register_profile(
    "hasctl-properties", derandomize=True, deadline=None, database=None, print_blob=False,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                           HealthCheck.filter_too_much])
#: the fixed profile, used as the parent of every test's settings (not loaded globally)
PROFILE = settings.get_profile("hasctl-properties")

NUMERIC = tuple(f.name for f in dataclasses.fields(Parameters) if f.metadata.get("bounds") is not None)
SETS = ("thesis", "upgraded")
BASES = {name: named(name) for name in SETS}


def _bounds(name):
    return field_info(name)["bounds"]


def _range_text(name):
    lo, hi, strict = _bounds(name)
    return f"{'(' if strict else '['}{lo:g}, {hi:g}]"


def _rejected(name, value, base=None) -> str:
    """The one-line message of the ValueError that replacing ``name`` by ``value`` must raise."""
    with pytest.raises(ValueError) as info:
        dataclasses.replace(base or thesis(), **{name: value})
    msg = str(info.value)
    assert msg and "\n" not in msg, msg
    return msg


# --- 1. invalid values are rejected, naming the field ---------------------------------------------------
@st.composite
def out_of_bounds(draw):
    """(field, value) with the value outside the field's bounds, non-finite or beyond the float range."""
    name = draw(st.sampled_from(NUMERIC))
    lo, hi, strict = _bounds(name)
    finite = {"allow_nan": False, "allow_infinity": False}
    options = [st.sampled_from([math.nan, math.inf, -math.inf, 10 ** 400, -10 ** 400])]
    if math.isfinite(lo):
        if strict:
            options += [st.floats(max_value=lo, **finite), st.integers(max_value=math.floor(lo))]
        else:   # -0.0 equals 0 and is allowed: strictly below only
            options += [st.floats(max_value=lo, **finite).filter(lambda v: v < lo),
                        st.integers(max_value=math.ceil(lo) - 1)]
    if math.isfinite(hi):
        options += [st.floats(min_value=hi, exclude_min=True, **finite), st.integers(min_value=math.floor(hi) + 1)]
    return name, draw(st.one_of(options))


@settings(PROFILE, max_examples=150)
@given(case=out_of_bounds(), set_name=st.sampled_from(SETS))
def test_out_of_bounds_value_is_rejected_naming_the_field(case, set_name):
    name, value = case
    msg = _rejected(name, value, BASES[set_name])
    assert msg.startswith(f"Parameters.{name}: "), msg
    assert f"allowed range {_range_text(name)}" in msg, msg
    assert field_info(name)["unit"] in msg, msg


NOT_NUMBERS = st.one_of(
    st.text(max_size=6), st.none(), st.booleans(), st.complex_numbers(max_magnitude=1e3),
    st.lists(st.floats(allow_nan=False), max_size=2), st.tuples(st.integers()), st.binary(max_size=3),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=1), st.just(object()))


@settings(PROFILE, max_examples=60)
@given(name=st.sampled_from(NUMERIC), value=NOT_NUMBERS)
def test_non_number_is_rejected_naming_the_field(name, value):
    msg = _rejected(name, value)
    assert msg.startswith(f"Parameters.{name}: "), msg
    assert "is not a number" in msg and field_info(name)["unit"] in msg, msg


@st.composite
def cross_field_violations(draw):
    """(set, field, value): inside the field's own bounds, but breaking a cross-field check."""
    set_name = draw(st.sampled_from(SETS))
    p = BASES[set_name]
    area = p.piston_area
    v_min = min(p.chamber_volume_a, p.chamber_volume_b)
    half_swept = 0.5 * p.stroke * area
    frac = st.floats(min_value=1e-6, max_value=1.0)          # how far into the forbidden side
    grow = st.floats(min_value=1.0, max_value=1e6)
    kind = draw(st.sampled_from(["volume", "stroke", "diameter_big", "diameter_small", "clearance"]))
    if kind == "volume":
        return set_name, draw(st.sampled_from(["chamber_volume_a", "chamber_volume_b"])), half_swept * draw(frac)
    if kind == "stroke":
        return set_name, "stroke", 2.0 * v_min / area * draw(grow)
    if kind == "diameter_big":
        return set_name, "piston_diameter", math.sqrt(8.0 * v_min / (math.pi * p.stroke)) * draw(grow)
    if kind == "diameter_small":
        return set_name, "piston_diameter", 2.0 * p.piston_clearance * draw(frac)
    return set_name, "piston_clearance", 0.5 * p.piston_diameter * draw(grow)


@settings(PROFILE, max_examples=60)
@given(case=cross_field_violations())
def test_cross_field_violation_names_the_field_that_was_set(case):
    set_name, name, value = case
    lo, hi, strict = _bounds(name)
    assert math.isfinite(value) and value > lo and value <= hi       # the field's own bounds hold
    msg = _rejected(name, value, BASES[set_name])
    assert msg.startswith("Parameters.") and f"Parameters.{name}" in msg, msg
    assert "must" in msg, msg                                        # says what is allowed


# --- 2. valid sets give equilibria --------------------------------------------------------------------
ENVELOPE = 3.0          #: each drawn field within x1/ENVELOPE .. xENVELOPE of its base value
#: fields where 0 is allowed and the car still has a stable, hydraulically fed equilibrium (damping = 0
#: is undamped, pump_speed = 0 is defect A below)
ZERO_OK = ("piston_mass", "end_stop_damping")


@st.composite
def valid_sets(draw):
    """A valid Parameters: 1-12 fields of ``thesis`` or ``upgraded`` scaled within the envelope."""
    set_name = draw(st.sampled_from(SETS))
    base = BASES[set_name]
    names = draw(st.lists(st.sampled_from(NUMERIC), min_size=1, max_size=12, unique=True))
    log_f = st.floats(min_value=-math.log(ENVELOPE), max_value=math.log(ENVELOPE))
    changes = {}
    for name in names:
        if name in ZERO_OK and draw(st.booleans()):
            changes[name] = 0.0
            continue
        value = getattr(base, name) * math.exp(draw(log_f))
        changes[name] = min(value, _bounds(name)[1])               # discharge coefficient <= 1
    try:
        params = dataclasses.replace(base, **changes)
    except ValueError as exc:                                       # a cross-field check (tested above)
        note(f"rejected: {exc}")
        assume(False)
    note(f"{set_name} with {changes}")
    return params


def _rate_residual(plant, op) -> float:
    """max |rhs(x, u)| / rate scale at an operating point."""
    f = np.asarray(plant.rhs(op.x, op.u)).ravel()
    return float(np.max(np.abs(f) / np.asarray(plant.rate_scale, float)))


def _implied_state_error(plant, op) -> float:
    """max |J^-1 rhs| / state scale: the Newton step still to take, in units of each state's scale."""
    f = np.asarray(plant.rhs(op.x, op.u)).ravel()
    J = np.asarray(plant.jac_x(op.x, op.u))
    return float(np.max(np.abs(np.linalg.solve(J, f)) / np.asarray(plant.state_scale, float)))


@settings(PROFILE, max_examples=40)
@given(p=valid_sets())
def test_valid_set_gives_passive_equilibrium_and_stable_linearisation(p):
    plant = PassiveSuspension(p)
    op = plant.equilibrium()
    assert math.isfinite(op.residual) and op.residual < 1e-10
    assert _implied_state_error(plant, op) < 1e-10
    assert _rate_residual(plant, op) < 1e-9
    g = p.gravity
    assert op.state("spring_ext") == pytest.approx(-p.body_mass * g / p.spring_stiffness, rel=1e-9)
    assert op.state("tyre_ext") == pytest.approx(-(p.body_mass + p.unsprung_mass) * g / p.tyre_stiffness,
                                                 rel=1e-9)
    assert op.state("v_body") == pytest.approx(0.0, abs=1e-12)
    poles = np.linalg.eigvals(plant.linearize(op).A)
    assert np.all(np.isfinite(poles)) and np.all(poles.real < 0), poles


def _check_hydraulic_equilibrium(plant, op, centred: bool):
    p = plant.params
    assert math.isfinite(op.residual) and op.residual <= 1e-8
    assert np.all(np.isfinite(op.x)) and _implied_state_error(plant, op) <= 1e-8
    assert _rate_residual(plant, op) < 1e-6
    va, vb = (float(v) for v in plant.volumes(op.state("spring_ext")))
    assert va > 0 and vb > 0, (va, vb)
    ps, p0 = op.state("p_supply"), p.return_pressure
    tol = 1e-6 * ps
    assert ps > p0
    for name in ("p_a", "p_b", "p_port_a", "p_port_b"):
        assert p0 - tol <= op.state(name) <= ps + tol, (name, op.state(name), p0, ps)
    travel = op.state("spring_ext") - p.cylinder_reference_extension
    if centred and abs(travel) < 0.45 * p.stroke:
        # valve centred, off the stops: balanced chambers, the spring carries body and piston
        assert op.state("p_a") - op.state("p_b") == pytest.approx(0.0, abs=1e-9 * ps)
        assert op.state("spring_ext") == pytest.approx(-p.body_mass * p.gravity / p.spring_stiffness, rel=1e-6)
    assert np.all(np.isfinite(np.asarray(plant.linearize(op).A)))


@settings(PROFILE, max_examples=40)
@given(p=valid_sets())
def test_valid_set_gives_hydraulic_equilibrium(p):
    plant = HydraulicSuspension(p)
    _check_hydraulic_equilibrium(plant, plant.equilibrium(), centred=True)


@settings(PROFILE, max_examples=40)
@given(p=valid_sets(), command=st.floats(min_value=-1.0, max_value=1.0))
def test_valid_set_at_held_valve_command_gives_equilibrium_or_clear_error(p, command):
    """A held command: a true equilibrium, or EquilibriumError naming the plant and the command.

    The error is not rare (about 3 % of draws, with a weak pump and the valve well open: the supply
    collapses far from the plant's initial guess at the relief setting); an equilibrium then usually
    exists (defect F, test_newton_finds_the_equilibrium_at_a_held_command).
    """
    plant = HydraulicSuspension(p)
    try:
        op = plant.equilibrium(valve_command=command)
    except EquilibriumError as exc:
        msg = str(exc)
        note(f"EquilibriumError: {msg}")
        assert "\n" not in msg and msg.startswith("hydraulic: "), msg
        assert "did not converge" in msg or "singular" in msg or "end stop" in msg, msg
        assert "did not converge" not in msg or "u = [" in msg, msg        # names the held inputs
        return
    _check_hydraulic_equilibrium(plant, op, centred=command == 0.0)


#: known defect B (see test_nan_residual_is_not_an_equilibrium): returned instead of raised
def _nan_residual(op) -> bool:
    return not math.isfinite(op.residual)


@settings(PROFILE, max_examples=50)
@given(set_name=st.sampled_from(SETS), name=st.sampled_from(NUMERIC),
       decades=st.floats(min_value=-12.0, max_value=12.0), zero=st.booleans())
def test_any_single_field_gives_equilibrium_or_clear_error(set_name, name, decades, zero):
    """Far outside the envelope (one field, up to 1e12 either way): an equilibrium or EquilibriumError."""
    base = BASES[set_name]
    lo, hi, strict = _bounds(name)
    value = 0.0 if zero and lo == 0.0 and not strict else min(getattr(base, name) * 10.0 ** decades, hi)
    try:
        p = dataclasses.replace(base, **{name: value})
    except ValueError:
        assume(False)
    for cls in (PassiveSuspension, HydraulicSuspension):
        if cls is HydraulicSuspension and p.pump_speed == 0.0:
            continue                                     # known defect A (test_hydraulic_plant_with_pump_stopped)
        try:
            plant = cls(p)
            op = plant.equilibrium()
        except EquilibriumError as exc:
            assert str(exc).startswith(cls.name), exc
            continue
        if _nan_residual(op) or _nan_residual(plant.reference):
            continue                                     # known defect B
        assert op.residual <= 1e-8 and np.all(np.isfinite(op.x))
        assert np.all(np.isfinite(np.asarray(plant.linearize(op).A)))


def test_undamped_passive_car_is_marginally_stable():
    """damping = 0 is inside the bounds [0, inf): the equilibrium exists, the poles sit on the axis."""
    plant = PassiveSuspension(dataclasses.replace(thesis(), damping=0.0))
    op = plant.equilibrium()
    assert op.residual < 1e-12
    poles = np.linalg.eigvals(plant.linearize(op).A)
    assert np.all(np.abs(poles.real) <= 1e-9 * np.abs(poles))


# Defects this file found outside its first remit, now fixed; each test guards its fix.
def test_hydraulic_plant_with_pump_stopped():
    """A stopped pump is the pump-loss fault, not a parameter set (the plant's scales are the pump flow)."""
    with pytest.raises(ValueError, match="Parameters.pump_speed"):
        dataclasses.replace(thesis(), pump_speed=0.0)


@pytest.mark.parametrize("change", [{"relief_cracking_pressure": 1e13}, {"oil_bulk_modulus": 1.6e3},
                                    {"pump_speed": 1e9}])
def test_nan_residual_is_not_an_equilibrium(change):
    """Pressures far above the oil bulk modulus overflow: a NaN residual is an EquilibriumError."""
    p = dataclasses.replace(thesis(), **change)
    try:
        op = HydraulicSuspension(p).equilibrium()
    except EquilibriumError:
        return
    assert math.isfinite(op.residual), op.residual


def test_equilibrium_has_positive_chamber_volumes():
    """290 t on the car: the piston would go through its stop; that is no equilibrium."""
    with pytest.raises(EquilibriumError, match="end stop"):
        HydraulicSuspension(dataclasses.replace(thesis(), sprung_mass=2.9e5))


def test_relief_smoothing_never_drains_the_supply_below_tank():
    """A relief ramp as wide as the cracking pressure opened the valve at tank pressure: now refused."""
    with pytest.raises(ValueError, match="relief_smoothing_pressure"):
        dataclasses.replace(thesis(), relief_smoothing_pressure=2e7)


def test_newton_finds_the_equilibrium_at_a_held_command():
    """Full-step Newton stalled here at 2.3e-7 of the state scales with 60 iterations; 200 converge."""
    p = dataclasses.replace(BASES["upgraded"], pump_speed=83.69466065139655,
                            discharge_coefficient=0.3699837024247064)
    op = HydraulicSuspension(p).equilibrium(valve_command=0.6484375)
    assert op.residual <= 1e-8


# --- 3. random road specs and command lines: never a traceback ------------------------------------------
NUMBER_JUNK = ["", " ", "-1", "0", "-0", "nan", "inf", "-inf", "x", "1e9", "1e308", "-1e308", "1e-323",
               "5e-324", "9" * 30, "\u0663", "\uff11", "0x10", "1_0", "\u00fc", "\U0001f600", "0.05", "2",
               "0.08", "0.01", "30", "1", "1e200", "-0.05"]
KINDS = ["iso8608", "bump", "step", "pothole", "sweep", "flat", "ISO8608", "Bump", " flat", "bumps", "",
         "iso", "\uff42ump", "FLAT"]
CLASSES = list("ABCDEFGHcZ") + ["", "CC", "\u00df", "\u0131", "c "]
ROAD_WORDS = ("road", "speed", "duration", "dt", "bump", "step", "pothole", "sweep", "iso8608", "class",
              "height", "depth", "length", "flat")


@st.composite
def road_specs(draw):
    if draw(st.integers(0, 9)) == 0:
        return draw(st.text(max_size=12))                           # anything at all
    kind = draw(st.sampled_from(KINDS))
    if kind.lower() == "iso8608":
        args = draw(st.lists(st.one_of(st.sampled_from(CLASSES), st.text(max_size=2)), max_size=2))
    else:
        number = st.one_of(st.sampled_from(NUMBER_JUNK), st.floats().map(repr), st.integers().map(str))
        args = draw(st.lists(number, max_size=4))
    return ":".join([kind, *args]) + draw(st.sampled_from(["", "", " ", ":"]))


def _check_road(road: Road, speed, dt):
    assert isinstance(road, Road) and len(road.t) >= 3 and road.speed == speed
    assert np.all(np.isfinite(road.t)) and np.all(np.isfinite(road.height)) and np.all(np.isfinite(road.velocity))
    assert road.dt == pytest.approx(dt, rel=1e-9)
    rebuilt = road.height[0] + np.cumsum(road.velocity[:-1]) * road.dt
    scale = max(float(np.max(np.abs(road.height))), 1e-300)
    assert np.allclose(rebuilt, road.height[1:], rtol=0, atol=1e-9 * scale)


@settings(PROFILE, max_examples=200)
@given(spec=road_specs(),
       speed=st.sampled_from([16.7, 10.0, 1e-3, 1e-300, 5e-324, 1e308, 0.0, -1.0, math.nan, math.inf]),
       duration=st.sampled_from([0.3, 0.05, 1.0, 0.0, -1.0, 5e-324, math.nan, math.inf, 1e300]),
       dt=st.sampled_from([1e-3, 2e-3, 5e-324, 1e300, 0.0, math.nan]),
       seed=st.integers(min_value=0, max_value=2 ** 70))
def test_parse_road_gives_a_road_or_one_line_value_error(spec, speed, duration, dt, seed):
    with warnings.catch_warnings():
        warnings.simplefilter("error")                  # a warning would be a second line on the CLI's stderr
        try:
            road = parse_road(spec, speed=speed, duration=duration, seed=seed, dt=dt)
        except ValueError as exc:
            msg = str(exc)
            assert msg and "\n" not in msg, msg
            assert any(w in msg.lower() for w in ROAD_WORDS), msg
            return
    _check_road(road, speed, dt)


JUNK = NUMBER_JUNK + ["--json", "=", ":", "--", "-x"]
SHORT = ["0.02", "0.05"]                                # the only valid durations drawn: runs stay short
BAD_DURATION = ["0", "-1", "nan", "inf", "x", "", "1e300", "1e-323", "5e-324", "9" * 30, "1e9", "\uff11e9"]
VALUES = {
    "--design": ["passive", "valve-closed", "lqr", "warp", "", "LQR", "passive,lqr", "\u00fc"],
    "--road": None,                                     # road_specs()
    "--speed-kmh": ["60", "30", "1e-323", "1e308", "0", "-5", "nan", "inf", "x"],
    "--duration": SHORT + BAD_DURATION,
    "--seed": ["0", "1", "7", "-1", "1.5", "x", "9" * 30, ""],
    "--dt": ["0.001", "0.002", "0", "-1", "nan", "inf", "1e-323", "5e-324", "1e300", "x", "10"],
    "--noise": ["p_a=1e4", "p_a", "body_acc=-1", "x=1", "p_a=nan", "p_a=1e308", "=1", "spring_ext=inf",
                "spring_ext=1e-3", "p_a=-0", "v_body=1e300", "body_acc=0.05", "", "=", "p_a==1"],
    "--delay": ["0", "0.001", "0.0015", "-1", "nan", "inf", "1e300", "1e20", "1e9", "0.2", "x", "5e-324"],
    "--engine": ["auto", "fused", "python", "reference", "warp", ""],
    "--params": ["thesis", "upgraded", "racing", "", "THESIS"],
    "--plant": ["hydraulic", "passive", "ideal-force", "x", ""],
    "--valve-command": ["0", "0.5", "-1", "1", "1.5", "-0.02", "nan", "inf", "x", "1e-300"],
    "--sprung-mass": ["290", "200", "1e-300", "5e-324", "1e8", "2.9e16", "1e300", "0", "-1", "nan", "x"],
    "--reduce": ["8", "4", "12", "0", "13", "99", "-1", "x", "9" * 30, "1.5"],
    "--repeats": ["0", "-1", "x", "", "1.5"],             # bench: never a valid count (a run is slow)
    "--peer-duration": BAD_DURATION,
    "--designs": ["warp", "passive,warp", "lqr,\u00fc", "x,,y", ",warp"],   # report: never all valid
    "--out": [str(Path(__file__))],                     # an existing file: refused before any work
}
OPTIONS = {
    "simulate": ["--design", "--road", "--speed-kmh", "--duration", "--seed", "--dt", "--noise", "--delay",
                 "--engine", "--params", "--json", "--out"],
    "linearize": ["--plant", "--valve-command", "--sprung-mass", "--reduce", "--params", "--json"],
    "reproduce-seed": ["--duration", "--json"],
    "designs": ["--json"],
    "params": ["--params", "--list", "--json"],
    "bench": ["--duration", "--peer-duration", "--no-peers", "--json"],
    "report": ["--params", "--out"],
}
FLAGS = {"--json", "--no-peers", "--list"}
#: options each command gets before the random ones, so that a run is short or refused early
REQUIRED = {"bench": ["--repeats"], "report": ["--designs"]}
VALID_COMMANDS = tuple(OPTIONS)


#: commands weighted towards the ones with most options; some junk in the command position
COMMANDS = (["simulate"] * 6 + ["linearize"] * 4 + ["reproduce-seed", "bench", "report", "designs", "params"]
            + ["bogus", "", "Simulate", "--version-nope", "--version"])


@st.composite
def command_lines(draw):
    cmd = draw(st.sampled_from(COMMANDS))
    argv = [cmd]
    opts = OPTIONS.get(cmd, ["--x"])
    chosen = REQUIRED.get(cmd, []) + draw(st.lists(st.sampled_from(opts), max_size=6))
    for opt in chosen:
        argv.append(opt)
        if opt in FLAGS:
            continue
        if opt == "--road":
            argv.append(draw(road_specs()))
        elif opt in ("--duration", "--dt", "--delay", "--peer-duration", "--repeats", "--designs", "--out"):
            argv.append(draw(st.sampled_from(VALUES[opt])))     # never free text: a long run, or files written
        elif opt in VALUES and draw(st.integers(0, 5)) > 0:
            argv.append(draw(st.sampled_from(VALUES[opt])))
        else:
            argv.append(draw(st.one_of(st.sampled_from(JUNK), st.text(max_size=6))))
    if draw(st.integers(0, 11)) == 0:                           # a stray token or an unknown option
        argv.insert(draw(st.integers(0, len(argv))), draw(st.sampled_from(JUNK + ["--bogus", "--help"])))
    if cmd in ("simulate", "reproduce-seed") and "--duration" not in argv:
        argv += ["--duration", "0.05"]                          # keep the runs short
    if cmd == "simulate" and "--design" not in argv and draw(st.integers(0, 5)) > 0:
        argv += ["--design", "passive"]
    return argv


def _tokens(argv) -> set[str]:
    """Words of a command line a good error message can name (options without dashes, values, parts)."""
    out = set()
    for item in argv[1:]:
        bare = item.strip().lstrip("-")
        words = {item, bare, bare.replace("-", "_"), bare.replace("-", " "), *bare.split("-")}
        for w in words | set(bare.replace("=", ":").split(":")):
            if len(w.strip()) >= 2:
                out.add(w.strip().lower())
        try:
            v = float(item)
        except ValueError:
            continue
        out.update({f"{v:g}", repr(v)})
    return out


def _without_casadi_warnings(err: str) -> list[str]:
    """stderr's lines without CasADi's evaluation warnings (known defect E, see below)."""
    return [ln for ln in err.strip().splitlines() if not (ln.startswith("CasADi - ") and " WARNING(" in ln)]


@settings(PROFILE, max_examples=200)
@given(argv=command_lines())
def test_random_command_lines_exit_cleanly(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                 # a stray token after --out must not write into the project
    note(f"argv = {argv!r}")
    with warnings.catch_warnings(record=True) as caught:        # pytest would hide them from stderr
        warnings.simplefilter("always")
        try:
            code = main(argv)
        except SystemExit as exc:               # --help: argparse prints it and exits 0
            code = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out, err
    assert code in (0, 1, 2), code
    if code == 0:
        return
    # on the command line a warning would be more lines on stderr than the one error line
    assert not caught, [f"{w.category.__name__}: {w.message} ({w.filename}:{w.lineno})" for w in caught]
    lines = _without_casadi_warnings(err)
    if code == 2 and not lines:                 # no command at all: the help on stdout
        assert "usage:" in out and not any(a in VALID_COMMANDS for a in argv), (out, err)
        return
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("hasctl"), line
    if code == 2 and line.startswith("hasctl: error: "):
        # a ValueError from inside the library: it must name what on the command line was wrong
        body = line[len("hasctl: error: "):].lower()
        assert any(t in body for t in _tokens(argv)), (line, sorted(_tokens(argv)))


@pytest.mark.parametrize("argv", [
    ["simulate", "--design", "lqr", "--duration", "0.05", "--delay", "1e20"],       # closedloop crashed
    ["simulate", "--design", "passive", "--duration", "0.05", "--speed-kmh", "1e-323"],  # ZeroDivisionError
    ["simulate", "--design", "passive", "--duration", "0.05", "--dt", "5e-324"],    # OverflowError
    ["simulate", "--design", "passive", "--duration", "1e300"],                     # numpy size error
    ["simulate", "--design", "passive", "--duration", "0.5", "--road", "bump:1e308"],   # non-finite road
    ["simulate", "--design", "passive", "--duration", "0.05", "--road", "sweep:0.01:1e-300:1e-299"],
    ["bench", "--repeats", "0"],                                                    # "no median for empty data"
    ["reproduce-seed", "--duration", "1e-5"],                                       # "t must be ... 2 points"
])
def test_found_cli_failures_now_name_the_problem(argv, capsys):
    """Command lines the properties above found giving a traceback or an unhelpful message."""
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert any(t in err.lower() for t in _tokens(argv)), err


def test_absurd_load_in_linearize_is_a_numerical_failure(capsys):
    """2.9e16 kg: no equilibrium (it came back with a NaN residual, defect B, and then failed in numpy's
    eigvals as 'hasctl: error: array must not contain infs or NaNs'); now one numerical-failure line."""
    assert main(["linearize", "--sprung-mass", "2.9e16", "--json"]) == 1
    out, err = capsys.readouterr()
    lines = _without_casadi_warnings(err)
    assert out == "" and len(lines) == 1 and lines[0].startswith("hasctl: numerical failure: hydraulic: "), err


def test_numerical_failure_is_one_line(capsys):
    """CasADi's 'NaN detected' warnings no longer reach stderr (show_eval_warnings off in the rootfinder)."""
    main(["linearize", "--sprung-mass", "2.9e16", "--json"])
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
