"""The course's bilingual glossary (English and 中文): one source file for every notebook.

The terms live in ``animlib/data/glossary.json``, a list of entries
``{"en": ..., "zh": ..., "chapter": "03_rotations", "also": [other Chinese spellings]}``
(``chapter`` is the stem of the course notebook that introduces the term).
Lecture notebooks write a term as "English (中文)" at first use and end with
``glossary.table(chapter="NN_name")``; ``course/glossary.ipynb`` renders the whole
list. ``tests/test_review_layer.py`` checks that every Chinese run in the
course notebooks (:func:`cjk_runs`) is a glossary term or a heading of the
review sheet (``animlib/data/sheet_map.json``).
"""

from __future__ import annotations

import functools
import html
import json
import re
from importlib import resources

__all__ = [
    "entries",
    "chinese_terms",
    "lookup",
    "cjk_runs",
    "unknown_terms",
    "table",
    "GlossaryTable",
]

# CJK unified ideographs (basic, extension A, compatibility). A run may hold digits,
# ASCII hyphens and the middle dot between two ideographs (龙格-库塔法,
# 旋转的5种表示方法), but never starts or ends with them.
_IDEOGRAPH = "\u3400-\u4dbf\u4e00-\u9fff\uf900-\ufaff"
_RUN = re.compile(rf"[{_IDEOGRAPH}](?:[0-9\-·]*[{_IDEOGRAPH}])*")


@functools.lru_cache(maxsize=1)
def _load():
    text = resources.files("animlib").joinpath("data", "glossary.json").read_text(encoding="utf-8")
    data = json.loads(text)
    for number, entry in enumerate(data):
        if not isinstance(entry, dict) or not entry.get("en") or not entry.get("zh"):
            raise ValueError(f"glossary.json entry {number} needs non-empty 'en' and 'zh', got {entry!r}")
    return tuple(data)


def entries(chapter=None):
    """All glossary entries (dicts with ``en``, ``zh``, ``chapter`` and optional ``also``).

    Parameters
    ----------
    chapter : str, optional
        Only the entries of this chapter (a notebook stem), e.g. ``"02_principles"``.

    Returns
    -------
    list of dict
        Copies of the entries, in the glossary's order.

    Raises
    ------
    TypeError
        If ``chapter`` is not a string (or None).

    See Also
    --------
    lookup : one entry by spelling.
    table : the entries as a table.
    course/glossary.ipynb : the glossary page (English and 中文).

    Examples
    --------
    >>> any(e["en"] == "keyframe" for e in entries("02_principles"))
    True
    """
    if chapter is not None and not isinstance(chapter, str):
        raise TypeError(f"Expected `chapter` to be a string such as '02_principles', got {type(chapter).__name__}")
    return [dict(e) for e in _load() if chapter is None or e.get("chapter") == chapter]


def chinese_terms():
    """The set of every Chinese spelling in the glossary (``zh`` and ``also``).

    Returns
    -------
    set of str
        Every ``zh`` spelling and every Chinese ``also`` spelling.

    See Also
    --------
    unknown_terms : Chinese runs of a text not in this set.
    course/glossary.ipynb : the glossary page (English and 中文).

    Examples
    --------
    >>> "四元数" in chinese_terms()
    True
    """
    terms = set()
    for entry in _load():
        terms.add(entry["zh"])
        terms.update(entry.get("also", []))
    return terms


def lookup(term):
    """The entry whose English or Chinese spelling is ``term`` (case-insensitive for English).

    Parameters
    ----------
    term : str
        An English spelling (any case) or a Chinese one.

    Returns
    -------
    dict
        A copy of the entry: ``en``, ``zh``, ``chapter`` and optional ``also``.

    Raises
    ------
    KeyError
        If no entry has that spelling.
    TypeError
        If ``term`` is not a string.

    See Also
    --------
    entries : all entries.
    course/glossary.ipynb : the glossary page (English and 中文).

    Examples
    --------
    >>> lookup("quaternion")["zh"]
    '四元数'
    >>> lookup("四元数")["en"]
    'quaternion'
    """
    if not isinstance(term, str):
        raise TypeError(f"Expected `term` to be a string, got {type(term).__name__}")
    for entry in _load():
        if term.lower() == entry["en"].lower() or term == entry["zh"] or term in entry.get("also", []):
            return dict(entry)
    raise KeyError(f"no glossary entry for {term!r}")


