"""``animlib similarity ASSIGNMENT``: pairs of suspiciously similar submissions.

Only the solution cells of each submission are compared (the cells whose
nbgrader metadata marks them as solutions, matched by grade id), with the
release's starter code of those cells as boilerplate, using copydetect
(winnowed fingerprints of normalised tokens, so renamed variables, reordered
functions and changed comments still match). Each submission is also compared
with :mod:`animlib`'s own source: the reference implementations are in every
student's hands, so copying them shows up as a pair with ``animlib``.
"""

from __future__ import annotations

import json
import pathlib
import re
import tempfile

__all__ = ["solution_code", "find_similar"]

_MARK = re.compile(r"^\s*###\s*(BEGIN|END) SOLUTION\s*$", re.M)


def _cells(nb):
    out = {}
    for cell in nb.get("cells", []) if isinstance(nb, dict) else []:
        if not isinstance(cell, dict) or cell.get("cell_type") != "code":
            continue
        meta = cell.get("metadata", {}).get("nbgrader", {}) if isinstance(
            cell.get("metadata"), dict) else {}
        if isinstance(meta, dict) and meta.get("solution") and meta.get("grade_id"):
            text = cell.get("source", "")
            out[str(meta["grade_id"])] = "".join(text) if isinstance(text, list) else str(text)
    return out


def solution_code(notebook, ids):
    """The code of ``notebook``'s solution cells with the given grade ids, joined."""
    cells = _cells(notebook)
    return "\n\n".join(_MARK.sub("", cells[gid]) for gid in ids if gid in cells)


def find_similar(course, assignment, *, out_file=None, top=20, include_animlib=True,
                 threshold=0.0):
    """Rank pairs of submissions (and submission-animlib pairs) by similarity.

    Parameters
    ----------
    course : path
        Course root (``nbgrader_config.py``, submitted/, the source and release).
    assignment : str
    out_file : path, optional
        Where copydetect's HTML report of the top pairs (with the matching regions
        highlighted) is written (default ``COURSE/reports/similarity-ASSIGNMENT.html``).
    top : int
        Pairs kept.
    include_animlib : bool
        Compare with :mod:`animlib`'s source too.
    threshold : float
        Pairs whose larger similarity is below it are dropped.

    Returns
    -------
    list of dict
        ``{"a", "b", "similarity_a", "similarity_b", "overlap"}`` (similarities in
        [0, 1]: the share of each side's fingerprints found in the other), most
        similar first; ``b`` is ``"animlib:<module>"`` for a copy of the library.
    """
    from copydetect import CopyDetector

    from .runner import discover, load_course_config

    course = pathlib.Path(course)
    config = load_course_config(course)
    release_dir = course / config.release_directory / assignment
    source_dir = course / config.source_directory / assignment
    tasks = discover(course, assignment, course_config=config)
    work = pathlib.Path(tempfile.mkdtemp(prefix="animlib-similarity-"))
    subs, boiler, refs = work / "submissions", work / "boilerplate", work / "animlib"
    for folder in (subs, boiler, refs):
        folder.mkdir()
    names = {}
    for path in sorted(source_dir.glob("*.ipynb")):
        source = json.loads(path.read_text(encoding="utf-8"))
        ids = list(_cells(source))
        release_path = release_dir / path.name
        if release_path.is_file():
            starter = solution_code(json.loads(release_path.read_text(encoding="utf-8")), ids)
            (boiler / f"{path.stem}.py").write_text(starter, encoding="utf-8")
        for index, task in enumerate(tasks):
            raw = task.notebooks.get(path.stem)
            if raw is None:
                continue
            try:
                nb = json.loads(raw.decode("utf-8", "replace"))
            except ValueError:
                continue
            code = solution_code(nb, ids)
            if code.strip():
                fname = f"s{index:05d}_{path.stem}.py"
                (subs / fname).write_text(code, encoding="utf-8")
                names[str(subs / fname)] = task.student
    if include_animlib:
        import animlib

        root = pathlib.Path(animlib.__file__).parent
        for module in sorted(root.rglob("*.py")):
            # every file of the maths, private kernels and package __init__ included (a
            # student may paste any of them); the grader is not course material
            if "grader" in module.parts or module.name == "__main__.py":
                continue
            target = refs / (module.relative_to(root).as_posix().replace("/", ".") )
            target.write_text(module.read_text(encoding="utf-8"), encoding="utf-8")
    out_file = pathlib.Path(out_file) if out_file else course / "reports" / \
        f"similarity-{assignment}.html"
    out_file.parent.mkdir(parents=True, exist_ok=True)
    detector = CopyDetector(test_dirs=[str(subs)],
                            ref_dirs=[str(subs)] + ([str(refs)] if include_animlib else []),
                            boilerplate_dirs=[str(boiler)], extensions=["py"], noise_t=15,
                            guarantee_t=15, display_t=threshold, autoopen=False, silent=True,
                            out_file=str(out_file))
    detector.run()
    pairs, seen = [], set()
    for sim_a, sim_b, file_a, file_b, *_rest, overlap in detector.get_copied_code_list():
        a = names.get(str(file_a), str(file_a))
        b = names.get(str(file_b)) or ("animlib:" + pathlib.Path(file_b).stem
                                       if str(file_b).startswith(str(refs)) else str(file_b))
        key = tuple(sorted((a, b)))
        if a == b or key in seen:
            continue
        seen.add(key)
        pairs.append({"a": a, "b": b, "similarity_a": float(sim_a),
                      "similarity_b": float(sim_b), "overlap": int(overlap)})
    pairs.sort(key=lambda p: -max(p["similarity_a"], p["similarity_b"]))
    if pairs:
        detector.generate_html_report()
    return pairs[:top]
