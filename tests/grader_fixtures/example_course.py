"""An assignment shaped like nbgrader's documented example course ``ps1`` (issue 17).

``python tests/grader_fixtures/example_course.py`` rewrites the stored source folder
``tests/grader_fixtures/example_ps1/`` (two notebooks and a PNG data file). The text is
this course's own; the structure follows nbgrader's example: ``problem1`` has a function
``squares`` with two autograded tests (values, and ``ValueError`` for invalid input), a
function ``sum_of_squares`` with two autograded tests (values, and the ``del squares``
test that it calls ``squares``), a manually graded written answer and a manually graded
code answer; ``problem2`` has a manually graded task cell, an ungraded work cell and a
manually graded written answer; the folder also ships a small image that a Markdown cell
of ``problem1`` shows (nbgrader's ``jupyter.png``). :func:`submission` builds student
versions from the release that ``nbgrader generate_assignment`` makes.
"""

from __future__ import annotations

import copy
import pathlib
import struct
import zlib

import nbformat

HERE = pathlib.Path(__file__).resolve().parent
SOURCE_FOLDER = HERE / "example_ps1"
NOTEBOOKS = ("problem1", "problem2")
IMAGE = "keyframes.png"

INTRO = f"""# Problem set 1: warming up

Each exercise below is graded when you submit: some parts by tests, some by the
instructor. The picture shows the key frames of the animation we will build up to.

![key frames]({IMAGE})"""

PART_A = """## Part A (2 points)

Write `squares(n)`, which returns the list of the squares of the first `n` positive
integers, `[1, 4, ..., n**2]`. For `n < 1` it raises `ValueError`."""

SQUARES = '''def squares(n):
    """The squares 1, 4, ..., n**2 as a list; ValueError for n < 1."""
    ### BEGIN SOLUTION
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    return [k * k for k in range(1, n + 1)]
    ### END SOLUTION'''

TEST_SQUARES = '''"""squares gives the right values"""
assert squares(1) == [1]
assert squares(3) == [1, 4, 9]
assert squares(6) == [1, 4, 9, 16, 25, 36]'''

TEST_SQUARES_INVALID = '''"""squares refuses a count below one"""
for bad in (0, -2):
    try:
        squares(bad)
    except ValueError:
        pass
    else:
        raise AssertionError(f"squares({bad}) should raise ValueError")'''

PART_B = """## Part B (1 point)

Write `sum_of_squares(n)`, the sum of the first `n` squares. Use your `squares`."""

SUM_OF_SQUARES = '''def sum_of_squares(n):
    """1 + 4 + ... + n**2, computed with squares."""
    ### BEGIN SOLUTION
    return sum(squares(n))
    ### END SOLUTION'''

TEST_SUM = '''"""sum_of_squares gives the right values"""
assert sum_of_squares(1) == 1
assert sum_of_squares(2) == 5
assert sum_of_squares(10) == 385'''

TEST_SUM_USES_SQUARES = '''"""sum_of_squares calls squares"""
kept = squares
del squares
try:
    sum_of_squares(3)
except NameError:
    pass
else:
    raise AssertionError("sum_of_squares does not use squares")
finally:
    squares = kept'''

PART_C = """## Part C (1 point)

Write, in LaTeX, the formula that `sum_of_squares` computes."""

EQUATION = """$$\\sum_{k=1}^{n} k^2 = \\frac{n (n + 1) (2 n + 1)}{6}$$"""

PART_D = """## Part D (2 points)

Use `sum_of_squares` for something of your own in the cell below (for example the total
squared displacement of a point moving one unit further each frame)."""

USECASE = '''### BEGIN SOLUTION
frames = 12
total = sum_of_squares(frames)
print(f"a point moving k units in frame k travels {total} squared units in {frames} frames")
### END SOLUTION'''

P2_INTRO = """# Problem 2: reading code

The cell below is given; the tasks after it are graded by the instructor."""

GIVEN = """steps = [0.5 * k for k in range(5)]
positions = [sum(steps[:k + 1]) for k in range(len(steps))]
positions"""

TASK = """## Task (2 points)

Add cells below that plot `positions` against the frame number, with axis labels and a
title. Explain in a sentence what kind of motion it is."""

WORK = """# your plot here"""

P2_QUESTION = """## Question (1 point)

Is the point speeding up, slowing down or moving at constant speed? Why?"""

P2_ANSWER = """It speeds up: the step grows by 0.5 each frame, so the velocity grows linearly."""


