"""Controllers for the full vehicle: each corner its quarter car's LQR, or one LQR on the whole car.

* :func:`decentralised_lqr`: at each corner the quarter car's full-state LQR (:func:`~hasctl.synthesis.lq.bryson_lqr`),
  designed on that corner's quarter car (:meth:`~hasctl.model.parameters.VehicleParameters.corner_params`) and fed
  the corner's own states, with the body's vertical velocity above the corner in place of the quarter car's
  ``v_body``: what a car with four independent corner controllers does.
* :func:`centralised_lqr`: one discrete LQR from all states to the four valves on the full vehicle's linear model,
  Bryson weights on any of its outputs (heave, pitch and roll accelerations, the seat, each corner's travel and
  tyre load), following the quarter car's procedure (:mod:`hasctl.synthesis.lq`): the warp-free model
  (:func:`~hasctl.model.vehicle.warp_free`; the gain reads its states through ``T^+``), its fast hydraulic
  states residualised, a zero-order hold, the DARE.

Both return a :class:`~hasctl.synthesis.controllers.LinearController` (a static gain on the plant's states and
outputs), which the closed loop runs on its fused engine.

Examples
--------
>>> import hasctl
>>> v = hasctl.parameters.saloon()
>>> K = centralised_lqr(v, limits={"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
...                                **{f"susp_travel_{c}": 0.04 for c in ("fl", "fr", "rl", "rr")}})
>>> K.commands[0], K.info["closed_loop_spectral_radius"] < 1.0
('valve_command_fl', True)
"""

from __future__ import annotations

import control
import numpy as np

from ..linear.reduction import FAST_HYDRAULIC_STATES, residualize
from ..model.hydraulic import HydraulicSuspension
from ..model.parameters import CORNERS, VehicleParameters
from ..model.vehicle import FullVehicle, warp_free
from .controllers import LinearController
from .lq import bryson_lqr, check_weights, dlqr

__all__ = ["decentralised_lqr", "centralised_lqr", "bryson_cost", "fast_vehicle_states", "corner_measurement", "vehicle_passive",
           "vehicle_valve_closed", "vehicle_lqr_decentralised", "vehicle_lqr", "preview_lqr", "vehicle_lqr_preview",
           "PreviewGain"]


def fast_vehicle_states(plant: FullVehicle) -> tuple[str, ...]:
    """The full vehicle's fast hydraulic states (supply nodes, valve ports, lines, supply lines): those the
    quarter car's LQR residualises, at every corner, and the shared supply's."""
    out = []
    for s in plant.state_names:
        base = s.rsplit("_", 1)[0] if s.endswith(tuple("_" + c for c in CORNERS)) else s
        if base in FAST_HYDRAULIC_STATES or base in ("q_supply", "p_valve"):
            out.append(s)
    return tuple(out)


def corner_measurement(plant: FullVehicle, state: str, corner: str) -> str:
    """What the full vehicle measures for the quarter car's ``state`` at ``corner``: the corner's own state,
    the body's vertical velocity above it (``body_vel_c``, an output) for ``v_body``, and its valve's feed
    (``p_valve_c`` on a shared supply, ``p_supply_c`` on its own) for ``p_supply``."""
    if state == "v_body":
        return f"body_vel_{corner}"
    if state == "p_supply":
        return f"p_valve_{corner}" if plant.shared else f"p_supply_{corner}"
    name = f"{state}_{corner}"
    if name not in plant.state_names:
        raise ValueError(f"the quarter car's state {state!r} has no counterpart on the full vehicle")
    return name


def _check(params) -> FullVehicle:
    if not isinstance(params, VehicleParameters):
        raise ValueError(f"params must be hasctl.parameters.VehicleParameters (e.g. hasctl.parameters.saloon()), "
                         f"not {type(params).__name__}")
    return FullVehicle(params)


