"""The student-side sandbox runtime: a fork server that runs untrusted code.

This file is executed as a script, ``python -I -B _child.py CTL_FD PROTOCOL_PY``,
inside bubblewrap (or, as a fallback, as a plain child process). It never
imports :mod:`animlib`: it loads only ``protocol.py`` by file path.

The fork server imports NumPy once, then waits on its control socket (a
``SOCK_SEQPACKET`` socket from the trusted side). For every submission it
receives a configuration and a fresh data socket (``SCM_RIGHTS``), forks, and
the child

1. moves to its own process group, closes every other file descriptor,
   points stdin/stdout/stderr at ``/dev/null``;
2. enters the submission's scratch folder, sets resource limits (CPU, address
   space, processes, file size, open files, no core files);
3. drops to the ``nobody`` user when it runs as root;
4. installs an audit hook (:func:`sys.addaudithook`, which cannot be removed)
   that refuses files outside the scratch folder and the Python install,
   sockets, subprocesses, ``fork``, signals to other processes, threads,
   ``ctypes`` and importing ``animlib``;
5. serves requests: execute a cell, describe names, call a function with plain
   data, and answers with plain data only.

The trusted side enforces every wall-clock limit by killing the child through
the fork server, which also kills every process the submission left behind.
"""

import os
import signal
import socket
import sys

NOBODY = 65534
_MISSING = object()


