"""Grey-box identification: records in, fitted parameters with honest intervals out.

The synthetic rig: the upgraded car with its valve x0.8, its piston leakage x1.5 (clearance x1.5^(1/3)), its
bulk modulus x0.7 and its damping x1.2 (:data:`hasctl.identification.study.DEMO_TRUTH`), driven by a multisine
on the valve, recorded by the CVODES reference integrator (not the fit's own discretisation) with the LQG's
sensor noise (:data:`hasctl.synthesis.kalman.SENSORS`).
"""

import dataclasses
import json

import numpy as np
import pytest

import hasctl
from hasctl.cli import main
from hasctl.identification import experiments, identify, load_record, record_from_arrays, write_record
from hasctl.identification.study import DEMO_FIT, design_check, rig

PRIOR = hasctl.parameters.upgraded()
TRUE = rig(PRIOR)
NOISE = experiments.SENSOR_NOISE
#: a rig whose valve and damper only differ from the prior (for fits of those two)
TRUE2 = dataclasses.replace(PRIOR, name="rig2", valve_area_gradient=0.8 * PRIOR.valve_area_gradient,
                            damping=1.2 * PRIOR.damping)


@pytest.fixture(scope="module")
def multisine():
    return experiments.multisine(duration=1.0, amplitude=0.2, seed=0)


@pytest.fixture(scope="module")
def record(multisine):
    return experiments.synthesize(TRUE, multisine, seed=11)


@pytest.fixture(scope="module")
def record2(multisine):
    return experiments.synthesize(TRUE2, multisine, seed=12)


@pytest.fixture(scope="module")
def fit4(record):
    return identify(record, PRIOR, DEMO_FIT, noise=NOISE)


# --- records ----------------------------------------------------------------------------------------------------

def test_record_units_are_converted_and_the_missing_road_is_zero(tmp_path):
    t = np.arange(50) * 1e-3
    path = tmp_path / "rig.csv"
    path.write_text("time [ms],valve_command [%],p_a [bar],susp_travel [mm],body_acc [g]\n" +
                    "".join(f"{1e3 * ti:g},{10.0},{55.0},{2.0},{0.5}\n" for ti in t))
    rec = load_record(path)
    assert rec.dt == pytest.approx(1e-3)
    assert rec.signals["valve_command"][0] == pytest.approx(0.1)
    assert rec.signals["p_a"][0] == pytest.approx(5.5e6)
    assert rec.signals["susp_travel"][0] == pytest.approx(2e-3)
    assert rec.signals["body_acc"][0] == pytest.approx(0.5 * 9.80665)
    assert np.all(rec.signals["road_velocity"] == 0.0) and "road_velocity not recorded" in rec.notes[0]
    assert rec.measured == ("body_acc", "susp_travel", "p_a")


def test_record_round_trips_through_csv_and_npz(tmp_path, record):
    for suffix in (".csv", ".npz"):
        path = tmp_path / f"r{suffix}"
        write_record(path, record.t, {k: record.signals[k] for k in ("valve_command", *record.measured)},
                     units={"p_a": "MPa", "susp_travel": "mm"})
        back = load_record(path)
        assert back.measured == record.measured
        for k in record.measured:
            assert np.allclose(back.signals[k], record.signals[k], rtol=1e-9, atol=1e-12 * np.abs(record.signals[k]).max())


BAD_RECORDS = {
    "no unit": ("time [s],valve_command,p_a [Pa]", "has no unit"),
    "unknown signal": ("time [s],valve_command [-],pressure [Pa]", "is not a signal of the plant"),
    "wrong unit kind": ("time [s],valve_command [-],p_a [mm]", "is not a unit of Pa"),
    "unknown unit": ("time [s],valve_command [-],p_a [atm]", "is not a unit of Pa"),
    "no command": ("time [s],p_a [Pa]", "no valve_command"),
    "no time": ("t [s],valve_command [-],p_a [Pa]", "no .time \\[s\\]. column"),
    "duplicate": ("time [s],valve_command [-],p_a [Pa],p_a [bar]", "appears twice"),
}


@pytest.mark.parametrize("case", sorted(BAD_RECORDS))
def test_bad_headers_are_one_line_errors(tmp_path, case):
    header, msg = BAD_RECORDS[case]
    ncol = header.count(",") + 1
    path = tmp_path / "bad.csv"
    path.write_text(header + "\n" + "".join(",".join([f"{1e-3 * k:g}"] + ["0"] * (ncol - 1)) + "\n" for k in range(20)))
    with pytest.raises(ValueError, match=msg) as exc:
        load_record(path)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("case, msg", [("nan", "NaN"), ("backwards", "not strictly increasing"),
                                       ("uneven", "resample to a uniform rate"), ("text", "is not a number"),
                                       ("overdriven", "within \\[-1, 1\\]")])