def decentralised_lqr(params: VehicleParameters, *, limits: dict, command_limit: float = 1.0, dt: float = 1e-3,
                      name: str = "lqr-decentralised") -> LinearController:
    """Each corner's quarter-car LQR with Bryson ``limits`` (quarter-car output names), on its own states."""
    plant = _check(params)
    meas, blocks, info = [], [], {}
    for c in CORNERS:
        quarter = HydraulicSuspension(params.corner_params(c))
        K = bryson_lqr(quarter, dt=dt, limits=limits, command_limit=command_limit, name=f"{name}-{c}")
        names = [corner_measurement(plant, s, c) for s in quarter.state_names]
        meas += names
        blocks.append(K.D)
        info[c] = K.info["closed_loop_spectral_radius"]
    D = np.zeros((len(CORNERS), len(meas)))
    col = 0
    for i, b in enumerate(blocks):
        D[i, col:col + b.shape[1]] = b
        col += b.shape[1]
    ref = plant.reference
    m0 = np.array([ref.output(n) if n in plant.output_names else ref.state(n) for n in meas])
    ctrl = LinearController.static_gain(D, dt=dt, measurements=tuple(meas), commands=plant.commands, m0=m0,
                                        u0=np.zeros(len(CORNERS)), name=name, lower=-1.0, upper=1.0)
    ctrl.info = {"limits": dict(limits), "command_limit": command_limit, "corner_spectral_radius": info}
    return ctrl


def centralised_lqr(params: VehicleParameters, *, limits: dict, command_limit: float = 1.0, dt: float = 1e-3,
                    name: str = "lqr-vehicle") -> LinearController:
    """One discrete full-state LQR on the full vehicle with Bryson ``limits`` on its outputs (module docstring)."""
    plant = _check(params)
    check_weights(plant, limits, command_limit)
    op = plant.reference
    G, Tp, Gs, Gd = _design_model(plant, dt)
    cmds = list(plant.commands)
    lq = bryson_cost(Gd, limits, command_limit)
    K = _full_state_gain(plant, G, Gs, Tp, lq["K"])
    poles = lq["poles"]
    ctrl = LinearController.static_gain(-K, dt=dt, measurements=plant.state_names, commands=plant.commands, m0=op.x,
                                        u0=np.zeros(len(cmds)), name=name, lower=-1.0, upper=1.0)
    ctrl.info = {"gain": K, "limits": dict(limits), "command_limit": command_limit,
                 "closed_loop_spectral_radius": float(np.max(np.abs(poles))), "design_states": list(Gs.state_labels)}
    return ctrl


# --- Designs --------------------------------------------------------------------------------------------------

def _design(name, ctrl, params, *, plant="full-vehicle", summary="", details=None):
    from .design import Design, as_state_space

    linear = as_state_space(ctrl) if isinstance(ctrl, LinearController) else None
    return Design(name=name, controller=ctrl, params=params, plant=plant, summary=summary, linear_equivalent=linear,
                  details=dict(details or {}))


def vehicle_passive(params: VehicleParameters, *, name: str = "passive", summary: str = ""):
    """The full vehicle on its springs and dampers: the reference of every full-vehicle design."""
    _check(params)
    return _design(name, None, params, plant="passive-vehicle",
                   summary=summary or "the four corners' springs and dampers, no actuator")


def vehicle_valve_closed(params: VehicleParameters, *, name: str = "valve-closed", dt: float = 1e-3,
                         summary: str = ""):
    """The hydraulic full vehicle with its four valves held centred (four hydraulic locks), open loop."""
    from .controllers import ConstantController

    plant = _check(params)
    ctrl = ConstantController(u0=np.zeros(4), dt=dt, commands=plant.commands, name=name)
    from .design import Design

    return Design(name=name, controller=ctrl, params=params, plant="full-vehicle",
                  summary=summary or "the four valves held centred: hydraulic locks, open loop")


