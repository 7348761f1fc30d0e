"""Grey-box identification: the nonlinear model's parameters fitted to measured records, with honest uncertainty.

:func:`identify` fits the fields named in ``fit`` of a prior :class:`~hasctl.model.parameters.Parameters`
to one or more :class:`~hasctl.identification.record.Record` (a sine sweep, steps, a road: several
experiments at once share the parameters) by multiple shooting on the full nonlinear plant
(:mod:`hasctl.identification.shooting`).  Each parameter is fitted as ``ln(theta / theta_prior)`` within its
metadata's bounds; each record has its own initial state (the rig need not start at rest); each offset
signal has its own zero (``offsets``: by default every recorded deviation output, whose sensor zero a rig
never knows exactly).

**Uncertainty.**  At the optimum the weighted residuals' Jacobian in (initial states, parameters, offsets)
is built by propagating the intervals' sensitivities (:func:`~hasctl.identification.shooting.sensitivities`);
its Fisher information, with the initial states and offsets as nuisances (Schur complement), gives the
parameters' Gauss-Newton covariance ``s^2 F^-1`` with ``s^2`` the residuals' reduced chi-square (1 when the
noise levels are right and the model fits).  The 95 % interval is ``exp(s_hat +- 1.96 se)`` times the prior
value (the estimate is log-normal to first order, and the interval stays positive); ``stderr`` is its
first-order SI value ``theta se``.

**Identifiability.**  The information matrix scaled to unit diagonal is decomposed: an eigenvalue below
:data:`RANK_TOLERANCE` of the largest is a direction the records do not see (two parameters that enter only
as a product, e.g. ``valve_area_gradient`` and ``spool_stroke``); its parameters are reported not
identifiable, with the combination that *is* identified (from the unseen direction in log-parameters), their
``stderr`` infinite and no interval.  The other fields' intervals are then conditional on the unidentifiable
ones (held at their fitted values).  A
parameter whose interval spans more than a factor :data:`PRACTICAL_SPAN` is reported as poorly determined;
pairs correlated beyond :data:`CORRELATION_WARNING` are named.

**Noise.**  ``noise`` (signal -> standard deviation, SI) sets the weights; without it each signal's noise is
first estimated from its second differences (white noise on a signal sampled well above its bandwidth) and,
after a first fit, from the fit's residuals, and the fit is repeated with those weights.

Examples
--------
>>> import dataclasses, numpy as np, hasctl
>>> from hasctl.identification import experiments
>>> prior = hasctl.parameters.upgraded()
>>> true = dataclasses.replace(prior, damping=1.2 * prior.damping)
>>> rec = experiments.synthesize(true, experiments.multisine(duration=0.5, amplitude=0.2, seed=1), seed=1)
>>> fit = identify(rec, prior, ["damping"], noise=experiments.SENSOR_NOISE)
>>> lo, hi = fit.ci95["damping"]
>>> bool(lo < true.damping < hi), fit.identifiable["damping"]
(True, True)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..model.hydraulic import HydraulicSuspension
from ..model.parameters import Parameters, field_info
from ..model.parametric import THETA_NAMES, output_offsets, theta_of
from ..model.units import si_unit
from .record import DEVIATION as _DEVIATION, Record
from .shooting import MAX_FIT, Problem, selection, sensitivities, shooting_model, simulate, solve

__all__ = ["identify", "Identification", "RANK_TOLERANCE", "PRACTICAL_SPAN", "CORRELATION_WARNING", "FITTABLE"]

#: an eigenvalue of the unit-diagonal information below this fraction of the largest is not seen by the records
RANK_TOLERANCE = 1e-8
#: a 95 % interval wider than this factor (high over low) is "poorly determined"
PRACTICAL_SPAN = 4.0
#: pairs correlated beyond this are named in the warnings
CORRELATION_WARNING = 0.95
#: the fields a fit may estimate: the numeric fields of Parameters (SI, positive)
FITTABLE: tuple[str, ...] = THETA_NAMES


@dataclass(frozen=True)
class Identification:
    """What :func:`identify` found (module docstring: how the uncertainty is formed).

    Attributes
    ----------
    params : Parameters
        The fitted set (named ``name``): the prior with the fitted fields replaced.
    prior : Parameters
    fit : tuple of str
    estimate, stderr : dict
        Field -> SI value; ``stderr`` is ``inf`` for a field the records do not identify.
    ci95 : dict
        Field -> ``(low, high)`` SI, ``(nan, nan)`` for a field the records do not identify.
    correlation : ndarray (p, p)
        The estimates' correlation (nan where not identifiable).
    identifiable : dict
        Field -> bool: structurally seen by the records and within :data:`PRACTICAL_SPAN`.
    offsets : dict
        Offset signal -> its fitted sensor zero [SI] (model = measurement + offset).
    noise : dict
        Signal -> the standard deviation the final fit weighted it by [SI].
    noise_estimated : bool
    chi2 : float
        The residuals' reduced chi-square with those weights.
    residuals : tuple of dict
        Per record: signal -> measurement minus fitted model [SI], on the record's grid.
    fitted, prior_response : tuple of dict
        Per record: signal -> the fitted model's response (the shooting trajectory's outputs with the fitted
        sensor zeros; continuous when the fit converged) and the prior's (simulated from its rest state, no
        sensor zeros) to the record's inputs [SI].
    warnings : tuple of str
    status : str
        ipopt's return status; ``iterations`` its iterations (the last fit's), ``seconds`` all fits' time.
    """

    params: Parameters
    prior: Parameters
    fit: tuple[str, ...]
    estimate: dict
    stderr: dict
    ci95: dict
    correlation: np.ndarray
    identifiable: dict
    offsets: dict
    noise: dict
    noise_estimated: bool
    chi2: float
    residuals: tuple
    fitted: tuple
    prior_response: tuple
    records: tuple
    warnings: tuple[str, ...]
    status: str
    iterations: int
    seconds: float
    information_eigenvalues: np.ndarray = field(repr=False, default=None)

    @property
    def success(self) -> bool:
        """ipopt converged (``status`` Solve_Succeeded or Solved_To_Acceptable_Level)."""
        return self.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")

    def to_json(self) -> dict:
        """A JSON-able summary: ``fitted``, ``ci95`` (``[low, high]``, null where not identifiable),
        ``stderr``, ``correlation`` (``names``, ``matrix``), ``identifiable``, ``offsets``, ``noise``,
        ``warnings``, ``chi2``, ``status``, ``iterations``, ``params`` (the fitted set's name)."""
        def num(v):
            return None if v is None or not math.isfinite(v) else float(v)
        return {"params": self.params.name, "prior": self.prior.name,
                "fitted": {k: float(v) for k, v in self.estimate.items()},
                "ci95": {k: [num(lo), num(hi)] for k, (lo, hi) in self.ci95.items()},
                "stderr": {k: num(v) for k, v in self.stderr.items()},
                "prior_values": {k: float(getattr(self.prior, k)) for k in self.fit},
                "correlation": {"names": list(self.fit),
                                "matrix": [[num(v) for v in row] for row in np.asarray(self.correlation)]},
                "identifiable": dict(self.identifiable), "offsets": {k: float(v) for k, v in self.offsets.items()},
                "noise": {k: float(v) for k, v in self.noise.items()}, "noise_estimated": self.noise_estimated,
                "chi2": float(self.chi2), "warnings": list(self.warnings), "status": self.status,
                "iterations": self.iterations, "records": [r.name for r in self.records],
                "units": {k: field_info(k)["unit"] for k in self.fit}}


def _check_fit(fit, params: Parameters) -> tuple[str, ...]:
    if isinstance(fit, str):
        fit = [f for f in fit.split(",") if f.strip()]
    fit = tuple(f.strip() for f in fit)
    if not fit:
        raise ValueError("identify: fit names no parameter; give at least one field of Parameters")
    for f in fit:
        if f not in FITTABLE:
            raise ValueError(f"identify: {f!r} is not a numeric field of Parameters; allowed: {', '.join(FITTABLE)}")
        if not getattr(params, f) > 0:
            raise ValueError(f"identify: {f} is {getattr(params, f)!r} in the prior {params.name!r}; only a positive "
                             f"field can be fitted (as a ratio to its prior value)")
    if len(set(fit)) != len(fit):
        raise ValueError(f"identify: fit names a field twice: {', '.join(fit)}")
    if len(fit) > MAX_FIT:
        raise ValueError(f"identify: {len(fit)} fields; at most {MAX_FIT} are fitted at once")
    return fit


def _noise_from_differences(y: np.ndarray) -> float:
    """White noise's standard deviation from the second differences (robust: median absolute deviation)."""
    d2 = np.diff(y, 2)
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / math.sqrt(6.0))


