"""`animlib report` in a real browser: the page loads without console errors and shows figures."""

import pathlib

import pytest

from test_grader_report import report  # noqa: F401 - the graded course fixture

CHROMIUM = pathlib.Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]


@pytest.mark.browser
@pytest.mark.slow
def test_report_page_loads_and_shows_its_figures(report):  # noqa: F811
    """No console errors; every figure decodes to an image wider than 300 px."""
    from playwright.sync_api import sync_playwright

    assert CHROMIUM.exists(), "apt-get install -y chromium"
    page_path = report / "reports" / "report-vecops.html"
    errors = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS,
                                             headless=True)
        try:
            page = browser.new_page()
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(page_path.as_uri())
            page.wait_for_load_state("load")
            widths = page.eval_on_selector_all("img.figure", "els => els.map(e => e.naturalWidth)")
            title = page.title()
        finally:
            browser.close()
    assert not errors, errors
    assert len(widths) == 3 and min(widths) > 300
    assert title == "Report: vecops"
