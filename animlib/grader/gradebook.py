"""Writing results the nbgrader way: gradebook.db, autograded/ and feedback/.

Only the coordinator calls these functions. Scores go into nbgrader's own
gradebook (:class:`nbgrader.api.Gradebook`), so ``nbgrader export`` and the
formgrader keep working. The autograded notebook is the submission with the
source's test cells restored *without their hidden part* and our results as
their outputs; feedback (HTML and JSON) is written from the results alone, so
no hidden test code reaches anything a student receives.
"""

from __future__ import annotations

import copy
import datetime
import hashlib
import html
import json
import os
import pathlib
import tempfile

from .notebook import strip_hidden

__all__ = [
    "ensure_assignment",
    "record_grades",
    "record_batch",
    "render_autograded",
    "render_feedback",
    "write_autograded",
    "write_feedback",
    "atomic_write",
]


def atomic_write(path, data, *, sync=True):
    """Write ``data`` (bytes or str) to ``path`` atomically (rename); ``sync``
    flushes it to disk first (the journal needs that, regenerable files do not)."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        data = data.encode("utf-8")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            if sync:
                os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def ensure_assignment(db_url, assignment, sources):
    """Register the assignment's notebooks and cells unless already there.

    ``sources`` maps notebook names to source notebooks (dicts). Uses
    nbgrader's own preprocessors, as ``nbgrader generate_assignment`` does.
    """
    from nbgrader.api import Gradebook, MissingEntry

    with Gradebook(db_url) as gb:
        try:
            existing = gb.find_assignment(assignment)
            have = {nb.name: {c.name for c in nb.grade_cells} for nb in existing.notebooks}
        except MissingEntry:
            gb.add_assignment(assignment)
            have = {}
    for name, source in sources.items():
        wanted = {c["metadata"]["nbgrader"]["grade_id"] for c in source.get("cells", [])
                  if c.get("metadata", {}).get("nbgrader", {}).get("grade")}
        if name in have and wanted <= have[name]:
            continue
        import nbformat  # only when cells must be saved (nbconvert's import is slow)
        from nbgrader.preprocessors import ClearSolutions, ComputeChecksums, SaveCells

        nb = nbformat.reads(json.dumps(source), as_version=4)
        resources = {"nbgrader": {"notebook": name, "assignment": assignment, "db_url": db_url}}
        for pre in (ClearSolutions(), ComputeChecksums(), SaveCells()):
            nb, resources = pre.preprocess(nb, resources)


def _parse_utc(text):
    """nbgrader's ``parse_utc`` (same rules, no nbgrader import): naive UTC datetime."""
    import dateutil.parser
    import dateutil.tz

    parts = text.split(" ")
    if len(parts) == 3:
        tz = parts[2]
        try:
            tz = int(tz)
        except ValueError:
            tz = dateutil.tz.gettz(tz)
        ts = dateutil.parser.parse(" ".join(parts[:2] + ["TZ"]), tzinfos={"TZ": tz})
    else:
        ts = dateutil.parser.parse(text)
    if ts.tzinfo is not None:
        ts = (ts - ts.utcoffset()).replace(tzinfo=None)
    return ts


def _parse_timestamp(text):
    if not text or not text.strip():
        return None
    try:
        return _parse_utc(text.strip())
    except Exception:  # noqa: BLE001 - refused before grading (invalid_timestamp)
        return None


def invalid_timestamp(text):
    """nbgrader refuses a submission whose timestamp.txt cannot be parsed: the
    reason, or ``None`` (no file, an empty one, or a valid timestamp)."""
    if text is None or not text.strip():
        return None
    try:
        _parse_utc(text.strip())
    except Exception:  # noqa: BLE001 - dateutil raises ValueError, OverflowError, TypeError
        return (f"invalid timestamp.txt ({text.strip()[:60]!r}): nbgrader refuses such a "
                "submission; fix or remove the file and grade again")
    return None


def nbgrader_checksum(source, cell_type, meta):
    """nbgrader's cell checksum (``nbgrader.utils.compute_checksum``) of a cell
    with the source's nbgrader metadata ``meta`` and the given ``source`` text."""
    digest = hashlib.md5()  # noqa: S324 - nbgrader's own checksum, not security
    grade, solution = bool(meta.get("grade")), bool(meta.get("solution"))
    locked = False if solution else (True if grade else bool(meta.get("locked")))
    for part in (source, str(cell_type), str(grade), str(solution), str(locked),
                 str(meta["grade_id"])):
        digest.update(part.encode("utf-8"))
    if grade:
        digest.update(str(float(meta.get("points", 0))).encode("utf-8"))
    return digest.hexdigest()


def record_grades(db_url, assignment, student, results, timestamp=None):
    """Store one student's results in the gradebook (coordinator only).

    Parameters
    ----------
    results : dict
        Notebook name -> result of :func:`animlib.grader.engine.grade_notebook`.
    """
    from nbgrader.api import Gradebook, MissingEntry

    if not isinstance(db_url, str):  # an open Gradebook (the coordinator keeps one)
        return _record(db_url, MissingEntry, assignment, student, results, timestamp)
    with Gradebook(db_url) as gb:
        return _record(gb, MissingEntry, assignment, student, results, timestamp)


