"""A real browser turns a 3D view: animlib.viz.interactive.show in JupyterLab, dragged with the mouse.

JupyterLab (served as in tests/test_browser.py, on loopback, no network) opens a notebook
that builds a PyVista scene and shows it with :func:`animlib.viz.interactive.show`;
headless Chromium waits for plotly.js (WebGL) to draw it, drags across the view, and checks that
the picture changed (the camera turned) and that the kernel printed no error.
"""

import io
import time

import nbformat
import numpy as np
import pytest
from test_browser import CHROMIUM_ARGS, _run_all_cells, _wait_kernels_idle, chromium, jupyter_lab  # noqa: F401

pytestmark = [pytest.mark.browser, pytest.mark.slow, pytest.mark.timeout(300)]

CELLS = [
    "import numpy as np\nimport pyvista as pv\nfrom animlib.viz.interactive import show",
    # an asymmetric scene, so any rotation of the camera changes the picture
    "plotter = pv.Plotter(off_screen=True)\n"
    "plotter.add_mesh(pv.Cone(direction=(1, 0.3, 0.2), resolution=24), color='tomato', show_edges=True)\n"
    "plotter.add_mesh(pv.Cube(center=(0, 1.2, 0), x_length=0.6, y_length=0.6, z_length=0.6), color='steelblue')\n"
    "plotter.set_background('white')\n"
    "show(plotter, interactive=True, width=520, height=400)",
]


def _pixels(png):
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def test_3d_view_turns_with_the_mouse(chromium, jupyter_lab):  # noqa: F811
    """Drag across the interactive 3D view and the rendered picture changes."""
    from playwright.sync_api import sync_playwright

    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in CELLS])
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(notebook, jupyter_lab["root"] / "course" / "view3d.ipynb")
    base = jupyter_lab["base"]
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 900})
            page.set_default_timeout(60_000)
            console_errors = []
            page.on("console", lambda m: console_errors.append(m.text) if m.type == "error" else None)
            page.goto(f"{base}/lab/tree/course/view3d.ipynb", wait_until="domcontentloaded")
            page.wait_for_selector(".jp-NotebookPanel .jp-Cell", timeout=90_000)
            _wait_kernels_idle(base, 90, settle=1.0)
            page.locator(".jp-NotebookPanel .jp-Cell").first.click()
            _run_all_cells(page)
            _wait_kernels_idle(base, 120)
            errors = page.locator(".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.error']")
            assert errors.count() == 0, errors.first.inner_text()

            view = page.locator(".jp-NotebookPanel .js-plotly-plot").first
            try:
                view.wait_for(state="visible", timeout=60_000)
            except Exception as exc:  # noqa: BLE001 - say what the page shows instead
                page.screenshot(path=str(jupyter_lab["root"] / "view3d_missing.png"))
                outputs = " | ".join(page.locator(".jp-OutputArea-output").all_inner_texts())
                raise AssertionError(f"no plotly view appeared; outputs: {outputs[:2000]}") from exc
            view.scroll_into_view_if_needed()
            canvas = view.locator(".gl-container canvas").first
            canvas.wait_for(state="visible", timeout=60_000)
            box = canvas.bounding_box()
            assert box and box["width"] > 100 and box["height"] > 100, box

            def shot():
                time.sleep(1.0)  # WebGL renders on the next animation frame
                return _pixels(canvas.screenshot())

            before = shot()
            for _ in range(20):  # until vtk.js has drawn the scene (not a blank canvas)
                if before.std() > 5:
                    break
                before = shot()
            assert before.std() > 5, "the 3D view stayed blank"

            cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
            page.mouse.move(cx - 80, cy)
            page.mouse.down()
            for step in range(1, 21):
                page.mouse.move(cx - 80 + 8 * step, cy + 3 * step)
                time.sleep(0.03)
            page.mouse.up()
            after = shot()
            (jupyter_lab["root"] / "view3d_after.png").write_bytes(canvas.screenshot())
            changed = np.mean(np.any(before != after, axis=-1))
            assert changed > 0.01, f"only {changed:.2%} of the pixels changed after the drag"
        finally:
            browser.close()
    assert not [e for e in console_errors if "Uncaught" in e], console_errors
