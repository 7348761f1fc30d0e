"""Valve flow linearisation: the spool command that makes the valve's load flow linear in a flow command.

Each open metering edge of the four-way valve is a turbulent orifice, its flow ``Cd w x sqrt(2 dp / rho)``:
the flow for a given spool position ``x`` depends on the pressures across the edge, the supply's and the
valve's port pressures (:func:`hasctl.model.elements.metering_edges`).  With ``x > 0`` the valve feeds port A
from the supply and drains port B to the tank, so the load flow (the mean of the flow into A and out of B,
which moves the piston) is ``Cd w x g+(p)``, where::

    g+(p) = (sqrt(2 (p_supply - p_port_a) / rho) + sqrt(2 (p_port_b - p_tank) / rho)) / 2

and ``g-(p)`` the same with A and B swapped for ``x < 0``.  A linear controller designed on the plant
linearised at rest sees ``g(p_ref)``, the same for both signs, and no dependence on the pressures: at null
the orifices' flow does not change with the pressure drop (:mod:`hasctl.model.operating`).  The valve is
made to match that model by commanding::

    x = v * g(p_ref) / g_sign(v)(p)           (the factor capped at ``max_gain``)

for the controller's flow command ``v``: the load flow is then ``Cd w v g(p_ref)`` at any pressures, the
static square-root law inverted with the measured supply and port pressures (the classical flow-gain
linearisation of a servo-valve; e.g. Jelali & Kroll, *Hydraulic Servo-systems*, Springer 2003, ch. 5).  The
controller's model of the spool is the flow command's lag, so the measured spool is mapped back the same way
(``s * g_sign(s)(p) / g(p_ref)``) before it enters the controller.  The map is exact for the static orifices;
the spool lag and the edges' laminar leakage are left to the feedback.

The pressures are the ports', where the edges are, not the chambers'.  Between them are the lines: the oil's
inertia in them drops pressure wherever the flow changes, and their oil column rings against the ports' and
chambers' compliance, hardly damped and far above the MPC's move rate.  A map fed the chamber pressures
inverts the orifice law at pressures the edges do not see; the flow error it leaves grows with the flow and is
integrated into the actuator force, so at class C amplitude the plant rides well off the model
(``docs/designs.md``, ``tests/test_flowlin.py``).

Examples
--------
>>> import numpy as np
>>> import hasctl
>>> plant = hasctl.HydraulicSuspension(hasctl.parameters.upgraded())
>>> lin = FlowLinearisation(plant)
>>> m = plant.reference.x.copy()
>>> float(lin.spool_command(0.3, m)) == 0.3          # at the reference the map is the identity
True
>>> m[lin.index["a"]] += 2e6                          # port A up 2 MPa: feeding A needs more opening
>>> float(lin.spool_command(0.3, m)) > 0.3, -0.3 < float(lin.spool_command(-0.3, m)) < 0
(True, True)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

__all__ = ["FlowLinearisation", "MAX_GAIN", "PORTS"]

#: the largest factor the map applies to a flow command: where an edge's pressure drop collapses, the orifice
#: passes little whatever the opening, and a larger factor would only throw the spool to its stop
MAX_GAIN = 3.0
#: the least pressure drop [Pa] the map assumes across an open edge (an edge at zero drop passes nothing)
MIN_DROP = 0.2e6
#: the plant states the map reads as the pressures at the metering edges of A and B: the valve's ports
PORTS = ("p_port_a", "p_port_b")


@dataclass
class FlowLinearisation:
    """The flow-linearising map of a hydraulic plant's valve (module docstring), at its reference.

    ``spool_command(v, m)``: the spool command for the flow command ``v`` and the measured full state ``m``
    (SI, the plant's state order: it reads the spool, the supply and ``pressures``); ``flow_spool(m)``: the
    measured spool as the flow command it passes.  Both take numbers or CasADi symbols.  ``pressures``: the
    states read as the pressures at the edges of A and B, the ports' (:data:`PORTS`, where the edges are) or,
    to see what the lines cost, the chambers' (``("p_a", "p_b")``).
    """

    plant: object
    max_gain: float = MAX_GAIN
    pressures: tuple = PORTS
    index: dict = field(init=False, repr=False)

    def __post_init__(self):
        names = list(self.plant.state_names)
        self.pressures = tuple(self.pressures)
        if len(self.pressures) != 2:
            raise ValueError(f"flow linearisation: pressures {self.pressures!r} must name the states at edge A and B")
        read = ("spool", "p_supply", *self.pressures)
        missing = [k for k in read if k not in names]
        if missing:
            raise ValueError(f"flow linearisation needs the hydraulic plant's valve and pressures; "
                             f"{self.plant.name!r} has no {', '.join(missing)}")
        if not (np.isfinite(self.max_gain) and self.max_gain >= 1):
            raise ValueError(f"flow linearisation: max_gain {self.max_gain!r} must be at least 1")
        self.index = dict(zip(("spool", "p_supply", "a", "b"), (names.index(k) for k in read)))
        p = self.plant.params
        self._tank, self._rho = p.return_pressure, p.oil_density
        self._g0 = float(self._g(1.0, self.plant.reference.x))
        m, v = ca.SX.sym("m", len(names)), ca.SX.sym("v")
        self._command = ca.Function("flow_spool_command", [v, m], [self.spool_command(v, m)])
        self._spool = ca.Function("flow_spool", [m], [self.flow_spool(m)])

    def _g(self, sign, m):
        """The edges' mean sqrt(2 dp / rho) for a spool of ``sign`` at the pressures of ``m``."""
        i = self.index
        ps, pa, pb = m[i["p_supply"]], m[i["a"]], m[i["b"]]

        def root(dp):
            return ca.sqrt(2 * ca.fmax(dp, MIN_DROP) / self._rho)

        pos = (root(ps - pa) + root(pb - self._tank)) / 2
        neg = (root(ps - pb) + root(pa - self._tank)) / 2
        return ca.if_else(sign >= 0, pos, neg)

    def spool_command(self, v, m):
        """The spool command that passes the load flow the reference's model gives for ``v``."""
        if not isinstance(v, (ca.SX, ca.MX)) and not isinstance(m, (ca.SX, ca.MX)):
            return float(self._command(v, np.asarray(m, float)))
        return v * ca.fmin(self._g0 / self._g(v, m), self.max_gain)

    def flow_spool(self, m):
        """The measured spool as a flow command: the inverse of :meth:`spool_command` at these pressures."""
        if not isinstance(m, (ca.SX, ca.MX)):
            return float(self._spool(np.asarray(m, float)))
        s = m[self.index["spool"]]
        return s / ca.fmin(self._g0 / self._g(s, m), self.max_gain)
