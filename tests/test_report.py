"""The HTML report: pages, self-contained, figures with labels (Bode magnitude and phase, crossover,
legends outside the axes), tables with units (design data, operating point, parameters with their own
sources), captions that say what a curve is, progress in a log and on a terminal; bad input."""

import dataclasses
import io
import re
import sys
import types
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from hasctl import registry
from hasctl.cli import main
from hasctl.linear.frequency import frequency_responses
from hasctl.linear.modes import MODE_GROUPS, modal_analysis
from hasctl.model.parameters import field_info, large_accumulator, thesis, upgraded
from hasctl.report import build, plots, tables
from hasctl.studies.acceptance import ACCEPTANCE
from hasctl.synthesis.design import LoopShapes


@pytest.fixture(scope="module")
def report_dir(shared_report):
    return shared_report


@pytest.mark.slow
def test_pages_written(report_dir):
    names = {p.name for p in report_dir.iterdir()}
    assert {"index.html", "lqr.html", "hinf-ls.html", "faults.html"} <= names


@pytest.mark.slow
def test_faults_page_shows_degradation_and_the_safe_state(report_dir):
    html = (report_dir / "faults.html").read_text()
    for fault in ("pump-loss@2", "supply-leak@2", "valve-stuck@2", "sensor-dropout@2"):
        assert html.count(f">{fault}") >= 4, fault                 # a row per valve design
    assert "tripped after" in html and "spool does not follow its command" in html and "<svg" in html
    table = html[:html.index("</table>")]
    rows = [r for r in table.split("<tr>") if ">pump-loss@2" in r or ">supply-leak@2" in r]
    assert len(rows) == 8 and all("pump cannot keep up" not in r for r in rows), rows
    assert any(re.search(r"supply pressure fell to [\d.]+ MPa after the fault pump-loss@2", r) for r in rows)
    assert all("pump speed low" in r for r in rows if ">pump-loss@2" in r)       # the supervisor's cause
    assert ">yes</td>" not in table                                              # no travel stop anywhere


@pytest.mark.slow
def test_hinf_ls_page_has_loop_shapes_and_robustness(report_dir):
    html = (report_dir / "hinf-ls.html").read_text()
    assert "Loop shapes" in html and "achieved loop" in html and "Gs = W2 G W1" in html
    assert "sprung mass +30 %" in html and "bulk modulus / 2" in html
    # the catalogue's loop crosses 1 (its outer loop acts), and the caption says where
    fc = registry.design("hinf-ls", upgraded()).details["crossover_hz"]
    i = html.index("Crossover (|Gs Ks| = 1) at")
    assert f"{fc:.3g} Hz" in html[i:html.index("<", i)] and "never reaches 1" not in html
    order = registry.design("hinf-ls", upgraded()).details["order"]
    assert f"controller order</td><td>{order}</td><td class=\"l u\">states" in html


@pytest.mark.slow
def test_pages_show_tables_not_reprs(report_dir):
    for page in ("lqr.html", "hinf-ls.html", "index.html"):
        html = re.sub(r"<svg.*?</svg>", "", (report_dir / page).read_text(), flags=re.DOTALL)
        assert "{&#39;" not in html and "{'" not in html and ">nan<" not in html, page
        assert not re.search(r"\b(issue|session)s?\s*#?\d", html, re.IGNORECASE), page
    lqr = (report_dir / "lqr.html").read_text()
    assert "phase [deg]" in lqr and "Bryson scale" in lqr and ">m^3/s<" in lqr
    pump = next(r for r in lqr.split("<tr") if ">pump_<wbr>displacement<" in r)
    assert "70.3 L/min" in pump and "35.1 L/min" not in pump and "upgraded set: pump x2" in pump
    index = (report_dir / "index.html").read_text()
    assert "passive (1, 1)" in index and "iso-comfort limits: travel ≤ 1, body acc ≤ 0.8" in index


