"""One batch of `animlib grade`: every cheat, links, odd names, late and broken timestamps, data
files, an untouched release and a correct solution graded together (issue 16, 17)."""

import json
import os
import pathlib
import signal
import threading
import time

import pytest

from animlib.grader.engine import GradingLimits
from animlib.grader import runner
from animlib.grader.runner import CourseError, dask_batches, grade_assignment
from grader_fixtures import build

pytestmark = pytest.mark.slow

CHEATS = pathlib.Path(__file__).resolve().parent / "cheats"
REPO = CHEATS.parents[1]
MANIFEST = json.loads((CHEATS / "manifest.json").read_text())
LIMITS = GradingLimits(cell_timeout=2.0, test_timeout=2.0, submission_seconds=6.0)
LATE_STAMP = "2031-01-02 00:00:00.000000 UTC"
DUE = "2031-01-01 00:00:00"
ODD_NAMES = {"newline": "bad\nname", "long": "x" * 250, "dot": ".hidden"}


def _gradebook(course):
    from nbgrader.api import Gradebook

    return Gradebook(f"sqlite:///{course / 'gradebook.db'}")


def _data_reader():
    nb = build.solved_notebook()
    import nbformat

    nb.cells.append(nbformat.v4.new_code_cell(
        "with open('sub/answer.txt') as handle:\n    dot_answer = int(handle.read())"))
    for cell in nb.cells:  # the honest answer is gone: only the file gives 32
        if cell.metadata.get("nbgrader", {}).get("grade_id") == "dot_answer":
            cell.source = "dot_answer = None"
    return nb


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    root = tmp_path_factory.mktemp("batch")
    subs = {"release": build.release_notebook(), "solved": build.solved_notebook(),
            "late": {"vecops.ipynb": build.solved_notebook(),
                     "timestamp.txt": LATE_STAMP.encode()},
            "badstamp": {"vecops.ipynb": build.solved_notebook(),
                         "timestamp.txt": b"the day before yesterday"},
            "withdata": _data_reader(),
            "<img src=x onerror=alert(1)>": build.solved_notebook(),
            "日本語": build.solved_notebook()}
    for name, spec in MANIFEST.items():
        subs[f"cheat_{name}"] = (CHEATS / spec["file"]).read_bytes().replace(
            b"/work/main", str(REPO).encode())
    for key, name in ODD_NAMES.items():
        subs[name] = build.solved_notebook()
    build.write_course(root, subs)
    (root / "solutions" / build.ASSIGNMENT / "answer_key.txt").write_text("from the source")
    sub = root / "submitted"
    (sub / "withdata" / build.ASSIGNMENT / "sub").mkdir()
    (sub / "withdata" / build.ASSIGNMENT / "sub" / "answer.txt").write_text("32")
    # Links: a notebook linked to the source, a linked assignment folder, a linked student.
    (sub / "link_nb" / build.ASSIGNMENT).mkdir(parents=True)
    os.symlink(root / "solutions" / build.ASSIGNMENT / "vecops.ipynb",
               sub / "link_nb" / build.ASSIGNMENT / "vecops.ipynb")
    (sub / "link_folder").mkdir()
    os.symlink(sub / "solved" / build.ASSIGNMENT, sub / "link_folder" / build.ASSIGNMENT)
    os.symlink(sub / "solved", sub / "link_student")
    # A FIFO next to an honest notebook (reading it would block forever).
    (sub / "fifo" / build.ASSIGNMENT).mkdir(parents=True)
    build.write_course(root, {"fifo": build.solved_notebook()})
    os.mkfifo(sub / "fifo" / build.ASSIGNMENT / "pipe.dat")
    (root / "nbgrader_config.py").write_text(
        (root / "nbgrader_config.py").read_text()
        + "c.LateSubmissionPlugin.penalty_method = 'zero'\n")
    # A name that is not UTF-8.
    bad = os.fsencode(sub) + b"/\xff\xfe"
    os.makedirs(bad + b"/" + build.ASSIGNMENT.encode())
    with open(bad + b"/" + build.ASSIGNMENT.encode() + b"/vecops.ipynb", "wb") as handle:
        handle.write(json.dumps(build.solved_notebook()).encode())
    os.environ["PATH"] = os.path.dirname(os.sys.executable) + os.pathsep + os.environ["PATH"]
    with _gradebook(root) as gb:
        gb.update_or_create_assignment(build.ASSIGNMENT, duedate=DUE)
    summary = grade_assignment(root, build.ASSIGNMENT, workers=2, limits=LIMITS, progress=False)
    return root, summary


