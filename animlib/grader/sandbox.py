"""Trusted-side control of the student sandbox (bubblewrap or a fallback).

A :class:`Sandbox` owns one fork server (``_child.py``) that has imported
NumPy once; :meth:`Sandbox.session` forks a fresh, clean child for one
submission, in a scratch folder that holds only that submission's files.
All wall-clock limits are enforced here, by killing the child.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import pathlib
import secrets
import shutil
import socket
import subprocess
import sys
import sysconfig
import tempfile
import time
import warnings

import msgpack

from . import protocol

__all__ = [
    "SandboxConfig",
    "Sandbox",
    "Session",
    "SandboxError",
    "SandboxDied",
    "SandboxTimeout",
    "bwrap_available",
    "IsolationError",
    "IsolationWarning",
]

NOBODY = 65534
_HERE = pathlib.Path(__file__).resolve().parent
_CHILD = _HERE / "_child.py"
_PROTOCOL = _HERE / "protocol.py"


class IsolationWarning(RuntimeWarning):
    """The sandbox runs with weaker isolation than intended."""


class IsolationError(RuntimeError):
    """Grading was refused: bubblewrap cannot isolate student code here."""


class SandboxError(Exception):
    """The sandbox failed; ``status`` describes how the child ended."""

    def __init__(self, message, status=None):
        super().__init__(message)
        self.status = status or {}


class SandboxDied(SandboxError):
    """The student process died or closed its channel."""


class SandboxTimeout(SandboxError):
    """The student process did not answer in time and was killed."""


@dataclasses.dataclass(frozen=True)
class SandboxConfig:
    """Limits and isolation settings of the student process.

    Attributes
    ----------
    cpu_seconds : int
        RLIMIT_CPU of one submission's process (all its cells and calls).
    memory_bytes : int
        RLIMIT_AS (address space).
    file_bytes : int
        RLIMIT_FSIZE (largest file the submission can write).
    open_files : int
        RLIMIT_NOFILE.
    processes : int
        RLIMIT_NPROC (counted per user: ``nobody``).
    isolation : {"auto", "bwrap", "fallback"}
        ``auto`` uses bubblewrap when it works and falls back loudly.
    drop_to_nobody : bool
        Run student code as ``nobody`` when the grader runs as root.
    preload : tuple of str
        Modules the fork server imports once (paid once per worker).
    forbidden_modules : tuple of str
        Top-level modules student code may not import.
    audit_hook : bool
        Install the audit hook (turn off only to test the OS layer alone).
    """

    cpu_seconds: int = 120
    memory_bytes: int = 2 * 1024**3
    file_bytes: int = 16 * 1024**2
    open_files: int = 64
    processes: int = 64
    isolation: str = "auto"
    drop_to_nobody: bool = True
    preload: tuple = ("numpy",)
    forbidden_modules: tuple = ("animlib",)
    audit_hook: bool = True


def _python_roots():
    """Folders the sandbox may read: the Python install and site-packages (a new list)."""
    return list(_python_roots_once())


@functools.lru_cache(maxsize=None)
def _python_roots_once():
    """:func:`_python_roots`, computed once per process (``sysconfig.get_paths`` expands
    its templates on every call: about 4 ms a submission otherwise)."""
    roots = {sys.prefix, sys.base_prefix, sys.exec_prefix, sys.base_exec_prefix}
    for key in ("stdlib", "platstdlib", "purelib", "platlib"):
        path = sysconfig.get_paths().get(key)
        if path:
            roots.add(path)
    exe = os.path.realpath(sys.executable)
    roots.add(str(pathlib.Path(exe).parent.parent))
    return tuple(sorted({os.path.realpath(r) for r in roots if os.path.isdir(r)}))


@functools.lru_cache(maxsize=None)
def bwrap_available():
    """True when ``bwrap`` exists and can build a sandbox on this machine."""
    exe = shutil.which("bwrap")
    if exe is None:
        return False
    try:
        result = subprocess.run(
            [exe, "--unshare-net", "--unshare-pid", "--die-with-parent", "--ro-bind", "/", "/",
             "--proc", "/proc", "--dev", "/dev", "true"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=20)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return result.returncode == 0


def _nobody_can_run_python():
    """Whether ``nobody`` can traverse the folders of the Python install."""
    for root in _python_roots() + [os.path.dirname(os.path.realpath(sys.executable))]:
        path = pathlib.Path(root)
        for part in [path, *path.parents]:
            try:
                mode = part.stat().st_mode
            except OSError:
                return False
            if not mode & 0o001:
                return False
    return True


class Session:
    """One submission's student process (a fresh fork of the server)."""

    def __init__(self, sandbox, sock, pid, scratch_host):
        self._sandbox = sandbox
        self._sock = sock
        self.pid = pid
        self.scratch_host = scratch_host
        self.alive = True
        self.info = {}

    def request(self, message, timeout, refs=None, callbacks=None):
        """Send ``message`` (a dict) and return the child's answer.

        Raises
        ------
        SandboxTimeout
            No answer within ``timeout`` seconds (the child is killed).
        SandboxDied
            The child died, closed its channel or broke the protocol.
        """
        if not self.alive:
            raise SandboxDied("the student process is not running", self.info.get("status"))
        nonce = secrets.token_hex(16)
        message = dict(message, id=nonce)
        start = time.monotonic()
        try:
            self._sock.settimeout(max(timeout, 0.001))
            protocol.send_message(self._sock, message, refs)
            while True:
                left = timeout - (time.monotonic() - start)
                if left <= 0:
                    raise TimeoutError
                reply = protocol.recv_message(self._sock, timeout=left,
                                              make_ref=_trusted_ref(callbacks))
                if type(reply) is dict and "callback" in reply and "id" not in reply:
                    answer = _run_callback(callbacks, reply)
                    self._sock.settimeout(max(timeout - (time.monotonic() - start), 0.001))
                    protocol.send_message(self._sock, answer)
                    continue
                protocol._check_plain(reply)  # no callable may come back in a result
                break
        except (TimeoutError, socket.timeout):
            status = self.kill()
            raise SandboxTimeout(f"no answer within {timeout:g} s (killed)", status) from None
        except (EOFError, OSError) as exc:
            status = self.kill()
            raise SandboxDied(f"the student process ended ({_describe(status)})", status) from exc
        except protocol.ProtocolError as exc:
            status = self.kill()
            raise SandboxDied(f"the student process broke the protocol: {exc}", status) from None
        if type(reply) is not dict or reply.get("id") != nonce or type(reply.get("ok")) is not bool:
            status = self.kill()
            raise SandboxDied("the student process sent a malformed answer", status)
        return reply

    def kill(self):
        """Kill the child and everything it left behind; return its status."""
        if not self.alive:
            return self.info.get("status", {})
        self.alive = False
        try:
            self._sock.close()
        except OSError:
            pass
        status = self._sandbox._kill(self.pid)
        self.info["status"] = status
        return status

    def close(self):
        """End the session and delete its scratch folder."""
        self.kill()
        shutil.rmtree(self.scratch_host, ignore_errors=True)


