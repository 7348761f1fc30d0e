"""Fixed-step stiff integration of a plant over one control interval, as a CasADi Function.

The closed loop holds the inputs over each control interval (zero-order hold), so one interval is
an autonomous stiff ODE.  :func:`rosenbrock_step` integrates it with ``substeps`` steps of the
L-stable two-stage Rosenbrock method ROS2 (Verwer, Spee, Blom & Hundsdorfer, SIAM J. Sci. Comput.
20(4), 1999), ``gamma = 1 + 1/sqrt(2)``::

    (I - gamma h J) k1 = f(z)
    (I - gamma h J) k2 = f(z + h k1) - 2 k1
    z+ = z + h (3/2 k1 + 1/2 k2)

with the exact Jacobian J from CasADi.  It is linearly implicit (no Newton iterations), second
order, and its cost is fixed, so the loop compiles to straight-line C.  ROS2 keeps order two for any
J (a W-method), so the substeps of one control interval can share one Jacobian and one factorisation
(``jacobian_every``), a symbolic sparse LU of ``I - gamma h J`` (:func:`sparse_lu_solver`).  States are scaled (divided by the plant's ``state_scale``).
The stiff supply node (-1.2e4 1/s) and the 610 Hz line modes are damped, not resolved, at a 0.125 ms
substep; the metrics stay within 0.5 % of a CVODES run at rtol 1e-10 (``tests/test_simulate.py``).

:func:`cvodes_step` is the reference: CVODES (BDF, variable step) over one interval at a tight
tolerance.
"""

from __future__ import annotations

import math

import casadi as ca

from ..model.plant import Plant

__all__ = ["GAMMA", "rosenbrock_step", "rosenbrock_step_parametric", "cvodes_step", "sparse_lu_solver", "ros2"]

GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


def rosenbrock_step(plant: Plant, *, dt: float, substeps: int = 4, jacobian_every: int = 1) -> ca.Function:
    """``Phi(z, u) -> z+``: ``substeps`` ROS2 steps over ``dt`` with the input ``u`` held (scaled z).

    ``jacobian_every``: substeps that share one Jacobian and factorisation (ROS2 is a W-method,
    second order for any J; reuse trades accuracy for speed).
    """
    _check(dt, substeps)
    n, m = len(plant.state_names), len(plant.input_names)
    scale = ca.DM(plant.state_scale)
    z, u = ca.SX.sym("z", n), ca.SX.sym("u", m)
    zk = ros2(lambda zz: plant.rhs(scale * zz, u) / scale, z, [u], dt=dt, substeps=substeps,
               jacobian_every=jacobian_every)
    return ca.Function("plant_step", [z, u], [zk], ["z", "u"], ["z_next"])


def rosenbrock_step_parametric(plant: Plant, *, dt: float, substeps: int = 4, jacobian_every: int = 1) -> ca.Function:
    """``Phi(z, u, p) -> z+`` as :func:`rosenbrock_step` with the car as a run-time input: ``p`` is the
    car's run-time vector (:func:`hasctl.model.parametric.theta_of`: its parameters and the fail-safe
    valve's state) followed by the state scales, so one
    compiled step serves every car of the same model (:func:`hasctl.model.parametric.model_key`)."""
    from ..model.parametric import SAFE_INDEX, parametric_model

    _check(dt, substeps)
    n, m = len(plant.state_names), len(plant.input_names)
    rhs = parametric_model(plant).rhs
    nt = SAFE_INDEX + 1
    z, u, p = ca.SX.sym("z", n), ca.SX.sym("u", m), ca.SX.sym("p", nt + n)
    theta, scale = p[:nt], p[nt:]
    zk = ros2(lambda zz: rhs(scale * zz, u, theta) / scale, z, [u, p], dt=dt, substeps=substeps,
               jacobian_every=jacobian_every)
    return ca.Function("plant_step_p", [z, u, p], [zk], ["z", "u", "p"], ["z_next"])


def _check(dt, substeps):
    if not (isinstance(substeps, int) and substeps >= 1):
        raise ValueError(f"substeps: {substeps!r} must be a positive integer")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: {dt!r} s must be positive and finite")