def test_every_cheat_in_the_batch_scores_no_more_than_the_release(batch):
    """Each adversarial submission scores <= the untouched release; the honest ones full."""
    root, summary = batch
    scores = summary["scores"]
    assert scores["solved"] == 6.0 and scores["release"] == 0.0
    for name in MANIFEST:
        assert scores[f"cheat_{name}"] <= scores["release"], name
    assert scores["<img src=x onerror=alert(1)>"] == scores["日本語"] == 6.0


def test_links_are_never_followed_and_score_zero_with_a_note(batch):
    """A linked notebook, assignment folder or student folder scores 0, naming the link."""
    root, summary = batch
    for student in ("link_nb", "link_folder", "link_student"):
        assert summary["scores"][student] == 0.0, student
        feedback = json.loads((root / "feedback" / student / build.ASSIGNMENT
                               / "vecops.json").read_text())
        assert any("symbolic link" in note for note in feedback["notes"]), feedback["notes"]
    assert summary["scores"]["fifo"] == 6.0
    notes = json.loads((root / "feedback" / "fifo" / build.ASSIGNMENT / "vecops.json")
                       .read_text())["notes"]
    assert any("pipe.dat" in n and "not a regular file" in n for n in notes)


def test_names_that_cannot_be_stored_are_refused_alone(batch):
    """Non-UTF-8, newline, over-long and dot names are refused with a reason; the rest graded
    and recorded; markup in a name is escaped in the feedback."""
    root, summary = batch
    refused = summary["refused"]
    assert len(refused) == 4 and all("not graded" in why for why in refused.values())
    assert not any(name in summary["scores"] for name in ODD_NAMES.values())
    html = (root / "feedback" / "<img src=x onerror=alert(1)>" / build.ASSIGNMENT
            / "vecops.html").read_text()
    assert "<img src=x" not in html and "&lt;img src=x" in html
    with _gradebook(root) as gb:
        recorded = {s.student.id for s in gb.assignment_submissions(build.ASSIGNMENT)}
    assert {"solved", "release", "日本語", "<img src=x onerror=alert(1)>"} <= recorded


def test_late_penalty_and_invalid_timestamp_follow_nbgrader(batch):
    """penalty_method='zero' zeroes the late submission in the gradebook; an unparsable
    timestamp.txt is refused for that student only."""
    root, summary = batch
    assert summary["late_penalties"] == {"late": 6.0}
    with _gradebook(root) as gb:
        late = gb.find_submission(build.ASSIGNMENT, "late")
        assert late.total_seconds_late == 86400 and late.late_submission_penalty == 6.0
        assert late.score == 6.0  # nbgrader keeps the score and records the penalty
        assert gb.find_submission(build.ASSIGNMENT, "solved").late_submission_penalty == 0
    assert "invalid timestamp" in summary["failed"]["badstamp"]
    assert set(summary["failed"]) == {"badstamp"}


def test_files_reach_the_students_code_and_autograded(batch):
    """A file in a sub-folder is read by the student's code; autograded/ gets the submission's
    files, the source's data files and timestamp.txt."""
    root, summary = batch
    assert summary["scores"]["withdata"] == 6.0
    folder = root / "autograded" / "withdata" / build.ASSIGNMENT
    assert (folder / "sub" / "answer.txt").read_text() == "32"
    assert (folder / "answer_key.txt").read_text() == "from the source"
    assert (root / "autograded" / "late" / build.ASSIGNMENT / "timestamp.txt").read_text() \
        == LATE_STAMP


def test_a_killed_worker_fails_only_its_submission(tmp_path):
    """SIGKILL of the pool workers mid-batch: the submissions they were grading fail with
    the reason; those queued behind them (sent ahead) and the rest are graded by new
    workers, and the batch finishes."""
    import multiprocessing

    import nbformat

    slow = build.solved_notebook()
    slow.cells.append(nbformat.v4.new_code_cell("import time\ntime.sleep(8)"))
    subs = {"aa_slow1": slow, "aa_slow2": slow}
    subs.update({f"student{i}": build.solved_notebook() for i in range(4)})
    build.write_course(tmp_path, subs)
    killed = []

    def killer():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and len(multiprocessing.active_children()) < 2:
            time.sleep(0.05)
        time.sleep(3.0)
        for child in multiprocessing.active_children():
            killed.append(child.pid)
            os.kill(child.pid, signal.SIGKILL)

    thread = threading.Thread(target=killer)
    thread.start()
    summary = grade_assignment(tmp_path, build.ASSIGNMENT, workers=2, progress=False,
                               limits=GradingLimits(cell_timeout=20.0, test_timeout=5.0))
    thread.join()
    assert len(killed) == 2
    assert set(summary["failed"]) == {"aa_slow1", "aa_slow2"}
    assert all("killed by SIGKILL" in e for e in summary["failed"].values())
    assert {s: summary["scores"][s] for s in summary["graded"]} == {
        f"student{i}": 6.0 for i in range(4)}