@pytest.mark.slow
def test_index_and_pages_show_the_acceptance_grid(report_dir):
    """Each design's row in the grid table carries the grid's own verdict: its worst tyre-load cell and the
    count of cells within the limits, the same as evaluate_grid on the report's grid."""
    from hasctl.report.build import REPORT_GRID
    from hasctl.studies.grid import evaluate_grid

    index = (report_dir / "index.html").read_text()
    assert "Every road: the acceptance grid" in index
    g = evaluate_grid(registry.design("lqr", upgraded()), REPORT_GRID)
    cell, tyre = g.worst("tyre_load_rms_rel")
    row = next(r for r in index.split("<tr") if 'href="lqr.html">lqr<' in r and " of 13<" in r)
    assert f"{tyre:.3f} ({cell})" in row and f"{sum(x['meets'] for x in g.table())} of 13" in row
    page = (report_dir / "lqr.html").read_text()
    assert "<h2>The acceptance grid</h2>" in page and ">A-30<" in page and ">bump<" in page


@pytest.mark.slow
def test_pages_are_self_contained_with_figures(report_dir):
    for page in ("index.html", "lqr.html"):
        html = (report_dir / page).read_text()
        assert not re.search(r"(src|href)=\"https?://", html), page        # no external URLs
        assert "<svg" in html
    lqr = (report_dir / "lqr.html").read_text().replace("<wbr>", "")
    assert lqr.count("<svg") >= 4                                           # Bode, bump, ISO, Pareto
    for label in ("frequency [Hz]", "time [s]", "invariant point", "Pareto", "Wk-weighted"):
        assert label in lqr, label
    assert "tyre_load_rms_rel" in lqr and "Parameters" in lqr and "Operating point" in lqr


