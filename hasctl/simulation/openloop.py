"""Fixed-input simulation of a plant with CasADi CVODES (stiff BDF), and the power audit.

This exercises the plant; the sampled-data closed loop is :mod:`hasctl.simulation.closedloop`.  The input is
held constant on each interval of the time grid (zero-order hold).  States are integrated in scaled
form (each divided by the plant's ``state_scale``), so one absolute tolerance fits all of them.

Examples
--------
>>> import numpy as np
>>> from hasctl import PassiveSuspension
>>> from hasctl.parameters import thesis
>>> plant = PassiveSuspension(thesis())
>>> t = np.linspace(0.0, 1.0, 101)
>>> res = simulate_open_loop(plant, t=t, u=np.zeros((101, 1)))
>>> float(np.max(np.abs(res.y[:, plant.output_index("susp_travel")]))) < 1e-9   # rests at equilibrium
True
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import SimulationError
from ..model.plant import Plant

__all__ = ["OpenLoopResult", "simulate_open_loop", "power_audit"]


@dataclass(frozen=True)
class OpenLoopResult:
    """Trajectory on the grid ``t``: states ``x`` (N, n), inputs ``u`` (N, m), outputs ``y`` (N, p).

    With ``audit=True``, ``work`` holds the cumulative energies [J] on the grid: ``sources`` and
    ``dissipated`` (integrated powers), ``stored`` (sum of the stores, evaluated), ``stores`` (each),
    and ``terms``: each source's and dissipator's work and the actuator's (``actuator_power``), integrated.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    work: dict = field(default_factory=dict)

    def state(self, name: str) -> np.ndarray:
        """One state's trajectory."""
        return self.x[:, self.state_names.index(name)]

    def output(self, name: str) -> np.ndarray:
        """One output's trajectory."""
        return self.y[:, self.output_names.index(name)]


def _integrator(plant: Plant, n_steps: int, rtol: float, atol: float, audit: bool):
    """One CVODES interval in normalised time, accumulated over ``n_steps`` intervals.

    Each interval restarts CVODES, so the input jumps of the zero-order hold never enter a BDF
    history (a single CVODES run over a grid of piecewise-constant inputs fails its error test at
    tolerances below 1e-9, even on a linear oscillator).
    """
    n, m = len(plant.state_names), len(plant.input_names)
    scale = ca.DM(plant.state_scale)
    z, u, dt = ca.SX.sym("z", n), ca.SX.sym("u", m), ca.SX.sym("dt")
    x = scale * z
    dae = {"x": z, "p": ca.vertcat(u, dt), "ode": dt * plant.rhs(x, u) / scale}
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 200000}
    if audit:
        src, dis, _ = plant.power(x, u)
        extra = [plant.signals(x, u)[plant.signal_names.index("actuator_power")]] \
            if "actuator_power" in plant.signal_names else []
        dae["quad"] = dt * ca.vertcat(ca.sum1(src), ca.sum1(dis), src, dis, *extra)
        opts["quad_err_con"] = True
    return ca.integrator("open_loop", "cvodes", dae, 0.0, 1.0, opts).mapaccum(n_steps)