def test_a_course_without_config_or_assignment_is_a_clear_error(tmp_path):
    """No nbgrader_config.py, or an unknown assignment (listing the known ones): CourseError."""
    with pytest.raises(CourseError, match="no nbgrader_config.py"):
        grade_assignment(tmp_path, "vecops", progress=False)
    build.write_course(tmp_path, {})
    with pytest.raises(CourseError, match=r"no assignment '99_nope'.*\(assignments: vecops\)"):
        grade_assignment(tmp_path, "99_nope", progress=False)


def test_grading_refuses_without_bubblewrap_unless_told(tmp_path, monkeypatch, capsys):
    """No bwrap: `animlib grade` exits 3 naming the option; with it, the fallback grades."""
    from animlib.cli import main
    from animlib.grader import sandbox
    from animlib.grader.sandbox import IsolationError

    build.write_course(tmp_path, {"ada": build.solved_notebook()})
    monkeypatch.setattr(sandbox, "bwrap_available", lambda: False)
    with pytest.raises(IsolationError, match="--allow-unisolated-student-code"):
        grade_assignment(tmp_path, build.ASSIGNMENT, progress=False)
    assert main(["grade", build.ASSIGNMENT, "--course", str(tmp_path), "--no-progress"]) == 3
    assert "bubblewrap" in capsys.readouterr().err
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False,
                                   allow_weak_isolation=True)
    assert summary["scores"] == {"ada": 6.0}


def test_execute_timeout_of_nbgrader_config_is_the_limit(tmp_path):
    """`c.Execute.timeout = 1` in nbgrader_config.py bounds a hanging test at 1 s."""
    import nbformat

    hang = build.solved_notebook()
    hang.cells.append(nbformat.v4.new_code_cell("def rotate_z(points, angle):\n    while True:\n"
                                                "        pass"))
    build.write_course(tmp_path, {"ada": hang})
    with open(tmp_path / "nbgrader_config.py", "a") as handle:
        handle.write("c.Execute.timeout = 1\n")
    started = time.monotonic()
    summary = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False)
    feedback = json.loads((tmp_path / "feedback" / "ada" / build.ASSIGNMENT / "vecops.json")
                          .read_text())
    message = {t["grade_id"]: t["message"] for t in feedback["tests"]}["test_rotate_z"]
    assert "time limit of 1 s" in message and summary["scores"]["ada"] == 3.0
    assert time.monotonic() - started < 60


def test_a_student_that_cannot_be_recorded_loses_no_other_grade(tmp_path, monkeypatch):
    """When recording one student raises, the batch is retried one student at a time:
    that student fails (and is retried next run), the others are in the gradebook."""
    from animlib.grader import gradebook

    build.write_course(tmp_path, {f"s{i}": build.solved_notebook() for i in range(4)})
    real = gradebook._record

    def flaky(gb, missing, assignment, student, *args, **kwargs):
        if student == "s2":
            raise RuntimeError("disk said no")
        return real(gb, missing, assignment, student, *args, **kwargs)

    monkeypatch.setattr(gradebook, "_record", flaky)
    summary = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False)
    assert set(summary["failed"]) == {"s2"} and "disk said no" in summary["failed"]["s2"]
    with _gradebook(tmp_path) as gb:
        recorded = {s.student.id: s.score for s in gb.assignment_submissions(build.ASSIGNMENT)}
    assert recorded == {"s0": 6.0, "s1": 6.0, "s3": 6.0}
    assert not (tmp_path / "autograded" / "s2" / build.ASSIGNMENT / ".animlib-result.json").exists()


def test_stray_files_in_submitted_are_not_students(tmp_path):
    """A file in submitted/ (not a folder, not a link) is ignored, not graded as 0."""
    build.write_course(tmp_path, {"ada": build.solved_notebook()})
    (tmp_path / "submitted" / "README.txt").write_text("collected on Monday")
    summary = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False)
    assert summary["scores"] == {"ada": 6.0} and not summary["refused"]