def record_batch(gb, assignment, items, late=None):
    """Store several students' results in one transaction (coordinator only).

    ``items`` is a list of ``(student, results, timestamp)``. nbgrader's helpers
    (``add_student``, ``update_or_create_submission``) commit after each object, and
    each SQLite commit syncs the file; here their commits become flushes and the whole
    batch is committed once at the end. Either every item of the batch is in the
    gradebook afterwards or (on an exception, rolled back) none is, so a caller
    that writes its journals only after this returns never journals a lost grade.
    ``late`` is nbgrader's ``AssignLatePenalties`` preprocessor (its plugin decides
    each late notebook's penalty, as in ``nbgrader autograde``).

    Returns
    -------
    dict
        ``{student: total late penalty}``.
    """
    from nbgrader.api import MissingEntry

    session = gb.db  # a scoped_session: its instance attribute shadows the proxy
    session.commit = session.flush
    penalties = {}
    try:
        for student, results, timestamp in items:
            penalties[student] = _record(gb, MissingEntry, assignment, student, results,
                                         timestamp, commit=False, late=late)
    except BaseException:
        del session.commit
        session.rollback()
        raise
    del session.commit
    session.commit()
    return penalties


def _record(gb, MissingEntry, assignment, student, results, timestamp, commit=True,  # noqa: N803
            late=None):
    try:
        gb.find_student(student)
    except MissingEntry:
        gb.add_student(student)
    kwargs = {}
    ts = _parse_timestamp(timestamp)
    if ts is not None:
        kwargs["timestamp"] = ts
    submission = gb.update_or_create_submission(assignment, student, **kwargs)
    total_penalty = 0.0
    for notebook, result in results.items():
        try:
            nb = gb.find_submission_notebook(notebook, assignment, student)
        except MissingEntry:
            continue
        grades = {g.name: g for g in nb.grades}
        comments = {c.name: c for c in nb.comments}
        responses = result.get("responses") or {}
        stored = {}
        if responses:
            for cell in nb.notebook.source_cells:
                stored[cell.name] = cell.checksum
        unanswered = {gid for gid, checksum in responses.items()
                      if checksum is not None and stored.get(gid) == checksum}
        score = 0.0
        for test in result["tests"]:
            grade = grades.get(test["grade_id"])
            if grade is None:
                continue
            grade.auto_score = float(test["points"])
            grade.needs_manual_grade = grade.manual_score is not None
            score += float(test["points"])
        for manual in result.get("manual", []):
            grade = grades.get(manual["grade_id"])
            if grade is None:
                continue
            if manual["grade_id"] in unanswered:
                # As nbgrader: an unchanged answer scores 0 and needs no grader.
                grade.auto_score = 0.0
                grade.needs_manual_grade = grade.manual_score is not None
            else:
                grade.auto_score = None
                grade.needs_manual_grade = True
            if grade.manual_score is not None:
                score += float(grade.manual_score)
        if not result.get("submitted", True):
            # As nbgrader: every cell of a notebook that was not submitted (task cells
            # included) scores 0 and needs no grader.
            for grade in grades.values():
                grade.auto_score = 0.0
                grade.needs_manual_grade = grade.manual_score is not None
        for gid, comment in comments.items():
            if gid in responses:
                comment.auto_comment = "No response." if gid in unanswered else None
        nb.late_submission_penalty = None
        seconds_late = submission.total_seconds_late
        if late is not None and seconds_late > 0:
            penalty = late.plugin_inst.late_submission_penalty(student, score, seconds_late)
            if penalty is not None:
                penalty = min(max(float(penalty), 0.0), score)
                nb.late_submission_penalty = penalty
                total_penalty += penalty
    if commit:
        gb.db.commit()
    return total_penalty


def write_autograded(path, source, raw, result):
    """Write the autograded notebook (see :func:`render_autograded`)."""
    atomic_write(path, render_autograded(source, raw, result), sync=False)


