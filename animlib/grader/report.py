"""``animlib report ASSIGNMENT``: one static HTML page (and a CSV) for instructors.

Made from what ``animlib grade`` recorded (the journals in
``autograded/<student>/<assignment>/.animlib-result.json``) and nbgrader's
gradebook (scores after manual grading, timestamps, late penalties): a score
histogram, the pass rate of every test, the most common failure messages
grouped, the submissions that hit a limit or could not be graded and why, the
grading time per submission and the late submissions. Figures are Matplotlib
PNGs embedded in the page, so the page is one file with no network access.
"""

from __future__ import annotations

import base64
import collections
import csv
import html
import io
import json
import pathlib
import re

__all__ = ["build_report", "collect"]

_LIMIT_STATUSES = ("timeout", "crashed", "budget", "error")


def _journals(course, config, assignment):
    base = pathlib.Path(course) / config.autograded_directory
    out = {}
    if not base.is_dir():
        return out
    for student_dir in sorted(base.iterdir()):
        path = student_dir / assignment / ".animlib-result.json"
        if path.is_file() and not student_dir.is_symlink():
            try:
                out[student_dir.name] = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                continue
    return out


def _gradebook_rows(course, assignment):
    """``{student: (score, max_score, timestamp, seconds_late, penalty)}`` or {}."""
    db = pathlib.Path(course) / "gradebook.db"
    if not db.is_file():
        return {}
    try:
        from nbgrader.api import Gradebook, MissingEntry

        rows = {}
        with Gradebook(f"sqlite:///{db}") as gb:
            try:
                submissions = gb.assignment_submissions(assignment)
            except MissingEntry:
                return {}
            for sub in submissions:
                rows[sub.student.id] = (float(sub.score), float(sub.max_score),
                                        sub.timestamp.isoformat(sep=" ") if sub.timestamp
                                        else "", float(sub.total_seconds_late),
                                        float(sub.late_submission_penalty or 0.0))
        return rows
    except Exception:  # noqa: BLE001 - a report without the gradebook's columns
        return {}


def _group(message):
    """A failure message without its numbers and paths: the key to group by."""
    lines = [line.strip() for line in message.strip().splitlines() if line.strip()]
    first = lines[0] if lines else "(no message)"
    if first.endswith(":") and len(lines) > 1:
        # "your code raised an error:" + a traceback: the exception line names it.
        first = next((line for line in reversed(lines) if re.match(r"^[\w.]+(Error|Exception|"
                                                               r"Exit|Interrupt)\b", line)),
                     lines[-1])
    first = re.sub(r"0x[0-9a-f]+", "0x…", first)
    first = re.sub(r"-?\d+(\.\d+)?(e-?\d+)?", "#", first)
    return first[:160]


def collect(course, assignment):
    """Gather the report's data (plain dicts) for ``assignment`` of ``course``."""
    from .runner import load_course_config

    config = load_course_config(course)
    journals = _journals(course, config, assignment)
    book = _gradebook_rows(course, assignment)
    students, tests, failures, limits = [], collections.OrderedDict(), collections.Counter(), []
    for student, journal in journals.items():
        results = journal.get("results", {})
        score = sum(r.get("score", 0.0) for r in results.values())
        max_score = sum(r.get("max_score", 0.0) for r in results.values())
        seconds = sum(r.get("seconds", 0.0) for r in results.values())
        for name, result in results.items():
            for test in result.get("tests", []):
                key = f"{name}/{test['grade_id']}"
                passed, total = tests.get(key, (0, 0))
                tests[key] = (passed + bool(test["passed"]), total + 1)
                if not test["passed"]:
                    failures[(key, _group(test.get("message", "")))] += 1
                if test.get("status") in _LIMIT_STATUSES:
                    limits.append((student, key, test["status"], test.get("message", "")[:200]))
        row = book.get(student)
        students.append({
            "student": student, "score": row[0] if row else score,
            "autograded_score": score, "max_score": row[1] if row else max_score,
            "timestamp": row[2] if row else "", "seconds_late": row[3] if row else 0.0,
            "late_penalty": row[4] if row else 0.0, "grading_seconds": round(seconds, 3)})
    return {"assignment": assignment, "students": students, "tests": dict(tests),
            "failures": failures.most_common(20), "limits": limits}