def _load_protocol(path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("_animlib_sandbox_protocol", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ----------------------------------------------------------------- fork server
def serve_forever(ctl, protocol, in_pid_namespace):
    import msgpack

    children = set()
    while True:
        try:
            data, fds, _flags, _addr = socket.recv_fds(ctl, 1 << 20, 4)
        except OSError:
            return
        if not data:
            return
        request = msgpack.unpackb(data, raw=False)
        op = request.get("op")
        if op == "spawn":
            pid = os.fork()
            if pid == 0:
                try:
                    ctl.close()
                    run_submission(fds[0], request["config"], protocol)
                finally:
                    os._exit(70)
            for fd in fds:
                os.close(fd)
            children.add(pid)
            ctl.send(msgpack.packb({"pid": pid}))
        elif op == "kill":
            pid = request["pid"]
            status = _kill_and_reap(pid, in_pid_namespace)
            children.discard(pid)
            ctl.send(msgpack.packb({"status": status}))
        elif op == "quit":
            for pid in list(children):
                _kill_and_reap(pid, in_pid_namespace)
            return
        else:
            ctl.send(msgpack.packb({"error": f"unknown op {op!r}"}))


def _describe_status(status):
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        try:
            name = signal.Signals(sig).name
        except ValueError:
            name = str(sig)
        return {"signal": sig, "signal_name": name}
    if os.WIFEXITED(status):
        return {"exit_code": os.WEXITSTATUS(status)}
    return {"raw": status}


def _kill_and_reap(pid, in_pid_namespace):
    for target in (lambda: os.killpg(pid, signal.SIGKILL), lambda: os.kill(pid, signal.SIGKILL)):
        try:
            target()
        except (ProcessLookupError, PermissionError):
            pass
    status = None
    try:
        _, raw = os.waitpid(pid, 0)
        status = _describe_status(raw)
    except ChildProcessError:
        status = {"unknown": True}
    if in_pid_namespace:
        _empty_pid_namespace()
    # Reap any other zombies we own.
    while True:
        try:
            other, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:
            break
        if other == 0:
            break
    return status


def _others_in_namespace():
    me = os.getpid()
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit() and int(entry) not in (1, me):
            try:
                with open(f"/proc/{entry}/stat", "rb") as handle:
                    state = handle.read().rsplit(b")", 1)[1].split()[0]
            except OSError:
                continue
            if state not in (b"Z", b"X"):
                found.append(int(entry))
    return found


def _empty_pid_namespace(rounds=200):
    """Tear down everything a submission started (this worker's pid namespace
    holds only this server, bwrap's init and the submission's processes).

    ``kill(-1, SIGKILL)`` reaches every process of the namespace but this one
    and init in one pass that a concurrent ``fork`` cannot slip through (the
    kernel holds the task list while it signals); it is repeated, reaping
    zombies, until no live process is left, so no fork chain survives into the
    next submission.
    """
    for _ in range(rounds):
        try:
            os.kill(-1, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        while True:
            try:
                other, _ = os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                break
            if other == 0:
                break
        if not _others_in_namespace():
            return True
        import time

        time.sleep(0.002)
    return False


# --------------------------------------------------------------- a submission
class _CappedText:
    """A stdout/stderr replacement that keeps the first ``limit`` characters."""

    def __init__(self, limit=20000):
        self.limit = limit
        self.parts = []
        self.size = 0
        self.dropped = 0

    def write(self, text):
        text = str(text)
        room = self.limit - self.size
        if room > 0:
            self.parts.append(text[:room])
            self.size += min(room, len(text))
        self.dropped += max(0, len(text) - max(room, 0))
        return len(text)

    def flush(self):
        pass

    def isatty(self):
        return False

    def take(self):
        text = "".join(self.parts)
        if self.dropped:
            text += f"\n[... {self.dropped} more characters of output dropped]"
        self.parts, self.size, self.dropped = [], 0, 0
        return text


class _Shell:
    """Stand-in for IPython's shell: magics and shell escapes do nothing."""

    def run_line_magic(self, *args, **kwargs):
        return None

    def run_cell_magic(self, *args, **kwargs):
        return None

    def system(self, *args, **kwargs):
        return None

    def getoutput(self, *args, **kwargs):
        return []


def _set_limits(limits):
    import resource

    def lim(which, soft, hard=None):
        hard = soft if hard is None else hard
        try:
            resource.setrlimit(which, (soft, hard))
        except (ValueError, OSError):
            # Never raise a limit: keep the lower of the current hard limit.
            cur_soft, cur_hard = resource.getrlimit(which)
            if cur_hard != resource.RLIM_INFINITY:
                resource.setrlimit(which, (min(soft, cur_hard), cur_hard))

    cpu = int(limits["cpu_seconds"])
    lim(resource.RLIMIT_CPU, cpu, cpu + 2)
    lim(resource.RLIMIT_AS, int(limits["memory_bytes"]))
    lim(resource.RLIMIT_FSIZE, int(limits["file_bytes"]))
    lim(resource.RLIMIT_NOFILE, int(limits["open_files"]))
    lim(resource.RLIMIT_NPROC, int(limits["processes"]))
    lim(resource.RLIMIT_CORE, 0)


def _refuse_process(*args, **kwargs):
    raise PermissionError("grader sandbox: starting processes is not allowed")


def _disarm_process_primitives():
    """Process-creating primitives that raise no audit event of their own
    (``_posixsubprocess.fork_exec``, used by ``subprocess`` and
    ``multiprocessing``) are replaced before the hook is installed; the hook
    refuses importing their modules afresh."""
    import _posixsubprocess

    _posixsubprocess.fork_exec = _refuse_process
    for name in ("subprocess", "multiprocessing.util", "multiprocessing.popen_fork"):
        module = sys.modules.get(name)
        if module is not None:
            for attr in ("_fork_exec", "_posixsubprocess"):
                if hasattr(module, attr):
                    setattr(module, attr, _refuse_process if attr == "_fork_exec"
                            else _posixsubprocess)


def _drop_privileges(config):
    if os.getuid() != 0 or not config.get("drop_to_nobody", True):
        return False
    os.setgroups([])
    os.setresgid(NOBODY, NOBODY, NOBODY)
    os.setresuid(NOBODY, NOBODY, NOBODY)
    if os.getuid() != NOBODY or os.geteuid() != NOBODY:
        os._exit(71)
    return True


def _make_audit_hook(scratch, read_roots, write_roots, forbidden_modules, own_pid):
    """Build the audit hook. Everything it needs is captured as immutable values."""
    realpath = os.path.realpath
    isdir = os.path.isdir
    o_dir = getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_PATH", 0)
    fspath = os.fspath
    sep = os.sep
    read_roots = tuple(sorted({realpath(r) for r in read_roots}))
    write_roots = tuple(sorted({realpath(r) for r in write_roots}))
    forbidden = frozenset(forbidden_modules)
    write_flags = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_APPEND
    blocked = frozenset({
        "os.system", "os.exec", "os.posix_spawn", "os.spawn", "os.fork", "os.forkpty",
        "subprocess.Popen", "pty.spawn", "os.killpg", "signal.pthread_kill",
        "socket.__new__", "socket.connect", "socket.bind", "socket.sendto", "socket.sendmsg",
        "socket.getaddrinfo", "socket.gethostbyname", "socket.gethostbyaddr",
        "ctypes.dlopen", "ctypes.dlsym", "ctypes.call_function", "ctypes.cdata",
        "ctypes.string_at", "ctypes.wstring_at", "ctypes.set_errno",
        "sys.addaudithook", "_thread.start_new_thread", "gc.get_objects",
        "gc.get_referrers", "gc.get_referents", "os.symlink", "os.link", "os.chown",
        "os.setxattr", "resource.setrlimit", "resource.prlimit", "mmap.__new__",
        "sys.setprofile", "sys.settrace", "sys._current_frames", "os.startfile",
        "winreg.OpenKey", "webbrowser.open", "urllib.Request", "ftplib.connect",
        "http.client.connect", "imaplib.open", "nntplib.connect", "poplib.connect",
        "smtplib.connect", "telnetlib.Telnet.open",
    })

    # Extension modules whose fresh import would bring back a process primitive.
    reimport_blocked = frozenset({"_posixsubprocess", "_xxsubinterpreters"})

    def under(path, roots):
        for root in roots:
            if path == root or path.startswith(root + sep) or root == sep:
                return True
        return False

    def check_path(path, write):
        if isinstance(path, int):
            return
        try:
            text = fspath(path)
            if isinstance(text, bytes):
                text = text.decode("utf-8", "surrogateescape")
        except TypeError:
            raise PermissionError("grader sandbox: unusual path refused") from None
        full = realpath(text)
        if write:
            if not under(full, write_roots):
                raise PermissionError(f"grader sandbox: writing {text!r} is not allowed")
        elif not (under(full, write_roots) or under(full, read_roots)):
            raise PermissionError(f"grader sandbox: reading {text!r} is not allowed")
        return full

    def hook(event, args):
        if event in blocked:
            raise PermissionError(f"grader sandbox: {event} is not allowed")
        if event == "open":
            path, mode, flags = args
            write = bool(mode and any(c in mode for c in "wax+")) or bool(
                isinstance(flags, int) and flags & write_flags)
            full = check_path(path, write)
            # No directory descriptors: calls relative to one (dir_fd=, fwalk,
            # listdir(fd)) would resolve paths this hook cannot see.
            if full is not None and (isdir(full) or (isinstance(flags, int) and flags & o_dir)):
                raise PermissionError("grader sandbox: opening directories is not allowed")
        elif event == "import":
            name = str(args[0])
            if name in reimport_blocked:
                raise ImportError(f"grader sandbox: importing {name!r} is not allowed")
            if any(name == f or name.startswith(f + ".") for f in forbidden):
                raise ImportError(f"grader sandbox: importing {args[0]!r} is not allowed "
                                  "during grading")
        elif event == "os.kill":
            if args[0] != own_pid:
                raise PermissionError("grader sandbox: signalling other processes is not allowed")
        elif event in ("os.listdir", "os.scandir", "glob.glob", "os.walk", "os.fwalk"):
            target = args[0] if args and args[0] is not None else "."
            if isinstance(target, int):
                raise PermissionError("grader sandbox: listing a directory by descriptor is "
                                      "not allowed")
            check_path(target, False)
        elif event in ("os.chdir", "os.chroot"):
            check_path(args[0], True)
        elif event in ("os.remove", "os.rmdir", "os.mkdir", "os.rename", "os.truncate",
                       "os.chmod", "os.utime", "shutil.rmtree", "shutil.move",
                       "shutil.copyfile", "shutil.copytree", "os.removexattr"):
            for item in args:
                if isinstance(item, (str, bytes, os.PathLike)):
                    check_path(item, True)
        elif event == "object.__setattr__":
            if args[0] is hook or args[0] is check_path or args[0] is under:
                raise PermissionError("grader sandbox: tampering with the audit hook")

    return hook


def _format_error(exc, protocol, hidden_frames=("<sandbox>",)):
    import traceback

    try:
        lines = []
        te = traceback.TracebackException.from_exception(exc, limit=30)
        stack = [f for f in te.stack if f.filename.startswith("<cell")]
        te.stack = traceback.StackSummary.from_list(stack)
        lines = list(te.format())
        text = "".join(lines)
    except BaseException:  # noqa: BLE001 - the student may have broken traceback
        text = f"{type(exc).__name__}: <unprintable>"
    try:
        message = str(exc)
    except BaseException:  # noqa: BLE001
        message = "<unprintable>"
    base = type(exc)
    builtin = None
    for klass in base.__mro__:
        if klass.__module__ == "builtins" or klass.__qualname__ == "LinAlgError":
            builtin = klass.__qualname__
            break
    lineno = None
    try:
        if isinstance(exc, SyntaxError) and isinstance(exc.lineno, int):
            lineno = int(exc.lineno)
        else:
            tb = exc.__traceback__
            while tb is not None:
                if tb.tb_frame.f_code.co_filename.startswith("<cell"):
                    lineno = int(tb.tb_lineno)
                tb = tb.tb_next
    except BaseException:  # noqa: BLE001
        lineno = None
    return {"type": str(base.__qualname__)[:200], "builtin": builtin,
            "message": message[:4000], "traceback": text[-8000:], "lineno": lineno}


def _summary(func):
    """What a groundrule check (``animlib.testing.assert_does_not_use``) needs
    to know about a student function, as plain data: its module, the names
    its code uses (with the notebook's own helper functions followed) and the
    modules its globals come from."""
    import types

    def names_of(code):
        names = set(code.co_names)
        for const in code.co_consts:
            if isinstance(const, types.CodeType):
                names |= names_of(const)
        return names

    try:
        module = getattr(func, "__module__", None)
        qualname = getattr(func, "__qualname__", None)
        names, owners, seen, todo = set(), {}, set(), [func]
        while todo:
            current = todo.pop()
            code = getattr(current, "__code__", None)
            if not isinstance(code, types.CodeType) or id(code) in seen:
                continue
            seen.add(id(code))
            used = names_of(code)
            names |= used
            scope = getattr(current, "__globals__", {})
            for name in used:
                value = scope.get(name)
                if value is None:
                    continue
                if isinstance(value, types.ModuleType):
                    owners[name] = ["module", str(value.__name__)]
                elif isinstance(value, types.FunctionType) and value.__globals__ is scope:
                    todo.append(value)
                else:
                    owner = getattr(value, "__module__", None)
                    owners[name] = ["object", owner if isinstance(owner, str) else None]
        return {"module": module if isinstance(module, str) else None,
                "qualname": qualname if isinstance(qualname, str) else None,
                "names": sorted(str(n) for n in names)[:20000], "globals": owners}
    except Exception:  # noqa: BLE001 - an odd callable: report nothing
        return {"module": None, "qualname": None, "names": [], "globals": {}}


def run_submission(fd, config, protocol):
    import builtins
    import linecache

    from numpy import ndarray

    data = socket.socket(fileno=fd)
    os.setpgid(0, 0)
    keep = {0, 1, 2, data.fileno()}
    for entry in os.listdir("/proc/self/fd") if os.path.isdir("/proc/self/fd") else []:
        n = int(entry)
        if n not in keep:
            try:
                os.close(n)
            except OSError:
                pass
    devnull = os.open(os.devnull, os.O_RDWR)
    for target in (0, 1, 2):
        os.dup2(devnull, target)
    os.close(devnull)
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGPIPE, signal.SIGALRM):
        signal.signal(sig, signal.SIG_DFL)

    scratch = config["scratch"]
    _set_limits(config["limits"])
    dropped = _drop_privileges(config)
    os.chdir(scratch)
    os.environ["HOME"] = scratch
    os.environ["TMPDIR"] = scratch
    for key, value in (config.get("env") or {}).items():
        os.environ[str(key)] = str(value)

    # The sandbox's sys.path: Python's own folders and site-packages only.
    read_roots = list(config["read_roots"])
    sys.path[:] = [p for p in sys.path if p and any(
        os.path.realpath(p).startswith(os.path.realpath(r)) for r in read_roots)]
    for name in [m for m in sys.modules if m.partition(".")[0] in config["forbidden_modules"]]:
        del sys.modules[name]
    sys.dont_write_bytecode = True

    out = _CappedText()
    sys.stdout = sys.stderr = out
    namespace = {"__name__": "__main__", "__builtins__": builtins,
                 "get_ipython": lambda: _Shell(), "display": lambda *a, **k: None}
    own_pid = os.getpid()
    if config.get("audit_hook", True):
        _disarm_process_primitives()
        sys.addaudithook(_make_audit_hook(scratch, read_roots, config["write_roots"],
                                          config["forbidden_modules"], own_pid))

    send, recv_raw = protocol.send_message, protocol.recv_message
    encode_error = protocol.UnencodableError

    def make_ref(kind, ident):
        if kind == "student":
            function = namespace.get(ident)
            if not callable(function):
                raise protocol.ProtocolError(f"no function {ident!r}")
            return function

        def callback(*args, **kwargs):
            # A callable the test passed in (e.g. an acceleration): it runs on
            # the trusted side, with plain data both ways (callables the test
            # passed may be handed back by reference).
            send(data, {"callback": ident, "args": list(args), "kwargs": kwargs}, refs=back_ref)
            answer = recv_raw(data)
            if type(answer) is not dict or "callback_ok" not in answer:
                raise RuntimeError("the grader's callback channel broke")
            if not answer["callback_ok"]:
                raise RuntimeError(f"a callable passed by the test failed: {answer.get('error')}")
            return answer.get("value")

        callback.__name__ = callback.__qualname__ = "test_callable"
        stubs[id(callback)] = (callback, ident)
        return callback

    stubs = {}
    saved_names = {}

    def back_ref(obj):
        entry = stubs.get(id(obj))
        if entry is not None and entry[0] is obj:
            return ("callback", entry[1])
        return None

    def recv(sock):
        return recv_raw(sock, make_ref=make_ref)

    send(data, {"ready": True, "pid": own_pid, "uid": os.getuid(), "dropped": dropped})
    while True:
        stubs.clear()  # callables of the previous request are gone
        try:
            request = recv(data)
        except BaseException:  # noqa: BLE001 - EOF, or a broken message: stop
            os._exit(0)
        if type(request) is not dict:
            os._exit(72)
        reply = {"id": request.get("id")}
        op = request.get("op")
        try:
            if op == "exec":
                name = f"<cell {int(request['cell'])}>"
                code = str(request["code"])
                linecache.cache[name] = (len(code), None, code.splitlines(True), name)
                exec(compile(code, name, "exec"), namespace)  # noqa: S102 - sandboxed
                reply["ok"] = True
            elif op == "describe":
                kinds, meta, values = {}, {}, {}
                for key in request["names"]:
                    if key not in namespace:
                        kinds[key] = "missing"
                    elif callable(namespace[key]):
                        kinds[key] = "callable"
                        if request.get("meta"):
                            meta[key] = _summary(namespace[key])
                    else:
                        kinds[key] = "value"
                        values[key] = namespace[key]
                reply.update(ok=True, kinds=kinds, meta=meta, values=values)
                try:
                    protocol.encode(values)
                except encode_error:
                    # Some answer is not plain data: send the others, name the rest.
                    for key in list(values):
                        try:
                            protocol.encode(values[key])
                        except encode_error:
                            del values[key]
                            kinds[key] = "unencodable"
            elif op == "name":
                # A test's `del name` / `name = ...` on a student name; "restore"
                # puts every name back as the student's cells left it.
                action, key = request.get("action"), str(request.get("name"))
                if action == "restore":
                    for saved_key, saved in list(saved_names.items()):
                        if saved is _MISSING:
                            namespace.pop(saved_key, None)
                        else:
                            namespace[saved_key] = saved
                    saved_names.clear()
                else:
                    if key not in saved_names:
                        saved_names[key] = namespace.get(key, _MISSING)
                    if action == "delete":
                        namespace.pop(key, None)
                    elif action == "assign" and "ref" in request:
                        ref = str(request["ref"])
                        original = saved_names.get(ref, namespace.get(ref, _MISSING))
                        if original is not _MISSING:
                            namespace[key] = original
                    elif action == "assign":
                        namespace[key] = request.get("value")
                reply["ok"] = True
            elif op == "get":
                reply.update(ok=True, value=namespace[request["name"]])
            elif op == "call":
                function = namespace[request["name"]]
                args = request["args"]
                kwargs = request["kwargs"]
                # Copies of the array arguments, to report in-place changes
                # (the trusted side's own values never change: they crossed as bytes).
                before = [(i, a.copy()) for i, a in enumerate(args) if type(a) is ndarray]
                before += [(k, a.copy()) for k, a in kwargs.items() if type(a) is ndarray]
                value = function(*args, **kwargs)
                changed = {}
                for key, old in before:
                    now = args[key] if type(key) is int else kwargs[key]
                    if not (type(now) is ndarray and now.shape == old.shape
                            and now.dtype == old.dtype and now.tobytes() == old.tobytes()):
                        changed[str(key)] = now if request.get("in_place") else None
                reply.update(ok=True, value=value, changed=changed)
            else:
                reply.update(ok=False, error={"type": "ProtocolError", "builtin": None,
                                              "message": f"unknown op {op!r}", "traceback": ""})
        except BaseException as exc:  # noqa: BLE001 - SystemExit, KeyboardInterrupt too
            reply = {"id": request.get("id"), "ok": False, "error": _format_error(exc, protocol)}
        reply["output"] = out.take()[-4000:]
        try:
            send(data, reply)
        except encode_error as exc:
            send(data, {"id": request.get("id"), "ok": False, "output": "",
                        "error": {"type": "UnencodableError", "builtin": "TypeError",
                                  "message": str(exc), "traceback": ""}})
        except BaseException:  # noqa: BLE001 - the channel is gone
            os._exit(73)


def main():
    ctl_fd = int(sys.argv[1])
    protocol = _load_protocol(sys.argv[2])
    in_pid_namespace = sys.argv[3] == "bwrap"
    preload = [m for m in sys.argv[4].split(",") if m] if len(sys.argv) > 4 else []
    for module in ["numpy", "msgpack", "traceback", "linecache", "resource"] + preload:
        try:
            __import__(module)
        except ImportError:
            pass
    ctl = socket.socket(fileno=ctl_fd)
    import gc

    import msgpack

    # Everything imported so far moves to the permanent generation: a forked child's
    # garbage collections then never walk (and so never copy-on-write) the server's
    # objects (NumPy's and the interpreter's), only the submission's own.
    gc.freeze()
    ctl.send(msgpack.packb({"ready": True, "pid": os.getpid()}))
    serve_forever(ctl, protocol, in_pid_namespace)


if __name__ == "__main__":
    main()