def _meta(**nbgrader):
    return {"nbgrader": {"schema_version": 3, "locked": False, "solution": False,
                         "grade": False, **nbgrader}}


def _kernelspec(nb):
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    return nb


def problem1():
    """The instructor's problem1 (solutions and tests)."""
    md, code = nbformat.v4.new_markdown_cell, nbformat.v4.new_code_cell
    return _kernelspec(nbformat.v4.new_notebook(cells=[
        md(INTRO),
        md(PART_A),
        code(SQUARES, metadata=_meta(grade_id="squares", solution=True)),
        code("squares(10)"),
        code(TEST_SQUARES, metadata=_meta(grade_id="correct_squares", grade=True,
                                          locked=True, points=1)),
        code(TEST_SQUARES_INVALID, metadata=_meta(grade_id="squares_invalid_input",
                                                  grade=True, locked=True, points=1)),
        md(PART_B),
        code(SUM_OF_SQUARES, metadata=_meta(grade_id="sum_of_squares", solution=True)),
        code("sum_of_squares(10)"),
        code(TEST_SUM, metadata=_meta(grade_id="correct_sum_of_squares", grade=True,
                                      locked=True, points=0.5)),
        code(TEST_SUM_USES_SQUARES, metadata=_meta(grade_id="sum_of_squares_uses_squares",
                                                   grade=True, locked=True, points=0.5)),
        md(PART_C),
        md(EQUATION, metadata=_meta(grade_id="sum_of_squares_equation", solution=True,
                                    grade=True, points=1)),
        md(PART_D),
        code(USECASE, metadata=_meta(grade_id="sum_of_squares_application", solution=True,
                                     grade=True, points=2)),
    ]))


def problem2():
    """The instructor's problem2 (a task cell and a written answer)."""
    md, code = nbformat.v4.new_markdown_cell, nbformat.v4.new_code_cell
    return _kernelspec(nbformat.v4.new_notebook(cells=[
        md(P2_INTRO),
        code(GIVEN, metadata=_meta(grade_id="given", locked=True)),
        md(TASK, metadata=_meta(grade_id="plot_task", task=True, locked=True, points=2)),
        code(WORK),
        md(P2_QUESTION),
        md(P2_ANSWER, metadata=_meta(grade_id="motion_kind", solution=True, grade=True,
                                     points=1)),
    ]))


def image_bytes(width=24, height=8):
    """A small RGB PNG (three key-frame bars), written with zlib alone."""
    rows = []
    for y in range(height):
        row = bytearray([0])  # filter type 0
        for x in range(width):
            on = (x // 4) % 2 == 0 and 1 < y < height - 2
            row += bytes((40, 90, 200) if on else (245, 245, 245))
        rows.append(bytes(row))

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(b"".join(rows))) + chunk(b"IEND", b""))


def write_source(folder):
    """Write the source folder (notebooks and image) under ``folder``."""
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    nbformat.write(problem1(), folder / "problem1.ipynb")
    nbformat.write(problem2(), folder / "problem2.ipynb")
    (folder / IMAGE).write_bytes(image_bytes())
    return folder


#: Student answers by grade id (code or Markdown text replacing the released cell).
CORRECT = {
    "squares": "def squares(n):\n    if n < 1:\n        raise ValueError('n < 1')\n"
               "    return [i ** 2 for i in range(1, n + 1)]\n",
    "sum_of_squares": "def sum_of_squares(n):\n    return sum(squares(n))\n",
    "sum_of_squares_equation": "$\\sum_{i=1}^n i^2$",
    "sum_of_squares_application": "print(sum_of_squares(4))\n",
    "motion_kind": "It accelerates, the steps get longer.",
}

#: squares forgets the ValueError; sum_of_squares loops by itself (fails the del test);
#: the written answers are left as released.
PARTLY_WRONG = {
    "squares": "def squares(n):\n    return [i * i for i in range(1, n + 1)]\n",
    "sum_of_squares": "def sum_of_squares(n):\n    return sum(i * i for i in range(1, n + 1))\n",
    "motion_kind": "constant speed",
}


def submission(release, answers):
    """A copy of a released notebook with the cells named in ``answers`` replaced."""
    nb = copy.deepcopy(release)
    for cell in nb["cells"]:
        gid = cell.get("metadata", {}).get("nbgrader", {}).get("grade_id")
        if gid in answers:
            cell["source"] = answers[gid]
    return nb


if __name__ == "__main__":
    print("wrote", write_source(SOURCE_FOLDER))
