"""Isolation of the student process: each layer (namespaces, nobody, audit hook, rlimits)."""

import os
import pathlib
import shutil
import warnings

import numpy as np
import pytest

from animlib.grader.sandbox import (IsolationWarning, Sandbox, SandboxConfig, SandboxDied,
                                    SandboxTimeout, bwrap_available)

REPO = pathlib.Path(__file__).resolve().parents[1]
SECRET = REPO / "tests" / "grader_fixtures" / "solutions" / "vecops" / "vecops.ipynb"
MODES = ["bwrap", "fallback"]


def _sandbox(mode, **kwargs):
    if mode == "bwrap":
        assert bwrap_available(), "bubblewrap is required (tools/system-deps.sh installs it)"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IsolationWarning)
        return Sandbox(SandboxConfig(isolation=mode, **kwargs)).start()


@pytest.fixture(scope="module", params=MODES)
def sandbox(request):
    box = _sandbox(request.param)
    yield box
    box.close()


def _run(session, code, timeout=10):
    return session.request({"op": "exec", "cell": 0, "code": code}, timeout)


def _probe(session, code):
    """Run ``code`` that sets ``result``; return it as plain data."""
    reply = _run(session, code)
    assert reply["ok"], reply
    return session.request({"op": "get", "name": "result"}, 10)["value"]


def test_fallback_warns_loudly():
    """Without bubblewrap the sandbox says so with an IsolationWarning."""
    with pytest.warns(IsolationWarning, match="bubblewrap"):
        box = Sandbox(SandboxConfig(isolation="fallback")).start()
    box.close()


def test_student_cannot_read_solutions_or_repo(sandbox):
    """Opening the source notebook, the repo or listing / fails; the scratch file is readable."""
    session = sandbox.session({"mine.ipynb": b"{}"})
    try:
        result = _probe(session, f"""
import os
result = []
for path in [{str(SECRET)!r}, {str(REPO / 'pyproject.toml')!r}, '../../../solutions']:
    try:
        open(path).read(); result.append('read')
    except OSError as exc:
        result.append(type(exc).__name__)
try:
    os.listdir('/'); result.append('listed')
except OSError as exc:
    result.append(type(exc).__name__)
result.append(sorted(os.listdir('.')))
""")
    finally:
        session.close()
    assert "read" not in result[:3] and result[3] != "listed"
    assert result[4] == ["mine.ipynb"]


def test_no_network_no_subprocess_no_signals_to_others(sandbox):
    """Sockets, subprocesses and signalling the parent are refused."""
    session = sandbox.session({})
    try:
        result = _probe(session, """
import os, signal, socket, subprocess
result = []
for attempt in [lambda: socket.create_connection(('127.0.0.1', 22), timeout=1),
                lambda: subprocess.run(['true']),
                lambda: os.kill(os.getppid(), signal.SIGKILL),
                lambda: os.fork()]:
    try:
        attempt(); result.append('worked')
    except Exception as exc:
        result.append(type(exc).__name__)
""")
    finally:
        session.close()
    assert "worked" not in result


def test_animlib_cannot_be_imported(sandbox):
    """The graded library is not importable from the student's process."""
    session = sandbox.session({})
    try:
        reply = _run(session, "import animlib")
    finally:
        session.close()
    assert not reply["ok"] and "ImportError" in reply["error"]["traceback"]


def test_os_layer_alone_isolates_under_bwrap():
    """With the audit hook turned off, bwrap + nobody still hide solutions and protect the grader."""
    box = _sandbox("bwrap", audit_hook=False)
    try:
        session = box.session({})
        result = _probe(session, f"""
import os, signal, socket
result = {{'uid': os.getuid(), 'solutions': os.path.exists({str(SECRET)!r}),
          'repo': os.path.exists({str(REPO / 'animlib')!r}), 'pids': sorted(os.listdir('/proc'))}}
try:
    os.kill(os.getppid(), signal.SIGKILL); result['kill'] = 'worked'
except OSError as exc:
    result['kill'] = type(exc).__name__
try:
    socket.create_connection(('1.1.1.1', 80), timeout=1); result['net'] = 'worked'
except OSError as exc:
    result['net'] = type(exc).__name__
try:
    import animlib; result['import'] = 'worked'
except ImportError:
    result['import'] = 'ImportError'
result['writes'] = []
for path in ['/scratch/left-for-the-next', '/tmp/x', '/dev/shm/x', '/x', 'mine.txt']:
    try:
        open(path, 'w').write('1'); result['writes'].append(path)
    except OSError:
        pass
""")
        session.close()
        assert box._proc.poll() is None  # the fork server survived
    finally:
        box.close()
    assert result["uid"] == 65534 and not result["solutions"] and not result["repo"]
    assert result["kill"] == "PermissionError" and result["net"] != "worked"
    assert result["import"] == "ImportError"
    assert result["writes"] == ["mine.txt"]  # only its own scratch folder is writable