def vehicle_lqr_decentralised(params: VehicleParameters, *, limits: dict, command_limit: float = 1.0,
                              dt: float = 1e-3, name: str = "lqr-decentralised", summary: str = ""):
    """:func:`decentralised_lqr` as a Design."""
    ctrl = decentralised_lqr(params, limits=limits, command_limit=command_limit, dt=dt, name=name)
    return _design(name, ctrl, params, summary=summary or "each corner its quarter car's full-state LQR",
                   details={"limits": dict(limits), "command_limit": command_limit})


def vehicle_lqr(params: VehicleParameters, *, limits: dict, command_limit: float = 1.0, dt: float = 1e-3,
                name: str = "lqr-vehicle", summary: str = ""):
    """:func:`centralised_lqr` as a Design."""
    ctrl = centralised_lqr(params, limits=limits, command_limit=command_limit, dt=dt, name=name)
    return _design(name, ctrl, params, summary=summary or "one full-state LQR from every state to the four valves",
                   details={"limits": dict(limits), "command_limit": command_limit})


def _design_model(plant: FullVehicle, dt: float):
    """The discrete warp-free, residualised design model with every input (the valves, then the four roads)."""
    G, _, Tp = warp_free(plant.linearize(plant.reference), plant)
    Gs = residualize(G, fast_vehicle_states(plant), omega=np.logspace(-1, 3, 50)).sys
    names = list(Gs.input_labels)
    order = [names.index(u) for u in (*plant.commands, *plant.road_inputs)]
    Gu = control.ss(Gs.A, Gs.B[:, order], Gs.C, Gs.D[:, order], states=list(Gs.state_labels),
                    inputs=[names[i] for i in order], outputs=list(Gs.output_labels))
    return G, Tp, Gs, control.c2d(Gu, dt, "zoh")


def _bryson_rows(Gd, limits: dict):
    """The weighted outputs of Bryson ``limits`` on the design model ``Gd``: ``y_z = Cz x + Dz u + Dw w`` (``u``
    the four valves, ``w`` the four roads) and their weight ``W = diag(1 / limits^2)``."""
    C, D = np.asarray(Gd.C, float), np.asarray(Gd.D, float)
    nu = len(CORNERS)
    rows = [list(Gd.output_labels).index(k) for k in limits]
    return C[rows], D[rows][:, :nu], D[rows][:, nu:], np.diag([1.0 / limits[k] ** 2 for k in limits])


def _lq_terms(Cz, Dz, W, command_limit: float):
    """The stage cost ``x'Qx + u'Ru + 2 x'Nu`` of the weighted outputs ``Cz x + Dz u`` (``R`` with the commands'
    ``1 / command_limit^2``; ``Q`` regularised on its null directions)."""
    Q = Cz.T @ W @ Cz
    Q = 0.5 * (Q + Q.T) + 1e-12 * np.trace(Q) * np.eye(Cz.shape[1])
    R = np.eye(Dz.shape[1]) / command_limit ** 2 + Dz.T @ W @ Dz
    return Q, R, Cz.T @ W @ Dz


def bryson_cost(Gd, limits: dict, command_limit: float) -> dict:
    """The Bryson LQ cost on the discrete design model ``Gd`` (inputs: the four valves, then the four roads) and
    its DARE: the weighted outputs ``y_z = Cz x + Dz u + Dw w`` with ``W = diag(1 / limits^2)``, the stage cost
    ``x'Qx + u'Ru + 2 x'Nu`` (``R`` with the commands' ``1 / command_limit^2``), the gain ``K`` (``u = -K x``),
    the DARE's ``P`` and the closed-loop ``poles``: the one cost the vehicle's LQR, MPC and loop-shaping cascade
    share."""
    Cz, Dz, Dw, W = _bryson_rows(Gd, limits)
    Q, R, N = _lq_terms(Cz, Dz, W, command_limit)
    K, P, poles = dlqr(np.asarray(Gd.A, float), np.asarray(Gd.B, float)[:, :len(CORNERS)], Q, R, N)
    return {"Cz": Cz, "Dz": Dz, "Dw": Dw, "W": W, "Q": Q, "R": R, "N": N, "K": np.asarray(K), "P": np.asarray(P),
            "poles": np.asarray(poles)}


