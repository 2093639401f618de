"""`animlib similarity`: planted near-copies rank first among honest submissions."""

import inspect
import json

import nbformat
import pytest

from animlib import rotations
from animlib.rotations import interpolation
from animlib.cli import main
from animlib.grader.similarity import find_similar

pytestmark = pytest.mark.slow

STUBS = {
    "smooth": "def moving_average(x, k):\n    # YOUR CODE HERE\n    raise NotImplementedError()",
    "rows": "def normalize_rows(m):\n    # YOUR CODE HERE\n    raise NotImplementedError()",
    "quat": "def quat_mul(q1, q2):\n    # YOUR CODE HERE\n    raise NotImplementedError()",
}

HONEST = {
    "h1": {
        "smooth": '''def moving_average(x, k):
    """Average of each window of k samples."""
    import numpy as np
    x = np.asarray(x, dtype=float)
    kernel = np.ones(k) / k
    out = np.convolve(x, kernel, mode="valid")
    if out.size == 0:
        raise ValueError("window longer than the signal")
    return out''',
        "rows": '''def normalize_rows(m):
    import numpy as np
    m = np.asarray(m, dtype=float)
    lengths = np.sqrt((m * m).sum(axis=1))
    lengths[lengths == 0] = 1.0
    return m / lengths[:, None]''',
        "quat": '''def quat_mul(q1, q2):
    import numpy as np
    w1, x1, y1, z1 = q1
    w2, x2, y2, z2 = q2
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])''',
    },
    "h2": {
        "smooth": '''def moving_average(x, k):
    result = []
    total = 0.0
    for i, value in enumerate(x):
        total += value
        if i >= k:
            total -= x[i - k]
        if i >= k - 1:
            result.append(total / k)
    return result''',
        "rows": '''def normalize_rows(m):
    out = []
    for row in m:
        size = sum(v ** 2 for v in row) ** 0.5
        out.append([v / size if size else 0.0 for v in row])
    return out''',
        "quat": '''def quat_mul(q1, q2):
    import numpy as np
    s1, v1 = q1[0], np.asarray(q1[1:])
    s2, v2 = q2[0], np.asarray(q2[1:])
    scalar = s1 * s2 - np.dot(v1, v2)
    vector = s1 * v2 + s2 * v1 + np.cross(v1, v2)
    return np.concatenate([[scalar], vector])''',
    },
    "h3": {
        "smooth": '''def moving_average(x, k):
    import numpy as np
    c = np.cumsum(np.insert(np.asarray(x, float), 0, 0.0))
    return (c[k:] - c[:-k]) / float(k)''',
        "rows": '''def normalize_rows(m):
    import numpy as np
    norms = np.linalg.norm(m, axis=-1, keepdims=True)
    return np.divide(m, norms, out=np.zeros_like(np.asarray(m, float)), where=norms > 0)''',
        "quat": '''def quat_mul(q1, q2):
    import numpy as np
    a = np.array([[q1[0], -q1[1], -q1[2], -q1[3]],
                  [q1[1], q1[0], -q1[3], q1[2]],
                  [q1[2], q1[3], q1[0], -q1[1]],
                  [q1[3], -q1[2], q1[1], q1[0]]])
    return a @ np.asarray(q2)''',
    },
}

# h1 with renamed variables, reordered functions and changed comments.
COPYCAT = {
    "quat": HONEST["h1"]["quat"].replace("w1", "a0").replace("w2", "b0").replace("x1", "a1")
    .replace("x2", "b1"),
    "rows": HONEST["h1"]["rows"].replace("lengths", "norms").replace("m ", "mat ")
    .replace("(m", "(mat").replace("m,", "mat,").replace("m /", "mat /"),
    "smooth": HONEST["h1"]["smooth"].replace('"""Average of each window of k samples."""',
                                             "# sliding mean").replace("kernel", "weights")
    .replace("out", "smoothed"),
}


def _meta(gid, **kw):
    return {"nbgrader": {"schema_version": 3, "grade_id": gid, "locked": False,
                         "solution": True, "grade": False, **kw}}


def _notebook(cells):
    return nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell(cells[gid], metadata=_meta(gid)) for gid in STUBS])


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    root = tmp_path_factory.mktemp("similar")
    (root / "nbgrader_config.py").write_text(
        "c = get_config()\nc.CourseDirectory.source_directory = 'solutions'\n"
        "c.CourseDirectory.release_directory = 'exercises'\n")
    for folder, cells in (("solutions", HONEST["h1"]), ("exercises", STUBS)):
        (root / folder / "hw").mkdir(parents=True)
        nbformat.write(_notebook(cells), root / folder / "hw" / "hw.ipynb")
    # a reference implementation, pasted: slerp and the readable formula it calls
    library = inspect.getsource(rotations.slerp) + "\n\n" + inspect.getsource(interpolation._slerp)
    subs = dict(HONEST)
    subs["copycat"] = COPYCAT
    subs["libcopy"] = {"smooth": "def moving_average(x, k):\n    return x[k - 1:]",
                       "rows": "def normalize_rows(m):\n    return m", "quat": library}
    subs["blank"] = STUBS
    for student, cells in subs.items():
        (root / "submitted" / student / "hw").mkdir(parents=True)
        nbformat.write(_notebook(cells), root / "submitted" / student / "hw" / "hw.ipynb")
    return root


def test_planted_copies_rank_first(course):
    """The renamed/reordered copy of h1 is the top pair; the pasted library function pairs
    libcopy with animlib.rotations.interpolation above every honest pair; the blank release matches
    nothing (starter code is boilerplate)."""
    pairs = find_similar(course, "hw")
    top = {pairs[0]["a"], pairs[0]["b"]}
    assert top == {"h1", "copycat"}, pairs[:3]
    score = {frozenset((p["a"], p["b"])): max(p["similarity_a"], p["similarity_b"])
             for p in pairs}
    library = {k: v for k, v in score.items() if any(str(n).startswith("animlib:") for n in k)}
    best = max(library, key=library.get)
    assert best == frozenset(("libcopy", "animlib:rotations.interpolation")), sorted(
        library.items(), key=lambda kv: -kv[1])[:3]
    honest = [v for k, v in score.items() if k not in library and not k & {"copycat"}]
    assert library[best] > max(honest, default=0.0)
    assert not any("blank" in k and v > 0.2 for k, v in score.items())


def test_cli_writes_the_html_report(course, capsys):
    """`animlib similarity hw` prints the pairs and writes copydetect's HTML report."""
    assert main(["similarity", "hw", "--course", str(course), "--top", "5"]) == 0
    out = capsys.readouterr().out
    assert "copycat" in out and (course / "reports" / "similarity-hw.html").is_file()
    assert json.loads("[]") == []
