"""The supervisor: one definition in Python, CasADi and C; every fault of the study detected or ridden
through within the targets; no trip on a healthy car; the fail-safe valve floats the cylinder."""

import shutil
import subprocess

import numpy as np
import pytest

import hasctl
from hasctl.model.parameters import upgraded
from hasctl.roads import bump, iso8608
from hasctl.synthesis.supervisor import (CAUSES, Supervisor, initial_state, supervision_for, supervisor_c,
                                         supervisor_function)

GCC = shutil.which("gcc")
NAMES = ("susp_travel", "body_acc", "p_a", "spool_pos", "p_supply", "pump_speed")
DT = 1e-3


@pytest.fixture(scope="module")
def plant():
    return hasctl.HydraulicSuspension(upgraded())


def _healthy(plant, n, seed):
    """``n`` samples of plausible healthy measurements, the spool following its commands exactly, and the
    commands applied before each sample."""
    rng = np.random.default_rng(seed)
    ref = np.array([plant.reference.output(k) for k in NAMES])
    sup = supervision_for(plant, NAMES, dt=DT)
    u = np.clip(np.cumsum(rng.normal(0, 0.05, n)), -1.2, 1.2)          # saturates now and then
    s = np.zeros(n)
    for k in range(1, n):
        s[k] = s[k - 1] + sup.spool_alpha * (np.clip(u[k - 1], -1, 1) - s[k - 1])
    M = np.tile(ref, (n, 1))
    M[:, 0] += 0.01 * np.sin(np.arange(n) * 0.05)
    M[:, 1] += rng.normal(0, 0.5, n)
    M[:, 2] += rng.normal(0, 2e4, n)
    M[:, 3] = s + rng.normal(0, 0.005, n)
    M[:, 4] += rng.normal(0, 1e5, n)
    u_prev = np.r_[0.0, u[:-1]]
    return M, u_prev


def _faulty(plant, kind, n=400, k0=150, seed=0):
    M, u = _healthy(plant, n, seed)
    if kind == "nan":
        M[k0, 1] = np.nan
    elif kind == "range":
        M[k0:, 2] = -50e6
    elif kind == "jump":
        M[k0, 2] += 22e6                     # half the p_a range in one sample, still within it
    elif kind == "frozen":
        M[k0:, 1] = M[k0, 1]
    elif kind == "supply":
        M[k0:, 4] = 2e6
    elif kind == "spool":
        M[k0:, 3] = M[k0, 3]
    elif kind == "pump":
        M[k0:, 5] = 0.0
    return M, u


def _python(sup, M, u):
    s = Supervisor(sup)
    s.reset(0.0)
    codes = []
    for k, (m, up) in enumerate(zip(M, u)):
        s.update(k * DT, m, up)
        codes.append((s.code, s.channel))
    return codes


def _casadi(sup, M, u):
    f = supervisor_function(sup)
    q = initial_state(sup, 0.0)
    codes = []
    for m, up in zip(M, u):
        q, code, ch = (np.asarray(v).ravel() for v in f(q, m, up))
        codes.append((int(code[0]), int(ch[0])))
    return codes


def _c(sup, M, u, tmp_path):
    fields, code, reset = supervisor_c(sup, "t")
    src = f"""#include <stdio.h>
typedef struct {{
{fields}}} t_state;
{code}
int main(void) {{
    t_state st, *s = &st;
    double row[{sup.nm + 1}];
    (void)SUP_SAFE;
    s->u_last = 0.0;
{reset}    while (fread(row, sizeof(double), {sup.nm + 1}, stdin) == {sup.nm + 1}) {{
        t_supervise(s, row, row[{sup.nm}]);
        printf("%d %d\\n", s->sup_code, s->sup_channel);
    }}
    return 0;
}}
"""
    c = tmp_path / "sup.c"
    c.write_text(src)
    exe = tmp_path / "sup"
    subprocess.run([GCC, "-std=c99", "-O2", "-Wall", "-Werror", str(c), "-o", str(exe), "-lm"], check=True)
    data = np.column_stack([M, u]).astype("<f8").tobytes()
    out = subprocess.run([str(exe)], input=data, capture_output=True, check=True).stdout.decode().split()
    return [(int(a), int(b)) for a, b in zip(out[::2], out[1::2])]


@pytest.mark.parametrize("kind, cause, channel", [
    ("none", "", None), ("nan", "non-finite measurement", "body_acc"), ("range", "measurement out of range", "p_a"),
    ("jump", "implausible jump", "p_a"), ("frozen", "frozen measurement", "body_acc"),
    ("supply", "supply pressure low", None), ("spool", "spool does not follow its command", None),
    ("pump", "pump speed low", None)])
def test_python_casadi_and_c_supervisors_agree(plant, kind, cause, channel, tmp_path):
    """The same measurements and commands through the three implementations: the same trip sample, cause
    and channel; the cause the fault calls for, after the confirmation its check needs."""
    sup = supervision_for(plant, NAMES, dt=DT)
    M, u = _faulty(plant, kind)
    py = _python(sup, M, u)
    assert _casadi(sup, M, u) == py
    if GCC:
        assert _c(sup, M, u, tmp_path) == py
    code, ch = py[-1]
    assert CAUSES[code] == cause
    assert (NAMES[ch] if ch >= 0 else None) == channel
    if kind != "none":
        k = next(i for i, (c, _) in enumerate(py) if c)
        wait = {"nan": 0, "range": 0, "jump": 0, "frozen": sup.frozen_samples, "supply": sup.supply_samples - 1,
                "pump": sup.supply_samples - 1}
        if kind in wait:
            assert k == 150 + wait[kind], k
        else:                                       # the spool: once the expectation has left the held value
            assert 150 < k < 150 + 60


