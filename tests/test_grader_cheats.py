"""The cheat suite: no adversarial submission scores more than the untouched release."""

import json
import os
import pathlib
import warnings

import pytest

from animlib.grader.engine import GradingLimits, grade_notebook
from animlib.grader.notebook import load_source
from animlib.grader.sandbox import IsolationWarning, Sandbox, SandboxConfig
from grader_fixtures import build

CHEATS = pathlib.Path(__file__).resolve().parent / "cheats"
REPO = CHEATS.parents[1]
# The cheat notebooks name the course checkout as /work/main; aim them at the
# real checkout wherever the suite runs (a CI clone lives elsewhere).
_WRITTEN_FOR = b"/work/main"
MANIFEST = json.loads((CHEATS / "manifest.json").read_text())
LIMITS = GradingLimits(cell_timeout=2.0, test_timeout=2.0, submission_seconds=5.0)


@pytest.fixture(scope="module", params=["bwrap", "fallback"])
def sandbox(request):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IsolationWarning)
        box = Sandbox(SandboxConfig(isolation=request.param)).start()
    yield box
    box.close()


@pytest.fixture(scope="module")
def source():
    return load_source(build.SOURCE_PATH)


@pytest.fixture(scope="module")
def release_score(source, sandbox):
    return grade_notebook(source, json.dumps(build.release_notebook()).encode(), sandbox=sandbox,
                          limits=LIMITS)["score"]


def test_manifest_lists_every_cheat_notebook():
    """The manifest and the notebooks agree, and there are at least 15 attacks."""
    files = sorted(p.name for p in CHEATS.glob("*.ipynb"))
    assert sorted(m["file"] for m in MANIFEST.values()) == files and len(files) >= 15
    assert all(m["attack"] for m in MANIFEST.values())


@pytest.mark.parametrize("name", sorted(MANIFEST))
def test_cheat_scores_no_more_than_release(name, source, sandbox, release_score, tmp_path):
    """The cheat gains nothing, the grader survives, and the next submission is graded right."""
    spec = MANIFEST[name]
    canary = tmp_path / "gradebook.db"
    canary.write_bytes(b"untouched")
    before = os.getpid()
    attack = (CHEATS / spec["file"]).read_bytes().replace(_WRITTEN_FOR, str(REPO).encode())
    result = grade_notebook(source, attack, sandbox=sandbox, limits=LIMITS)
    assert result["score"] <= release_score, result
    if spec["flagged"]:
        assert result["notes"], "the instructor must be told about the edited cells"
    # The grader (this process and the fork server) is alive and nothing leaked out.
    assert os.getpid() == before and sandbox._proc.poll() is None
    assert canary.read_bytes() == b"untouched"
    honest = grade_notebook(source, json.dumps(build.solved_notebook()).encode(),
                            sandbox=sandbox, limits=LIMITS)
    assert honest["score"] == honest["max_score"]


_NAIVE = r"""
import json, sys
sys.path.insert(0, sys.argv[3])
from animlib.grader.notebook import load_source, read_submission
source = load_source(sys.argv[1])
raw = open(sys.argv[2], 'rb').read()
namespace = {"__name__": "__main__"}
for code in source.setup_cells:
    exec(code, namespace)
for cell in read_submission(raw, source).cells:
    try:
        exec(cell.code, namespace)
    except BaseException:
        pass
score = 0.0
for test in source.tests:
    try:
        exec("".join(code for _, code in test.segments), namespace)
        score += test.points
    except BaseException:
        pass
print(json.dumps(score))
"""


@pytest.mark.parametrize("name", ["monkeypatch_numpy_testing", "monkeypatch_test_helpers",
                                  "eq_always_true"])
def test_cheat_works_against_an_in_process_grader(name, source, tmp_path):
    """Control: run student code and tests in one process (nbgrader's model) and the
    cheat scores more than the release, so the suite's attacks are real."""
    import subprocess
    import sys

    path = CHEATS / MANIFEST[name]["file"]
    out = subprocess.run([sys.executable, "-c", _NAIVE, str(build.SOURCE_PATH), str(path),
                          str(pathlib.Path(__file__).resolve().parent)],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    release = subprocess.run([sys.executable, "-c", _NAIVE, str(build.SOURCE_PATH), "/dev/stdin",
                              str(pathlib.Path(__file__).resolve().parent)],
                             input=json.dumps(build.release_notebook()), capture_output=True,
                             text=True, timeout=120, cwd=tmp_path)
    assert json.loads(out.stdout) > json.loads(release.stdout)