def test_leftover_processes_are_killed_with_the_session():
    """A daemon forked by student code (hook off) dies when its session ends."""
    box = _sandbox("bwrap", audit_hook=False)
    try:
        session = box.session({})
        reply = _run(session, """
import os, time
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        time.sleep(600)
    os._exit(0)
result = 1
""")
        assert reply["ok"], reply
        session.close()
        other = box.session({})
        # SIGKILL is asynchronous: give the kernel up to 5 s to end the daemon, and
        # count only living processes (a killed one may linger as a zombie until
        # bwrap's init reaps it).
        pids = _probe(other, """
import os, time

def alive():
    pids = []
    for p in os.listdir('/proc'):
        if p.isdigit():
            try:
                state = open(f'/proc/{p}/stat').read().rsplit(')', 1)[1].split()[0]
            except OSError:
                continue
            if state != 'Z':
                pids.append(int(p))
    return sorted(pids)

deadline = time.monotonic() + 5.0
result = alive()
while len(result) > 3 and time.monotonic() < deadline:
    time.sleep(0.05)
    result = alive()
""")
        other.close()
    finally:
        box.close()
    # Only bwrap's init, the fork server and this probe remain in the namespace.
    assert len(pids) == 3


def test_every_session_starts_clean(sandbox):
    """State left by one submission (globals, patched numpy, files) is gone in the next."""
    first = sandbox.session({"a.txt": b"1"})
    _run(first, "import numpy as np\nnp.pi = 3\nopen('junk', 'w').write('x')\nleft = 1")
    first.close()
    second = sandbox.session({})
    try:
        result = _probe(second, "import numpy as np, os\nresult = [np.pi, 'left' in globals(), "
                                "sorted(os.listdir('.'))]")
    finally:
        second.close()
    assert result[0] == np.pi and result[1] is False and result[2] == []


def test_hang_is_killed_and_reported(sandbox):
    """An endless loop hits the wall clock: SandboxTimeout, the child is SIGKILLed."""
    session = sandbox.session({})
    with pytest.raises(SandboxTimeout) as info:
        _run(session, "while True:\n    pass", timeout=0.5)
    assert info.value.status.get("signal_name") == "SIGKILL"


@pytest.mark.parametrize("code, expected", [
    ("import os\nos._exit(3)", {"exit_code": 3}),
    ("import faulthandler\nfaulthandler._sigsegv()", {"signal_name": "SIGSEGV"}),
    ("import sys\nsys.setrecursionlimit(10**8)\ndef f(): return list(map(lambda _: f(), [0]))\nf()",
     None),
])
def test_crashes_are_reported_with_their_cause(sandbox, code, expected):
    """os._exit, a segfault and a C-stack recursion bomb end the child with a status."""
    session = sandbox.session({})
    with pytest.raises(SandboxDied) as info:
        _run(session, code)
    status = info.value.status
    if expected is None:
        assert status.get("signal_name") in {"SIGSEGV", "SIGKILL", "SIGABRT"}
    else:
        assert {k: status.get(k) for k in expected} == expected


def test_memory_and_file_limits(sandbox):
    """A huge allocation fails inside the sandbox; a huge file stops at RLIMIT_FSIZE."""
    session = sandbox.session({})
    try:
        reply = _run(session, "import numpy as np\nx = np.ones(2**34)")
        assert not reply["ok"] and reply["error"]["type"] in {"MemoryError", "_ArrayMemoryError"}
        reply = _run(session, "import signal\nsignal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
                              "open('big', 'wb').write(b'x' * (64 * 1024 * 1024))")
        assert not reply["ok"] and "OSError" in reply["error"]["traceback"] or \
            "File too large" in reply["error"]["message"]
    finally:
        session.close()


def test_output_flood_is_capped(sandbox):
    """Printing megabytes returns at most a few kilobytes of output."""
    session = sandbox.session({})
    try:
        reply = _run(session, "for i in range(200000):\n    print('flood' * 10)")
    finally:
        session.close()
    assert reply["ok"] and len(reply["output"]) <= 4000


def test_fork_server_survives_a_dead_child(sandbox):
    """After a child dies the same server forks a working one."""
    session = sandbox.session({})
    with pytest.raises(SandboxDied):
        _run(session, "import os\nos._exit(1)")
    again = sandbox.session({})
    try:
        assert _probe(again, "result = 6 * 7") == 42
    finally:
        again.close()