def simulate_open_loop(plant: Plant, *, t, u, x0=None, rtol: float = 1e-8, atol: float = 1e-10,
                       audit: bool = False) -> OpenLoopResult:
    """Integrate ``plant`` from ``x0`` (default: its reference equilibrium) with inputs ``u``.

    Parameters
    ----------
    plant : Plant
    t : array (N,)
        Strictly increasing output grid [s].
    u : array (N, m) or (N - 1, m)
        Inputs in the order of ``plant.input_names``; ``u[k]`` is held on ``[t[k], t[k+1])``.
    x0 : array (n,), optional
    rtol, atol : float
        CVODES tolerances (``atol`` in units of the state scales).
    audit : bool
        Also integrate the source and dissipated powers (see :func:`power_audit`).

    Raises
    ------
    SimulationError
        When CVODES fails or the state becomes non-finite.
    """
    t = np.asarray(t, float)
    n, m = len(plant.state_names), len(plant.input_names)
    if t.ndim != 1 or len(t) < 2 or not np.all(np.diff(t) > 0):
        raise ValueError("t must be a strictly increasing 1-D grid with at least 2 points")
    u = np.atleast_2d(np.asarray(u, float))
    if u.shape[1] != m or u.shape[0] not in (len(t), len(t) - 1):
        raise ValueError(f"u must have shape ({len(t)}, {m}) or ({len(t) - 1}, {m}) "
                         f"for inputs {plant.input_names}, got {u.shape}")
    if not np.all(np.isfinite(u)):
        raise ValueError("u must be finite")
    x0 = plant.reference.x if x0 is None else np.asarray(x0, float)
    if x0.shape != (n,):
        raise ValueError(f"x0 must have shape ({n},), got {x0.shape}")
    F = _integrator(plant, len(t) - 1, rtol, atol, audit)
    scale = np.asarray(plant.state_scale, float)
    try:
        out = F(x0=x0 / scale, p=np.vstack([u[: len(t) - 1].T, np.diff(t)[None, :]]))
    except RuntimeError as exc:
        raise SimulationError(f"CVODES failed on {plant.name}: {str(exc).splitlines()[-1][:200]}",
                              time=float("nan"), state=x0) from None
    x = np.vstack([x0, (np.asarray(out["xf"]).T * scale)])
    if not np.all(np.isfinite(x)):
        k = int(np.argmax(~np.all(np.isfinite(x), axis=1)))
        raise SimulationError(f"non-finite state on {plant.name}", time=float(t[k]), state=x[k - 1])
    u_full = np.vstack([u[: len(t) - 1], u[len(t) - 2: len(t) - 1]])
    y = np.asarray(plant.output.map(len(t))(x.T, u_full.T)).T
    work = {}
    if audit:
        qf = np.asarray(out["qf"])
        q = np.hstack([np.zeros((len(qf), 1)), np.cumsum(qf, axis=1)])
        stores = np.asarray(plant.power.map(len(t))(x.T, u_full.T)[2])
        names = (*plant.source_names, *plant.dissipator_names) + (
            ("actuator_power",) if "actuator_power" in plant.signal_names else ())
        work = {"sources": q[0], "dissipated": q[1], "stored": stores.sum(axis=0),
                "stores": dict(zip(plant.store_names, stores)), "terms": dict(zip(names, q[2:]))}
    return OpenLoopResult(t=t, x=x, u=u_full, y=y, state_names=plant.state_names,
                          input_names=plant.input_names, output_names=plant.output_names, work=work)


def power_audit(result: OpenLoopResult) -> dict:
    """Energy balance of an audited run: ``W_sources - W_dissipated - (H_end - H_start)``.

    Returns the three terms [J], the ``imbalance`` and ``relative`` = imbalance over the largest of
    the three terms' magnitudes.
    """
    if not result.work:
        raise ValueError("run simulate_open_loop(..., audit=True) first")
    w = result.work
    src, dis = float(w["sources"][-1]), float(w["dissipated"][-1])
    dh = float(w["stored"][-1] - w["stored"][0])
    imbalance = src - dis - dh
    out = {"sources": src, "dissipated": dis, "stored_change": dh, "imbalance": imbalance,
           "relative": abs(imbalance) / max(abs(src), abs(dis), abs(dh), 1e-300)}
    terms = w.get("terms", {})
    if "pump" in terms:
        out["account"] = _hydraulic_account(w)
    return out


def _hydraulic_account(w: dict) -> dict:
    """The hydraulic side's energy account [J] (:mod:`hasctl.model.power`): the pump's work against the
    losses, the actuator's work into the car and the change of the hydraulic stores, and its imbalance."""
    from ..model.power import HYDRAULIC_LOSSES, HYDRAULIC_STORES

    terms = {k: float(v[-1]) for k, v in w["terms"].items()}
    acc = {"pump_work": terms["pump"], "actuator_work": terms["actuator_power"],
           **{k.replace("_loss", "_work"): sum(terms[n] for n in names) for k, names in HYDRAULIC_LOSSES.items()},
           "hydraulic_stored_change": sum(float(w["stores"][n][-1] - w["stores"][n][0]) for n in HYDRAULIC_STORES),
           "accumulator_stored_change": float(w["stores"]["accumulator_gas"][-1] - w["stores"]["accumulator_gas"][0])}
    out = acc["pump_work"] - sum(acc[k] for k in acc if k not in ("pump_work", "accumulator_stored_change"))
    acc["imbalance"] = out
    acc["relative"] = abs(out) / max(abs(acc["pump_work"]), 1e-300)
    return acc