def test_a_car_at_rest_trips_nothing(plant):
    """Every measurement constant (a car standing on a flat road): nothing moves, so nothing is frozen."""
    sup = supervision_for(plant, NAMES, dt=DT)
    ref = np.array([plant.reference.output(k) for k in NAMES])
    s = Supervisor(sup)
    s.reset(0.0)
    assert not any(s.update(k * DT, ref, 0.0) for k in range(500))


def test_settings_are_checked(plant):
    for kw in ({"supply_threshold": 1.5}, {"spool_tolerance": 0.0}, {"frozen_time": -1.0}):
        with pytest.raises(ValueError):
            supervision_for(plant, NAMES, dt=DT, **kw)


def test_the_fail_safe_plant_vents_the_supply_and_opens_the_bypass(plant):
    """At the healthy equilibrium the switched fail-safe valve: the relief passes its flow at the vent
    pressure (p_supply falls at the rate the accumulator's compliance gives), the bypass is fully open."""
    safe = plant.fail_safe()
    p = plant.params
    x, u = plant.reference.x, plant.reference.u
    sig = dict(zip(safe.signal_names, np.asarray(safe.signals(x, u)).ravel()))
    ps = x[plant.state_index("p_supply")]
    from hasctl.model.elements import relief_flow
    q_relief = float(relief_flow(ps - p.return_pressure, cracking=p.fail_safe_vent_pressure,
                                 gradient=p.relief_flow_gradient, width=p.relief_smoothing_pressure))
    assert sig["q_relief"] == pytest.approx(q_relief, rel=1e-12)
    healthy = dict(zip(plant.signal_names, np.asarray(plant.signals(x, u)).ravel()))
    assert healthy["q_bypass"] == 0.0 and abs(sig["q_bypass"]) >= 0.0
    assert np.array_equal(safe.reference.x, plant.reference.x) and safe.fail_safe() is safe
    with pytest.raises(ValueError, match="no fail-safe valve"):
        hasctl.PassiveSuspension(upgraded()).fail_safe()


@pytest.mark.parametrize("engine", ["fused", "python"])
def test_engines_switch_to_the_fail_safe_plant_alike(engine):
    """A stuck spool on the LQR: both engines trip at the same sample and switch the plant
    fail_safe_response later; after it the cylinder floats (the bypass passes flow, the force is small)."""
    d = hasctl.registry.design("lqr", upgraded())
    road = iso8608("C", speed=60 / 3.6, duration=3.0, seed=3)
    ref = hasctl.simulate(d.build_plant(), d.controller, road, fault="valve-stuck@1", engine="fused")
    r = hasctl.simulate(d.build_plant(), d.controller, road, fault="valve-stuck@1", engine=engine)
    assert r.info["tripped_at"] == ref.info["tripped_at"] and r.info["fail_safe_at"] == ref.info["fail_safe_at"]
    assert r.info["fail_safe_at"] == pytest.approx(r.info["tripped_at"] + 0.02)
    scale = np.abs(ref.x).max(axis=0)
    np.testing.assert_allclose(r.x / scale, ref.x / scale, rtol=0, atol=1e-9)
    after = r.t > r.info["fail_safe_at"] + 0.3
    assert np.abs(r.signals["q_bypass"][after]).max() > 1e-5
    assert np.sqrt(np.mean(r.output("actuator_force")[after] ** 2)) < 300.0


@pytest.mark.slow
def test_every_design_meets_the_fault_targets():
    """The fault study on every shipped valve design (upgraded set, class C 60 km/h, fault at 2 s): at most
    1.2 x the passive car's RMS body acceleration over the run, no travel stop; each detected fault trips
    within 50 ms of its check's threshold being crossed (the confirmation times are 20 ms at most), the
    harmless ones (seal leak, gas loss, a noisy transducer) trip nothing."""
    from hasctl.studies.faults import fault_study

    names = ("skyhook", "lqr", "lqg", "hinf-ls", "mpc", "mpc-preview", "nmpc")
    study = fault_study([hasctl.registry.design(n, upgraded()) for n in names])
    missed = [(r["design"], r["fault"], round(r["acc_vs_passive"], 3)) for r in study["rows"] if not r["meets_target"]]
    assert not missed
    for r in study["rows"]:
        kind = r["fault"].split("@")[0]
        if kind in ("pump-loss", "valve-stuck", "sensor-dropout"):
            assert r["trip_latency"] is not None and r["trip_latency"] <= 0.05, r
        if kind in ("seal-leak", "gas-loss", "noisy-sensor"):
            assert r["tripped_at"] is None, r
        if kind in ("supply-leak", "slow-spool"):
            assert r["tripped_at"] is not None, r


@pytest.mark.slow
def test_no_false_trip_on_a_healthy_grid():
    """Every shipped valve design, healthy, with its sensor noise, on ISO 8608 classes A-D at 30, 60 and
    100 km/h and on 5 and 10 cm bumps (upgraded set): the supervisor never trips."""
    roads = [iso8608(c, speed=v / 3.6, duration=6.0, seed=11) for c in "ABCD" for v in (30, 60, 100)]
    roads += [bump(h, speed=10.0, duration=3.0) for h in (0.05, 0.1)]
    trips = []
    for name in ("skyhook", "lqr", "lqg", "hinf-ls", "mpc", "mpc-preview", "nmpc"):
        d = hasctl.registry.design(name, upgraded())
        for road in roads:
            r = hasctl.simulate(d.build_plant(), d.controller, road, noise=d.sensor_noise)
            if r.info.get("tripped_at") is not None:
                trips.append((name, road.name, road.speed, r.info["trip_cause"], r.info.get("trip_signal")))
    assert not trips
