"""A linear MPC whose prediction model is linearised where its own closed loop runs.

The hydraulic plant's exact linearisation at rest has the valve centred, where the orifices' flow does not
depend on the pressures: the linear model has no valve damping (:mod:`hasctl.model.operating`).  On a road
the valve is open most of the time, so a controller designed on that model mispredicts the chamber
pressures, and the actuator force is their small difference: the preview MPC rides much worse on the plant
than it predicts for itself (:func:`linear_prediction`; ``docs/results.md`` sets the two side by side).

:func:`quasilinear_mpc` designs the MPC, runs it on the nonlinear plant over ``roads``, averages the exact
Jacobians over the states and inputs visited (:func:`~hasctl.model.operating.quasilinear_point`), designs
again on that model, and repeats ``iterations`` times (no convergence test; ``tools/quasilinear.py`` uses
two).  The roads should span the roughness
the design will meet: the valve damping grows with the opening, so a model averaged on class C alone
over-damps the model of a smooth road (a model averaged on class C alone breaks the tyre-load limit on
class A).  :func:`fitting_roads` gives classes A-D.  The catalogue's ``mpc-preview`` takes the other way to
the same end: its valve is flow-linearised (:mod:`hasctl.synthesis.flowlin`), so the plant follows the model
at rest; ``docs/results.md`` sets the three side by side.  :func:`frozen_supply_nmpc` does for the NMPC's
reduced model what :func:`quasilinear_mpc` does for the linear one, on its supply pressure
(``tools/quasilinear.py`` stores the catalogue's ``nmpc-preview``'s).

Examples
--------
>>> import hasctl
>>> from hasctl.roads import iso8608
>>> p = hasctl.parameters.upgraded()
>>> w = {"limits": {"body_acc": 1.0, "susp_travel": 0.0316, "tyre_force_dyn": 3162.0}, "command_limit": 1.0}
>>> d, op = quasilinear_mpc(p, roads=[iso8608("C", speed=60 / 3.6, duration=0.5, seed=1000)], iterations=1,
...                         every=10, mpc={**w, "preview": 0.5})
>>> op.samples, d.details["model"].startswith("quasi-linear")
(51, True)
"""

from __future__ import annotations

import numpy as np

from ..model.operating import QuasiLinearPoint, quasilinear_point
from ..model.parameters import Parameters
from ..synthesis import designs as syn
from ..synthesis.design import PLANTS
from ..synthesis.lq import lq_design
from ..synthesis.mpc_qp import previewed_road
from .evaluate import evaluate, passive_run

__all__ = ["quasilinear_mpc", "frozen_supply_nmpc", "linear_prediction", "least_damped_mode", "fitting_roads",
           "FIT_SEED"]

#: the roads models are fitted on: ISO 8608 classes at 60 km/h, 10 s each, on a road seed that neither the
#: weight selection (1..12), the judging grid (101..112) nor the physical-limit study (1..3) uses
FIT_SPEED_KMH, FIT_DURATION, FIT_SEED = 60.0, 10.0, 1000


def fitting_roads(classes: str = "ABCD") -> list:
    """The roads a model is fitted on (:data:`FIT_SEED`): one per ISO 8608 class in ``classes``.

    >>> [r.name for r in fitting_roads("AC")][1].startswith("iso8608:C")
    True
    """
    from ..model.roads import iso8608

    return [iso8608(c, speed=FIT_SPEED_KMH / 3.6, duration=FIT_DURATION, seed=FIT_SEED) for c in classes]


def _checked(what: str, roads, iterations) -> list:
    """The roads as a list, after checking them and the iteration count (one-line errors)."""
    if not (isinstance(iterations, int) and iterations >= 1):
        raise ValueError(f"{what}: iterations {iterations!r} must be a positive integer")
    roads = list(roads)
    if not roads:
        raise ValueError(f"{what}: roads must name at least one road to run the closed loop on")
    return roads


def quasilinear_mpc(params: Parameters, *, roads, mpc: dict, iterations: int = 2, every: int = 5,
                    start: QuasiLinearPoint | None = None):
    """The linear MPC ``hasctl.synthesis.mpc(params, **mpc)`` on its quasi-linear model over ``roads``
    (module docstring): ``(design, point)``, the last design and the point it was designed at.

    ``every``: average every ``every``-th sample of the runs; ``start``: the first design's point (None:
    the reference equilibrium).
    """
    roads = _checked("quasilinear_mpc", roads, iterations)
    if "op" in mpc:
        raise ValueError("quasilinear_mpc: the model's point is what it computes; give the first one as start=")
    d, op = syn.mpc(params, **mpc, op=start), start
    plant = PLANTS["hydraulic"](params)
    for _ in range(iterations):
        runs = [evaluate(d, r).result for r in roads]
        for r in runs:
            if not np.all(np.isfinite(r.x)):
                raise RuntimeError(f"quasilinear_mpc: the closed loop on {r.road.name} did not stay finite")
        source = "closed loop on " + ", ".join(r.name for r in roads)
        op = quasilinear_point(plant, np.vstack([r.x for r in runs]), np.vstack([r.u for r in runs]),
                               every=every, source=source)
        d = syn.mpc(params, **mpc, op=op)
    return d, op


