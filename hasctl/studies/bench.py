"""``hasctl bench``: the closed-loop engine against the routes a Python user would otherwise write.

All routes run the same sampled-data loop (1 kHz, zero-order hold) of an LQR on the full nonlinear
hydraulic plant on the same ISO 8608 class C road at 60 km/h:

* ``hasctl fused``   — controller and plant step in one CasADi loop, plant step compiled with gcc;
* ``hasctl python``  — the Python loop around the same compiled step (any controller);
* ``scipy BDF`` / ``scipy LSODA`` — ``solve_ivp`` per control step with CasADi's rhs and exact
  Jacobian (rtol 1e-6, atol 1e-9 of each state's scale);
* ``python-control`` — ``input_output_response`` of the plant as a ``NonlinearIOSystem`` with the
  state feedback closed continuously (python-control cannot mix a discrete controller with a
  continuous plant), ``solve_ivp_method="BDF"``, same tolerances.

Then the toolbox's own rows (``designs=True``): every catalogue design on the upgraded set on the engine
it runs on (fused, compiled C loop), a controller written in Python, a sweep's perturbed cars (a new car
per run) and a batch of 16 roads through :func:`hasctl.simulate_many`; each with its real-time factor and
its speed-up over the slowest peer.

Times are wall-clock medians over repeats on this machine, per simulated second, with compilation
measured separately (into a fresh cache, then loaded from it).  The peers run shorter records
(``peer_duration``) because they are slow; the ratio compares cost per simulated second.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time

import casadi as ca
import numpy as np

__all__ = ["run_bench", "format_bench", "BENCH_LIMITS"]

#: Bryson limits of the benchmark's LQR (fixed, so the benchmark does not depend on the catalogue's choice)
BENCH_LIMITS = {"body_acc": 1.0, "susp_travel": 0.04, "tyre_force_dyn": 1000.0}


def _median_time(fn, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), ts


def run_bench(*, duration: float = 10.0, repeats: int = 5, peer_duration: float = 0.5,
              peer_repeats: int = 1, peers: bool = True, designs: bool = True) -> dict:
    """Measure every route; returns a JSON-ready dict (seconds, real-time factors, ratios)."""
    from .. import jit
    from ..model.parameters import thesis
    from ..model import HydraulicSuspension
    from ..model.roads import iso8608
    from ..simulation.closedloop import SUBSTEPS, simulate
    from ..simulation.integrators import rosenbrock_step
    from ..synthesis import bryson_lqr

    params = thesis()
    plant = HydraulicSuspension(params)
    ctrl = bryson_lqr(plant, dt=1e-3, limits=BENCH_LIMITS)
    road = iso8608("C", speed=60 / 3.6, duration=duration, seed=1)
    out: dict = {"machine": {"cpus": os.cpu_count()}, "duration": duration, "repeats": repeats,
                 "road": road.name, "speed_kmh": 60.0, "substeps": SUBSTEPS}
    # compilation into a fresh cache, then a load from it
    old = os.environ.get("HASCTL_CACHE")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["HASCTL_CACHE"] = tmp
        try:
            step = rosenbrock_step(plant, dt=1e-3, substeps=SUBSTEPS, jacobian_every=SUBSTEPS)
            t0 = time.perf_counter()
            jit.compiled(step)
            out["compile_s"] = time.perf_counter() - t0
            t0 = time.perf_counter()
            _, info = jit.compile_info(step)
            out["cached_load_s"] = time.perf_counter() - t0
            out["cache_hit_second_time"] = bool(info.get("cache_hit"))
        finally:
            if old is None:
                os.environ.pop("HASCTL_CACHE", None)
            else:
                os.environ["HASCTL_CACHE"] = old
    simulate(plant, ctrl, road)                           # warm: compile or load the user cache
    routes = {}
    med, ts = _median_time(lambda: simulate(plant, ctrl, road, engine="fused"), repeats)
    routes["hasctl fused"] = {"per_sim_s": med / duration, "runs_s": ts, "sim_s": duration}
    med, ts = _median_time(lambda: simulate(plant, ctrl, road, engine="python"), max(1, repeats // 2))
    routes["hasctl python"] = {"per_sim_s": med / duration, "runs_s": ts, "sim_s": duration}
    if peers:
        short = iso8608("C", speed=60 / 3.6, duration=peer_duration, seed=1)
        for method in ("BDF", "LSODA"):
            med, ts = _median_time(lambda: _scipy_route(plant, ctrl, short, method), peer_repeats)
            routes[f"scipy {method}"] = {"per_sim_s": med / peer_duration, "runs_s": ts, "sim_s": peer_duration}
        med, ts = _median_time(lambda: _python_control_route(plant, ctrl, short), peer_repeats)
        routes["python-control"] = {"per_sim_s": med / peer_duration, "runs_s": ts, "sim_s": peer_duration}
    if designs:
        routes.update(_toolbox_rows(road, duration, max(1, min(3, repeats))))
    fused = routes["hasctl fused"]["per_sim_s"]
    peer_rows = [r["per_sim_s"] for k, r in routes.items() if not k.startswith(("hasctl", "design"))]
    slowest = max(peer_rows) if peer_rows else None
    for r in routes.values():
        r["realtime_factor"] = 1.0 / r["per_sim_s"]
        r["ratio_vs_fused"] = r["per_sim_s"] / fused
        r["speedup_vs_slowest_peer"] = slowest / r["per_sim_s"] if slowest else None
    out["routes"] = routes
    out["targets"] = {"realtime_factor_min": 50.0, "ratio_vs_peers_min": 30.0}
    return out


class _PythonGain:
    """A static gain written in Python (what a user's own controller costs in the Python loop)."""

    name, dt, measurements, commands = "python static gain", 1e-3, ("susp_vel",), ("valve_command",)

    def reset(self):
        pass

    def step(self, t, m):
        return np.array([min(1.0, max(-1.0, -2.0 * m[0]))])


def _toolbox_rows(road, duration, repeats) -> dict:
    """Every catalogue design on the upgraded set (the engine it runs on), a Python controller, a sweep's
    perturbed cars (a new car per run: its equilibrium and loop build included) and a batch of roads."""
    from dataclasses import replace

    from .. import registry
    from ..model.parameters import upgraded
    from ..model.roads import iso8608
    from ..simulation.batch import simulate_many
    from ..simulation.closedloop import simulate

    rows = {}
    params = upgraded()
    for name in ("passive", "skyhook", "lqr", "lqg", "hinf-ls", "mpc", "mpc-preview", "nmpc"):
        d = registry.design(name, params)
        plant = d.build_plant()
        res = simulate(plant, d.controller, road, noise=d.sensor_noise)            # warm (compile or load)
        med, ts = _median_time(lambda: simulate(plant, d.controller, road, noise=d.sensor_noise), repeats)
        rows[f"design {name} [{res.info['engine']}]"] = {"per_sim_s": med / duration, "runs_s": ts, "sim_s": duration}
    plant = registry.design("lqr", params).build_plant()
    simulate(plant, _PythonGain(), road)
    med, ts = _median_time(lambda: simulate(plant, _PythonGain(), road), repeats)
    rows["hasctl python loop (Python gain)"] = {"per_sim_s": med / duration, "runs_s": ts, "sim_s": duration}
    lqr = registry.design("lqr", params)
    cars = [replace(params, sprung_mass=params.sprung_mass * f, oil_bulk_modulus=params.oil_bulk_modulus * g)
            for f, g in ((0.9, 0.8), (1.1, 0.9), (0.95, 0.6), (1.2, 0.7))]
    t0 = time.perf_counter()
    for car in cars:
        simulate(lqr.build_plant(car), lqr.controller, road, noise=lqr.sensor_noise)
    wall = time.perf_counter() - t0
    rows["hasctl sweep (new car per run)"] = {"per_sim_s": wall / (len(cars) * duration), "runs_s": [wall],
                                             "sim_s": len(cars) * duration}
    roads = [iso8608("C", speed=60 / 3.6, duration=duration, seed=s) for s in range(16)]
    simulate_many(lqr, roads[:2])
    med, ts = _median_time(lambda: simulate_many(lqr, roads), max(1, repeats - 1))
    rows["hasctl batch (16 roads, 2 threads)"] = {"per_sim_s": med / (16 * duration), "runs_s": ts,
                                                 "sim_s": 16 * duration}
    return rows


def _casadi_fj(plant):
    x, u = ca.SX.sym("x", len(plant.state_names)), ca.SX.sym("u", len(plant.input_names))
    f = ca.Function("f", [x, u], [plant.rhs(x, u)])
    J = ca.Function("J", [x, u], [ca.jacobian(plant.rhs(x, u), x)])
    return f, J


def _scipy_route(plant, ctrl, road, method):
    import scipy.integrate

    f, J = _casadi_fj(plant)
    atol = 1e-9 * np.asarray(plant.state_scale)
    K, xr = ctrl.D, ctrl.m0
    x = plant.reference.x.copy()
    for k in range(len(road.t) - 1):
        u = np.array([float(np.clip(K @ (x - xr), -1, 1)[0]), road.velocity[k]])
        sol = scipy.integrate.solve_ivp(lambda t, xx: np.asarray(f(xx, u)).ravel(), (0.0, road.dt), x,
                                        method=method, jac=lambda t, xx: np.asarray(J(xx, u)), rtol=1e-6,
                                        atol=atol)
        x = sol.y[:, -1]
    return x


def _python_control_route(plant, ctrl, road):
    import control

    f, _ = _casadi_fj(plant)
    K, xr = ctrl.D, ctrl.m0
    names = list(plant.state_names)
    p_io = control.nlsys(lambda t, x, u, params: np.asarray(f(x, u)).ravel(), lambda t, x, u, params: x,
                         inputs=["valve_command", "road_velocity"], outputs=names, states=len(names), name="plant")
    c_io = control.nlsys(None, lambda t, x, u, params: np.clip(K @ (u - xr), -1, 1), inputs=names,
                         outputs=["valve_command"], name="ctrl")
    cl = control.interconnect([p_io, c_io], inputs=["road_velocity"], outputs=names)
    atol = 1e-9 * np.asarray(plant.state_scale)
    res = control.input_output_response(cl, road.t, road.velocity, X0=plant.reference.x, solve_ivp_method="BDF",
                                        solve_ivp_kwargs={"rtol": 1e-6, "atol": atol})
    return res.states[:, -1]


def format_bench(b: dict) -> str:
    """The benchmark as a table with ratios."""
    lines = [f"closed loop: LQR on the nonlinear hydraulic plant, {b['road']} at {b['speed_kmh']:g} km/h, 1 kHz, "
             f"{b['machine']['cpus']} CPUs",
             f"compile (fresh cache) {b['compile_s']:.2f} s; load from cache {b['cached_load_s'] * 1e3:.0f} ms "
             f"(cache hit: {b['cache_hit_second_time']})", "",
             f"{'route':36s} {'sim s':>6s} {'wall per sim s':>15s} {'x real time':>12s} {'cost vs fused':>14s} "
             f"{'vs slowest peer':>16s}"]
    for name, r in b["routes"].items():
        peer = f"{r['speedup_vs_slowest_peer']:15.0f}x" if r.get("speedup_vs_slowest_peer") else f"{'-':>16s}"
        lines.append(f"{name:36s} {r['sim_s']:6.1f} {r['per_sim_s'] * 1e3:12.2f} ms {r['realtime_factor']:12.1f} "
                     f"{r['ratio_vs_fused']:13.1f}x {peer}")
    fused = b["routes"]["hasctl fused"]
    lines.append("")
    lines.append(f"target: fused >= {b['targets']['realtime_factor_min']:g}x real time -> "
                 f"{fused['realtime_factor']:.0f}x ({'met' if fused['realtime_factor'] >= 50 else 'NOT met'})")
    peers = {k: v for k, v in b["routes"].items() if not k.startswith(("hasctl", "design"))}
    if peers:
        worst = min(peers.items(), key=lambda kv: kv[1]["ratio_vs_fused"])
        lines.append(f"target: >= {b['targets']['ratio_vs_peers_min']:g}x faster than every peer -> "
                     f"{worst[1]['ratio_vs_fused']:.0f}x vs {worst[0]} "
                     f"({'met' if worst[1]['ratio_vs_fused'] >= 30 else 'NOT met'})")
    return "\n".join(lines)