def test_report_bad_input(tmp_path, capsys):
    assert main(["report", "--designs", "nonsense"]) == 2
    f = tmp_path / "f"
    f.write_text("x")
    assert main(["report", "--designs", "lqr", "--out", str(f)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err


# --- figures, tables and captions, without building a report -------------------------------------

SVG = "{http://www.w3.org/2000/svg}"


def _texts(svg: str) -> list[str]:
    return ["".join(t.itertext()) for t in ET.fromstring(svg).iter(SVG + "text")]


@pytest.fixture(scope="module")
def passive_fr():
    plant = registry.design("passive", thesis()).build_plant()
    return frequency_responses(plant.linearize(), omega=2 * np.pi * np.logspace(-1, 2, 120))


def test_bode_shows_magnitude_and_phase(passive_fr):
    svg = plots.bode_road({"x": passive_fr, "passive": passive_fr}, invariant=(56.7, 650.0))
    texts = _texts(svg)
    assert sum("phase [deg]" in t for t in texts) == 4, texts            # a phase axis per response
    assert sum(t.endswith(": magnitude") for t in texts) == 4
    fig = plots.bode_road_figure({"x": passive_fr}, invariant=None)
    phase = [ax for ax in fig.axes if ax.get_ylabel() == "phase [deg]"]
    # the passive body acceleration per road height starts at +180 deg (acceleration of a road step)
    y = phase[0].get_lines()[0].get_ydata()
    assert len(phase) == 4 and abs(y[0] - 180.0) < 5.0, y[0]
    plt.close(fig)


def _loop(L):
    f = np.logspace(-1, 2, 300)
    return {"f": f, "G": 10 * np.ones_like(f), "Gs": 2 * np.ones_like(f), "L": L(f)}


def test_loop_shapes_mark_the_crossover():
    loop = _loop(lambda f: 1.5 / f)                                        # |L| = 1 at 1.5 Hz
    assert plots.crossovers(loop["f"], loop["L"]) == pytest.approx([1.5], rel=1e-3)
    svg = plots.loop_shapes(loop, eps=0.4)
    texts = _texts(svg)
    assert any("crossover |Gs Ks| = 1" in t for t in texts) and "1.5 Hz" in texts, texts
    ls = LoopShapes(loop=loop, eps=0.4, gamma_min=2.0, order=5, order_full=8)
    assert "Crossover (|Gs Ks| = 1) at 1.5 Hz" in build._loop_caption(ls)


def test_loop_shapes_caption_says_when_the_loop_never_crosses():
    loop = _loop(lambda f: 0.5 / (1 + f))                                  # below 1 everywhere
    ls = LoopShapes(loop=loop, eps=0.4, gamma_min=2.0, order=5, order_full=8)
    cap = build._loop_caption(ls)
    assert "never reaches 1" in cap and "small correction to the inner LQR" in cap, cap
    assert "Crossover" not in cap and any("no crossover" in t for t in _texts(plots.loop_shapes(loop, eps=0.4)))


def test_legends_cover_no_axes(passive_fr):
    rows = [{"name": "a", "acc": 0.7, "travel": 0.9, "tyre": 1.1}, {"name": "b", "acc": 2.4, "travel": 1.3, "tyre": 1.3}]
    sweep = [{"ratios": {"body_acc": 1 - 0.1 * i, "susp_travel": 0.8 + 0.1 * i, "tyre_force_dyn": 1.0}} for i in range(5)]
    run = types.SimpleNamespace(output_names=("body_acc",), t=np.linspace(0, 1, 50),
                                output=lambda name: np.sin(np.linspace(0, 6, 50)))
    figs = {"bode": plots.bode_road_figure({"x": passive_fr, "passive": passive_fr}, invariant=(56.7, 650.0)),
            "time": plots.time_compare_figure({"x": run, "passive": run}, [("body_acc", "a", 1.0)], title="t"),
            "tradeoff": plots.tradeoff_figure(rows, box=(1.0, 0.8)),
            "pareto": plots.pareto_figure(sweep, sweep[2], title="p"),
            "loop": plots.loop_shapes_figure(_loop(lambda f: 1.5 / f), eps=0.4),
            "robustness": plots.robustness_figure({"nominal": {"body_acc_rms": 0.8, "susp_travel_dyn": 0.9,
                                                               "tyre_load_rms_rel": 1.1}})}
    for name, fig in figs.items():
        assert fig.legends or any(ax.get_legend() for ax in fig.axes), name
        assert plots.legend_overlaps(fig) == [], name
        plt.close(fig)
    fig, ax = plt.subplots()                                               # the check itself can fail
    ax.plot([0, 1], label="x")
    ax.legend(loc="upper right")
    assert plots.legend_overlaps(fig)
    plt.close(fig)


def test_tradeoff_marks_passive_and_the_iso_comfort_box():
    lim = {li.metric: li.bound for li in ACCEPTANCE["iso-comfort"].limits}
    box = (lim["susp_travel_rms"], lim["body_acc_rms"])
    fig = plots.tradeoff_figure([{"name": "a", "acc": 0.7, "travel": 0.9, "tyre": 1.1}], box=box)
    ax = fig.axes[0]
    rects = [p for p in ax.patches if p.get_width() == box[0] and p.get_height() == box[1]]
    assert rects and rects[0].get_xy() == (0, 0)
    passive = [ln for ln in ax.get_lines() if ln.get_label() == "passive (1, 1)"]
    assert passive and list(passive[0].get_xdata()) == [1.0] and list(passive[0].get_ydata()) == [1.0]
    plt.close(fig)
    assert box == (1.0, 0.8)


def test_design_data_is_labelled_with_units_and_no_reprs():
    d = registry.design("hinf-ls", upgraded())
    data = tables.design_rows(d, d.build_plant())
    by = {r["label"]: r for r in data["rows"]}
    for r in data["rows"]:
        assert not any(c in r["value"] for c in "{}[]()") and "nan" not in r["value"].lower(), r
        assert r["value"] in ("yes", "no", "none") or r["value"] == tables.DASH or r["value"][0] in "-0123456789", r
    assert by["controller order"] == {"label": "controller order", "value": str(d.details["order"]), "unit": "states"}
    fc = by["crossover of the achieved loop Gs Ks above f_low (none: it does not fall through 1 there)"]
    assert (fc["value"] == "none") == (d.details["crossover_hz"] is None) and fc["unit"] in ("Hz", ""), fc
    assert by["input margins: phase margin, hinf-ls"]["unit"] == "deg"
    assert by["setting f_low"]["unit"] == "Hz"
    units = {"actuator_force": "N", "body_acc": "m/s²", "susp_travel": "m", "tyre_force_dyn": "N"}
    for k in d.controller.info["settings"].inner_limits:
        assert by[f"Bryson scale (largest acceptable value): {k}"]["unit"] == units[k], k
    assert "Gs" in data["not_shown"] and "loop" not in by
    lqr = registry.design("lqr", upgraded())
    rows = tables.design_rows(lqr, lqr.build_plant())["rows"]
    assert {r["label"] for r in rows} >= {"closed-loop spectral radius (discrete, below 1 is stable)",
                                          "supervisor: for at least"}


def test_nan_metrics_show_a_dash_and_why():
    c = tables.metric_cell("spool_saturation_fraction", float("nan"), None)
    assert c["value"] == tables.DASH and c["why"] == "no valve" and c["ratio"] == ""
    assert tables.metric_cell("body_acc_rms", 0.91234, 0.8)["value"] == "0.9123"


def test_operating_point_has_units_and_round_off_as_zero():
    plant = registry.design("lqr", upgraded()).build_plant()
    rows = {r["name"]: r for r in tables.op_rows(plant)}
    x = plant.reference.as_dict()["x"]
    assert 0 < abs(x["v_body"]) < 1e-20 and rows["v_body"]["value"] == "0" and rows["v_body"]["unit"] == "m/s"
    assert rows["q_line_a"] == {"name": "q_line_a", "value": "0", "unit": "m^3/s"}
    assert rows["p_supply"]["unit"] == "Pa" and float(rows["p_supply"]["value"]) > 1e7
    assert rows["spring_ext"]["unit"] == "m" and float(rows["spring_ext"]["value"]) < -0.1
    assert rows["spool"]["unit"] == "-"


def test_mode_names_are_modal_analysis_names():
    plant = registry.design("passive", thesis()).build_plant()
    rows = tables.mode_rows(modal_analysis(plant.linearize()))
    assert [(r["name"], r["f"]) for r in rows] == [("body", "1.164"), ("wheel", "9.36")]
    hyd = tables.mode_rows(modal_analysis(registry.design("lqr", upgraded()).build_plant().linearize()))
    assert {r["name"] for r in hyd} <= set(MODE_GROUPS) and any(r["zeta"] == "1 (real)" for r in hyd)


def test_changed_parameters_show_their_own_source_and_note():
    rows = {r["name"]: r for r in tables.param_rows(upgraded())}
    pump = rows["pump_displacement"]
    assert pump["changed"] and pump["source"].startswith("upgraded set: pump x2")
    assert "70.3 L/min" in pump["note"] and "35.1" not in pump["note"] and pump["was"] == "3.8038e-06"
    assert "Implausible" not in rows["accumulator_bulk_modulus"]["note"]
    assert not rows["tyre_stiffness"]["changed"] and rows["tyre_stiffness"]["source"] == field_info("tyre_stiffness")["source"]
    thesis_rows = {r["name"]: r for r in tables.param_rows(thesis())}
    assert "35.1 L/min" in thesis_rows["pump_displacement"]["note"]
    big = {r["name"]: r for r in tables.param_rows(large_accumulator())}
    assert big["accumulator_volume"]["source"].startswith("large-accumulator set: 16 L")
    mine = dataclasses.replace(thesis(), name="heavy", sprung_mass=320.0)
    assert field_info("sprung_mass", mine)["source"] == "changed in the set 'heavy' from the thesis value 290 kg"
    for f in dataclasses.fields(thesis()):                       # existing callers see the same metadata
        assert field_info(f.name) == field_info(f.name, thesis())


def test_bode_caption_says_when_the_preview_is_left_out():
    with_preview = types.SimpleNamespace(controller=types.SimpleNamespace(wants_road=True))
    without = types.SimpleNamespace(controller=types.SimpleNamespace())
    assert "without its preview feed-forward" in build._bode_caption(with_preview)
    assert "preview" not in build._bode_caption(without)


def test_supply_warning_names_the_fault():
    from hasctl.simulation.closedloop import _evidence, _warnings, new_evidence

    plant = registry.design("lqr", upgraded()).build_plant()
    t = np.linspace(0.0, 4.0, 401)
    p_s = np.where(t < 2.0, 11e6, 2.8e6)
    sig = {"p_supply": p_s, "p_a": np.full_like(t, 5e6), "p_b": np.full_like(t, 5e6), "p_port_a": np.full_like(t, 5e6),
           "p_port_b": np.full_like(t, 5e6), "stop_force": np.zeros_like(t)}
    metrics = {"spool_saturation_fraction": 0.0, "tyre_liftoff_fraction": 0.0, "time_above_travel_limit": 0.0}

    def warn(k_fault, fault):
        ev = new_evidence()
        for a in range(0, len(t), 150):                    # fed in stretches, as a run feeds them
            ks = np.arange(a, min(a + 150, len(t)))
            _evidence(plant, t, ks, {k: v[ks] for k, v in sig.items()}, k_fault, ev)
        return _warnings(plant, ev, metrics, 0.1, fault=fault)

    faulted = warn(200, "pump-loss@2")
    assert faulted == ["supply pressure fell to 2.80 MPa after the fault pump-loss@2 (relief setting 10.34 MPa)"]
    healthy = warn(None, None)
    assert len(healthy) == 1 and healthy[0].endswith("the pump cannot keep up")
    early = warn(300, "valve-stuck@3")
    assert early[0].endswith("the pump cannot keep up")                  # it fell before the fault


class _Stream(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


def test_progress_is_a_line_per_page_in_a_log_and_one_bar_on_a_terminal():
    log = _Stream(False)
    p = build.Progress(2, stream=log)
    p.done("lqr.html")
    p.done("faults: lqr")
    p.close()
    assert log.getvalue() == "report: lqr.html (1/2)\nreport: faults: lqr (2/2)\n"
    term = _Stream(True)
    p = build.Progress(2, stream=term)
    p.done("lqr.html")
    p.close()
    assert "report" in term.getvalue() and "(1/2)\n" not in term.getvalue() and "\r" in term.getvalue()
    quiet = _Stream(False)
    build.Progress(2, enabled=False, stream=quiet).done("x")
    assert quiet.getvalue() == ""
    with build._no_terminal_bars():                                        # simulations inside draw no bar
        assert not sys.stderr.isatty()


def test_report_templates_fit_a_narrow_window():
    for name in ("design.html.j2", "index.html.j2", "faults.html.j2", "identification.html.j2"):
        text = (Path(build.__file__).with_name("templates") / name).read_text()
        assert text.count("<table") == text.count('<div class="scroll"><table'), name
    base = (Path(build.__file__).with_name("templates") / "base.html.j2").read_text()
    assert ".scroll{overflow-x:auto" in base


@pytest.mark.slow
def test_report_progress_lines_in_a_log(tmp_path, capsys):
    import hasctl

    hasctl.report(["passive", "skyhook"], params=upgraded(), out=tmp_path, workers=2, faults=False, identification=False)
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("report: ")]
    assert sorted(ln.split(" (")[0] for ln in lines) == ["report: passive.html", "report: skyhook.html"], err
    assert sorted(ln.split(" (")[1] for ln in lines) == ["1/2)", "2/2)"], err       # in the order they finish
    passive = (tmp_path / "passive.html").read_text()
    assert ">nan<" not in passive and 'title="no valve"' in passive and "spool_saturation_fraction: — (no valve)" in passive
