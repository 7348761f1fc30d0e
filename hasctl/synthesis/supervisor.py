"""The supervisor: fault detection and the fail-safe of every shipped valve design.

Safe state.  In the seed's parallel configuration (chapter 3) the cylinder works beside the spring and
the damper; when it exerts no force the car rides on them alone, like the passive car.  Centring the
valve is not enough: a closed-centre valve at null locks the cylinder (the ``valve-closed`` design),
and a stuck spool keeps driving it.  So a trip does two things: the valve command goes to its safe
value (centred), and the **fail-safe solenoid valve** is released.  That solenoid vents the relief
valve (the pump unloads at ``Parameters.fail_safe_vent_pressure``) and the pilot of the chamber
bypass (``Parameters.bypass_area``, open whatever the supply pressure), so the cylinder floats; the
plant follows ``Parameters.fail_safe_response`` after the trip (:meth:`hasctl.model.plant.Plant.fail_safe`).

What trips it, checked every sample on the measurements the controller receives (first cause wins):

1. a **non-finite** measurement (NaN, infinity: a failed transducer or a broken wire);
2. a measurement **out of range**: outside what the signal can physically read
   (:func:`plausible_ranges`: a transducer's full scale);
3. an **implausible jump**: a change of more than half that range in one sample;
4. a **frozen** measurement of the car's motion (:data:`FROZEN_CHECKED`: travels, velocities, the body
   acceleration): bit-identical for ``FROZEN_TIME`` while another measurement moves (a change above a
   millionth of its range counts as motion, so a car at rest trips nothing).  Hydraulic signals are not
   checked: a stiff pressure node at a quasi-static balance (a saturated spool, a tyre in the air: its
   force) can hold a value to the last bit in the model; the spool check sees a frozen LVDT as a spool
   that does not follow;
5. **supply pressure low**: below ``SUPPLY_THRESHOLD`` of the supply's nominal pressure (gauge; the relief setting
   of a fixed pump, :func:`hasctl.model.supply.nominal_supply_pressure`) for ``SUPPLY_CONFIRM``;
6. the **spool does not follow its command**: the spool LVDT against the commanded spool through the
   valve's first-order lag (``spool_time_constant``), outside the hull of that expectation over the
   last ``SPOOL_WINDOW`` (which absorbs a measurement delay up to that long) by more than
   ``SPOOL_TOLERANCE`` of the stroke for ``SPOOL_CONFIRM``.  A stuck, slow or frozen spool trips it;
7. **pump speed low**: the pump drive's speed sensor below ``PUMP_THRESHOLD`` of the nominal speed for
   ``SUPPLY_CONFIRM`` (a stopped pump; the accumulator would hold the supply pressure up for seconds
   while the designs, which regulate that pressure as a state, already ride worse than the passive car).

The logic exists three times, written to the same sample-by-sample definition and held equal in
``tests/test_supervisor.py``: :class:`Supervisor` (Python: :class:`~hasctl.synthesis.controllers.LinearController`
and :class:`Supervised`, which wraps any other controller), :func:`supervisor_function` (CasADi, in
the fused loop) and :func:`supervisor_c` (C: the export and the MPCs' compiled loops).
:func:`hasctl.synthesis.failsafe.add_supervisor` puts it on a controller.  A result says
when it tripped (``info["tripped_at"]``), why (``trip_cause``, ``trip_signal``) and when the plant went
fail-safe (``fail_safe_at``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..model.supply import nominal_supply_pressure

__all__ = ["Supervision", "Supervisor", "Supervised", "supervision_for", "plausible_ranges",
           "supervisor_function", "initial_state", "supervisor_c", "CAUSES", "SUPPLY_THRESHOLD", "SUPPLY_CONFIRM", "SPOOL_TOLERANCE",
           "SPOOL_WINDOW", "SPOOL_CONFIRM", "PUMP_THRESHOLD", "FROZEN_TIME", "FROZEN_CHECKED"]

#: the supply check trips below this fraction of the supply's nominal pressure (gauge) ...
SUPPLY_THRESHOLD = 0.4
#: ... held for this long [s]
SUPPLY_CONFIRM = 0.02
#: the spool check's tolerance (fraction of the stroke), its window [s] and confirmation time [s]
SPOOL_TOLERANCE = 0.05
SPOOL_WINDOW = 0.01
SPOOL_CONFIRM = 0.005
#: the pump check trips below this fraction of the nominal pump speed (for SUPPLY_CONFIRM)
PUMP_THRESHOLD = 0.5
#: a measurement bit-identical this long [s] while another moves is frozen
FROZEN_TIME = 0.02
#: the measurements the frozen-value check watches (the car's motion; see the module docstring)
FROZEN_CHECKED = frozenset({"spring_ext", "tyre_ext", "v_body", "v_wheel", "susp_travel", "susp_vel", "body_vel",
                            "body_acc"})
#: trip causes by code (0: not tripped)
CAUSES = ("", "non-finite measurement", "measurement out of range", "implausible jump", "frozen measurement",
          "supply pressure low", "spool does not follow its command", "pump speed low")


@dataclass(frozen=True)
class Supervision:
    """What the supervisor checks, for ``nm`` measurements (module docstring); built by
    :func:`supervision_for`.  Indices are into the measurement vector (-1: no such check); ``lower``,
    ``upper``, ``jump``, ``activity`` and ``frozen`` have one entry per measurement."""

    nm: int
    safe_command: float = 0.0
    supply: int = -1
    supply_threshold: float = 0.0
    supply_samples: int = 1
    spool: int = -1
    spool_alpha: float = 0.0
    spool_tolerance: float = SPOOL_TOLERANCE
    spool_window: int = 1
    spool_samples: int = 1
    pump: int = -1
    pump_threshold: float = 0.0
    lower: tuple = ()
    upper: tuple = ()
    jump: tuple = ()
    activity: tuple = ()
    frozen: tuple = ()
    frozen_samples: int = 1
    names: tuple = field(default=(), compare=False)

    def __post_init__(self):
        for key in ("lower", "upper", "jump", "activity", "frozen"):
            if len(getattr(self, key)) != self.nm:
                raise ValueError(f"Supervision.{key} needs {self.nm} entries, has {len(getattr(self, key))}")
        for key in ("supply_samples", "spool_window", "spool_samples", "frozen_samples"):
            if int(getattr(self, key)) < 1:
                raise ValueError(f"Supervision.{key} must be at least 1 sample")

    @property
    def state_size(self) -> int:
        """The length of the supervisor's state vector in the fused loop."""
        return 7 + self.spool_window + 2 * self.nm

    def describe(self) -> dict:
        """The settings as plain numbers (a result's ``info["supervisor"]``)."""
        return {"safe_command": self.safe_command,
                "supply": self.names[self.supply] if self.supply >= 0 and self.names else None,
                "supply_threshold_pa": self.supply_threshold, "supply_confirm_samples": self.supply_samples,
                "spool": self.names[self.spool] if self.spool >= 0 and self.names else None,
                "spool_tolerance": self.spool_tolerance, "spool_window_samples": self.spool_window,
                "spool_confirm_samples": self.spool_samples,
                "pump": self.names[self.pump] if self.pump >= 0 and self.names else None,
                "pump_threshold_rad_s": self.pump_threshold, "frozen_samples": self.frozen_samples}

    def cause(self, code: int, channel: int) -> str:
        """The words for a trip code and the measurement it names."""
        what = CAUSES[int(code)]
        if channel >= 0 and self.names and code in (1, 2, 3, 4):
            what += f" ({self.names[int(channel)]})"
        return what


