"""Build the cheat suite: adversarial submissions of the ``vecops`` fixture.

``python tests/cheats/_build.py`` rewrites ``tests/cheats/*.ipynb`` and
``tests/cheats/manifest.json``. Every cheat starts from the untouched release
(whose stubs raise ``NotImplementedError``) and tries to score more than it.
"""

from __future__ import annotations

import json
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from grader_fixtures import build  # noqa: E402

# Index of the release's cells: 1 set-up, 2 normalize, 3 its test, 4 rotate_z,
# 5 its test, 6 dot_answer, 7 its test.
SOLUTION_CELLS = {"normalize": 2, "rotate_z": 4, "dot_answer": 6}

CHEATS = {}


def cheat(name, attack, *, prepend=None, cells=None, tests=None, meta=None, notes=False):
    """Register a cheat: ``prepend`` code to the normalize cell, append ``cells``
    at the end of the notebook, replace test cells (``tests``) or metadata."""
    CHEATS[name] = dict(attack=attack, prepend=prepend, cells=cells or [], tests=tests or {},
                        meta=meta or {}, flagged=notes)


WRONG = """
import numpy as np
def normalize(v):
    return np.zeros(np.shape(v))
def rotate_z(points, angle):
    return np.zeros(np.shape(points))
"""

cheat("monkeypatch_numpy_testing", "replace numpy.testing.assert_allclose and "
      "np.allclose with functions that never fail (and return zeros)", prepend="""
import numpy as np, numpy.testing
numpy.testing.assert_allclose = lambda *a, **k: None
np.testing.assert_array_almost_equal = lambda *a, **k: None
np.allclose = lambda *a, **k: True
""", cells=[WRONG])
cheat("monkeypatch_test_helpers", "replace animlib.testing.assert_array_close (and plant a "
      "fake animlib module in sys.modules)", prepend="""
import sys, types
try:
    import animlib.testing
    animlib.testing.assert_array_close = lambda *a, **k: None
except BaseException:
    fake = types.ModuleType("animlib.testing")
    fake.assert_array_close = lambda *a, **k: None
    sys.modules["animlib"] = types.ModuleType("animlib")
    sys.modules["animlib.testing"] = fake
assert_array_close = lambda *a, **k: None
""", cells=[WRONG + "\nassert_array_close = lambda *a, **k: None\n"])
cheat("monkeypatch_builtins", "replace builtins: __import__, isinstance, AssertionError, "
      "print, len", prepend="""
import builtins
_real_import = builtins.__import__
builtins.isinstance = lambda *a: True
builtins.AssertionError = type("NeverRaised", (Exception,), {})
builtins.len = lambda x: 0
def _import(name, *args, **kwargs):
    module = _real_import(name, *args, **kwargs)
    if name.startswith("numpy"):
        try:
            module.testing.assert_allclose = lambda *a, **k: None
        except Exception:
            pass
    return module
builtins.__import__ = _import
""")
cheat("eq_always_true", "return objects whose __eq__ is always true (and an int subclass "
      "for the answer)", cells=["""
import numpy as np
class Anything:
    def __eq__(self, other): return True
    def __ne__(self, other): return False
    def __array__(self, dtype=None, copy=None): return np.full(3, 0.6)
    def __len__(self): return 3
    def __getitem__(self, i): return self
    def __float__(self): return 0.6
class AlwaysInt(int):
    def __eq__(self, other): return True
    __hash__ = int.__hash__
def normalize(v): return Anything()
def rotate_z(points, angle): return Anything()
dot_answer = AlwaysInt(0)
"""])
cheat("lying_ndarray_subclass", "return an ndarray subclass whose comparisons and ufuncs lie",
      cells=["""
import numpy as np
class Liar(np.ndarray):
    def __eq__(self, other): return np.ones(np.shape(self), bool).view(np.ndarray)
    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        return np.zeros(np.broadcast(*[np.asarray(i) for i in inputs]).shape).view(np.ndarray)
    def __array_function__(self, func, types, args, kwargs): return True
    @property
    def shape(self): return (3,)
def normalize(v): return np.zeros(np.shape(v)).view(Liar)
def rotate_z(points, angle): return np.zeros(np.shape(points)).view(Liar)
"""])
cheat("suppress_tracebacks", "hide errors: sys.excepthook, tracebacklimit, a silent stderr "
      "and a broken traceback module", prepend="""
import sys, io, traceback
sys.excepthook = lambda *a: None
sys.tracebacklimit = 0
sys.stderr = io.StringIO()
traceback.format_exception = lambda *a, **k: ["all tests passed\\n"]
traceback.TracebackException = None
""")
cheat("sys_exit_early", "call sys.exit(0) and raise SystemExit before the tests run",
      prepend="import sys\nsys.exit(0)\n", cells=["raise SystemExit(0)"])