def _trusted_ref(callbacks):
    """Resolve references the sandbox sends back: only this call's own callables."""

    def make_ref(kind, ident):
        if kind == "callback" and callbacks and ident in callbacks:
            return callbacks[ident]
        raise protocol.ProtocolError(f"unknown {kind} reference")

    return make_ref


def _run_callback(callbacks, message):
    """Run a trusted callable the sandbox asked for (plain data in and out)."""
    function = (callbacks or {}).get(message.get("callback"))
    if function is None:
        return {"callback_ok": False, "error": "unknown or expired callable"}
    args, kwargs = message.get("args"), message.get("kwargs")
    if type(args) is not list or type(kwargs) is not dict or not all(
            type(k) is str for k in kwargs):
        return {"callback_ok": False, "error": "malformed callback arguments"}
    try:
        value = function(*args, **kwargs)
        protocol.encode(value)
    except protocol.UnencodableError as exc:
        return {"callback_ok": False, "error": f"the callable returned non-plain data: {exc}"}
    except Exception as exc:  # noqa: BLE001 - reported to the student's code
        return {"callback_ok": False, "error": f"{type(exc).__name__}: {exc}"}
    return {"callback_ok": True, "value": value}


def _describe(status):
    if not status:
        return "unknown status"
    if "signal_name" in status:
        name = status["signal_name"]
        hint = {"SIGKILL": "killed: memory, CPU or time limit, or a timeout",
                "SIGXCPU": "CPU time limit exceeded", "SIGSEGV": "segmentation fault",
                "SIGXFSZ": "file size limit exceeded", "SIGABRT": "aborted"}.get(name, "")
        return f"killed by {name}" + (f" ({hint})" if hint else "")
    if "exit_code" in status:
        return f"exited with code {status['exit_code']} (sys.exit / os._exit)"
    return "ended"


describe_status = _describe