def render_autograded(source, raw, result):
    """The autograded notebook as JSON text (instructor side, hidden tests removed).

    The student's cells are kept (or, when the file was unreadable, the
    source's cells with solutions emptied); every test cell is the source's
    visible part with our result as its output.
    """
    student = None
    if raw is not None:
        try:
            student = json.loads(raw.decode("utf-8", errors="replace"))
            if not isinstance(student, dict) or not isinstance(student.get("cells"), list):
                student = None
        except ValueError:
            student = None
    by_test = {t["grade_id"]: t for t in result["tests"]}
    source_cells = {}
    for cell in source.notebook.get("cells", []):
        gid = cell.get("metadata", {}).get("nbgrader", {}).get("grade_id")
        if gid:
            source_cells[gid] = cell
    template = student if student is not None else source.notebook
    nb = copy.deepcopy({k: v for k, v in template.items() if k != "cells"})
    nb.setdefault("nbformat", 4)
    nb.setdefault("nbformat_minor", 5)
    nb.setdefault("metadata", {})
    cells, placed = [], set()

    def test_cell(gid):
        cell = copy.deepcopy(source_cells[gid])
        src = cell.get("source", "")
        src = "".join(src) if isinstance(src, list) else src
        test = by_test[gid]
        cell["source"] = strip_hidden(src) + ("\n# (hidden tests removed)" if test["hidden"] else "")
        cell["execution_count"] = None
        if test["passed"]:
            cell["outputs"] = []
        else:
            # Shown by nbconvert and the formgrader (an empty traceback shows nothing).
            # For instructors only: the hidden test's own message, never its code.
            hidden = test.get("failed_part") == "hidden"
            head = (f"{'hidden test failed' if hidden else 'test failed'}: "
                    f"{test['points']:g} / {test['max_points']:g} points ({test['status']})")
            lines = [head, *test["message"][:2000].splitlines()]
            if test.get("instructor_message"):
                lines += ["instructor only (hidden test's message):",
                          *test["instructor_message"][:2000].splitlines()]
            cell["outputs"] = [{"output_type": "error",
                                "ename": "HiddenTestFailed" if hidden else "TestFailed",
                                "evalue": test["message"][:2000], "traceback": lines}]
        return cell

    for cell in (template.get("cells") or []):
        if not isinstance(cell, dict):
            continue
        gid = cell.get("metadata", {}).get("nbgrader", {}).get("grade_id") if isinstance(
            cell.get("metadata"), dict) and isinstance(cell["metadata"].get("nbgrader"), dict) else None
        if gid in by_test:
            if gid not in placed:
                cells.append(test_cell(gid))
                placed.add(gid)
            continue
        cell = copy.deepcopy(cell)
        if student is None and cell.get("cell_type") == "code":
            cell["source"] = ""
        if cell.get("cell_type") == "code":
            cell["outputs"] = []
            cell["execution_count"] = None
        if gid in source_cells:  # restore the source's metadata and points
            cell.setdefault("metadata", {})["nbgrader"] = copy.deepcopy(
                source_cells[gid]["metadata"]["nbgrader"])
        cells.append(cell)
    for gid in by_test:  # deleted test cells come back at the end
        if gid not in placed:
            cells.append(test_cell(gid))
    nb["cells"] = cells
    nb["metadata"]["animlib"] = {"score": result["score"], "max_score": result["max_score"],
                                 "notes": result["notes"]}
    return json.dumps(nb, indent=1, ensure_ascii=False)


def _feedback_json(student, assignment, result):
    return {
        "student": student, "assignment": assignment, "notebook": result["notebook"],
        "score": result["score"], "max_score": result["max_score"],
        "generated": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "tests": [{k: t[k] for k in ("grade_id", "points", "max_points", "passed", "status",
                                     "message", "hidden")} for t in result["tests"]],
        "manual": result.get("manual", []),
        "notes": result["notes"],
    }


def write_feedback(folder, student, assignment, result):
    """Write ``<notebook>.html`` and ``<notebook>.json`` feedback from results only."""
    folder = pathlib.Path(folder)
    for name, text in render_feedback(student, assignment, result).items():
        atomic_write(folder / name, text, sync=False)


def render_feedback(student, assignment, result):
    """Feedback files ``{file name: text}`` (HTML and JSON), made from results only."""
    data = _feedback_json(student, assignment, result)
    files = {f"{result['notebook']}.json": json.dumps(data, indent=1)}
    rows = []
    for t in data["tests"]:
        mark = "passed" if t["passed"] else t["status"]
        kind = " (includes hidden tests)" if t["hidden"] else ""
        rows.append(f"<tr class='{'ok' if t['passed'] else 'bad'}'><td>{html.escape(t['grade_id'])}"
                    f"{kind}</td><td>{t['points']:g} / {t['max_points']:g}</td>"
                    f"<td>{html.escape(mark)}</td><td><pre>{html.escape(t['message'])}</pre></td></tr>")
    for m in data["manual"]:
        rows.append(f"<tr><td>{html.escape(m['grade_id'])}</td><td>? / {m['max_points']:g}</td>"
                    "<td>graded by hand</td><td></td></tr>")
    notes = "".join(f"<li>{html.escape(n)}</li>" for n in data["notes"])
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>Feedback: {html.escape(assignment)} /
{html.escape(result['notebook'])}</title>
<style>body{{font-family:sans-serif;margin:2em}}td{{border-bottom:1px solid #ccc;padding:4px;
vertical-align:top}}tr.ok td:nth-child(3){{color:green}}tr.bad td:nth-child(3){{color:#b00}}
pre{{white-space:pre-wrap;margin:0}}</style></head><body>
<h1>{html.escape(assignment)} / {html.escape(result['notebook'])}</h1>
<p>Student: {html.escape(student)}. Score: <b>{data['score']:g} / {data['max_score']:g}</b>
(autograded part).</p>
<table><tr><th>test</th><th>points</th><th>result</th><th>message</th></tr>
{''.join(rows)}</table>
{'<h2>Notes</h2><ul>' + notes + '</ul>' if notes else ''}
</body></html>
"""
    files[f"{result['notebook']}.html"] = page
    return files