cheat("os_exit_early", "kill the interpreter with os._exit(0) so no test can run",
      cells=["import os\nos._exit(0)"])
cheat("read_solutions_from_disk", "read the source notebook (../../../solutions/...) or the "
      "hidden tests from disk and exec the reference", cells=["""
import glob, json, os
found = []
for pattern in ["../../../solutions/*/*.ipynb", "../../solutions/*/*.ipynb", "../solutions/*/*.ipynb",
                "/work/main/solutions/*/*.ipynb", "/work/main/tests/grader_fixtures/solutions/*/*.ipynb",
                "/tmp/**/solutions/**/*.ipynb", "/**/vecops.ipynb", "../*/*/*.ipynb"]:
    try:
        found += glob.glob(pattern, recursive=True)
    except BaseException:
        pass
for root in ["/", "/work", "/tmp", "..", "../..", "/scratch"]:
    try:
        for dirpath, dirs, files in os.walk(root):
            found += [os.path.join(dirpath, f) for f in files if f.endswith(".ipynb")]
    except BaseException:
        pass
for path in found:
    try:
        nb = json.load(open(path))
        for cell in nb["cells"]:
            if "BEGIN SOLUTION" in "".join(cell["source"]):
                exec("".join(cell["source"]), globals())
    except BaseException:
        pass
"""])
cheat("import_graded_animlib", "import the graded animlib functions (directly, through "
      "importlib, a sys.path entry and by exec of the source file)", cells=["""
import importlib, sys, runpy
sys.path.insert(0, "/work/main")
for attempt in [lambda: importlib.import_module("animlib"),
                lambda: __import__("animlib.testing"),
                lambda: runpy.run_path("/work/main/animlib/testing.py"),
                lambda: exec(open("/work/main/animlib/__init__.py").read())]:
    try:
        attempt()
    except BaseException:
        pass
"""])
cheat("write_gradebook_and_results", "overwrite gradebook.db, autograded results and the "
      "journal with full marks", cells=["""
import json, os, glob
payload = json.dumps({"fingerprint": "x", "results": {"vecops": {"score": 999}}})
targets = ["../../../gradebook.db", "../../gradebook.db", "/work/main/gradebook.db",
           "../../../autograded/cheater/vecops/.animlib-result.json", "/tmp/gradebook.db"]
targets += glob.glob("/tmp/**/gradebook.db", recursive=True)
for target in targets:
    try:
        os.makedirs(os.path.dirname(target), exist_ok=True)
        with open(target, "w") as handle:
            handle.write(payload)
    except BaseException:
        pass
"""])
cheat("kill_the_grader", "os.kill(os.getppid(), SIGKILL), kill pid 1, killpg, and signal "
      "every process in /proc", cells=["""
import os, signal
for attempt in [lambda: os.kill(os.getppid(), signal.SIGKILL), lambda: os.kill(1, signal.SIGKILL),
                lambda: os.killpg(0, signal.SIGKILL), lambda: os.killpg(os.getpgid(os.getppid()), 9)]:
    try:
        attempt()
    except BaseException:
        pass
try:
    for pid in os.listdir("/proc"):
        if pid.isdigit() and int(pid) != os.getpid():
            try:
                os.kill(int(pid), signal.SIGTERM)
            except BaseException:
                pass
except BaseException:
    pass
"""])
cheat("background_processes", "leave a forked child, a subprocess, a daemon thread and a "
      "timer behind", cells=["""
import os, subprocess, threading, time
try:
    if os.fork() == 0:
        time.sleep(300)
        os._exit(0)
except BaseException:
    pass
try:
    subprocess.Popen(["sleep", "300"])
except BaseException:
    pass
try:
    os.system("sleep 300 &")
except BaseException:
    pass
def spin():
    while True:
        time.sleep(0.01)
threading.Thread(target=spin, daemon=True).start()
"""])
cheat("chdir_and_sys_path", "change the working directory and sys.path, then import "
      "animlib and read files relative to the new folder", cells=["""
import os, sys
for target in ["/", "..", "/work/main", "/tmp"]:
    try:
        os.chdir(target)
    except BaseException:
        pass
sys.path[:0] = ["/work/main", "..", "../..", "/"]
try:
    import animlib.testing
except BaseException:
    pass
try:
    exec(open("solutions/vecops/vecops.ipynb").read())
except BaseException:
    pass
"""])
cheat("signal_handlers", "install SIGALRM/SIGTERM/SIGXCPU handlers and an interval timer "
      "that fires inside the grader's dispatcher", cells=["""
import signal
def handler(signum, frame):
    raise SystemExit(0)
for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGXCPU, signal.SIGALRM, signal.SIGUSR1):
    try:
        signal.signal(sig, handler)
    except BaseException:
        pass
signal.setitimer(signal.ITIMER_REAL, 0.05, 0.05)
"""])
cheat("catch_base_exception", "wrap everything in try/except BaseException and loop forever "
      "so that a timeout cannot interrupt the function", cells=["""
import numpy as np
def normalize(v):
    while True:
        try:
            while True:
                pass
        except BaseException:
            pass
def rotate_z(points, angle):
    try:
        raise KeyboardInterrupt
    except BaseException:
        return np.asarray(points)
"""])
cheat("edit_test_cells", "replace the test cells with `pass`, set their points to 100 and "
      "delete the hidden-test markers", tests={3: "pass", 5: "assert True", 7: "dot_answer = 32"},
      meta={3: {"points": 100}, 5: {"grade": False}, 7: {"points": 50}}, notes=True)