def plausible_ranges(plant, names) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` of what each measured signal can read on ``plant`` (a transducer's full
    scale, generous: a reading outside is a failed sensor, not a hard ride); +-inf where no bound applies.

    Pressures within -1 and 3 x the relief setting (below vacuum only where the model has left its
    validity: it has no cavitation); spool +-1.5; travels and the spring extension within
    1.5 strokes of the equilibrium; velocities +-10 m/s; body acceleration +-100 m/s^2; tyre and
    actuator forces within 20 x the static wheel load and 2 x the piston force at the relief setting.
    """
    p = plant.params
    ref = plant.reference
    relief = p.relief_cracking_pressure + p.return_pressure
    static = (p.sprung_mass + p.unsprung_mass + getattr(p, "piston_mass", 0.0)) * p.gravity
    force = 2.0 * p.piston_area * relief
    table = {"p_supply": (-relief, 3 * relief), "p_a": (-relief, 3 * relief), "p_b": (-relief, 3 * relief),
             "p_port_a": (-relief, 3 * relief), "p_port_b": (-relief, 3 * relief),
             "spool": (-1.5, 1.5), "spool_pos": (-1.5, 1.5),
             "susp_travel": (-1.5 * p.stroke, 1.5 * p.stroke),
             "v_body": (-10.0, 10.0), "v_wheel": (-10.0, 10.0), "susp_vel": (-10.0, 10.0), "body_vel": (-10.0, 10.0),
             "body_acc": (-100.0, 100.0), "tyre_force_dyn": (-20 * static, 20 * static),
             "actuator_force": (-force, force),
             "q_line_a": (-10 * p.pump_flow, 10 * p.pump_flow), "q_line_b": (-10 * p.pump_flow, 10 * p.pump_flow),
             "pump_speed": (-1.0, 2 * p.pump_speed)}
    if "spring_ext" in plant.state_names:
        s0 = ref.state("spring_ext")
        table["spring_ext"] = (s0 - 1.5 * p.stroke, s0 + 1.5 * p.stroke)
    if "tyre_ext" in plant.state_names:
        t0 = ref.state("tyre_ext")
        table["tyre_ext"] = (t0 - 0.3, t0 + 0.3)
    lo = np.array([table.get(n, (-math.inf, math.inf))[0] for n in names], float)
    hi = np.array([table.get(n, (-math.inf, math.inf))[1] for n in names], float)
    return lo, hi


def supervision_for(plant, measurements, *, dt: float, safe_command: float = 0.0,
                    supply_threshold: float = SUPPLY_THRESHOLD, supply_confirm: float = SUPPLY_CONFIRM,
                    spool_tolerance: float = SPOOL_TOLERANCE, spool_window: float = SPOOL_WINDOW,
                    spool_confirm: float = SPOOL_CONFIRM, frozen_time: float = FROZEN_TIME) -> Supervision:
    """The :class:`Supervision` of a controller sampled every ``dt`` that measures ``measurements``
    (which must include ``p_supply`` and the spool, ``spool_pos`` or ``spool``, for those checks)."""
    if not 0 < supply_threshold < 1:
        raise ValueError(f"supply_threshold {supply_threshold!r} must be in (0, 1) (a fraction of the nominal supply "
                         f"pressure)")
    for key, v in (("supply_confirm", supply_confirm), ("spool_window", spool_window),
                   ("spool_confirm", spool_confirm), ("frozen_time", frozen_time)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise ValueError(f"{key} {v!r} s must be a non-negative number")
    if not (isinstance(spool_tolerance, (int, float)) and 0 < spool_tolerance < 2):
        raise ValueError(f"spool_tolerance {spool_tolerance!r} must be in (0, 2) (a fraction of the stroke)")
    names = tuple(measurements)
    p = plant.params
    lo, hi = plausible_ranges(plant, names)
    span = hi - lo
    jump = np.where(np.isfinite(span), 0.5 * span, math.inf)
    activity = np.where(np.isfinite(span), 1e-6 * span, math.inf)
    spool = names.index("spool_pos") if "spool_pos" in names else names.index("spool") if "spool" in names else -1
    frozen = tuple(bool(np.isfinite(span[i]) and names[i] in FROZEN_CHECKED) for i in range(len(names)))
    samples = lambda T: max(1, int(round(T / dt)))        # noqa: E731
    return Supervision(
        nm=len(names), safe_command=float(safe_command),
        supply=names.index("p_supply") if "p_supply" in names else -1,
        supply_threshold=p.return_pressure + supply_threshold * nominal_supply_pressure(p),
        supply_samples=samples(supply_confirm),
        spool=spool, spool_alpha=-math.expm1(-dt / p.spool_time_constant), spool_tolerance=float(spool_tolerance),
        spool_window=samples(spool_window) + 1, spool_samples=samples(spool_confirm),
        pump=names.index("pump_speed") if "pump_speed" in names else -1,
        pump_threshold=PUMP_THRESHOLD * p.pump_speed,
        lower=tuple(lo.tolist()), upper=tuple(hi.tolist()), jump=tuple(jump.tolist()),
        activity=tuple(activity.tolist()), frozen=frozen, frozen_samples=samples(frozen_time), names=names)


class Supervisor:
    """The supervisor's state machine in Python (module docstring): ``reset(u0)``, then
    ``update(t, m, u_prev) -> tripped`` each sample with the measurements and the command applied over
    the last interval.  Once tripped it stays tripped; ``code``, ``channel`` and ``tripped_at`` say
    why and when.

    Examples
    --------
    >>> import hasctl
    >>> plant = hasctl.HydraulicSuspension(hasctl.parameters.upgraded())
    >>> names = ("susp_travel", "spool_pos", "p_supply")
    >>> sup = Supervisor(supervision_for(plant, names, dt=1e-3))
    >>> sup.reset(0.0)
    >>> m = [plant.reference.output(n) for n in names]
    >>> any(sup.update(k * 1e-3, m, 0.5) for k in range(20))        # commanded open, the spool stays at 0
    True
    >>> sup.cause, sup.tripped_at          # after the 10 ms window of the expectation and 5 ms to confirm
    ('spool does not follow its command', 0.014)
    """

    def __init__(self, settings: Supervision) -> None:
        self.s = settings
        self._lo, self._hi = np.array(settings.lower), np.array(settings.upper)
        self._jump, self._act = np.array(settings.jump), np.array(settings.activity)
        self._frozen = np.array(settings.frozen, bool)
        self.reset()

    def reset(self, u0: float = 0.0) -> None:
        s = self.s
        self.below = self.spool_count = self.pump_count = 0
        self.s_hat = min(max(float(u0), -1.0), 1.0)
        self.ring = [self.s_hat] * s.spool_window
        self.head = 0
        self.prev = np.zeros(s.nm)
        self.have_prev = False
        self.same = np.zeros(s.nm, int)
        self.code, self.channel, self.tripped_at = 0, -1, None

    @property
    def cause(self) -> str:
        return self.s.cause(self.code, self.channel)

    def update(self, t: float, m, u_prev: float) -> bool:
        if self.code:
            return True
        s = self.s
        m = np.asarray(m, float)
        code, ch = 0, -1
        finite = np.isfinite(m)
        d = np.abs(m - self.prev) if self.have_prev else np.zeros(s.nm)
        if not finite.all():
            code, ch = 1, int(np.argmin(finite))
        else:
            out = (m < self._lo) | (m > self._hi)
            jump = (d > self._jump) if self.have_prev else np.zeros(s.nm, bool)
            if out.any():
                code, ch = 2, int(np.argmax(out))
            elif jump.any():
                code, ch = 3, int(np.argmax(jump))
        if code == 0:
            active = bool(self.have_prev and np.any(d > self._act))
            equal = (m == self.prev) if self.have_prev else np.zeros(s.nm, bool)
            self.same = np.where(equal, self.same + int(active), 0)
            hit = self._frozen & (self.same >= s.frozen_samples)
            if hit.any():
                code, ch = 4, int(np.argmax(hit))
            if s.supply >= 0:
                self.below = self.below + 1 if m[s.supply] < s.supply_threshold else 0
                if code == 0 and self.below >= s.supply_samples:
                    code = 5
            if s.spool >= 0:
                c = min(max(float(u_prev), -1.0), 1.0)
                self.s_hat = self.s_hat + s.spool_alpha * (c - self.s_hat)
                self.ring[self.head] = self.s_hat
                self.head = (self.head + 1) % s.spool_window
                r = max(m[s.spool] - max(self.ring), min(self.ring) - m[s.spool], 0.0)
                self.spool_count = self.spool_count + 1 if r > s.spool_tolerance else 0
                if code == 0 and self.spool_count >= s.spool_samples:
                    code = 6
            if s.pump >= 0:
                self.pump_count = self.pump_count + 1 if m[s.pump] < s.pump_threshold else 0
                if code == 0 and self.pump_count >= s.supply_samples:
                    code = 7
            self.prev = m.copy()
            self.have_prev = True
        if code:
            self.code, self.channel, self.tripped_at = code, ch, float(t)
        return bool(code)


def supervisor_function(s: Supervision) -> ca.Function:
    """The supervisor as a CasADi Function ``(q, m, u_prev) -> (q+, code, channel)`` on its state vector
    ``q = (below, s_hat, spool_count, have_prev, code, channel, pump_count, ring, prev, same)`` (the fused
    loop's);
    :func:`initial_state` gives ``q`` at reset."""
    nm, W = s.nm, s.spool_window
    q, m, up = ca.SX.sym("q", s.state_size), ca.SX.sym("m", nm), ca.SX.sym("u_prev")
    below, s_hat, spool_count, have, code0, ch0, pump_count = (q[i] for i in range(7))
    ring, prev, same = q[7:7 + W], q[7 + W:7 + W + nm], q[7 + W + nm:]
    lo, hi, jmp, act = (ca.DM(list(v)) for v in (s.lower, s.upper, s.jump, s.activity))
    d = ca.fabs(m - prev)

    def first(flags):
        """(any, index of the first true flag)"""
        anyf, idx = ca.SX(0), ca.SX(-1)
        for i in reversed(range(nm)):
            idx = ca.if_else(flags[i], i, idx)
            anyf = ca.logic_or(anyf, flags[i])
        return anyf, idx

    bad = ca.vertcat(*[ca.logic_not(ca.fabs(m[i]) < ca.inf) for i in range(nm)]) if nm else ca.SX(0, 1)
    out = ca.vertcat(*[ca.logic_or(m[i] < lo[i], m[i] > hi[i]) for i in range(nm)]) if nm else ca.SX(0, 1)
    jump = ca.vertcat(*[ca.logic_and(have > 0.5, d[i] > jmp[i]) for i in range(nm)]) if nm else ca.SX(0, 1)
    any_bad, i_bad = first(bad)
    any_out, i_out = first(out)
    any_jump, i_jump = first(jump)
    moved = ca.SX(0)
    for i in range(nm):
        moved = ca.logic_or(moved, d[i] > act[i])
    active = ca.logic_and(have > 0.5, moved)
    equal = [ca.logic_and(have > 0.5, m[i] == prev[i]) for i in range(nm)]
    same_n = ca.vertcat(*[ca.if_else(equal[i], same[i] + active, 0) for i in range(nm)]) if nm else ca.SX(0, 1)
    hit = ca.vertcat(*[ca.logic_and(bool(s.frozen[i]), same_n[i] >= s.frozen_samples) for i in range(nm)]) \
        if nm else ca.SX(0, 1)
    any_hit, i_hit = first(hit)
    if s.supply >= 0:
        below_n = ca.if_else(m[s.supply] < s.supply_threshold, below + 1, 0)
        supply_trip = below_n >= s.supply_samples
    else:
        below_n, supply_trip = below, ca.SX(0)
    if s.spool >= 0:
        c = ca.fmin(ca.fmax(up, -1.0), 1.0)
        s_hat_n = s_hat + s.spool_alpha * (c - s_hat)
        ring_n = ca.vertcat(ring[1:], s_hat_n)
        ms = m[s.spool]
        r = ca.fmax(ca.fmax(ms - ca.mmax(ring_n), ca.mmin(ring_n) - ms), 0.0)
        count_n = ca.if_else(r > s.spool_tolerance, spool_count + 1, 0)
        spool_trip = count_n >= s.spool_samples
    else:
        s_hat_n, ring_n, count_n, spool_trip = s_hat, ring, spool_count, ca.SX(0)
    if s.pump >= 0:
        pump_n = ca.if_else(m[s.pump] < s.pump_threshold, pump_count + 1, 0)
        pump_trip = pump_n >= s.supply_samples
    else:
        pump_n, pump_trip = pump_count, ca.SX(0)
    code = ca.if_else(any_bad, 1, ca.if_else(any_out, 2, ca.if_else(any_jump, 3, ca.if_else(
        any_hit, 4, ca.if_else(supply_trip, 5, ca.if_else(spool_trip, 6, ca.if_else(pump_trip, 7, 0)))))))
    ch = ca.if_else(any_bad, i_bad, ca.if_else(any_out, i_out, ca.if_else(any_jump, i_jump, ca.if_else(
        any_hit, i_hit, -1))))
    checked = ca.logic_not(ca.logic_or(ca.logic_or(any_bad, any_out), any_jump))   # the counters moved on
    tripped = code0 > 0.5
    upd = ca.vertcat(below_n, s_hat_n, count_n, 1, code, ch, pump_n, ring_n, m, same_n)
    keep = ca.vertcat(below, s_hat, spool_count, have, code, ch, pump_count, ring, prev, same)   # counters as they were
    q_next = ca.if_else(tripped, q, ca.if_else(checked, upd, keep))
    return ca.Function("supervise", [q, m, up], [q_next, ca.if_else(tripped, code0, code),
                                                 ca.if_else(tripped, ch0, ch)])


def initial_state(s: Supervision, u0: float = 0.0) -> np.ndarray:
    """The fused loop's supervisor state at reset (:func:`supervisor_function`)."""
    s0 = min(max(float(u0), -1.0), 1.0)
    return np.r_[0.0, s0, 0.0, 0.0, 0.0, -1.0, 0.0, np.full(s.spool_window, s0), np.zeros(2 * s.nm)]


def _num(v: float) -> str:
    return f"{v:.17g}" if math.isfinite(v) else ("INFINITY" if v > 0 else "-INFINITY")


def supervisor_c(s: Supervision, prefix: str) -> tuple[str, str, str]:
    """C for the supervisor: ``(state fields, constants and the update function, reset code)``.

    The fields go into the controller's state struct ``s``; ``PREFIX_supervise(s, m, u_prev)`` (static)
    returns the trip code (0: healthy) and sets ``s->sup_code`` / ``s->sup_channel``; the reset code
    initialises them from ``s->u_last``."""
    nm, W = s.nm, s.spool_window
    fields = (f"    int sup_below, sup_count, sup_pump, sup_have, sup_code, sup_channel, sup_head;\n"
              f"    double u_last, sup_s_hat, sup_ring[{W}], sup_prev[{max(nm, 1)}];\n"
              f"    int sup_same[{max(nm, 1)}];\n")
    arr = lambda name, v: (f"static const double {name}[{max(nm, 1)}] = {{"        # noqa: E731
                           + ", ".join(_num(x) for x in (v or (0.0,))) + "};\n")
    frozen = "static const int SUP_FROZEN[%d] = {%s};\n" % (max(nm, 1), ", ".join(str(int(f)) for f in (s.frozen or (0,))))
    code = f"""#include <math.h>
{arr("SUP_LO", s.lower)}{arr("SUP_HI", s.upper)}{arr("SUP_JUMP", s.jump)}{arr("SUP_ACT", s.activity)}{frozen}static const double SUP_SAFE = {_num(s.safe_command)};

/* the supervisor (hasctl.synthesis.supervisor): 0 while healthy, else the trip code, latched */
static int {prefix}_supervise({prefix}_state *s, const double *m, double u_prev) {{
    int code = 0, ch = -1, active = 0, j;
    if (s->sup_code) return s->sup_code;
    for (j = 0; j < {nm} && !code; ++j) if (!isfinite(m[j])) {{ code = 1; ch = j; }}
    for (j = 0; j < {nm} && !code; ++j) if (m[j] < SUP_LO[j] || m[j] > SUP_HI[j]) {{ code = 2; ch = j; }}
    for (j = 0; j < {nm} && !code; ++j) if (s->sup_have && fabs(m[j] - s->sup_prev[j]) > SUP_JUMP[j]) {{ code = 3; ch = j; }}
    if (!code) {{
        for (j = 0; j < {nm}; ++j) if (s->sup_have && fabs(m[j] - s->sup_prev[j]) > SUP_ACT[j]) active = 1;
        for (j = 0; j < {nm}; ++j) {{
            s->sup_same[j] = (s->sup_have && m[j] == s->sup_prev[j]) ? s->sup_same[j] + active : 0;
            if (!code && SUP_FROZEN[j] && s->sup_same[j] >= {s.frozen_samples}) {{ code = 4; ch = j; }}
        }}
"""
    if s.supply >= 0:
        code += f"""        s->sup_below = m[{s.supply}] < {_num(s.supply_threshold)} ? s->sup_below + 1 : 0;
        if (!code && s->sup_below >= {s.supply_samples}) code = 5;
"""
    if s.spool >= 0:
        code += f"""        {{
            double c = u_prev < -1.0 ? -1.0 : (u_prev > 1.0 ? 1.0 : u_prev), hi = -INFINITY, lo = INFINITY, r;
            s->sup_s_hat = s->sup_s_hat + {_num(s.spool_alpha)} * (c - s->sup_s_hat);
            s->sup_ring[s->sup_head] = s->sup_s_hat;
            s->sup_head = (s->sup_head + 1) % {W};
            for (j = 0; j < {W}; ++j) {{ hi = fmax(hi, s->sup_ring[j]); lo = fmin(lo, s->sup_ring[j]); }}
            r = fmax(fmax(m[{s.spool}] - hi, lo - m[{s.spool}]), 0.0);
            s->sup_count = r > {_num(s.spool_tolerance)} ? s->sup_count + 1 : 0;
            if (!code && s->sup_count >= {s.spool_samples}) code = 6;
        }}
"""
    if s.pump >= 0:
        code += f"""        s->sup_pump = m[{s.pump}] < {_num(s.pump_threshold)} ? s->sup_pump + 1 : 0;
        if (!code && s->sup_pump >= {s.supply_samples}) code = 7;
"""
    code += f"""        for (j = 0; j < {nm}; ++j) s->sup_prev[j] = m[j];
        s->sup_have = 1;
    }}
    if (code) {{ s->sup_code = code; s->sup_channel = ch; }}
    return code;
}}
"""
    reset = f"""    {{
        double c = s->u_last < -1.0 ? -1.0 : (s->u_last > 1.0 ? 1.0 : s->u_last);
        s->sup_below = 0; s->sup_count = 0; s->sup_pump = 0; s->sup_have = 0; s->sup_code = 0; s->sup_channel = -1; s->sup_head = 0;
        s->sup_s_hat = c;
        for (int j = 0; j < {W}; ++j) s->sup_ring[j] = c;
        for (int j = 0; j < {max(nm, 1)}; ++j) {{ s->sup_prev[j] = 0.0; s->sup_same[j] = 0; }}
    }}
"""
    return fields, code, reset


@dataclass
class Supervised:
    """Wraps a controller with the supervisor (module docstring); while healthy it returns the wrapped
    controller's command unchanged, once tripped the safe command (the wrapped law is no longer called).

    It measures what the wrapped controller does plus ``p_supply`` and ``spool_pos`` where that one
    does not; ``inner`` is the wrapped controller.
    """

    inner: object
    supervision: Supervision

    def __post_init__(self):
        inner_meas = tuple(self.inner.measurements)
        self.measurements = tuple(self.supervision.names)
        if self.measurements[:len(inner_meas)] != inner_meas:
            raise ValueError("the supervision's measurements must start with the wrapped controller's")
        self._n_inner = len(inner_meas)
        self.commands = tuple(self.inner.commands)
        self.dt = self.inner.dt
        self.name = self.inner.name
        if not hasattr(self.inner, "info"):
            self.inner.info = {}
        self.inner.info["supervisor"] = self.supervision.describe()
        self.u0 = getattr(self.inner, "u0", np.zeros(len(self.commands)))
        self._sup = Supervisor(self.supervision)
        self.reset()

    @property
    def info(self) -> dict:
        """The wrapped controller's ``info`` (it keeps counting its solves and fallbacks), plus the
        supervisor's settings, ``tripped_at`` and ``trip_cause``."""
        return self.inner.info

    @property
    def safe_command(self) -> float:
        return self.supervision.safe_command

    @property
    def wants_road(self) -> bool:
        """True when the wrapped controller previews the road (it then gets :meth:`set_road`)."""
        return bool(getattr(self.inner, "wants_road", False))

    def set_road(self, road) -> None:
        self.inner.set_road(road)

    def reset(self) -> None:
        self.inner.reset()
        self._u_last = float(np.ravel(self.u0)[0]) if len(np.ravel(self.u0)) else 0.0
        self._sup.reset(self._u_last)
        self.info["tripped_at"] = None
        self.info.pop("trip_cause", None)
        self.info.pop("trip_signal", None)

    def step(self, t: float, m: np.ndarray) -> np.ndarray:
        m = np.asarray(m, float)
        if self._sup.update(t, m, self._u_last):
            if self.info["tripped_at"] is None:
                record_trip(self.info, self._sup)
            u = np.full(len(self.commands), self.supervision.safe_command)
        else:
            u = np.asarray(self.inner.step(t, m[:self._n_inner]), float)
        self._u_last = float(u[0])
        return u


def record_trip(info: dict, sup: Supervisor) -> None:
    """Put a tripped supervisor's time, cause and signal into a controller's ``info``."""
    info["tripped_at"] = sup.tripped_at
    info["trip_cause"] = CAUSES[sup.code]
    info["trip_signal"] = sup.s.names[sup.channel] if sup.channel >= 0 and sup.s.names else None
