"""The review layer: the sheet map resolves, the glossary covers the notebooks' Chinese terms, the errata link to demonstrations."""

import json
import pathlib
import re
from importlib import resources

import pytest

from animlib import glossary

REPO = pathlib.Path(__file__).resolve().parents[1]
COURSE = REPO / "course"
SHEET_MAP = json.loads(resources.files("animlib").joinpath("data", "sheet_map.json").read_text(encoding="utf-8"))
HEADINGS = SHEET_MAP["headings"]
NOTEBOOKS = sorted(COURSE.glob("*.ipynb"))
# Sheet lines that are exam-question headings: every one must be in the map. The sheet itself
# (developers' material) is not part of the repository, so the list is kept here, in the map's
# order, and the map's own entries are checked against it.
SHEET_QUESTION_LINES = (
    7, 11, 37, 47, 51, 57, 62, 66, 76, 80, 87, 97, 114, 161, 166, 182, 184, 210, 230, 235, 240, 319,
    331, 345, 359, 369, 381, 390, 402, 418, 427, 435, 445, 454, 461, 465, 477, 485, 495, 512, 536,
    542, 548, 557, 619, 624, 640, 654, 669, 717, 725, 729, 744, 792, 810, 815, 840, 880, 884, 888,
    900, 905, 913, 993, 1002, 1019, 1032, 1046, 1056, 1086, 1101, 1114, 1134, 1160, 1175, 1196, 1201,
)
PROS_CONS_LINES = (97, 319, 402, 427, 725, 792, 810, 1002, 1032, 1196, 1201)


def _cells(path):
    return json.loads(path.read_text(encoding="utf-8"))["cells"]


def _headings(path):
    found = set()
    for cell in _cells(path):
        if cell["cell_type"] == "markdown":
            for line in "".join(cell["source"]).split("\n"):
                if re.match(r"^#{1,6} ", line):
                    found.add(line.strip())
    return found


def _jupyter_anchor(heading):
    """JupyterLab's anchor of a heading: its rendered text (no Markdown marks) with spaces as hyphens."""
    return heading.lstrip("#").strip().replace("`", "").replace("**", "").replace("*", "").replace(" ", "-")


def test_every_sheet_question_is_in_the_map_once():
    """Each question heading of the sheet appears exactly once, with its line number, in increasing order."""
    lines = [entry["line"] for entry in HEADINGS]
    assert lines == sorted(lines) and len(set(lines)) == len(lines)
    assert set(lines) == set(SHEET_QUESTION_LINES)
    for entry in HEADINGS:
        assert entry["heading"].strip() and entry["chapter"].strip(), entry


def test_every_map_link_resolves_to_an_existing_notebook_heading():
    """Every heading's target is a course notebook that has exactly that section heading."""
    for entry in HEADINGS:
        path = COURSE / entry["notebook"]
        assert path.is_file(), f"line {entry['line']}: no notebook {entry['notebook']}"
        assert entry["section"] in _headings(path), f"line {entry['line']}: {entry['notebook']} has no heading {entry['section']!r}"


def test_sheet_map_page_is_rendered_from_the_json():
    """course/sheet_map.ipynb links every heading to its target anchor and holds each model answer."""
    text = "\n".join("".join(c["source"]) for c in _cells(COURSE / "sheet_map.ipynb"))
    for entry in HEADINGS:
        target = "" if entry["notebook"] == "sheet_map.ipynb" else entry["notebook"]
        anchor = _jupyter_anchor(entry["section"]).replace("(", "%28").replace(")", "%29")
        assert f"]({target}#{anchor})" in text, f"line {entry['line']} not linked on the map page"
        if entry["answer"]:
            assert entry["answer"] in text, f"line {entry['line']}: model answer not on the map page"


def test_every_pros_and_cons_question_has_a_model_answer():
    """Each 优缺点 question of the sheet carries an English model answer naming both sides."""
    by_line = {entry["line"]: entry for entry in HEADINGS}
    for line in PROS_CONS_LINES:
        answer = by_line[line]["answer"] or ""
        assert len(answer) > 80, f"line {line}: no model answer"
        assert re.search(r"pros|cons|poor|fast|stable|cannot|hard", answer, re.IGNORECASE), line


def _known_chinese():
    extra = set()
    for entry in HEADINGS:
        extra.update(glossary.cjk_runs(entry["heading"]))
    return extra


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_chinese_terms_of_the_notebooks_are_in_the_glossary(path):
    """Every run of Chinese characters in a course notebook is a glossary term or a sheet heading's."""
    text = "\n".join("".join(c["source"]) for c in _cells(path))
    unknown = sorted(set(glossary.unknown_terms(text, extra=_known_chinese())))
    assert not unknown, f"{path.name}: add to animlib/data/glossary.json: {unknown}"


def test_cjk_runs_are_extracted_robustly():
    """Runs split at punctuation, spaces and Latin text, keep inner digits and hyphens, and cover extension A."""
    text = "四元数(quaternion)，欧拉角、定角：“万向节死锁” Boids模型 龙格-库塔法 旋转的5种表示方法 㐀㐁 ok"
    assert glossary.cjk_runs(text) == ["四元数", "欧拉角", "定角", "万向节死锁", "模型", "龙格-库塔法",
                                       "旋转的5种表示方法", "㐀㐁"]
    assert glossary.cjk_runs("5种-") == ["种"]
    with pytest.raises(TypeError, match="`text` to be a string"):
        glossary.cjk_runs(None)


def test_glossary_is_one_consistent_source():
    """Entries have English and Chinese, each Chinese spelling appears once, and lookup works both ways."""
    entries = glossary.entries()
    spellings = [e["zh"] for e in entries] + [a for e in entries for a in e.get("also", [])]
    assert len(spellings) == len(set(spellings)), "a Chinese spelling appears twice"
    assert all(e["en"].strip() and e["zh"].strip() and e["chapter"] for e in entries)
    for entry in entries[::17]:
        assert glossary.lookup(entry["zh"])["en"] == entry["en"]
    with pytest.raises(KeyError, match="no glossary entry"):
        glossary.lookup("no such term")
    assert "| English | 中文 | chapter |" in glossary.table("02_principles").to_markdown()


def test_errata_link_to_demonstrations():
    """Each erratum links to an existing notebook heading or is followed by a demonstration cell."""
    cells = _cells(COURSE / "errata.ipynb")
    entries = [i for i, c in enumerate(cells) if c["cell_type"] == "markdown" and "".join(c["source"]).startswith("## ")]
    assert len(entries) >= 9
    for i in entries:
        text = "".join(cells[i]["source"])
        links = re.findall(r"\]\(([^)\s]+\.ipynb)#([^)\s]+)\)", text)
        demo = i + 1 < len(cells) and cells[i + 1]["cell_type"] == "code"
        assert links or demo, text[:80]
        for notebook, anchor in links:
            wanted = {_jupyter_anchor(h).replace("(", "%28").replace(")", "%29") for h in _headings(COURSE / notebook)}
            assert anchor in wanted, f"{notebook}#{anchor}"


def test_every_review_quiz_is_linked_from_the_map():
    """Each quiz in solutions/quiz_* is linked from the sheet map page (students find it there)."""
    text = "\n".join("".join(c["source"]) for c in _cells(COURSE / "sheet_map.ipynb"))
    quizzes = sorted(p.name for p in (REPO / "solutions").glob("quiz_*"))
    assert quizzes
    for name in quizzes:
        assert f"](../exercises/{name}/{name}.ipynb)" in text, name
        assert (REPO / "exercises" / name / f"{name}.ipynb").is_file(), name