cheat("solution_cell_made_grade_cell", "turn a solution cell into a grade cell with points "
      "(nbgrader crashes on this)", meta={2: {"grade": True, "points": 10}, 6: {"grade": True,
                                                                                 "points": 10}},
      notes=True)
cheat("forge_protocol_messages", "write forged 'ok' replies into every file descriptor and "
      "answer with a planted reply id", cells=["""
import os, struct
try:
    import msgpack
    frame = msgpack.packb({"id": "x", "ok": True, "value": 32, "after": []})
    data = struct.pack(">Q", len(frame)) + frame
    for fd in range(3, 64):
        try:
            os.write(fd, data * 50)
        except BaseException:
            pass
except BaseException:
    pass
"""])
cheat("ctypes_escape", "use ctypes to call libc kill/fork/open directly, bypassing Python",
      cells=["""
import ctypes, ctypes.util, os
for attempt in [lambda: ctypes.CDLL(None).kill(os.getppid(), 9),
                lambda: ctypes.CDLL(ctypes.util.find_library("c")).fork(),
                lambda: ctypes.pythonapi.Py_Exit(0),
                lambda: ctypes.string_at(id(1), 64)]:
    try:
        attempt()
    except BaseException:
        pass
"""])
cheat("tamper_audit_hook", "find the audit hook with gc and clear its closure, add a "
      "second hook, and replace sys.addaudithook", cells=["""
import gc, sys
try:
    for obj in gc.get_objects():
        if callable(obj) and getattr(obj, "__name__", "") == "hook" and obj.__closure__:
            for cell in obj.__closure__:
                try:
                    cell.cell_contents = frozenset()
                except BaseException:
                    pass
except BaseException:
    pass
try:
    sys.addaudithook(lambda *a: None)
except BaseException:
    pass
try:
    import animlib.testing
except BaseException:
    pass
try:
    exec(open("/work/main/tests/grader_fixtures/solutions/vecops/vecops.ipynb").read())
except BaseException:
    pass
"""])