def test_bad_data_are_one_line_errors(tmp_path, case, msg):
    t = np.arange(30) * 1e-3
    p = np.full(30, 5e6)
    u = np.zeros(30)
    cells = None
    if case == "nan":
        p[7] = np.nan
    elif case == "backwards":
        t[10] = t[8]
    elif case == "uneven":
        t = t * (1 + 0.2 * (np.arange(30) > 15))
    elif case == "text":
        cells = "oops"
    elif case == "overdriven":
        u[3] = 1.5
    lines = [f"{a:.10g},{c:.10g},{b:.10g}" for a, b, c in zip(t, p, u)]
    if cells:
        lines[4] = f"0.004,0,{cells}"
    path = tmp_path / "bad.csv"
    path.write_text("time [s],valve_command [-],p_a [Pa]\n" + "\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=msg) as exc:
        load_record(path)
    assert "\n" not in str(exc.value)


# --- the fit ----------------------------------------------------------------------------------------------------

def test_fit_recovers_the_rig_within_its_intervals(fit4):
    assert fit4.success and 0.8 < fit4.chi2 < 1.2
    for f in DEMO_FIT:
        lo, hi = fit4.ci95[f]
        assert lo < getattr(TRUE, f) < hi, (f, lo, getattr(TRUE, f), hi)
        assert fit4.identifiable[f] and hi / lo < 1.5
        # not the prior: every field moved by at least 4 standard errors from where the fit started
        assert abs(fit4.estimate[f] - getattr(PRIOR, f)) > 4 * fit4.stderr[f]
    assert fit4.params.name == "upgraded-fitted"
    assert fit4.params.damping == fit4.estimate["damping"]
    # the valve and the leakage both set how fast the piston follows the command: their errors go together
    assert fit4.correlation[0, 1] > 0.5


def test_fitted_responses_match_the_measurements_to_the_noise(fit4, record):
    for s in record.measured:
        resid = fit4.residuals[0][s]
        assert np.std(resid) == pytest.approx(NOISE[s], rel=0.1), s
        # the prior misses the recording by far more than the noise (the travel 20x, the acceleration 4x)
        if s in ("body_acc", "susp_travel"):
            assert np.std(record.signals[s] - fit4.prior_response[0][s]) > 3 * NOISE[s]


def test_a_product_of_parameters_is_reported_not_identifiable(record2):
    """The valve's orifice area is its gradient times its stroke: only the product enters the model."""
    r = identify(record2, PRIOR, ["valve_area_gradient", "spool_stroke", "damping"], noise=NOISE)
    assert not r.identifiable["valve_area_gradient"] and not r.identifiable["spool_stroke"]
    assert all(np.isnan(v) for v in r.ci95["spool_stroke"]) and r.stderr["valve_area_gradient"] == np.inf
    msg = [w for w in r.warnings if "not identifiable" in w]
    assert len(msg) == 1 and "valve_area_gradient" in msg[0] and "spool_stroke" in msg[0] and "product" in msg[0]
    # what the records do see, the full-stroke orifice area, is recovered
    area = r.estimate["valve_area_gradient"] * r.estimate["spool_stroke"]
    assert area == pytest.approx(TRUE2.valve_area_gradient * TRUE2.spool_stroke, rel=0.01)
    assert r.identifiable["damping"] and r.ci95["damping"][0] < TRUE2.damping < r.ci95["damping"][1]
    obj = r.to_json()
    assert obj["ci95"]["spool_stroke"] == [None, None] and obj["identifiable"]["spool_stroke"] is False
    json.dumps(obj, allow_nan=False)


def test_the_identified_combination_has_the_model_s_exponents(record2):
    """The piston leaks as clearance^3 / length: only that combination is seen, neither a product nor a ratio."""
    r = identify(record2, PRIOR, ["piston_clearance", "piston_length"], noise=NOISE)
    msg = [w for w in r.warnings if "not identifiable" in w]
    assert len(msg) == 1 and "piston_clearance x piston_length^-0.33" in msg[0], msg
    assert "product" not in msg[0] and "ratio" not in msg[0]


def test_sensor_zeros_are_fitted_apart_from_the_parameters(record2):
    shifted = record_from_arrays(record2.t, {**record2.signals, "susp_travel": record2.signals["susp_travel"] + 1e-3,
                                             "body_acc": record2.signals["body_acc"] + 0.3}, name="shifted")
    fits = [identify(rec, PRIOR, ["valve_area_gradient", "damping"], noise=NOISE) for rec in (record2, shifted)]
    # model = measurement + offset: a sensor reading 1 mm high needs an offset 1 mm lower
    assert fits[1].offsets["susp_travel"] - fits[0].offsets["susp_travel"] == pytest.approx(-1e-3, abs=2e-5)
    assert fits[1].offsets["body_acc"] - fits[0].offsets["body_acc"] == pytest.approx(-0.3, abs=0.01)
    for f in ("valve_area_gradient", "damping"):
        assert fits[1].estimate[f] == pytest.approx(fits[0].estimate[f], rel=0.1 * fits[0].stderr[f] / fits[0].estimate[f])
    without = identify(shifted, PRIOR, ["valve_area_gradient", "damping"], noise=NOISE, offsets="")
    assert any("no fitted zero" in w for w in without.warnings) and without.chi2 > 1.5
    with pytest.raises(ValueError, match="twice"):
        identify(record2, PRIOR, ["damping"], noise=NOISE, offsets="susp_travel,susp_travel")


def test_noise_levels_are_estimated_when_not_given(record2):
    r = identify(record2, PRIOR, ["valve_area_gradient", "damping"])
    assert r.noise_estimated
    for f in ("valve_area_gradient", "damping"):
        assert r.ci95[f][0] < getattr(TRUE2, f) < r.ci95[f][1]
    for s in record2.measured:
        assert r.noise[s] == pytest.approx(NOISE[s], rel=0.15), s
    assert any("noise levels estimated" in w for w in r.warnings)


def test_several_experiments_fit_together(multisine):
    steps = experiments.steps(amplitude=0.1, hold=0.1, repeats=2)
    recs = [experiments.synthesize(TRUE2, multisine, seed=3, name="ms"),
            experiments.synthesize(TRUE2, steps, seed=4, name="steps")]
    r = identify(recs, PRIOR, ["valve_area_gradient", "damping"], noise=NOISE)
    for f in ("valve_area_gradient", "damping"):
        assert r.ci95[f][0] < getattr(TRUE2, f) < r.ci95[f][1]
    assert [x.name for x in r.records] == ["ms", "steps"] and len(r.residuals) == 2
    slow = record_from_arrays(recs[0].t[::2], {k: v[::2] for k, v in recs[0].signals.items()}, name="slow")
    with pytest.raises(ValueError, match="resample them to one rate"):
        identify([recs[0], slow], PRIOR, ["damping"], noise=NOISE)


@pytest.mark.parametrize("fit, msg", [(["bogus"], "not a numeric field"), ([], "names no parameter"),
                                      (["damping", "damping"], "twice"),
                                      (["anti_roll"], "not a numeric field")])
def test_bad_fit_requests_are_errors(record, fit, msg):
    with pytest.raises(ValueError, match=msg):
        identify(record, PRIOR, fit, noise=NOISE)


@pytest.mark.slow
def test_intervals_cover_the_truth_in_17_of_20_seeds(multisine):
    covered = {f: 0 for f in DEMO_FIT}
    est, corr = [], []
    start = None                       # each fit after the first starts from the one before (not the optimum)
    for seed in range(20):
        r = identify(experiments.synthesize(TRUE, multisine, seed=100 + seed), PRIOR, DEMO_FIT, noise=NOISE,
                     start=start)
        start = r.estimate
        assert r.success
        for f in DEMO_FIT:
            covered[f] += r.ci95[f][0] <= getattr(TRUE, f) <= r.ci95[f][1]
        est.append([np.log(r.estimate[f]) for f in DEMO_FIT])
        corr.append(r.correlation)
    assert all(v >= 17 for v in covered.values()), covered
    # the reported correlation of the valve's and the leakage's errors is the one the seeds show
    sample = np.corrcoef(np.array(est).T)[0, 1]
    assert sample == pytest.approx(np.mean([c[0, 1] for c in corr]), abs=0.3)


@pytest.mark.slow
def test_a_design_on_the_fitted_set_rides_as_the_true_sets(fit4):
    chk = design_check(PRIOR, fit4.params, TRUE)
    fitted = chk["deviation"][f"fitted ({fit4.params.name})"]
    prior = chk["deviation"][f"prior ({PRIOR.name})"]
    assert fitted < 0.02 and prior > 2 * fitted, chk["ratios"]


# --- experiments ------------------------------------------------------------------------------------------------

def test_excitations_stay_within_the_stroke_and_rank_what_they_identify(multisine):
    assert np.max(np.abs(multisine.command)) == pytest.approx(0.2)
    peaks = experiments.check(PRIOR, multisine)
    assert 0 < peaks["travel_peak"] < 0.5 * hasctl.HydraulicSuspension(PRIOR).travel_to_stop
    with pytest.raises(ValueError, match="lower the amplitude"):
        experiments.check(PRIOR, experiments.multisine(duration=2.0, amplitude=1.0, f_low=0.05, f_high=1.0))
    ranks = experiments.sensitivity(PRIOR, multisine, ["damping", "valve_area_gradient", "oil_bulk_modulus"])
    assert [r["field"] for r in ranks] == ["valve_area_gradient", "damping", "oil_bulk_modulus"]
    assert all(r["collinearity"] < 15 and 0 < r["stderr_rel"] < 0.2 for r in ranks)
    # the valve's gradient and its stroke are one product: together they are collinear beyond any fit
    ranks = experiments.sensitivity(PRIOR, multisine, ["valve_area_gradient", "spool_stroke"])
    assert ranks[1]["collinearity"] > 1e3
    sweep = experiments.sine_sweep(duration=2.0, amplitude=0.1, f_low=1.0, f_high=40.0)
    assert np.max(np.abs(sweep.command)) == pytest.approx(0.1, rel=1e-3)
    late = sweep.command[sweep.t > 1.7]                 # 0.3 s near the end: about 35-40 Hz, 2 crossings a period
    crossings = np.count_nonzero(np.diff(np.sign(late[late != 0])))
    assert 18 <= crossings <= 26


# --- CLI --------------------------------------------------------------------------------------------------------

def test_cli_identify_json_and_files(tmp_path, record2, capsys):
    record, TRUE = record2, TRUE2
    data = tmp_path / "rig.csv"
    write_record(data, record.t, {k: record.signals[k] for k in ("valve_command", *record.measured)},
                 units={"p_a": "bar", "p_b": "bar", "susp_travel": "mm"})
    args = ["identify", "--data", str(data), "--fit", "valve_area_gradient,damping", "--params", "upgraded"]
    assert main([*args, "--json", *[f"--noise={k}={v}" for k, v in NOISE.items()]]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert set(obj["fitted"]) == {"valve_area_gradient", "damping"}
    lo, hi = obj["ci95"]["valve_area_gradient"]
    assert lo < TRUE.valve_area_gradient < hi and obj["fitted"]["valve_area_gradient"] == pytest.approx(
        TRUE.valve_area_gradient, rel=0.01)
    assert {"stderr", "correlation", "warnings"} <= set(obj)
    out = tmp_path / "fit"
    assert main([*args, "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "95 % interval" in text and "wrote" in text
    assert {p.name for p in out.iterdir()} == {"identification.json", "params.json", "identification.html"}
    params = json.loads((out / "params.json").read_text())
    assert params["name"] == "upgraded-fitted" and params["damping"] == pytest.approx(
        json.loads((out / "identification.json").read_text())["fitted"]["damping"])
    page = (out / "identification.html").read_text()
    assert "Residual spectra" in page and 'href="index.html"' not in page      # no report beside it


def test_cli_identify_bad_input_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("time [s],valve_command [-],p_a [furlong]\n0,0,1\n")
    out = tmp_path / "never"
    for args, msg in ((["--data", str(bad), "--fit", "damping"], "is not a unit of Pa"),
                      (["--data", str(tmp_path / "none.csv"), "--fit", "damping"], "no such file"),
                      (["--data", str(bad), "--fit", "damping", "--noise", "p_a=-1"], "positive")):
        assert main(["identify", *args, "--out", str(out)]) == 2
        o, err = capsys.readouterr()
        assert msg in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err and o == ""
        assert not any(out.iterdir()) if out.exists() else True


def test_cli_experiment_writes_a_playable_file(tmp_path, capsys):
    path = tmp_path / "ms.csv"
    assert main(["experiment", "--kind", "multisine", "--duration", "1", "--fit", "valve_area_gradient,damping",
                 "--out", str(path), "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert [r["field"] for r in obj["sensitivity"]] == ["valve_area_gradient", "damping"]
    head = path.read_text().splitlines()[0]
    assert head == "time [s],valve_command [-]"
    assert main(["experiment", "--kind", "steps", "--amplitude", "1.5", "--fit", "damping"]) == 2
    assert "amplitude" in capsys.readouterr().err

