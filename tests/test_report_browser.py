"""The report in a real browser: headless Chromium (Debian's package) via Playwright.

Each page loads without console errors and every figure renders with a non-zero size; a screenshot
of each is saved next to the pages.  Skips with a message where Chromium or Playwright is absent
(.ci/run installs Chromium).
"""

import shutil

import pytest


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("headless Chromium not found (Debian package 'chromium'); the browser test needs it")
    playwright = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (test extra)")
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def report_dir(browser, shared_report):
    return shared_report


@pytest.mark.slow
def test_every_page_renders_its_figures(browser, report_dir):
    out = report_dir
    pages = sorted(out.glob("*.html"))
    assert {p.name for p in pages} == {"index.html", "passive.html", "lqr.html", "hinf-ls.html", "skyhook.html",
                                       "mpc-preview.html", "faults.html", "identification.html"}
    assert 'href="identification.html"' in (out / "index.html").read_text()
    ident = (out / "identification.html").read_text()
    assert "Does the fit make a better design?" in ident and "Residual spectra" in ident
    assert 'href="index.html"' in ident
    for page_file in pages:
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        errors = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(page_file.as_uri())
        sizes = page.eval_on_selector_all(
            "figure svg", "els => els.map(e => [e.getBoundingClientRect().width, e.getBoundingClientRect().height])")
        shot = out / f"{page_file.stem}.png"
        page.screenshot(path=str(shot), full_page=True)
        page.close()
        assert not errors, (page_file.name, errors)
        assert sizes and all(w > 50 and h > 50 for w, h in sizes), (page_file.name, sizes)
        assert shot.stat().st_size > 10_000


@pytest.mark.slow
def test_pages_fit_a_700_px_window(browser, report_dir):
    """Wide tables scroll inside their container and long cells wrap: no page is wider than the window."""
    out = report_dir
    for page_file in sorted(out.glob("*.html")):
        page = browser.new_page(viewport={"width": 700, "height": 900})
        page.goto(page_file.as_uri())
        width = page.evaluate("document.documentElement.scrollWidth")
        tables = page.eval_on_selector_all("table", "els => els.map(e => e.parentElement.className)")
        page.screenshot(path=str(out / f"{page_file.stem}-700.png"), full_page=True)
        page.close()
        assert width <= 700, (page_file.name, width)
        assert tables and all(c == "scroll" for c in tables), (page_file.name, tables)