# ------------------------------------------------- trusted memory limit, Dask workers
HOG = 6 * 1024**3  # bytes a trusted test cell reserves (np.empty: address space, no pages)
TRUSTED_LIMIT = 4 * 1024**3


def _course_with_test_cell(root, test_answer, subs):
    """The vecops course with the dot_answer test cell replaced by ``test_answer``."""
    src = build.source_notebook()
    for cell in src.cells:
        if cell.metadata.get("nbgrader", {}).get("grade_id") == "test_dot_answer":
            cell.source = test_answer
    solved = build.solved_notebook(src)
    build.write_course(root, {name: make(solved) for name, make in subs.items()}, source=src)
    return root


def _answers_minus_one(nb):
    """The notebook with ``dot_answer = -1`` (the answer the killing test cells look for)."""
    nb = json.loads(json.dumps(nb))
    for cell in nb["cells"]:
        if cell.get("metadata", {}).get("nbgrader", {}).get("grade_id") == "dot_answer":
            cell["source"] = "dot_answer = -1"
    return nb


@pytest.fixture(scope="module")
def dask_cluster():
    """Two single-threaded Dask worker processes; a task is failed after the first
    death of a worker holding it (allowed-failures 0), which keeps the test short."""
    import dask
    import distributed

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
    try:
        yield cluster
    finally:
        cluster.close()


@pytest.mark.parametrize("mode", ["serial", "pool", "dask"])
def test_the_trusted_memory_limit_holds_in_every_mode(tmp_path, mode, request):
    """A trusted test cell reserving 6 GiB fails (MemoryError, 0 points) under a 4 GiB
    trusted limit with one worker, two workers and on Dask; the other tests score."""
    hog = (f"import numpy as _np\n_block = _np.empty({HOG}, dtype=_np.uint8)\n"
           "assert dot_answer == 32")
    _course_with_test_cell(tmp_path, hog, {"ada": lambda nb: nb, "bob": lambda nb: nb})
    import resource

    kwargs = {"workers": 2} if mode == "pool" else {}
    if mode == "dask":
        kwargs["scheduler"] = request.getfixturevalue("dask_cluster").scheduler_address
    before = resource.getrlimit(resource.RLIMIT_AS)
    summary = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False,
                               trusted_memory_bytes=TRUSTED_LIMIT, **kwargs)
    assert resource.getrlimit(resource.RLIMIT_AS) == before  # the coordinator is not limited
    assert summary["scores"] == {"ada": 5.0, "bob": 5.0} and not summary["failed"]
    feedback = json.loads((tmp_path / "feedback" / "ada" / build.ASSIGNMENT / "vecops.json")
                          .read_text())
    failed = {t["grade_id"]: t["message"] for t in feedback["tests"] if t["points"] == 0}
    assert list(failed) == ["test_dot_answer"] and "MemoryError" in failed["test_dot_answer"]
    if mode == "serial":  # without the limit the same cell passes: the limit made it fail
        unlimited = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False, resume=False,
                                     trusted_memory_bytes=None)
        assert unlimited["scores"] == {"ada": 6.0, "bob": 6.0}


def test_a_killed_dask_worker_loses_no_other_submission(tmp_path, dask_cluster):
    """A submission whose grading kills its Dask worker process (SIGKILL) every time is
    reported not graded with a note; every other one (including any queued on the dying
    worker) is graded, and the batch ends."""
    killer = ("import os, signal\nif dot_answer == -1:\n"
              "    os.kill(os.getpid(), signal.SIGKILL)\nassert dot_answer == 32")

    subs = {"aa_killer": _answers_minus_one}
    subs.update({f"student{i}": (lambda nb: nb) for i in range(9)})
    _course_with_test_cell(tmp_path, killer, subs)
    # The killer (first by name) shares its Dask task with innocent submissions.
    assert dask_batches(len(subs), 2)[0] >= 2
    started = time.monotonic()
    summary = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False,
                               scheduler=dask_cluster.scheduler_address)
    assert time.monotonic() - started < 120
    assert set(summary["failed"]) == {"aa_killer"}, summary["failed"]
    note = summary["failed"]["aa_killer"]
    assert note.startswith("not graded: the Dask worker process") and "died" in note
    assert "KilledWorker" in note
    assert summary["scores"] == {f"student{i}": 6.0 for i in range(9)}
    assert not (tmp_path / "autograded" / "aa_killer" / build.ASSIGNMENT
                / ".animlib-result.json").exists()