def identify(data, params: Parameters, fit, *, noise: dict | None = None, offsets=None, name: str | None = None,
             start: dict | None = None, max_iter: int = 100, verbose: bool = False) -> Identification:
    """Fit the fields ``fit`` of ``params`` to the records ``data`` (module docstring).

    Parameters
    ----------
    data : Record or sequence of Record
        The experiments (:func:`~hasctl.identification.record.load_record`); each must carry the same
        measured signals at the same sample rate.
    params : Parameters
        The prior set: the fit's start, and every field not fitted.
    fit : sequence of str (or "a,b")
        Numeric fields of Parameters, at most :data:`MAX_FIT`.
    noise : dict, optional
        Measured signal -> noise standard deviation [SI]; estimated when not given.
    offsets : sequence of str, optional
        Measured signals whose zero is fitted; default every measured deviation output (travel,
        accelerations, velocities, forces).  ``()`` fits none.
    name : str, optional
        The fitted set's name (default ``"<prior>-fitted"``).
    start : dict, optional
        Field -> SI value to start the fit from (e.g. an earlier fit's ``estimate`` on similar records);
        default the prior's values.  The start moves where ipopt begins, not the optimum, nor the prior the
        fields are scaled by and that every unfitted field keeps.

    Raises
    ------
    ValueError
        An unknown or duplicated field, a field that is not positive, records of different rates or
        signals, a noise level that is not positive, an offset signal not measured.
    """
    records = (data,) if isinstance(data, Record) else tuple(data)
    if not records or not all(isinstance(r, Record) for r in records):
        raise ValueError("identify: data must be a Record or a sequence of Records (hasctl.identification.load_record)")
    fit = _check_fit(fit, params)
    measured = records[0].measured
    dt = records[0].dt
    for r in records[1:]:
        if r.measured != measured:
            raise ValueError(f"identify: record {r.name} measures {', '.join(r.measured)}, record {records[0].name} "
                             f"{', '.join(measured)}; every record must carry the same signals")
        if abs(r.dt - dt) > 1e-9 * dt:
            raise ValueError(f"identify: record {r.name} is sampled every {r.dt * 1e3:g} ms, record {records[0].name} "
                             f"every {dt * 1e3:g} ms; resample them to one rate")
    if isinstance(offsets, str):
        offsets = [o for o in offsets.split(",") if o.strip()]
    offsets = tuple(m for m in measured if _DEVIATION[m]) if offsets is None else tuple(o.strip() for o in offsets)
    for o in offsets:
        if o not in measured:
            raise ValueError(f"identify: offset signal {o!r} is not measured; measured: {', '.join(measured)}")
    if len(set(offsets)) != len(offsets):
        raise ValueError(f"identify: offsets names a signal twice: {', '.join(offsets)}")
    E = selection(fit)
    lower, upper = np.empty(len(fit)), np.empty(len(fit))
    for j, f in enumerate(fit):
        lo, hi, _ = field_info(f)["bounds"]
        v = getattr(params, f)
        lower[j] = max(math.log(lo / v) if lo > 0 else -math.inf, -math.log(100.0))
        upper[j] = min(math.log(hi / v) if math.isfinite(hi) else math.inf, math.log(100.0))
    P = np.zeros((len(measured), len(offsets)))
    for j, o in enumerate(offsets):
        P[measured.index(o), j] = 1.0
    if noise is not None:
        missing = [m for m in measured if m not in noise]
        if missing:
            raise ValueError(f"identify: noise gives no level for {', '.join(missing)}; give one per measured signal "
                             f"or none")
        for k, v in noise.items():
            if not (isinstance(v, (int, float)) and v > 0 and math.isfinite(v)):
                raise ValueError(f"identify: noise[{k!r}] = {v!r} must be a positive standard deviation [SI]")
        sigma = np.array([float(noise[m]) for m in measured])
        floor = sigma
    else:
        sigma = np.array([np.median([_noise_from_differences(r.signals[m]) for r in records]) for m in measured])
        floor = np.maximum(1e-6 * np.array([max(np.std(r.signals[m]) for r in records) for m in measured]), 1e-300)
        sigma = np.maximum(sigma, floor)
    plant = HydraulicSuspension(params)
    model = shooting_model(plant, dt=dt, nfit=len(fit))
    rows = np.array([plant.output_names.index(m) for m in measured])
    theta0 = theta_of(params)

    def problem(sig):
        return Problem(model=model, theta0=theta0, E=E, nfit=len(fit), lower=lower, upper=upper,
                       inputs=tuple(r.inputs for r in records), measured=tuple(r.outputs for r in records),
                       rows=rows, sigma=np.asarray(sig, float), offset_rows=P, dt=dt)

    prob = problem(sigma)
    z_ref = np.asarray(plant.reference.x, float) / model.scale
    prior_Z = simulate(prob, np.zeros(len(fit)), [z_ref] * len(records))
    s0 = np.zeros(len(fit))
    if start is not None:
        unknown = [k for k in start if k not in fit]
        if unknown:
            raise ValueError(f"identify: start gives {unknown[0]!r}, which is not fitted; fitted: {', '.join(fit)}")
        for j, f in enumerate(fit):
            v = float(start.get(f, getattr(params, f)))
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"identify: start[{f!r}] = {v!r} must be positive and finite")
            s0[j] = min(max(math.log(v / getattr(params, f)), lower[j]), upper[j])
    start_Z = prior_Z if start is None else simulate(prob, s0, [z_ref] * len(records))
    guess = [_with_measured_states(Z, r, plant, model.scale) for Z, r in zip(start_Z, records)]
    sol = solve(prob, guess, s0=s0, max_iter=max_iter, verbose=verbose)
    seconds = sol["seconds"]
    if noise is None:                                    # weights from the first fit's residuals, then refit
        _, res = sensitivities(prob, sol["s"], sol["b"], sol["Z"])
        resid = np.vstack(res) * sigma[None, :]
        sigma = np.maximum(np.sqrt(np.mean(resid ** 2, axis=0)), floor)
        prob = problem(sigma)
        sol = solve(prob, sol["Z"], s0=sol["s"], max_iter=max_iter, verbose=verbose)
        seconds += sol["seconds"]
    return _result(prob, sol, records, params, fit, measured, offsets, sigma, noise is None, prior_Z, name, seconds)