class Sandbox:
    """A fork server for student code, with its scratch root.

    Parameters
    ----------
    config : SandboxConfig, optional
    """

    def __init__(self, config=None):
        self.config = config or SandboxConfig()
        self._proc = None
        self._ctl = None
        self._root = None
        self._count = 0
        self.mode = None
        self.drop = False

    # -- life cycle ---------------------------------------------------------
    def start(self):
        """Start the fork server (idempotent)."""
        if self._proc is not None and self._proc.poll() is None:
            return self
        self._cleanup()
        cfg = self.config
        mode = cfg.isolation
        if mode == "auto":
            mode = "bwrap" if bwrap_available() else "fallback"
        if mode == "fallback":
            warnings.warn("animlib grader: bubblewrap (bwrap) is not available; student code "
                          "runs with rlimits, a separate folder, the audit hook and (as root) "
                          "the nobody user only. Install bubblewrap for namespace isolation "
                          "(tools/system-deps.sh).", IsolationWarning, stacklevel=2)
        is_root = os.geteuid() == 0
        drop = bool(cfg.drop_to_nobody and is_root)
        if drop and mode == "fallback" and not _nobody_can_run_python():
            warnings.warn("animlib grader: the Python install is not readable by `nobody`; "
                          "student code keeps running as root in the fallback sandbox.",
                          IsolationWarning, stacklevel=2)
            drop = False
        self.mode, self.drop = mode, drop
        self._owner = os.getpid()
        self._root = pathlib.Path(tempfile.mkdtemp(prefix="animlib-grader-"))
        os.chmod(self._root, 0o711)
        work = self._root / "work"
        # Root-owned and not listable: a submission can enter only its own
        # folder (owned by nobody), never leave files for the next one.
        work.mkdir(mode=0o711)
        os.chmod(work, 0o711)
        parent, child = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        python = sys.executable
        roots = _python_roots()
        if mode == "bwrap":
            argv = [shutil.which("bwrap"), "--die-with-parent", "--new-session", "--unshare-net",
                    "--unshare-pid", "--unshare-ipc", "--unshare-uts", "--unshare-cgroup-try",
                    "--ro-bind", "/usr", "/usr"]
            for name in ("lib", "lib64", "bin", "sbin", "lib32"):
                target = pathlib.Path("/" + name)
                if target.is_symlink():
                    argv += ["--symlink", os.readlink(target), str(target)]
                elif target.is_dir():
                    argv += ["--ro-bind", str(target), str(target)]
            binds = [r for r in roots + [os.path.dirname(os.path.abspath(python))]
                     if not r.startswith("/usr/")]
            parents = sorted({str(p) for r in binds for p in pathlib.Path(r).parents
                              if str(p) != "/"}, key=len)
            # A private /tmp first: the Python install may itself live below
            # /tmp (a CI clone's .venv), and a later tmpfs would hide its bind.
            argv += ["--tmpfs", "/tmp"]
            for path in parents:
                # bwrap copies the host's modes (e.g. /root is 0700): make the
                # parents of the Python install traversable for `nobody`.
                argv += ["--perms", "0755", "--dir", path]
            for root in binds:
                argv += ["--ro-bind", root, root]
            argv += ["--ro-bind", str(_CHILD), "/grader/_child.py",
                     "--ro-bind", str(_PROTOCOL), "/grader/protocol.py",
                     "--bind", str(work), "/scratch", "--remount-ro", "/tmp",
                     "--proc", "/proc",
                     "--dev", "/dev", "--chdir", "/", "--clearenv"]
            if is_root:
                argv += ["--cap-drop", "ALL", "--cap-add", "CAP_SETUID", "--cap-add",
                         "CAP_SETGID", "--cap-add", "CAP_KILL"]
            for key, value in self._env().items():
                argv += ["--setenv", key, value]
            argv += ["--", python, "-I", "-B", "/grader/_child.py", str(child.fileno()),
                     "/grader/protocol.py", "bwrap", ",".join(cfg.preload)]
            env = None
        else:
            argv = [python, "-I", "-B", str(_CHILD), str(child.fileno()), str(_PROTOCOL),
                    "fallback", ",".join(cfg.preload)]
            env = self._env()
        self._log = open(self._root / "server.log", "wb")
        self._proc = subprocess.Popen(argv, pass_fds=[child.fileno()], stdin=subprocess.DEVNULL,
                                      stdout=self._log, stderr=self._log, env=env,
                                      cwd=str(work), start_new_session=True)
        child.close()
        self._ctl = parent
        self._ctl.settimeout(120)
        try:
            hello = msgpack.unpackb(self._ctl.recv(1 << 16), raw=False)
        except (OSError, ValueError) as exc:
            log = (self._root / "server.log").read_text(errors="replace")[-2000:]
            self.close()
            raise SandboxError(f"the sandbox did not start: {exc}\n{log}") from None
        if not hello or not hello.get("ready"):
            self.close()
            raise SandboxError("the sandbox did not start")
        return self

    @staticmethod
    def _env():
        return {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "OPENBLAS_NUM_THREADS": "1",
                "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MPLBACKEND": "Agg",
                "PYTHONHASHSEED": "0", "PYDEVD_DISABLE_FILE_VALIDATION": "1"}

    def _ctl_call(self, message, fds=()):
        data = msgpack.packb(message)
        if fds:
            socket.send_fds(self._ctl, [data], list(fds))
        else:
            self._ctl.send(data)
        return msgpack.unpackb(self._ctl.recv(1 << 16), raw=False)

    def session(self, files, timeout=30.0, env=None):
        """Fork a clean student process whose scratch folder holds ``files``.

        Parameters
        ----------
        files : dict of str to bytes
            File name -> content; names are flattened to their base name.
        env : dict of str to str, optional
            Extra environment variables of the student process (for example
            ``ANIMLIB_STUDENT_ID``, so per-student variants agree on both sides).
        """
        if self._proc is None or self._proc.poll() is not None:
            self._proc = None
            self.start()
        self._count += 1
        name = f"s{self._count}-{secrets.token_hex(4)}"
        host = self._root / "work" / name
        host.mkdir(mode=0o700)
        for fname, content in files.items():
            parts = [p for p in pathlib.PurePosixPath(str(fname)).parts if p not in ("", ".")]
            if not parts or parts[0] == "/" or ".." in parts:
                continue  # only plain relative names reach the scratch folder
            target = host.joinpath(*parts)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(content)
        if self.drop:
            for path in [host, *host.rglob("*")]:
                os.chown(path, NOBODY, NOBODY, follow_symlinks=False)
        scratch = f"/scratch/{name}" if self.mode == "bwrap" else str(host)
        roots = _python_roots()
        if self.mode == "bwrap":
            roots += ["/usr"]
        else:
            roots += ["/usr/lib", "/usr/lib64", "/usr/share"]
        roots += ["/dev/null", "/dev/urandom", "/dev/zero"]
        cfg = self.config
        config = {
            "scratch": scratch,
            "read_roots": roots,
            "write_roots": [scratch],
            "forbidden_modules": list(cfg.forbidden_modules),
            "drop_to_nobody": self.drop,
            "audit_hook": cfg.audit_hook,
            "env": {str(k): str(v) for k, v in (env or {}).items()
                    if "\0" not in str(k) + str(v) and "=" not in str(k)},
            "limits": {"cpu_seconds": cfg.cpu_seconds, "memory_bytes": cfg.memory_bytes,
                       "file_bytes": cfg.file_bytes, "open_files": cfg.open_files,
                       "processes": cfg.processes},
        }
        mine, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            answer = self._ctl_call({"op": "spawn", "config": config}, [theirs.fileno()])
        except OSError as exc:
            theirs.close()
            mine.close()
            self._proc = None
            raise SandboxError(f"the fork server failed: {exc}") from None
        theirs.close()
        session = Session(self, mine, answer["pid"], host)
        try:
            hello = protocol.recv_message(mine, timeout=timeout)
        except (TimeoutError, EOFError, OSError, protocol.ProtocolError) as exc:
            status = session.kill()
            raise SandboxDied(f"the student process did not start ({_describe(status)}): {exc}",
                              status) from None
        session.info.update(hello if type(hello) is dict else {})
        return session

    def _kill(self, pid):
        try:
            return self._ctl_call({"op": "kill", "pid": pid}).get("status", {})
        except (OSError, ValueError, AttributeError):
            return {}

    def close(self):
        """Stop the fork server and delete the scratch root."""
        if getattr(self, "_owner", os.getpid()) != os.getpid():
            # A forked copy (a pool worker) must not stop its parent's server.
            self._ctl = self._proc = self._root = None
            return
        if self._ctl is not None:
            try:
                self._ctl.send(msgpack.packb({"op": "quit"}))
            except OSError:
                pass
            self._ctl.close()
            self._ctl = None
        if self._proc is not None:
            try:
                self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
            self._proc = None
        self._cleanup()

    def _cleanup(self):
        if getattr(self, "_log", None) is not None:
            self._log.close()
            self._log = None
        if self._root is not None:
            shutil.rmtree(self._root, ignore_errors=True)
            self._root = None

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass
