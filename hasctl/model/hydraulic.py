"""The seed's hydraulic active suspension (chapters 5-6), corrected; see docs/model.md.

Circuit: pump (Sf, V_p w_p) -> supply node with accumulator (C3) and relief valve (R4) -> four-way
spool valve, four metering edges P-A, A-T, P-B, B-T (seed R7, R20, R8, R21) -> valve port volumes ->
lines (I9, I10) -> cylinder chambers A and B (C13, C14), internal leakage A-B (R17) -> piston
(TF: A) -> quarter car (I33 with the piston mass, I34, C28, R29, C38, Se: gravity, Sf: road).

Signs: the normalised spool ``spool`` in [-1, 1] follows ``valve_command`` (clipped to [-1, 1])
with a first-order lag.  ``spool > 0`` opens P->A and B->T, ``spool < 0`` opens P->B and A->T.
Chamber A extends the cylinder: ``F = A (p_a - p_b)`` pushes the body up; the piston travel from
the reference extension is ``d = spring_ext - cylinder_reference_extension``, so the chamber
volumes are ``V_a = V_a0 + A d`` and ``V_b = V_b0 - A d``.

The fail-safe solenoid valve (``safe_valve``: 0 energised, the healthy circuit; 1 switched, see
:meth:`~hasctl.model.plant.Plant.fail_safe`) vents the relief valve and the bypass pilot: the pump
unloads at ``fail_safe_vent_pressure`` and the bypass A -> B opens fully.

Flows are reference volume flows (mass flow / rho0), pressures absolute; see
:mod:`hasctl.model.elements` for why this makes the power audit close exactly.

Examples
--------
>>> from hasctl import HydraulicSuspension
>>> from hasctl.parameters import thesis
>>> plant = HydraulicSuspension(thesis())
>>> op = plant.reference
>>> op.residual < 1e-10
True
>>> abs(op.state("p_a") - op.state("p_b")) < 1.0    # balanced chambers at null: spring holds the car
True
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .plant import Plant
from .power import power_signals
from .supply import pump_stroke
from .elements import (effort, laminar_flow, metering_edges, node_pressure_rate, oil_energy, orifice_flow,
                       relief_flow)
from .quarter_car import MECH_STATES, QuarterCar

__all__ = ["HydraulicSuspension"]

_HYD_STATES = ("spool", "p_supply", "p_port_a", "p_port_b", "q_line_a", "q_line_b", "p_a", "p_b")


class HydraulicSuspension(Plant):
    """Nonlinear hydraulic active suspension (12 states), as CasADi Functions.

    States: ``spring_ext, tyre_ext`` [m], ``v_body, v_wheel`` [m/s], ``spool`` [-],
    ``p_supply, p_port_a, p_port_b`` [Pa], ``q_line_a, q_line_b`` [m^3/s, positive towards the
    chamber], ``p_a, p_b`` [Pa].  Inputs: ``valve_command`` [-1..1], ``road_velocity`` [m/s].
    Outputs: ``body_acc`` [m/s^2], ``susp_travel`` [m], ``tyre_force_dyn`` [N],
    ``actuator_force`` [N] (deviations from the reference equilibrium), ``susp_vel, body_vel`` [m/s],
    ``p_supply, p_a, p_b`` [Pa, absolute], ``spool_pos`` [-], ``pump_speed`` [rad/s] (the pump drive's
    speed sensor: the nominal speed, a fraction of it under a pump-loss fault).
    """

    name = "hydraulic"
    has_supply = True
    has_chambers = True
    has_valve = True

    state_names = MECH_STATES + _HYD_STATES
    input_names = ("valve_command", "road_velocity")
    _outputs = (
        ("body_acc", "body_acc", True),
        ("susp_travel", "spring_ext", True),
        ("tyre_force_dyn", "tyre_force", True),
        ("actuator_force", "actuator_force", True),
        ("susp_vel", "susp_vel", True),
        ("body_vel", "body_vel", True),
        ("p_supply", "p_supply", False),
        ("p_a", "p_a", False),
        ("p_b", "p_b", False),
        ("spool_pos", "spool", False),
        ("pump_speed", "pump_speed", False),
    )

    @property
    def state_scale(self):
        q = self.params.pump_flow
        return (0.1, 0.01, 1.0, 1.0, 1.0, 1e7, 1e7, 1e7, q, q, 1e7, 1e7)

    @property
    def rate_scale(self):
        p = self.params
        e_v = p.oil_bulk_modulus * p.pump_flow / p.chamber_volume_a
        return (1.0, 1.0, 10.0, 10.0, 1.0 / p.spool_time_constant, e_v, e_v, e_v,
                1e7 / p.line_inertance, 1e7 / p.line_inertance, e_v, e_v)

    def volumes(self, spring_ext):
        """Oil volumes of the chambers A and B (half a line each included) [m^3]."""
        p = self.params
        d = spring_ext - p.cylinder_reference_extension
        half_line = 0.5 * p.line_volume
        return (p.chamber_volume_a + p.piston_area * d + half_line,
                p.chamber_volume_b - p.piston_area * d + half_line)

    def _model(self, x, u):
        p = self.params
        s_ext, t_ext, v_b, v_w, spool, ps, pva, pvb, qa, qb, pa, pb = (x[i] for i in range(12))
        cmd, v_road = u[0], u[1]
        p0, E = p.return_pressure, p.oil_bulk_modulus
        oil = {"p0": p0, "bulk_modulus": E}

        def g(pr):
            return effort(pr, **oil)

        # spool: first-order lag from the clipped command (a signal, no power bond)
        fault = self.fault.kind if self.fault is not None else None
        severity = self.fault.severity if self.fault is not None else None
        tau = p.spool_time_constant * (severity if fault == "slow-spool" else 1.0)
        spool_dot = (ca.fmin(ca.fmax(cmd, -1.0), 1.0) - spool) / tau
        if fault == "valve-stuck":
            spool_dot = 0 * spool
        # metering edges (elements.metering_edges)
        orf = {"cd": p.discharge_coefficient, "rho": p.oil_density, "dp_t": p.orifice_transition_pressure}
        w_pa, w_at, w_pb, w_bt = metering_edges(spool, p_supply=ps, p_a=pva, p_b=pvb, p_tank=p0,
                                                full_area=p.valve_full_area, edge_smoothing=p.spool_edge_smoothing,
                                                null_conductance=p.null_leakage_conductance, **orf)
        pump_share = 1.0 - self.fault.severity if fault == "pump-loss" else 1.0     # a failing pump drive
        stroke = pump_stroke(p, p_supply=ps, p_port_a=pva, p_port_b=pvb)    # the supply's kind (model.supply)
        w_pump = p.pump_flow * pump_share * stroke
        # a burst supply line: an orifice to tank passing severity x the pump flow at the relief setting
        a_burst = (self.fault.severity * p.pump_flow / (p.discharge_coefficient * ca.sqrt(
            2.0 * p.relief_cracking_pressure / p.oil_density))) if fault == "supply-leak" else 0.0
        w_burst = orifice_flow(a_burst, ps - p0, **orf) if fault == "supply-leak" else 0 * ps
        # the fail-safe solenoid (safe = 1 once switched) vents the relief, which then unloads the pump
        safe = self.safe_valve
        cracking = p.relief_cracking_pressure + safe * (p.fail_safe_vent_pressure - p.relief_cracking_pressure)
        w_relief = relief_flow(ps - p0, cracking=cracking,
                               gradient=p.relief_flow_gradient, width=p.relief_smoothing_pressure)
        w_leak = laminar_flow(pa - pb, p.leakage_conductance * (severity if fault == "seal-leak" else 1.0))  # A -> B
        # fail-safe bypass A -> B, piloted by the supply pressure: exactly closed above pilot + 0.5 MPa;
        # the switched fail-safe solenoid vents its pilot and opens it fully
        bypass_open = ca.fmax(ca.fmin(ca.fmax((p.bypass_pilot_pressure + 0.5e6 - (ps - p0)) / 1.0e6, 0.0), 1.0),
                              safe)
        w_bypass = orifice_flow(p.bypass_area * bypass_open, pa - pb, **orf)
        # supply node: gallery oil plus the accumulator (seed C3 = V/E) as a parallel compliance
        gas = p.accumulator_volume * (1.0 - severity if fault == "gas-loss" else 1.0)
        c_acc = gas / p.accumulator_bulk_modulus
        v_supply = p.port_volume + c_acc * (ps - p0)
        ps_dot = node_pressure_rate(ps, w_pump - w_relief - w_burst - w_pa - w_pb, volume=v_supply,
                                    extra_compliance=c_acc, **oil)
        # valve ports: gallery plus half a line (pi model of the line)
        v_port = p.port_volume + 0.5 * p.line_volume
        pva_dot = node_pressure_rate(pva, w_pa - w_at - qa, volume=v_port, **oil)
        pvb_dot = node_pressure_rate(pvb, w_pb - w_bt - qb, volume=v_port, **oil)
        # lines: inertance and laminar friction, driven by the effort difference
        r_line, i_line = p.line_resistance, p.line_inertance
        qa_dot = (g(pva) - g(pa) - r_line * qa) / i_line
        qb_dot = (g(pvb) - g(pb) - r_line * qb) / i_line
        # chambers with volume-dependent compliance; the piston displaces A * susp_vel
        va, vb = self.volumes(s_ext)
        a = p.piston_area
        car = QuarterCar(p, body_mass=p.body_mass, tyre_contact=self.tyre_contact, stops=True)
        force = a * (pa - pb)
        mech = car.equations(x[0:4], force, v_road)
        v_rel = mech["signals"]["susp_vel"]
        pa_dot = node_pressure_rate(pa, qa - w_leak - w_bypass, volume=va, volume_rate=a * v_rel, **oil)
        pb_dot = node_pressure_rate(pb, qb + w_leak + w_bypass, volume=vb, volume_rate=-a * v_rel, **oil)

        xdot = ca.vertcat(mech["xdot"], spool_dot, ps_dot, pva_dot, pvb_dot, qa_dot, qb_dot,
                          pa_dot, pb_dot)
        signals = dict(mech["signals"])
        signals.update({"actuator_force": force, "p_supply": ps, "p_a": pa, "p_b": pb, "spool": spool,
                        "p_port_a": pva, "p_port_b": pvb, "q_pa": w_pa, "q_at": w_at, "q_pb": w_pb,
                        "q_bt": w_bt, "q_relief": w_relief, "q_leak": w_leak, "q_burst": w_burst, "q_bypass": w_bypass,
                        "q_pump": w_pump + 0 * ps, "pump_stroke": stroke + 0 * ps, "pump_speed": p.pump_speed * pump_share + 0 * ps,
                        "q_line_a": qa, "q_line_b": qb,
                        "supply_power": (w_pa + w_pb) * g(ps), "pump_power": w_pump * g(ps),
                        "actuator_power": force * v_rel})
        sources = dict(mech["sources"])
        sources["pump"] = w_pump * g(ps)
        dissipators = dict(mech["dissipators"])
        dissipators.update({
            "edge_pa": w_pa * (g(ps) - g(pva)), "edge_at": w_at * g(pva),
            "edge_pb": w_pb * (g(ps) - g(pvb)), "edge_bt": w_bt * g(pvb),
            "relief": w_relief * g(ps), "supply_burst": w_burst * g(ps),
            "piston_leak": w_leak * (g(pa) - g(pb)), "bypass": w_bypass * (g(pa) - g(pb)),
            "line_a": r_line * qa ** 2, "line_b": r_line * qb ** 2,
        })
        stores = dict(mech["stores"])
        stores.update({
            "accumulator_gas": 0.5 * c_acc * (ps - p0) ** 2,
            "oil_supply": oil_energy(ps, volume=v_supply, **oil),
            "oil_port_a": oil_energy(pva, volume=v_port, **oil),
            "oil_port_b": oil_energy(pvb, volume=v_port, **oil),
            "line_a_kinetic": 0.5 * i_line * qa ** 2, "line_b_kinetic": 0.5 * i_line * qb ** 2,
            "oil_chamber_a": oil_energy(pa, volume=va, **oil),
            "oil_chamber_b": oil_energy(pb, volume=vb, **oil),
        })
        signals.update(power_signals(x, xdot, dissipators=dissipators, stores=stores))
        return {"xdot": xdot, "signals": signals, "sources": sources, "dissipators": dissipators,
                "stores": stores}

    def _initial_guess(self, u):
        p = self.params
        car = QuarterCar(p, body_mass=p.body_mass)
        s, t = car.static_state()
        gl_total = p.null_leakage_conductance
        dp_s = p.relief_cracking_pressure + max(
            (p.pump_flow - gl_total * p.relief_cracking_pressure) / p.relief_flow_gradient, 0.0)
        if p.supply == "pressure-compensated":       # at the deadhead, less the stroke null leakage takes
            dp_s = p.compensator_pressure - p.compensator_band * gl_total * p.compensator_pressure / p.pump_flow
        elif p.supply == "load-sensing":              # the margin above chambers at half the supply
            dp_s = min(2.0 * p.load_sensing_margin, p.compensator_pressure)
        ps = p.return_pressure + dp_s
        pm = p.return_pressure + 0.5 * dp_s
        spool = float(np.clip(u[0], -1.0, 1.0))
        return np.array([s, t, 0.0, 0.0, spool, ps, pm, pm, 0.0, 0.0, pm, pm])