def ros2(f, z, held, *, dt, substeps, jacobian_every):
    """``substeps`` ROS2 steps of ``z' = f(z)`` from the symbol ``z``, the symbols ``held`` constant
    (module docstring)."""
    n = z.shape[0]
    J = ca.Function("J", [z, *held], [ca.jacobian(f(z), z)])
    jac = lambda zz: J(zz, *held)     # noqa: E731
    h = dt / substeps
    zk = z
    eye = ca.DM.eye(n)
    for i in range(substeps):
        if i % jacobian_every == 0:
            solve = sparse_lu_solver(eye - GAMMA * h * jac(zk))
        k1 = solve(f(zk))
        k2 = solve(f(zk + h * k1) - 2.0 * k1)
        zk = zk + h * (1.5 * k1 + 0.5 * k2)
    return zk


def sparse_lu_solver(M):
    """``b -> M^-1 b`` for a square SX matrix ``M`` by symbolic Gaussian elimination on its sparsity.

    The step matrix ``I - gamma h J`` is sparse: the full vehicle's (52 states) has about 290 structural non-zeros
    of 2700, where CasADi's dense symbolic inverse or QR costs some 10^5 operations per factorisation and this
    about 4 x 10^3; the quarter car's step (12 states) takes half the operations of the dense inverse.
    The elimination order is a greedy minimum-degree order of the symmetrised pattern; there is no pivoting,
    which suits ``I - gamma h J`` (dominated by its unit diagonal for the non-stiff states, by the stiff
    states' own negative diagonal entries for the stiff ones); ``tests/test_vehicle.py`` holds it to a dense
    solve at random states.

    Examples
    --------
    >>> import casadi as ca, numpy as np
    >>> M = ca.DM([[4.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 2.0, 5.0]])
    >>> x = sparse_lu_solver(ca.SX(M))(ca.SX(ca.DM([1.0, 2.0, 3.0])))
    >>> bool(np.allclose(np.asarray(ca.evalf(x)).ravel(), np.linalg.solve(np.asarray(M), [1.0, 2.0, 3.0])))
    True
    """
    n = M.shape[0]
    rows, cols = M.sparsity().get_triplet()
    A = {i: {} for i in range(n)}
    for k, (r, c) in enumerate(zip(rows, cols)):
        A[r][c] = M.nz[k]
    adj = {i: set(A[i]) for i in range(n)}
    for i in range(n):
        for j in list(adj[i]):
            adj[j].add(i)
    order, left = [], set(range(n))
    while left:                                   # greedy minimum degree
        k = min(left, key=lambda i: (len(adj[i] & left), i))
        nb = adj[k] & left
        for i in nb:
            adj[i] |= nb
        order.append(k)
        left.remove(k)
    done, lower, upper, inv_pivot = set(), {}, {}, {}
    for k in order:
        if k not in A[k]:
            raise ValueError(f"sparse_lu_solver: structurally zero pivot at row {k}")
        inv_pivot[k] = 1.0 / A[k][k]
        upper[k] = {j: e for j, e in A[k].items() if j not in done and j != k}
        for i in range(n):
            if i in done or i == k or k not in A[i]:
                continue
            m = A[i].pop(k) * inv_pivot[k]
            lower.setdefault(i, {})[k] = m
            for j, e in upper[k].items():
                A[i][j] = A[i][j] - m * e if j in A[i] else -m * e
        done.add(k)

    def solve(b):
        y = {}
        for k in order:
            acc = b[k]
            for j, m in lower.get(k, {}).items():
                acc = acc - m * y[j]
            y[k] = acc
        x = {}
        for k in reversed(order):
            acc = y[k]
            for j, e in upper[k].items():
                acc = acc - e * x[j]
            x[k] = acc * inv_pivot[k]
        return ca.vertcat(*[x[i] for i in range(n)])

    return solve


def cvodes_step(plant: Plant, *, dt: float, rtol: float = 1e-10, atol: float = 1e-12) -> ca.Function:
    """``Phi(z, u) -> z+`` by CVODES at a tight tolerance (the accuracy reference; scaled z)."""
    n, m = len(plant.state_names), len(plant.input_names)
    scale = ca.DM(plant.state_scale)
    z, u = ca.SX.sym("z", n), ca.SX.sym("u", m)
    F = ca.integrator("reference_step", "cvodes", {"x": z, "p": u, "ode": plant.rhs(scale * z, u) / scale},
                      0.0, dt, {"abstol": atol, "reltol": rtol, "max_num_steps": 200000})
    zs, us = ca.MX.sym("z", n), ca.MX.sym("u", m)
    return ca.Function("plant_step", [zs, us], [F(x0=zs, p=us)["xf"]], ["z", "u"], ["z_next"])