def _with_measured_states(Z, record: Record, plant, scale) -> np.ndarray:
    """The prior's trajectory with every state that a record measures directly set to the measurement."""
    Z = Z.copy()
    ref = np.asarray(plant._s_ref, float)
    for out, key, dev in plant._outputs:
        if out in record.measured and key in plant.state_names:
            i = plant.state_names.index(key)
            level = ref[plant.signal_names.index(key)] if dev else 0.0
            Z[:, i] = (record.signals[out] + level) / scale[i]
    return Z


def _result(prob, sol, records, params, fit, measured, offsets, sigma, estimated, prior_Z, name, seconds):
    n, p, nb, nrec = prob.model.n, len(fit), prob.nb, len(records)
    J, res = sensitivities(prob, sol["s"], sol["b"], sol["Z"])
    r_all = np.vstack(res).ravel()
    dof = max(1, r_all.size - (n * nrec + p + nb))
    chi2 = float(r_all @ r_all / dof)
    F = J.T @ J
    idx_s = np.arange(n * nrec, n * nrec + p)
    idx_nu = np.setdiff1d(np.arange(F.shape[0]), idx_s)
    Fss = F[np.ix_(idx_s, idx_s)]
    Fsn = F[np.ix_(idx_s, idx_nu)]
    Fnn = F[np.ix_(idx_nu, idx_nu)]
    Fred = Fss - Fsn @ np.linalg.pinv(Fnn, rcond=1e-13, hermitian=True) @ Fsn.T
    Fred = 0.5 * (Fred + Fred.T)
    d = np.sqrt(np.maximum(np.diag(Fred), 1e-300))
    Fn = Fred / np.outer(d, d)
    lam, V = np.linalg.eigh(Fn)
    warnings = []
    blind = np.zeros(p, bool)
    for k in np.nonzero(lam < RANK_TOLERANCE * lam.max())[0]:
        v = V[:, k] / d                           # the unseen direction in log-parameters
        v = v / np.linalg.norm(v)
        involved = np.nonzero(np.abs(v) > 0.05 * np.abs(v).max())[0]
        blind[involved] = True
        warnings.append(_blind_message([fit[i] for i in involved], v[involved]))
    if nb:                                        # the sensor zeros, with the initial states as nuisances
        ib, iz = np.arange(n * nrec + p, n * nrec + p + nb), np.arange(n * nrec)
        Fb = F[np.ix_(ib, ib)] - F[np.ix_(ib, iz)] @ np.linalg.pinv(F[np.ix_(iz, iz)], rcond=1e-13,
                                                                  hermitian=True) @ F[np.ix_(iz, ib)]
        for j in np.nonzero(np.diag(Fb) < 1e-8 * np.diag(F[np.ix_(ib, ib)]))[0]:
            warnings.append(f"the zero of {offsets[j]} is not seen apart from the initial state in these records; "
                            f"its fitted offset is arbitrary (record a signal that fixes the rest state, or give "
                            f"offsets without it)")
    zero_info = np.diag(Fred) <= 1e-12 * max(np.diag(Fss).max(), 1e-300)
    for i in np.nonzero(zero_info & ~blind)[0]:
        blind[i] = True
        warnings.append(f"{fit[i]} is not identifiable from these records: the recorded outputs do not depend on it")
    s_hat = np.asarray(sol["s"], float)
    est = {f: float(getattr(params, f) * math.exp(s_hat[j])) for j, f in enumerate(fit)}
    stderr, ci95, ident = {}, {}, {}
    corr = np.full((p, p), np.nan)
    ok = ~blind
    if ok.any():
        C = chi2 * np.linalg.inv(Fred[np.ix_(ok, ok)])
        se = np.sqrt(np.diag(C))
        corr[np.ix_(ok, ok)] = C / np.outer(se, se)
        se_all = np.full(p, np.inf)
        se_all[ok] = se
    else:
        se_all = np.full(p, np.inf)
    for j, f in enumerate(fit):
        if blind[j]:
            stderr[f], ci95[f], ident[f] = math.inf, (math.nan, math.nan), False
            continue
        lo, hi = est[f] * math.exp(-1.96 * se_all[j]), est[f] * math.exp(1.96 * se_all[j])
        stderr[f], ci95[f] = est[f] * se_all[j], (lo, hi)
        ident[f] = hi / lo <= PRACTICAL_SPAN
        if not ident[f]:
            warnings.append(f"{f} is poorly determined by these records: its 95 % interval spans a factor "
                            f"{hi / lo:.3g} ({lo:.4g} to {hi:.4g} {field_info(f)['unit']}); excite it more or fix it")
        if s_hat[j] <= prob.lower[j] + 1e-6 or s_hat[j] >= prob.upper[j] - 1e-6:
            warnings.append(f"{f} ends on its bound ({est[f]:.4g} {field_info(f)['unit']}): the interval is not valid "
                            f"there")
    for i in range(p):
        for j in range(i + 1, p):
            if ok[i] and ok[j] and abs(corr[i, j]) > CORRELATION_WARNING:
                warnings.append(f"{fit[i]} and {fit[j]} are strongly correlated in these records (r = "
                                f"{corr[i, j]:+.3f}): their sum or ratio is better known than either")
    if not sol["success"]:
        warnings.insert(0, f"the fit did not converge (ipopt: {sol['status']}); its figures are not an optimum")
    bare = [m for m in measured if _DEVIATION[m] and m not in offsets]
    if bare:
        warnings.append(f"{', '.join(bare)} compared about the prior's rest state with no fitted zero: a fitted field "
                        f"that moves the static equilibrium (masses, spring) is pulled towards the prior's")
    if estimated:
        warnings.append("noise levels estimated from the fit's residuals: " + ", ".join(
            f"{m} {s:.3g} {si_unit(m)}" for m, s in zip(measured, sigma)))
    for r in records:
        warnings.extend(f"record {r.name}: {note}" for note in r.notes)
    fitted_params = dataclasses.replace(params, name=name or f"{params.name}-fitted", **est)
    # offsets: model = measurement + offset; residual = measurement - (fitted model with its offsets)
    off = {o: float(-sol["b"][j] * sigma[measured.index(o)]) for j, o in enumerate(offsets)}
    residuals, fitted, prior_resp = [], [], []
    for r, Zp, rr in zip(records, prior_Z, res):
        residuals.append({m: -rr[:, j] * sigma[j] for j, m in enumerate(measured)})
        fitted.append({m: r.signals[m] - residuals[-1][m] for m in measured})
        yp = _outputs(prob, Zp, r, np.zeros(p))
        prior_resp.append({m: yp[:, j] for j, m in enumerate(measured)})
    return Identification(params=fitted_params, prior=params, fit=fit, estimate=est, stderr=stderr, ci95=ci95,
                          correlation=corr, identifiable=ident, offsets=off,
                          noise={m: float(s) for m, s in zip(measured, sigma)}, noise_estimated=estimated, chi2=chi2,
                          residuals=tuple(residuals), fitted=tuple(fitted), prior_response=tuple(prior_resp),
                          records=tuple(records), warnings=tuple(warnings), status=sol["status"],
                          iterations=sol["iterations"], seconds=seconds, information_eigenvalues=lam)