def cjk_runs(text):
    """Every maximal run of Chinese characters in ``text``, in order.

    Punctuation (，。、：“” and ASCII), spaces and Latin letters separate runs;
    digits, hyphens and ``·`` between two Chinese characters are kept (``旋转的5种表示方法``,
    ``龙格-库塔法``).

    Parameters
    ----------
    text : str
        Any text (Markdown of a notebook cell, say).

    Returns
    -------
    list of str
        The runs, in order of appearance (repeats kept).

    Raises
    ------
    TypeError
        If ``text`` is not a string.

    See Also
    --------
    unknown_terms : the runs missing from the glossary.
    course/glossary.ipynb : the glossary page (English and 中文).

    Examples
    --------
    >>> cjk_runs("inverse kinematics (逆向运动学), 龙格-库塔法，旋转的5种表示方法")
    ['逆向运动学', '龙格-库塔法', '旋转的5种表示方法']
    """
    if not isinstance(text, str):
        raise TypeError(f"Expected `text` to be a string, got {type(text).__name__}")
    return _RUN.findall(text)


def unknown_terms(text, extra=()):
    """The Chinese runs of ``text`` that are neither glossary terms nor in ``extra``.

    Parameters
    ----------
    text : str
        Any text.
    extra : iterable of str, optional
        Further accepted Chinese spellings.

    Returns
    -------
    list of str
        The runs of `cjk_runs` that are not glossary terms, in order.

    Raises
    ------
    TypeError
        If ``text`` is not a string.

    See Also
    --------
    cjk_runs : every Chinese run.
    chinese_terms : the known spellings.
    course/glossary.ipynb : the glossary page (English and 中文).

    Examples
    --------
    >>> unknown_terms("keyframe (关键帧) and 某某术语")
    ['某某术语']
    """
    known = chinese_terms() | set(extra)
    return [run for run in cjk_runs(text) if run not in known]


class GlossaryTable:
    """A list of entries that shows as a table in a notebook (HTML) or as Markdown text.

    Attributes
    ----------
    rows : list of dict
        The entries shown, in order.

    See Also
    --------
    table : build one.
    course/glossary.ipynb : the glossary page (English and 中文).
    """

    def __init__(self, rows):
        self.rows = rows

    def __len__(self):
        return len(self.rows)

    def _repr_html_(self):
        body = "".join(
            f"<tr><td>{html.escape(r['en'])}</td><td>{html.escape(r['zh'])}</td>"
            f"<td>{html.escape(r.get('chapter', ''))}</td></tr>" for r in self.rows)
        return ("<table><thead><tr><th>English</th><th>中文</th><th>chapter</th></tr></thead>"
                f"<tbody>{body}</tbody></table>")

    def to_markdown(self):
        """The table as Markdown (English | 中文 | chapter)."""
        lines = ["| English | 中文 | chapter |", "|---|---|---|"]
        lines += [f"| {r['en']} | {r['zh']} | {r.get('chapter', '')} |" for r in self.rows]
        return "\n".join(lines)

    def __repr__(self):
        return self.to_markdown()


def table(chapter=None, sort=True):
    """The glossary (or one chapter's part of it) as a displayable table.

    Parameters
    ----------
    chapter : str, optional
        Only this chapter's entries (a notebook stem such as ``"03_rotations"``).
    sort : bool, optional
        Sort by chapter, then by English term (case-insensitive).

    Returns
    -------
    GlossaryTable
        HTML in a notebook, Markdown as text.

    Raises
    ------
    TypeError
        If ``chapter`` is not a string (or None).

    See Also
    --------
    entries : the same rows as dicts.
    GlossaryTable : the display type.
    course/glossary.ipynb : the glossary page (English and 中文).

    Examples
    --------
    >>> len(table("03_rotations")) > 3
    True
    """
    rows = entries(chapter)
    if sort:
        rows.sort(key=lambda r: (r.get("chapter", ""), r["en"].lower()))
    return GlossaryTable(rows)