def _full_state_gain(plant: FullVehicle, G, Gs, Tp, Ks) -> np.ndarray:
    """A gain on the design model's states (the residualised warp-free states ``Gs``, scaled) as a gain on the
    plant's SI states: through ``T^+`` (:func:`~hasctl.model.vehicle.warp_free`), so the road's twist is read off
    the states and left alone."""
    scale = np.asarray(plant.state_scale, float)
    Kr = np.zeros((Ks.shape[0], G.nstates))          # on the warp-free states, zero on the residualised ones
    labels = list(G.state_labels)
    for j, s in enumerate(Gs.state_labels):
        Kr[:, labels.index(s)] = Ks[:, j]
    return (Kr @ Tp) / scale[None, :]


def preview_lqr(params: VehicleParameters, *, limits: dict, command_limit: float = 1.0, dt: float = 1e-3,
                speed: float = 60 / 3.6, name: str = "lqr-wheelbase-preview") -> LinearController:
    """The centralised LQR with wheelbase preview: the rear wheels meet the road the front wheels met
    ``wheelbase / speed`` earlier, so the front wheels' road velocities (outputs ``road_vel_fl``, ``road_vel_fr``)
    are the rear wheels' future road, and the LQ-optimal controller uses them (Tomizuka, ASME J. Dyn. Syst. 98,
    1976: preview as a shift register in the design model).

    Returns a :class:`PreviewGain`.  The design model is :func:`centralised_lqr`'s, augmented per side with a register of the front wheel's last
    ``d = round(wheelbase / (speed dt))`` road velocities, whose oldest entry is the rear wheel's road input; the
    front wheels' own road stays an unknown disturbance.  The DARE on the augmented model gives ``u = -K_x x -
    K_r r``: the controller's state is the two registers (``2 d`` states, fed by the measured front road
    velocities), ``K_r`` the preview gains.  The same Bryson ``limits`` as an LQR without preview make the two
    comparable.  It is designed for one ``speed`` [m/s] (the delay): at another speed its preview is misaligned.
    The unconstrained, infinite-horizon limit of a preview MPC; a constrained preview MPC is not built.
    """
    plant = _check(params)
    check_weights(plant, limits, command_limit)
    if not (np.isfinite(speed) and speed > 0):
        raise ValueError(f"speed {speed!r} m/s must be positive")
    d = int(round(params.wheelbase / (speed * dt)))
    if not 1 <= d <= 2000:
        raise ValueError(f"the wheelbase delay is {d} samples at {speed:g} m/s and dt = {dt:g} s: 1 to 2000 allowed")
    G, Tp, Gs, Gd = _design_model(plant, dt)
    n, nu = Gs.nstates, len(plant.commands)
    A, B = np.asarray(Gd.A), np.asarray(Gd.B)
    Bu, Br = B[:, :nu], B[:, nu:]
    ir = {c: nu + i for i, c in enumerate(CORNERS)}
    S = np.eye(d, k=1)                                   # r_j(k+1) = r_{j+1}(k)
    e0 = np.zeros((1, d))
    e0[0, 0] = 1.0
    na = n + 2 * d
    Aa = np.zeros((na, na))
    Aa[:n, :n] = A
    Aa[:n, n:n + d] = Br[:, [ir["rl"] - nu]] @ e0         # the left register's oldest entry: the rear left's road
    Aa[:n, n + d:] = Br[:, [ir["rr"] - nu]] @ e0
    Aa[n:n + d, n:n + d] = S
    Aa[n + d:, n + d:] = S
    Ba = np.vstack([Bu, np.zeros((2 * d, nu))])
    C, Dz, Dw, W = _bryson_rows(Gd, limits)          # the LQR's weighted outputs, the registers' roads added
    Cz = np.hstack([C, Dw[:, [ir["rl"] - nu]] @ e0, Dw[:, [ir["rr"] - nu]] @ e0])
    Ka, _, poles = dlqr(Aa, Ba, *_lq_terms(Cz, Dz, W, command_limit))
    Ka = np.asarray(Ka)
    Kx = _full_state_gain(plant, G, Gs, Tp, Ka[:, :n])
    Kr = Ka[:, n:]
    ctrl = PreviewGain(Kx=Kx, Kr=Kr, x0=plant.reference.x, dt=dt, measurements=(*plant.state_names, "road_vel_fl",
                                                                                 "road_vel_fr"),
                       commands=plant.commands, name=name)
    ctrl.info = {"limits": dict(limits), "command_limit": command_limit, "speed": speed, "preview_samples": d,
                 "closed_loop_spectral_radius": float(np.max(np.abs(poles)))}
    return ctrl


