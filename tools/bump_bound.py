"""What the ideal-force car can do on Alleyne's bump within the ISO limits: python tools/bump_bound.py

``ACCEPTANCE["bump"]`` asks for a peak body acceleration <= 0.6 x passive on the 5 cm bump (``bump5``)
from a design that also meets ``ACCEPTANCE["iso-comfort"]`` (ISO 8608 class C at 60 km/h: RMS body
acceleration <= 0.8, travel <= 1.0, tyre load <= 1.2 x passive).  On the seed 5.3 ideal-force car
(linear, exact here) this script computes three bounds, each the least bump peak subject to those ISO
limits:

1. the Bryson LQR family the catalogue's designs come from (diagonal weights on body acceleration,
   travel, tyre load, body and suspension velocity and force; 3600 designs, continuous time);
2. any static full-state feedback ``F = -K x`` (4 gains; ipopt from 12 LQR starts; nonconvex, so a
   local optimum: an upper bound on the best static gain);
3. any causal LTI controller with full-state measurement, of any order: with the state measured the
   road velocity is known one sample late, so every such controller is a causal filter ``F = h * w``
   and all closed-loop maps are affine in ``h``.  The bound is a convex program (FIR ``h`` of 0.8 s at
   2 ms, impulse responses over 3.2 s; RMS ratios exact for white road velocity, as ISO 8608's
   n^-2 displacement spectrum gives), solved with ipopt.

The ISO ratios are ratios to the passive car, so the road's level cancels.  Takes 90 s on an idle two-core
machine (4 minutes under load).
"""

import itertools
import time
import warnings

import casadi as ca
import control
import numpy as np
import scipy.linalg

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import ACCEPTANCE, IdealForceSuspension, PassiveSuspension, spectral_rms  # noqa: E402
from hasctl.model.parameters import named  # noqa: E402
from hasctl.studies.evaluate import scenario_road  # noqa: E402

OUTS = ("body_acc", "susp_travel", "tyre_force_dyn")
#: the linear model's output for each metric of ACCEPTANCE["iso-comfort"]
_OUTPUT = {"body_acc_rms": "body_acc", "susp_travel_rms": "susp_travel", "tyre_load_rms_rel": "tyre_force_dyn"}
ISO = {_OUTPUT[lim.metric]: lim.bound for lim in ACCEPTANCE["iso-comfort"].limits}
(BUMP,) = ACCEPTANCE["bump"].limits
IPOPT = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": 3000}


def _peak(sys, road) -> float:
    return float(np.max(np.abs(control.forced_response(sys, T=road.t, U=road.velocity).outputs)))


def setup():
    params = named("upgraded")          # the mechanical car is the same in every parameter set
    G = IdealForceSuspension(params).linearize()
    Gp = PassiveSuspension(params).linearize()
    rows = [G.output_labels.index(o) for o in OUTS]
    road = scenario_road(BUMP.scenario)
    pas_iso = spectral_rms(Gp, road_class="C", speed=60 / 3.6)
    pas_peak = _peak(Gp[Gp.output_labels.index("body_acc"), :], road)
    return G, rows, road, pas_iso, pas_peak


def closed(G, rows, K):
    A, B, C, D = G.A, G.B, G.C[rows], G.D[rows]
    return control.ss(A - B[:, [0]] @ K, B[:, [1]], C - D[:, [0]] @ K, D[:, [1]], outputs=list(OUTS),
                      inputs=["road_velocity"])


def iso_ratios(cl, pas_iso):
    iso = spectral_rms(cl, road_class="C", speed=60 / 3.6)
    return {k: iso[k] / pas_iso[k] for k in OUTS}


def feasible(r):
    return all(r[k] <= ISO[k] + 1e-9 for k in OUTS)


def bryson_family(G, rows, road, pas_iso, pas_peak):
    outs = list(OUTS) + ["body_vel", "susp_vel"]
    r5 = [G.output_labels.index(o) for o in outs]
    A, B, C, D = G.A, G.B, G.C[r5], G.D[r5]
    best = None
    for lims in itertools.product([0.5, 1, 2, 4, np.inf], [0.01, 0.02, 0.04], [300, 1000, 3000, np.inf],
                                  [0.02, 0.05, 0.1, 0.2, np.inf], [0.05, 0.1, 0.2, 0.5, np.inf], [1e3, 3e3, 1e4]):
        w = np.diag(1.0 / np.array(lims[:5]) ** 2)
        Q, R, N = C.T @ w @ C, D[:, [0]].T @ w @ D[:, [0]] + 1.0 / lims[5] ** 2, C.T @ w @ D[:, [0]]
        try:
            K, _, _ = control.lqr(A, B[:, [0]], Q + 1e-12 * np.eye(4), R, N)
        except Exception:
            continue
        cl = closed(G, rows, K)
        r = iso_ratios(cl, pas_iso)
        if feasible(r):
            peak = _peak(cl[0, 0], road) / pas_peak
            if best is None or peak < best[0]:
                best = (peak, r, dict(zip(outs + ["force"], lims)), K)
    return best


