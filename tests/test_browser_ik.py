"""A real browser drags the IK target: course/11_ik.ipynb's widget in JupyterLab (headless Chromium).

The notebook runs from the Run menu; the first slider of the drag-the-target widget
(``target x``) is moved with the keyboard; the kernel re-solves and redraws: the readout's
error line and the picture change.
"""

import re
import time

import pytest
from test_browser import CHROMIUM_ARGS, _run_all_cells, _wait_kernels_idle, chromium, jupyter_lab  # noqa: F401

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.timeout(400)]

NOTEBOOK = "course/11_ik.ipynb"


def test_ik_target_slider_resolves_in_chromium(chromium, jupyter_lab):  # noqa: F811
    """Run 11_ik in Chromium, move the target-x slider, and the IK widget re-solves and redraws."""
    from playwright.sync_api import sync_playwright

    base = jupyter_lab["base"]
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.set_default_timeout(60_000)
            page.goto(f"{base}/lab/tree/{NOTEBOOK}", wait_until="domcontentloaded")
            page.wait_for_selector(".jp-NotebookPanel .jp-Cell", timeout=90_000)
            _wait_kernels_idle(base, 90, settle=1.0)
            page.locator(".jp-NotebookPanel .jp-Cell").first.click()
            _run_all_cells(page)
            widget = page.locator(".animlib-ik").first
            errors = page.locator(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.error']")
            try:
                widget.wait_for(state="visible", timeout=180_000)
            except Exception as exc:  # noqa: BLE001 - Run All stops at the first error: report it
                raise AssertionError("the IK widget never appeared; errors: "
                                     + " | ".join(errors.all_inner_texts())[:3000]) from exc
            _wait_kernels_idle(base, 180)
            assert errors.count() == 0, errors.first.inner_text()
            widget.scroll_into_view_if_needed()
            image = widget.locator("img").first
            readout = widget.locator(".widget-html-content").last
            page.wait_for_function("(img) => img.complete && img.naturalWidth > 0", arg=image.element_handle())
            before_src = image.get_attribute("src")
            before_text = readout.inner_text()
            assert re.search(r"error [0-9.e+-]+ m", before_text), before_text
            slider = widget.locator(".widget-slider").first
            value_box = slider.locator(".widget-readout").first
            start = float(value_box.inner_text())
            handle = slider.locator(".noUi-handle").first
            handle.focus()
            for _ in range(12):
                handle.press("ArrowLeft")
            page.wait_for_function("([box, v]) => parseFloat(box.innerText) != v",
                                   arg=[value_box.element_handle(), start], timeout=20_000)
            time.sleep(1.0)
            assert float(value_box.inner_text()) < start
            page.wait_for_function("([img, src]) => img.src !== src && img.complete && img.naturalWidth > 0",
                                   arg=[image.element_handle(), before_src], timeout=60_000)
            page.wait_for_function("([el, text]) => el.innerText !== text",
                                   arg=[readout.element_handle(), before_text], timeout=60_000)
            page.screenshot(path=str(jupyter_lab["root"] / "ik_after.png"))
        finally:
            browser.close()