def _figure_png(draw):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.2), dpi=100)
    draw(ax)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _img(data, alt):
    return f'<img class="figure" alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def build_report(course, assignment, out_dir=None):
    """Write ``report-<assignment>.html`` and ``.csv``; return their paths.

    Parameters
    ----------
    course : path
        The course root (``nbgrader_config.py``, autograded/, gradebook.db).
    assignment : str
    out_dir : path, optional
        Where to write (default: the course's ``reports/``).

    Raises
    ------
    ValueError
        If nothing of ``assignment`` has been graded yet.
    """
    data = collect(course, assignment)
    if not data["students"]:
        raise ValueError(f"Expected graded submissions of {assignment!r} (run `animlib grade "
                         f"{assignment}` first), got none")
    out_dir = pathlib.Path(out_dir) if out_dir else pathlib.Path(course) / "reports"
    out_dir.mkdir(parents=True, exist_ok=True)
    students = data["students"]
    scores = [s["score"] for s in students]
    max_score = max(s["max_score"] for s in students) or 1.0

    def histogram(ax):
        ax.hist(scores, bins=min(20, max(5, len(set(scores)))), range=(0, max_score),
                color="#3572a5", edgecolor="white")
        ax.set(title=f"Scores of {assignment} ({len(scores)} submissions)",
               xlabel="score (points)", ylabel="submissions")

    names = list(data["tests"])
    rates = [100.0 * p / t for p, t in data["tests"].values()]

    def pass_rates(ax):
        ax.barh(range(len(names)), rates, color="#4c9a2a")
        ax.set_yticks(range(len(names)), [n.split("/", 1)[1] for n in names], fontsize=7)
        ax.invert_yaxis()
        ax.set(title="Pass rate per test", xlabel="submissions passing (%)", xlim=(0, 100))

    seconds = [s["grading_seconds"] for s in students]

    def timing(ax):
        ax.hist(seconds, bins=20, color="#a55a35", edgecolor="white")
        ax.set(title="Grading time per submission", xlabel="wall-clock time (s)",
               ylabel="submissions")

    figures = [_img(_figure_png(histogram), "score histogram"),
               _img(_figure_png(pass_rates), "pass rate per test"),
               _img(_figure_png(timing), "grading time per submission")]
    esc = html.escape
    failure_rows = "".join(f"<tr><td>{count}</td><td>{esc(test)}</td><td><code>{esc(msg)}"
                           "</code></td></tr>" for (test, msg), count in data["failures"])
    limit_rows = "".join(f"<tr><td>{esc(s)}</td><td>{esc(t)}</td><td>{esc(st)}</td>"
                         f"<td>{esc(m)}</td></tr>" for s, t, st, m in data["limits"])
    late = [s for s in students if s["seconds_late"] > 0]
    late_rows = "".join(f"<tr><td>{esc(s['student'])}</td><td>{esc(s['timestamp'])}</td>"
                        f"<td>{s['seconds_late'] / 3600:.1f}</td><td>{s['late_penalty']:g}</td>"
                        "</tr>" for s in late)
    student_rows = "".join(f"<tr><td>{esc(s['student'])}</td><td>{s['score']:g}</td>"
                           f"<td>{s['max_score']:g}</td><td>{s['grading_seconds']:.2f}</td></tr>"
                           for s in sorted(students, key=lambda s: s["score"]))
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Report: {esc(assignment)}</title>
<style>body{{font-family:sans-serif;margin:2em;max-width:60em}}td,th{{border-bottom:1px solid
#ccc;padding:3px 6px;text-align:left;vertical-align:top}}.figure{{display:block;margin:1em 0}}
</style></head><body>
<h1>Report: {esc(assignment)}</h1>
<p>{len(students)} graded submissions; mean score {sum(scores) / len(scores):.2f} of
{max_score:g}. CSV: <a href="report-{esc(assignment)}.csv">report-{esc(assignment)}.csv</a>.</p>
{''.join(figures)}
<h2>Most common failure messages</h2>
<table><tr><th>count</th><th>test</th><th>message (numbers replaced by #)</th></tr>
{failure_rows or '<tr><td colspan=3>none</td></tr>'}</table>
<h2>Submissions that hit a limit or could not be graded</h2>
<table><tr><th>student</th><th>test</th><th>status</th><th>message</th></tr>
{limit_rows or '<tr><td colspan=4>none</td></tr>'}</table>
<h2>Late submissions</h2>
<table><tr><th>student</th><th>submitted</th><th>hours late</th><th>penalty</th></tr>
{late_rows or '<tr><td colspan=4>none</td></tr>'}</table>
<h2>All submissions</h2>
<table><tr><th>student</th><th>score</th><th>of</th><th>grading time (s)</th></tr>
{student_rows}</table>
</body></html>
"""
    html_path = out_dir / f"report-{assignment}.html"
    csv_path = out_dir / f"report-{assignment}.csv"
    html_path.write_text(page, encoding="utf-8")
    with open(csv_path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(students[0]))
        writer.writeheader()
        writer.writerows(students)
    return html_path, csv_path
