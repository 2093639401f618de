"""Every lecture notebook runs top to bottom headless, in time, and is stored without outputs."""

import json
import os
import pathlib
import queue
import time

import nbformat
import pytest
from nbclient import NotebookClient

REPO = pathlib.Path(__file__).resolve().parents[1]
COURSE_NOTEBOOKS = sorted((REPO / "course").glob("*.ipynb"))
ALL_NOTEBOOKS = sorted(
    p
    for folder in ("course", "solutions", "exercises")
    for p in (REPO / folder).rglob("*.ipynb")
    if ".ipynb_checkpoints" not in p.parts
)
BUDGET_SECONDS = 60


def test_course_has_notebooks():
    """The course ships its index, the conventions page and at least one chapter."""
    names = {p.name for p in COURSE_NOTEBOOKS}
    assert {"index.ipynb", "00_conventions.ipynb", "03_rotations.ipynb"} <= names


@pytest.mark.parametrize("path", ALL_NOTEBOOKS, ids=lambda p: str(p.relative_to(REPO)))
def test_notebook_stored_without_outputs(path):
    """Notebooks are committed without outputs or execution counts."""
    notebook = json.loads(path.read_text(encoding="utf-8"))
    for cell in notebook["cells"]:
        if cell["cell_type"] == "code":
            assert cell.get("outputs", []) == [], f"{path.name}: a code cell has stored outputs"
            assert cell.get("execution_count") is None, f"{path.name}: a code cell has an execution count"


#: Longest wait of one poll of a kernel channel (seconds); see :class:`_SlicedPollClient`.
POLL_SLICE_SECONDS = 0.5


def _poll_in_slices(channel):
    """Make ``channel.get_msg(timeout)`` poll in short slices up to the same deadline."""
    original = channel.get_msg

    async def get_msg(timeout=None):
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            wait = POLL_SLICE_SECONDS
            if deadline is not None:
                wait = min(wait, max(0.0, deadline - time.monotonic()))
            try:
                return await original(timeout=wait)
            except queue.Empty:
                if deadline is not None and time.monotonic() >= deadline:
                    raise

    channel.get_msg = get_msg


class _SlicedPollClient(NotebookClient):
    """nbclient whose waits for the kernel's replies never sleep through a reply.

    With nbclient 0.11, jupyter_client 8.10 and pyzmq 27, a reply that the kernel
    sent within two seconds was now and then picked up only when nbclient's 60 s
    wait on the shell channel ran out (the cell's ``shell.execute_reply`` stamp
    was 58 s before the client saw it; in 13_deformation's ``interact`` cells,
    three runs in five under load; nbclient issue #312 reports the same with
    ipywidgets). One long ``poll`` on the asyncio socket misses the wake-up; a new
    poll sees the queued message at once. Polling both channels in slices of
    :data:`POLL_SLICE_SECONDS` keeps every timeout as it was and makes a missed
    wake-up cost at most one slice.
    """

    async def async_start_new_kernel_client(self):
        client = await super().async_start_new_kernel_client()
        _poll_in_slices(client.shell_channel)
        _poll_in_slices(client.iopub_channel)
        return client


def _execute(path):
    """Run a notebook in a fresh kernel; return it, the wall time and the slowest cell."""
    notebook = nbformat.read(path, as_version=4)
    stamps = {}

    def started(cell, cell_index):
        stamps[cell_index] = time.perf_counter()

    def executed(cell, cell_index, execute_reply):
        stamps[cell_index] = time.perf_counter() - stamps[cell_index]

    env_backup = dict(os.environ)
    os.environ["MPLBACKEND"] = "Agg"
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    client = _SlicedPollClient(
        notebook,
        timeout=BUDGET_SECONDS,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
        on_cell_start=started,
        on_cell_executed=executed,
    )
    start = time.perf_counter()
    try:
        client.execute()
    finally:
        os.environ.clear()
        os.environ.update(env_backup)
    slowest = max(stamps.items(), key=lambda item: item[1], default=(None, 0.0))
    return notebook, time.perf_counter() - start, slowest


@pytest.mark.slow
@pytest.mark.parametrize("path", COURSE_NOTEBOOKS, ids=lambda p: p.name)
def test_course_notebook_runs(path, tmp_path):
    """The notebook runs top to bottom headless within the budget, without errors or X warnings."""
    notebook, elapsed, slowest = _execute(path)
    assert elapsed < BUDGET_SECONDS, (
        f"{path.name} took {elapsed:.1f} s (budget {BUDGET_SECONDS} s); slowest cell {slowest[0]}: {slowest[1]:.1f} s")
    for cell in notebook.cells:
        for output in cell.get("outputs", []):
            text = output.get("text", "") if output.get("output_type") == "stream" else ""
            assert "bad X server connection" not in text, f"{path.name}: X-server warning in outputs"
            assert "Traceback" not in text, f"{path.name}: a traceback was printed"


@pytest.mark.parametrize("path", COURSE_NOTEBOOKS, ids=lambda p: p.name)
def test_course_links_resolve(path):
    """Every relative Markdown link in a lecture notebook points to a file of the repository."""
    import re

    notebook = json.loads(path.read_text(encoding="utf-8"))
    broken = []
    for cell in notebook["cells"]:
        if cell["cell_type"] != "markdown":
            continue
        for target in re.findall(r"\]\(([^)\s]+)\)", "".join(cell["source"])):
            if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                continue
            if not (path.parent / target.split("#")[0]).exists():
                broken.append(target)
    assert not broken, f"{path.name}: broken links {broken}"
