"""The HTML report: pages, self-contained, figures with labels; bad input."""

import re

import pytest

from hasctl.cli import main


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--designs", "lqr,hinf-ls", "--params", "upgraded", "--out", str(out)]) == 0
    return out


@pytest.mark.slow
def test_pages_written(report_dir):
    names = {p.name for p in report_dir.iterdir()}
    assert {"index.html", "lqr.html", "hinf-ls.html", "faults.html"} <= names


@pytest.mark.slow
def test_faults_page_shows_degradation_and_the_safe_state(report_dir):
    html = (report_dir / "faults.html").read_text()
    for fault in ("pump-loss@2", "supply-leak@2", "valve-stuck@2", "sensor-dropout@2"):
        assert html.count(f">{fault}") >= 2, fault                 # a row per design (lqr, hinf-ls)
    assert "monitor tripped" in html and "<svg" in html and "pump cannot keep up" in html


@pytest.mark.slow
def test_hinf_ls_page_has_loop_shapes_and_robustness(report_dir):
    html = (report_dir / "hinf-ls.html").read_text()
    assert "Loop shapes" in html and "achieved loop" in html and "Gs = W2 G W1" in html
    assert "sprung mass +30 %" in html and "bulk modulus / 2" in html


@pytest.mark.slow
def test_pages_are_self_contained_with_figures(report_dir):
    for page in ("index.html", "lqr.html"):
        html = (report_dir / page).read_text()
        assert not re.search(r"(src|href)=\"https?://", html), page        # no external URLs
        assert "<svg" in html
    lqr = (report_dir / "lqr.html").read_text()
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