def _outputs(prob, Z, record, s) -> np.ndarray:
    """The model's measured outputs (deviation outputs about the prior's reference) along ``Z``."""
    y = np.asarray(prob.model.observe.map(len(Z))(Z.T, record.inputs.T, prob.pad(s), prob.theta0, prob.E)[0])
    return y[prob.rows].T - output_offsets(prob.model.plant)[prob.rows][None, :]


def _blind_message(names, v) -> str:
    if len(names) == 1:
        return (f"{names[0]} is not identifiable from these records: the recorded outputs do not depend on it; "
                f"fix it or record a signal that does")
    # v is the unseen direction in log-parameters; what the records see is orthogonal to it
    if len(names) == 2:
        w = np.array([-v[1], v[0]])
        w = w / w[0]
        combo = f"{names[0]} x {names[1]}^{w[1]:.2f}"
        kind = " (they enter the model as a product)" if abs(w[1] - 1.0) < 0.05 else (
            " (they enter the model as a ratio)" if abs(w[1] + 1.0) < 0.05 else "")
        return (f"{names[0]} and {names[1]} are not identifiable from these records: only {combo} is{kind}; "
                f"fix one of them")
    return (f"{', '.join(names)} are not identifiable from these records together: a combination of them leaves "
            f"every recorded output unchanged; fix some of them")