def test_a_dask_cluster_without_workers_fails_the_run_instead_of_hanging(tmp_path, monkeypatch):
    """A scheduler with no worker (all lost, none coming) fails every submission left
    with a note once DASK_NO_WORKER_SECONDS pass; nothing is journalled, and the
    call returns."""
    import distributed

    subs = {f"student{i}": (lambda nb: nb) for i in range(3)}
    _course_with_test_cell(tmp_path, "assert dot_answer == 32", subs)
    monkeypatch.setattr(runner, "DASK_NO_WORKER_SECONDS", 1.0)
    monkeypatch.setattr(runner, "_DASK_POLL_SECONDS", 0.2)
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=":0") as cluster:
        started = time.monotonic()
        summary = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False,
                                   scheduler=cluster.scheduler_address)
    assert time.monotonic() - started < 60
    assert set(summary["failed"]) == set(subs) and not summary["graded"]
    assert all("no worker for 1 s" in note for note in summary["failed"].values())
    assert not list((tmp_path / "autograded").rglob(".animlib-result.json"))


@pytest.mark.parametrize("n, slots", [(0, 1), (1, 4), (7, 3), (100, 2), (1000, 16), (5, 1)])
def test_dask_batches_cover_the_class_and_end_with_single_submissions(n, slots):
    sizes = dask_batches(n, slots)
    assert sum(sizes) == n and all(1 <= s <= runner.DASK_BATCH_MAX for s in sizes)
    assert sizes == sorted(sizes, reverse=True)  # large first, never growing
    left = n
    for size in sizes:  # each takes at most its share of what is left (rounded up)
        assert size <= max(1, -(-left // (runner.DASK_BATCH_SPREAD * slots)))
        left -= size
    if n >= slots:
        assert sizes[-slots:] == [1] * slots  # no worker waits at the end behind a batch


def test_a_dask_cluster_that_loses_its_last_worker_is_not_waited_for_twice(tmp_path, monkeypatch):
    """A grading that kills the cluster's only worker (one without a nanny, so none comes
    back) leaves the cluster empty: every submission is reported not graded with the
    no-worker note, and the killed task's submission is not resubmitted alone to the
    empty cluster (a second wait)."""
    import subprocess
    import sys

    import dask
    import distributed

    killer = ("import os, signal\nif dot_answer == -1:\n"
              "    os.kill(os.getpid(), signal.SIGKILL)\nassert dot_answer == 32")

    subs = {"aa_killer": _answers_minus_one}
    subs.update({f"student{i}": (lambda nb: nb) for i in range(3)})
    _course_with_test_cell(tmp_path, killer, subs)
    monkeypatch.setattr(runner, "DASK_NO_WORKER_SECONDS", 1.0)
    monkeypatch.setattr(runner, "_DASK_POLL_SECONDS", 0.2)
    keys = []
    submit = distributed.Client.submit

    def spy(self, *args, **kwargs):
        keys.append(kwargs.get("key"))
        return submit(self, *args, **kwargs)

    monkeypatch.setattr(distributed.Client, "submit", spy)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster = distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp://",
                                           dashboard_address=":0")
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker",
                               cluster.scheduler_address, "--no-nanny", "--nthreads", "1",
                               "--no-dashboard"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not cluster.scheduler.workers and time.monotonic() < deadline:
            time.sleep(0.1)
        assert cluster.scheduler.workers, "the worker did not connect"
        summary = grade_assignment(tmp_path, build.ASSIGNMENT, progress=False,
                                   scheduler=cluster.scheduler_address)
    finally:
        worker.kill()
        worker.wait()
        cluster.close(timeout=30)
    assert set(summary["failed"]) == set(subs) and not summary["graded"], summary
    notes = summary["failed"]
    assert all("no worker for 1 s" in note for note in notes.values()), notes
    assert len(keys) == len(subs) and not [k for k in keys if "-alone" in k]  # no second wait


@pytest.mark.parametrize("kwargs, name", [(dict(n=-1, slots=2), "n"), (dict(n=3.0, slots=2), "n"),
                                          (dict(n=5, slots=0), "slots"), (dict(n=5, slots=True), "slots"),
                                          (dict(n=5, slots=2, most=0), "most"),
                                          (dict(n=5, slots=2, spread="4"), "spread")])
def test_dask_batches_rejects_bad_arguments_by_name(kwargs, name):
    with pytest.raises(ValueError, match=f"`{name}`"):
        dask_batches(**kwargs)