class PreviewGain:
    """``u = clip(-K_x (x - x0) - K_r r, -1, 1)``: a state feedback with the preview registers ``r`` of
    :func:`preview_lqr` (the front wheels' last ``d`` road velocities, left then right, oldest first), kept as
    ring buffers, so a move costs ``O(d)`` (as a :class:`~hasctl.synthesis.controllers.LinearController` the
    registers' shift would be a dense ``2d x 2d`` matrix).  Measurements: the plant's states, then
    ``road_vel_fl`` and ``road_vel_fr``."""

    def __init__(self, *, Kx, Kr, x0, dt, measurements, commands, name):
        self.Kx, self.x0 = np.asarray(Kx, float), np.asarray(x0, float)
        Kr = np.asarray(Kr, float)
        self.d = Kr.shape[1] // 2
        self.Kr = (Kr[:, :self.d], Kr[:, self.d:])
        self.dt, self.measurements, self.commands, self.name = float(dt), tuple(measurements), tuple(commands), name
        self.u0 = np.zeros(len(commands))
        self.info: dict = {}
        self.reset()

    def reset(self) -> None:
        self._buf = np.zeros((2, self.d))
        self._head = 0                      # the oldest entry's index in each ring buffer

    def as_state_space(self) -> control.StateSpace:
        """The small-signal law as a discrete StateSpace (the registers' shift as a dense matrix)."""
        d, nx = self.d, len(self.x0)
        A = np.zeros((2 * d, 2 * d))
        A[:d, :d] = A[d:, d:] = np.eye(d, k=1)
        B = np.zeros((2 * d, nx + 2))
        B[d - 1, nx] = B[2 * d - 1, nx + 1] = 1.0
        return control.ss(A, B, -np.hstack(self.Kr), np.hstack([-self.Kx, np.zeros((len(self.commands), 2))]),
                          self.dt, inputs=list(self.measurements), outputs=list(self.commands), name=self.name)

    def step(self, t: float, m) -> np.ndarray:
        m = np.asarray(m, float)
        nx = len(self.x0)
        h = self._head
        u = -self.Kx @ (m[:nx] - self.x0)
        for side in (0, 1):
            r = np.concatenate([self._buf[side, h:], self._buf[side, :h]])
            u -= self.Kr[side] @ r
        self._buf[:, h] = m[nx:nx + 2]      # the newest replaces the oldest, which the rear wheel met now
        self._head = (h + 1) % self.d
        return np.clip(u, -1.0, 1.0)


def vehicle_lqr_preview(params: VehicleParameters, *, limits: dict, command_limit: float = 1.0, dt: float = 1e-3,
                        speed: float = 60 / 3.6, name: str = "lqr-wheelbase-preview", summary: str = ""):
    """:func:`preview_lqr` as a Design."""
    ctrl = preview_lqr(params, limits=limits, command_limit=command_limit, dt=dt, speed=speed, name=name)
    return _design(name, ctrl, params, summary=summary or (
        f"the centralised LQR with wheelbase preview at {speed * 3.6:g} km/h: the rear wheels fed the road the front "
        f"wheels met {params.wheelbase / speed:.3f} s earlier"),
        details={"limits": dict(limits), "command_limit": command_limit, "speed": speed})
