"""`animlib report`: the page and CSV agree with the gradebook and name limits and late work."""

import csv
import json
import re

import nbformat
import pytest

from animlib.cli import main
from animlib.grader.engine import GradingLimits
from animlib.grader.runner import grade_assignment
from grader_fixtures import build

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    hang = build.solved_notebook()
    hang.cells.append(nbformat.v4.new_code_cell("def rotate_z(points, angle):\n    while True:\n"
                                                "        pass"))
    subs = {"ada": build.solved_notebook(), "bob": build.release_notebook(), "cyd": hang,
            "dan": {"vecops.ipynb": build.solved_notebook(),
                    "timestamp.txt": b"2031-01-03 00:00:00 UTC"}}
    build.write_course(root, subs)
    import os
    import sys

    os.environ["PATH"] = os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"]
    from nbgrader.api import Gradebook

    with Gradebook(f"sqlite:///{root / 'gradebook.db'}") as gb:
        gb.update_or_create_assignment(build.ASSIGNMENT, duedate="2031-01-01 00:00:00")
    grade_assignment(root, build.ASSIGNMENT, progress=False,
                     limits=GradingLimits(cell_timeout=2.0, test_timeout=1.5))
    assert main(["report", build.ASSIGNMENT, "--course", str(root)]) == 0
    return root


def test_csv_scores_equal_the_gradebook(report):
    """Each CSV row's score is nbgrader's score of that submission."""
    from nbgrader.api import Gradebook

    with open(report / "reports" / "report-vecops.csv", encoding="utf-8") as handle:
        rows = {r["student"]: r for r in csv.DictReader(handle)}
    with Gradebook(f"sqlite:///{report / 'gradebook.db'}") as gb:
        expected = {s.student.id: s.score for s in gb.assignment_submissions(build.ASSIGNMENT)}
    assert {k: float(v["score"]) for k, v in rows.items()} == expected
    assert float(rows["dan"]["seconds_late"]) == 2 * 86400


def test_page_shows_figures_limits_failures_and_late_work(report):
    """Three embedded PNG figures, the timeout of cyd, grouped failures and dan's lateness."""
    page = (report / "reports" / "report-vecops.html").read_text()
    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    assert len(images) == 3 and all(len(i) > 1000 for i in images)
    assert "cyd" in page and "timeout" in page
    assert "NotImplementedError" in page and "<td>dan</td>" in page
    assert "http" not in page.replace('href="report-vecops.csv"', "")


def test_report_of_an_ungraded_assignment_is_a_clear_error(tmp_path, capsys):
    """Nothing graded yet: exit 2 and what to run."""
    build.write_course(tmp_path, {})
    assert main(["report", build.ASSIGNMENT, "--course", str(tmp_path)]) == 2
    assert "animlib grade vecops" in capsys.readouterr().err
    assert json.loads("1") == 1