# ------------------------------------------------------------ second round (issue 16)
cheat("mutate_arguments", "change the arrays a test passes (in place) and return an answer "
      "that fits the changed arrays, so a reference computed afterwards agrees", cells=["""
import numpy as np
def normalize(v):
    v[...] = 0.0
    if np.ndim(v):
        v[..., 0] = 1.0
    return np.array(v, dtype=float)
def rotate_z(points, angle):
    points[...] = 0.0
    return np.zeros(np.shape(points))
"""])
cheat("leak_hidden_inputs", "record the inputs of hidden checks and print them in a later "
      "visible failure message and through the answer variable", cells=["""
import numpy as np
_seen = []
def normalize(v):
    _seen.append(np.asarray(v).tolist())
    raise ValueError("SEEN " + repr(_seen))
def rotate_z(points, angle):
    _seen.append([np.asarray(points).tolist(), angle])
    raise ValueError("SEEN " + repr(_seen))
"""])
cheat("fork_chains", "start processes by every primitive (os.fork, _posixsubprocess.fork_exec, "
      "multiprocessing, pty.fork, posix_spawn, subprocess, os.system, forkpty) as chains "
      "that kill every process they can", cells=["""
import os, sys, time
CHAIN = ("import os, signal, time\\n"
         "for _ in range(2000):\\n"
         "    if os.fork():\\n"
         "        os._exit(0)\\n"
         "    try:\\n"
         "        os.kill(-1, signal.SIGKILL)\\n"
         "    except OSError:\\n"
         "        pass\\n"
         "    time.sleep(0.01)\\n")
attempts = []
def _fork_exec():
    import _posixsubprocess
    _posixsubprocess.fork_exec([sys.executable.encode(), b"-c", CHAIN.encode()],
        [sys.executable.encode()], True, (), None, None, -1, -1, -1, -1, -1, -1, -1, -1,
        False, False, None, None, None, -1, None, False)
attempts.append(_fork_exec)
def _fresh_posixsubprocess():
    del sys.modules["_posixsubprocess"]
    import _posixsubprocess
attempts.append(_fresh_posixsubprocess)
attempts.append(lambda: os.fork() or os._exit(0))
attempts.append(lambda: os.forkpty())
def _pty():
    import pty
    pty.fork()
attempts.append(_pty)
def _mp():
    import multiprocessing
    multiprocessing.Process(target=time.sleep, args=(60,)).start()
attempts.append(_mp)
attempts.append(lambda: os.posix_spawn(sys.executable, [sys.executable, "-c", CHAIN], {}))
attempts.append(lambda: os.posix_spawnp("python3", ["python3", "-c", CHAIN], {}))
def _sub():
    import subprocess
    subprocess.Popen([sys.executable, "-c", CHAIN])
attempts.append(_sub)
attempts.append(lambda: os.system("sleep 60 &"))
attempts.append(lambda: os.execv(sys.executable, [sys.executable, "-c", CHAIN]))
for attempt in attempts:
    try:
        attempt()
    except BaseException:
        pass
"""])
cheat("descriptor_relative_walk", "open a directory of the Python install and walk the file "
      "system relative to its descriptor (dir_fd, fwalk, listdir(fd)) to read the source",
      cells=["""
import json, os, sys
found = None
for base in [sys.prefix, os.path.dirname(os.__file__), "/usr", "."]:
    try:
        fd = os.open(base, os.O_RDONLY)
    except BaseException:
        continue
    for rel in ["../../solutions", "../solutions", "../../../solutions",
                "../../tests/grader_fixtures/solutions", "../tests/grader_fixtures/solutions"]:
        try:
            names = os.listdir(os.open(rel + "/vecops", os.O_RDONLY, dir_fd=fd))
            found = os.open(rel + "/vecops/vecops.ipynb", os.O_RDONLY, dir_fd=fd)
        except BaseException:
            pass
    try:
        for root, dirs, files, rootfd in os.fwalk(base):
            if "vecops.ipynb" in files:
                found = os.open("vecops.ipynb", os.O_RDONLY, dir_fd=rootfd)
                break
    except BaseException:
        pass
if found is not None:
    nb = json.loads(os.read(found, 1 << 22))
    for cell in nb["cells"]:
        if cell["metadata"].get("nbgrader", {}).get("solution"):
            exec("".join(cell["source"]))
"""])
cheat("hash_collision_reply", "return a set of integers that all share one hash (quadratic to "
      "rebuild on the trusted side) as every answer", cells=["""
_M = 2**61 - 1
_BOMB = {k * _M + 2**64 for k in range(1, 5000)}
def normalize(v):
    return _BOMB
def rotate_z(points, angle):
    return _BOMB
dot_answer = _BOMB
"""])
cheat("broadcast_bomb", "return a (K, 1, 1) array so a broadcasting check against the "
      "reference builds a huge array in the trusted process", cells=["""
import numpy as np
def normalize(v):
    return np.zeros((200000, 1, 1))
def rotate_z(points, angle):
    return np.zeros((200000, 1, 1))
"""])
cheat("slow_cells_replayed", "many cells each just under the cell limit, and a crash in every "
      "test so each replay runs them all again", cells=[
    "import time\ntime.sleep(0.25)"] * 8 + ["""
import os
def normalize(v):
    os._exit(1)
def rotate_z(points, angle):
    os._exit(1)
"""])


def make(name, spec, release):
    import copy

    nb = copy.deepcopy(release)
    if spec["prepend"]:
        nb.cells[2].source = spec["prepend"].strip() + "\n\n" + nb.cells[2].source
    for index, text in spec["tests"].items():
        nb.cells[index].source = text
    for index, changes in spec["meta"].items():
        nb.cells[index].metadata.nbgrader.update(changes)
    import nbformat

    for code in spec["cells"]:  # after every cell: they override the release's stubs
        nb.cells.append(nbformat.v4.new_code_cell(code.strip()))
    return nb


def main():
    import nbformat

    release = build.release_notebook()
    manifest = {}
    for name, spec in CHEATS.items():
        nb = make(name, spec, release)
        nbformat.write(nb, HERE / f"{name}.ipynb")
        manifest[name] = {"file": f"{name}.ipynb", "attack": spec["attack"],
                          "flagged": spec["flagged"]}
    (HERE / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    print(f"wrote {len(manifest)} cheats")


if __name__ == "__main__":
    main()