def frozen_supply_nmpc(params: Parameters, *, roads, nmpc: dict, iterations: int = 2):
    """The NMPC ``hasctl.synthesis.nmpc(params, **nmpc)`` with its reduced model's supply frozen where its
    own closed loop holds it: the NMPC runs on the nonlinear plant over ``roads``, the mean supply pressure
    of the runs becomes its frozen supply, and so ``iterations`` times.  At rest the whole pump flow passes
    the relief; on a road the valve draws flow and the supply sits lower, and the NMPC frozen at the
    reference overrates what its metering edges pass.  Returns ``(design, supply_pressure)``."""
    roads = _checked("frozen_supply_nmpc", roads, iterations)
    if "supply_pressure" in nmpc:
        raise ValueError("frozen_supply_nmpc: the supply pressure is what it computes")
    plant = PLANTS["hydraulic"](params)
    i = plant.state_names.index("p_supply")
    d, ps = syn.nmpc(params, **nmpc), None
    for _ in range(iterations):
        runs = [evaluate(d, r).result for r in roads]
        xs = np.concatenate([r.x[:, i] for r in runs])
        if not np.all(np.isfinite(xs)):
            raise RuntimeError("frozen_supply_nmpc: a closed loop did not stay finite")
        ps = float(np.mean(xs))
        d = syn.nmpc(params, **nmpc, supply_pressure=ps)
    return d, ps


def _linear_mpc(design, what: str):
    """The :class:`~hasctl.synthesis.linear_mpc.LinearMPC` of a design (inside its supervisor), or a one-line error."""
    ctrl = getattr(design.controller, "inner", design.controller)
    if not hasattr(getattr(ctrl, "problem", None), "design"):
        raise ValueError(f"{what}: {design.name} is not a linear MPC (hasctl.synthesis.mpc)")
    return ctrl


def linear_prediction(design, road, *, passive=None) -> dict:
    """What a linear MPC design predicts for itself: its unconstrained move closed around its own
    prediction model (discrete, scaled, residualised; the road averaged over each move as the MPC sees it)
    on ``road``, from rest; the RMS body acceleration, suspension travel and dynamic tyre load as ratios to
    the passive car's on the same road (``passive``: that run, else simulated), under the keys of
    :func:`~hasctl.studies.evaluate.evaluate`'s ratios.  Set beside the design's own run on the plant, it
    shows how far the plant is from what the design was made for."""
    ctrl = _linear_mpc(design, "linear_prediction")
    q = ctrl.problem
    G, sm = q.design.model, q.design.scaled
    out = list(G.output_labels)
    keys = ("body_acc", "susp_travel", "tyre_force_dyn")
    rows = [out.index(k) for k in keys]
    sy = np.array([sm.sy[list(sm.physical.output_labels).index(k)] for k in keys])
    moves = (len(road.t) - 1) // q.every
    x = np.zeros(G.nstates)
    y = np.zeros((moves, 3))
    for k in range(moves):
        v = previewed_road(road if ctrl.preview else None, k * q.every * road.dt, road.dt, q.preview_moves,
                           q.every) / q.road_scale
        here = previewed_road(road, k * q.every * road.dt, road.dt, 1, q.every) / q.road_scale
        u = q.unconstrained_move(x, v)
        w = np.array([u, here[0]])
        y[k] = (G.C[rows] @ x + G.D[rows] @ w) * sy
        x = G.A @ x + G.B @ w
    pas = (passive_run(design.params, road) if passive is None else passive).metrics
    static = PLANTS["hydraulic"](design.params).static_tyre_load
    rms = np.sqrt(np.mean(y ** 2, axis=0))
    return {"body_acc_rms": float(rms[0] / pas["body_acc_rms"]),
            "susp_travel_rms": float(rms[1] / pas["susp_travel_rms"]),
            "tyre_load_rms_rel": float(rms[2] / static / pas["tyre_load_rms_rel"])}


def least_damped_mode(design, op=None) -> dict:
    """The least damped mode of a linear MPC design's unconstrained law (its LQR at its sample time) closed
    around the plant's model at ``op`` (None: the equilibrium, where the valve is centred, as on a road so
    smooth that it hardly opens; the design's own point: what it was made for): ``damping`` (ratio),
    ``hz`` (its frequency) and ``spectral_radius`` of the discrete closed loop (below 1: stable)."""
    ctrl = _linear_mpc(design, "least_damped_mode")
    q = ctrl.problem
    d = lq_design(ctrl.plant, dt=q.settings.ts, limits=ctrl.limits, command_limit=ctrl.command_limit, op=op)
    if d.states != q.design.states or not np.allclose(d.scaled.sx, q.design.scaled.sx):
        raise ValueError("least_damped_mode: the models' design coordinates differ")
    ev = np.linalg.eigvals(d.model.A - d.model.B[:, [0]] @ q.lqr_gain).astype(complex)
    s = np.log(ev) / q.settings.ts
    zeta = -s.real / np.abs(s)
    i = int(np.argmin(zeta))
    return {"damping": float(zeta[i]), "hz": float(abs(s[i]) / (2 * np.pi)), "spectral_radius": float(np.abs(ev).max())}