def static_gain(G, rows, road, pas_iso, pas_peak, starts):
    A, B, C, D = G.A, G.B, G.C[rows], G.D[rows]
    n, dt = A.shape[0], 2e-3
    w = road.velocity[::2][:int(1.2 / dt)]
    K, s = ca.MX.sym("K", 1, n), ca.MX.sym("s")
    Acl, Ccl, E = A - B[:, [0]] @ K, C - D[:, [0]] @ K, B[:, [1]]
    Lm = ca.kron(ca.DM(np.eye(n)), Acl) + ca.kron(Acl, ca.DM(np.eye(n)))     # Lyapunov, vectorised
    X = ca.reshape(ca.solve(Lm, -ca.vec(ca.DM(E @ E.T))), n, n)
    var = ca.diag(ca.mtimes([Ccl, X, Ccl.T]))
    Xp = control.lyap(A, E @ E.T)
    v0 = np.diag(C @ Xp @ C.T)                     # the passive car is the ideal car with F = 0
    x, acc = ca.DM.zeros(n), []
    f = lambda x, u: ca.mtimes(Acl, x) + E * u    # noqa: E731
    for u in w:                                    # RK4 at 2 ms on the bump
        acc.append(ca.mtimes(Ccl[0, :], x))
        k1 = f(x, u); k2 = f(x + dt / 2 * k1, u); k3 = f(x + dt / 2 * k2, u); k4 = f(x + dt * k3, u)  # noqa: E702
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    acc = ca.vertcat(*acc)
    nb = len(w)
    g = ca.vertcat(var / v0, acc - s, acc + s)
    lbg = np.r_[0, 0, 0, -np.inf * np.ones(nb), np.zeros(nb)]
    ubg = np.r_[[ISO[k] ** 2 for k in OUTS], np.zeros(nb), np.inf * np.ones(nb)]
    S = ca.nlpsol("static", "ipopt", {"x": ca.vertcat(K.T, s), "f": s, "g": g}, IPOPT)
    best = None
    for K0 in starts:
        sol = S(x0=np.r_[np.ravel(K0), 5.0], lbg=lbg, ubg=ubg)
        Kf = np.asarray(sol["x"]).ravel()[:n][None, :]
        if not S.stats()["success"] or np.max(np.linalg.eigvals(A - B[:, [0]] @ Kf).real) >= 0:
            continue
        cl = closed(G, rows, Kf)
        r = iso_ratios(cl, pas_iso)
        peak = _peak(cl[0, 0], road) / pas_peak      # re-measured on the continuous closed loop
        if feasible({k: v - 1e-6 for k, v in r.items()}) and (best is None or peak < best[0]):
            best = (peak, r, Kf)
    return best


def lti_bound(G, road, pas_peak, *, dt=2e-3, memory=0.8, horizon=3.2):
    rows = [G.output_labels.index(o) for o in OUTS]
    Gd = control.c2d(G, dt, "zoh")
    A, B, C, D = Gd.A, Gd.B, Gd.C[rows], Gd.D[rows]
    M, L = int(round(horizon / dt)), int(round(memory / dt))

    def impulse(j):
        g, x = np.zeros((M, len(rows))), B[:, j].copy()
        g[0] = D[:, j]
        for k in range(1, M):
            g[k], x = C @ x, A @ x
        return g

    gF, gw = impulse(0), impulse(1)
    step = int(round(dt / road.dt))
    w = road.velocity[::step][:int(1.2 / dt)]
    h, s = ca.MX.sym("h", L - 1), ca.MX.sym("s")
    hh = ca.vertcat(0, h)                           # strictly causal: w is known one sample late
    c = {o: gw[:, i] + ca.mtimes(ca.DM(scipy.linalg.toeplitz(gF[:, i], np.zeros(L))), hh) for i, o in enumerate(OUTS)}
    n0 = {o: float(np.sum(gw[:, i] ** 2)) for i, o in enumerate(OUTS)}
    Wb = scipy.linalg.toeplitz(w, np.zeros(M))
    a = ca.mtimes(ca.DM(Wb), c["body_acc"])
    a0 = Wb @ gw[:, 0]
    nb = len(w)
    g = ca.vertcat(*[ca.sumsqr(c[o]) / n0[o] for o in OUTS], a - s, a + s)
    lbg = np.r_[0, 0, 0, -np.inf * np.ones(nb), np.zeros(nb)]
    ubg = np.r_[[ISO[o] ** 2 for o in OUTS], np.zeros(nb), np.inf * np.ones(nb)]
    S = ca.nlpsol("lti", "ipopt", {"x": ca.vertcat(h, s), "f": s, "g": g}, IPOPT)
    sol = S(x0=np.r_[np.zeros(L - 1), 10.0], lbg=lbg, ubg=ubg)
    x = np.asarray(sol["x"]).ravel()
    ev = ca.Function("ev", [h], [a] + [ca.sqrt(ca.sumsqr(c[o]) / n0[o]) for o in OUTS])(x[:-1])
    peak = float(np.max(np.abs(np.asarray(ev[0])))) / float(np.max(np.abs(a0)))
    return peak, {o: float(ev[i + 1]) for i, o in enumerate(OUTS)}, S.stats()["return_status"], \
        float(np.max(np.abs(a0))) / pas_peak


def main():
    t0 = time.time()
    G, rows, road, pas_iso, pas_peak = setup()
    fmt = lambda r: ", ".join(f"{k} x{v:.3f}" for k, v in r.items())   # noqa: E731
    print(f"ISO limits: {fmt(ISO)}; {BUMP.scenario} passive peak body acceleration {pas_peak:.3f} m/s^2; "
          f"target x{BUMP.bound:g}")
    b = bryson_family(G, rows, road, pas_iso, pas_peak)
    print(f"1. Bryson LQR family          : bump peak x{b[0]:.3f}  (ISO {fmt(b[1])})")
    static = static_gain(G, rows, road, pas_iso, pas_peak, starts=[b[3]])
    print(f"2. static full-state feedback : bump peak x{static[0]:.3f}  (ISO {fmt(static[1])}; local optimum)")
    peak, r, status, check = lti_bound(G, road, pas_peak)
    print(f"3. any causal LTI controller  : bump peak x{peak:.3f}  (ISO {fmt(r)}; ipopt {status}; "
          f"discrete passive peak / continuous {check:.4f})")
    print(f"done in {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