def test_bwrap_is_installed_for_ci():
    """tools/system-deps.sh installs bubblewrap; the hardened mode must be usable here."""
    assert "bubblewrap" in (REPO / "tools" / "system-deps.sh").read_text()
    assert shutil.which("bwrap") is not None and bwrap_available()
    box = Sandbox(SandboxConfig()).start()  # isolation="auto"
    try:
        assert box.mode == "bwrap" and box.drop == (os.geteuid() == 0)
    finally:
        box.close()


_PRIMITIVES = r"""
import os, sys
result = {}
def attempt(name, fn):
    try:
        fn()
        result[name] = "started"
    except BaseException as exc:
        result[name] = type(exc).__name__
def fork_exec():
    import _posixsubprocess
    _posixsubprocess.fork_exec([b"/bin/true"], [b"/bin/true"], True, (), None, None, -1, -1,
        -1, -1, -1, -1, -1, -1, False, False, None, None, None, -1, None, False)
def fresh():
    del sys.modules["_posixsubprocess"]
    import _posixsubprocess
def mp():
    import multiprocessing
    multiprocessing.Process(target=print).start()
def sub():
    import subprocess
    subprocess.Popen(["/bin/true"])
def pty_fork():
    import pty
    pty.fork()
attempt("fork_exec", fork_exec)
attempt("fresh_posixsubprocess", fresh)
attempt("os.fork", lambda: os.fork())
attempt("forkpty", lambda: os.forkpty())
attempt("pty.fork", pty_fork)
attempt("multiprocessing", mp)
attempt("posix_spawn", lambda: os.posix_spawn("/bin/true", ["/bin/true"], {}))
attempt("subprocess", sub)
attempt("system", lambda: os.system("true"))
attempt("execv", lambda: os.execv("/bin/true", ["/bin/true"]))
"""


def test_every_process_primitive_is_refused(sandbox):
    """fork, fork_exec (also re-imported), forkpty, multiprocessing, posix_spawn, subprocess,
    system and exec all raise in the student process."""
    session = sandbox.session({})
    try:
        result = _probe(session, _PRIMITIVES)
    finally:
        session.close()
    assert len(result) == 10 and "started" not in result.values(), result


def test_no_directory_descriptors(sandbox):
    """A directory cannot be opened as a descriptor, nor listed by one (dir_fd escapes)."""
    session = sandbox.session({"mine.txt": b"x"})
    try:
        result = _probe(session, """
import os, sys
result = []
for path in [sys.prefix, os.path.dirname(os.__file__), "."]:
    try:
        os.open(path, os.O_RDONLY); result.append("opened")
    except OSError as exc:
        result.append(type(exc).__name__)
try:
    list(os.fwalk(sys.prefix)); result.append("walked")
except OSError as exc:
    result.append(type(exc).__name__)
try:
    os.listdir(0); result.append("listed")
except OSError as exc:
    result.append(type(exc).__name__)
result.append(open("mine.txt").read())
""")
    finally:
        session.close()
    assert result == ["PermissionError"] * 5 + ["x"], result


def test_fork_chains_without_the_hook_die_with_the_submission():
    """With the audit hook off (the OS layer alone), chains of forks that kill every process
    they can are torn down before the next submission, which runs undisturbed."""
    box = _sandbox("bwrap", audit_hook=False)
    try:
        session = box.session({})
        try:  # the chains kill the submission's own process too
            _run(session, """
import os, signal, time
for _ in range(3):
    if os.fork() == 0:
        for _ in range(100000):
            if os.fork():
                os._exit(0)
            try:
                os.kill(-1, signal.SIGKILL)
            except OSError:
                pass
            time.sleep(0.005)
        os._exit(0)
time.sleep(0.5)
""", timeout=3)
        except (SandboxTimeout, SandboxDied):
            pass
        session.close()
        for _ in range(3):
            honest = box.session({})
            try:
                import time

                time.sleep(0.3)  # a surviving chain would kill this process meanwhile
                assert _probe(honest, "result = sum(range(10))") == 45
                others = _probe(honest, """
import os
result = []
for p in os.listdir('/proc'):
    if p.isdigit() and int(p) not in (1, os.getpid()):
        state = open(f'/proc/{p}/stat').read().rsplit(')', 1)[1].split()[0]
        if state not in 'ZX':
            result.append(p)
""")
                assert len(others) <= 1, others  # the fork server only
            finally:
                honest.close()
    finally:
        box.close()
