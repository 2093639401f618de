"""Plain-data wire format between the trusted grader and the student sandbox.

Only plain data crosses the process boundary: ``None``, ``bool``, ``int``,
``float``, ``complex``, ``str``, ``bytes``, ``list``, ``tuple``, ``set``, ``dict`` and
NumPy arrays / scalars of a numeric or boolean dtype. Values are serialised
with MessagePack (never pickle); arrays travel as ``dtype + shape + bytes``.

The decoder is the security boundary: it rebuilds every value from scratch
with exact built-in types (``type(v) is float``, ``type(a) is np.ndarray``),
checks each array's dtype against a whitelist and its byte count against its
shape, caps sizes and nesting, and rejects anything else. So an object with a
lying ``__eq__`` or an ``ndarray`` subclass can never reach the trusted side.

This module imports only the standard library, NumPy and msgpack: the sandbox
loads it by file path (it never imports :mod:`animlib`).
"""

from __future__ import annotations

import re
import socket
import struct

import msgpack
import numpy as np

__all__ = [
    "ProtocolError",
    "UnencodableError",
    "MAX_MESSAGE_BYTES",
    "encode",
    "decode",
    "send_message",
    "recv_message",
]

#: Largest message accepted in either direction (bytes).
MAX_MESSAGE_BYTES = 64 * 1024 * 1024
#: Deepest nesting of containers accepted.
MAX_DEPTH = 64
#: Most array dimensions accepted.
MAX_NDIM = 32
#: Most dict keys / set elements of a hash-predictable type (anything but str
#: and bytes, whose hashes are randomised) in one container, and in one message.
#: Integers that share one hash make building a set or dict quadratic; with
#: these caps the worst case is bounded (about 1024 * 16384 probes).
MAX_HASHED_PER_CONTAINER = 1024
MAX_HASHED_PER_MESSAGE = 16384

_EXT_NDARRAY = 1
_EXT_TUPLE = 2
_EXT_COMPLEX = 3
_EXT_NPSCALAR = 4
_EXT_BIGINT = 5
_EXT_SET = 6
_EXT_FROZENSET = 7
_EXT_REF = 8  # a callable passed by reference: ["student", name] or ["callback", token]

# bool, signed/unsigned integers, floats and complex numbers; any byte order.
_DTYPE_RE = re.compile(r"^[<>|=]?(b1|[iu][1248]|f[248]|c(8|16))$")
_HEADER = struct.Struct(">Q")


class ProtocolError(Exception):
    """A message broke the wire format (size, type, dtype, nesting, framing)."""


class UnencodableError(TypeError):
    """A value is not plain data and cannot cross the boundary."""


# --------------------------------------------------------------------- encode
def _check_dtype(dtype):
    if dtype.fields is not None or dtype.subdtype is not None or not _DTYPE_RE.match(dtype.str):
        raise UnencodableError(f"arrays of dtype {dtype} cannot cross the sandbox boundary")


import threading

_REFS = threading.local()


def _default(obj):
    kind = type(obj)
    refs = getattr(_REFS, "refs", None)
    if refs is not None and callable(obj):
        ref = refs(obj)
        if ref is not None:
            return msgpack.ExtType(_EXT_REF, msgpack.packb(list(ref)))
    if kind is np.ndarray:
        _check_dtype(obj.dtype)
        if obj.ndim > MAX_NDIM:
            raise UnencodableError(f"array has {obj.ndim} dimensions (at most {MAX_NDIM})")
        data = np.ascontiguousarray(obj).tobytes()
        return msgpack.ExtType(_EXT_NDARRAY, msgpack.packb([obj.dtype.str, list(obj.shape), data]))
    if isinstance(obj, np.generic) and kind.__module__ == "numpy":
        dtype = np.dtype(kind)
        _check_dtype(dtype)
        return msgpack.ExtType(_EXT_NPSCALAR, msgpack.packb([dtype.str, obj.tobytes()]))
    if kind is tuple:
        return msgpack.ExtType(_EXT_TUPLE, _packb(list(obj)))
    if kind is set or kind is frozenset:
        code = _EXT_SET if kind is set else _EXT_FROZENSET
        return msgpack.ExtType(code, _packb(list(obj)))
    if kind is complex:
        return msgpack.ExtType(_EXT_COMPLEX, struct.pack(">dd", obj.real, obj.imag))
    if kind is int:  # too large for msgpack's 64-bit integers
        text = str(obj)
        if len(text) > 4000:
            raise UnencodableError("integer too large to cross the sandbox boundary")
        return msgpack.ExtType(_EXT_BIGINT, text.encode("ascii"))
    if isinstance(obj, np.ndarray):
        raise UnencodableError(f"an ndarray subclass ({kind.__qualname__}) cannot cross the "
                               "sandbox boundary; return a plain numpy.ndarray")
    raise UnencodableError(f"a value of type {kind.__qualname__} is not plain data (numbers, "
                           "strings, lists, tuples, dicts, None or numeric NumPy arrays)")


def _packb(value):
    return msgpack.packb(value, default=_default, strict_types=True, use_bin_type=True)


def encode(value, refs=None):
    """Serialise plain data to bytes.

    ``refs``, on the trusted side only, maps a callable argument to a
    reference ``(kind, ident)`` (a student function by name, or a trusted
    callback by token) instead of refusing it.

    Raises
    ------
    UnencodableError
        If ``value`` holds anything but plain data (exact types only: a
        subclass of ``float``, ``dict`` or ``numpy.ndarray`` is refused).
    """
    _REFS.refs = refs
    try:
        data = _packb(value)
    except UnencodableError:
        raise
    except (TypeError, ValueError, OverflowError) as exc:
        raise UnencodableError(str(exc)) from None
    finally:
        _REFS.refs = None
    if len(data) > MAX_MESSAGE_BYTES:
        raise UnencodableError(f"value too large ({len(data)} bytes > {MAX_MESSAGE_BYTES})")
    return data


# --------------------------------------------------------------------- decode
def _decode_dtype(text):
    if type(text) is not str or not _DTYPE_RE.match(text):
        raise ProtocolError(f"refused dtype {text!r}")
    return np.dtype(text)


class _Decoder:
    def __init__(self, make_ref=None):
        self.depth = 0
        self.make_ref = make_ref
        self.hashed = 0

    def _charge(self, keys):
        """Count keys whose hash an attacker can predict; refuse past the caps."""
        count = 0
        for key in keys:
            kind = type(key)
            if kind is not str and kind is not bytes:
                count += 1
        if count > MAX_HASHED_PER_CONTAINER:
            raise ProtocolError(f"a dict or set with {count} non-string keys (at most "
                                f"{MAX_HASHED_PER_CONTAINER})")
        self.hashed += count
        if self.hashed > MAX_HASHED_PER_MESSAGE:
            raise ProtocolError(f"more than {MAX_HASHED_PER_MESSAGE} non-string dict keys or set "
                                "elements in one message")

    def pairs(self, items):
        keys = [key for key, _ in items]
        for key in keys:
            _check_plain(key)  # also refuses unhashable keys before hashing anything
            if type(key) in (list, dict, set) or (type(key) is np.ndarray):
                raise ProtocolError("unhashable dict key")
        self._charge(keys)
        try:
            return dict(items)
        except TypeError:
            raise ProtocolError("unhashable dict key") from None

    def ext_hook(self, code, data):
        if code == _EXT_REF:
            if self.make_ref is None:
                raise ProtocolError("callables cannot cross to the trusted side")
            parts = msgpack.unpackb(data, raw=False, use_list=True)
            if (type(parts) is not list or len(parts) != 2 or parts[0] not in ("student", "callback")
                    or type(parts[1]) is not str):
                raise ProtocolError("malformed reference")
            return self.make_ref(parts[0], parts[1])
        if code == _EXT_NDARRAY:
            parts = msgpack.unpackb(data, raw=False, use_list=True)
            if type(parts) is not list or len(parts) != 3:
                raise ProtocolError("malformed array")
            dtype = _decode_dtype(parts[0])
            shape, buffer = parts[1], parts[2]
            if type(shape) is not list or len(shape) > MAX_NDIM or not all(
                    type(n) is int and 0 <= n for n in shape):
                raise ProtocolError(f"malformed array shape {shape!r}")
            if type(buffer) is not bytes:
                raise ProtocolError("malformed array data")
            count = 1
            for n in shape:
                count *= n
            if count * dtype.itemsize != len(buffer):
                raise ProtocolError("array data does not match its shape and dtype")
            array = np.frombuffer(buffer, dtype=dtype).reshape(shape)
            return array.astype(dtype.newbyteorder("="), copy=True)
        if code == _EXT_NPSCALAR:
            parts = msgpack.unpackb(data, raw=False, use_list=True)
            if type(parts) is not list or len(parts) != 2 or type(parts[1]) is not bytes:
                raise ProtocolError("malformed NumPy scalar")
            dtype = _decode_dtype(parts[0])
            if len(parts[1]) != dtype.itemsize:
                raise ProtocolError("NumPy scalar data does not match its dtype")
            return np.frombuffer(parts[1], dtype=dtype).astype(dtype.newbyteorder("="))[0]
        if code == _EXT_TUPLE:
            self.depth += 1
            if self.depth > MAX_DEPTH:
                raise ProtocolError("nesting too deep")
            try:
                items = self.unpack(data)
            finally:
                self.depth -= 1
            if type(items) is not list:
                raise ProtocolError("malformed tuple")
            return tuple(items)
        if code in (_EXT_SET, _EXT_FROZENSET):
            self.depth += 1
            if self.depth > MAX_DEPTH:
                raise ProtocolError("nesting too deep")
            try:
                items = self.unpack(data)
            finally:
                self.depth -= 1
            if type(items) is not list:
                raise ProtocolError("malformed set")
            for item in items:
                _check_plain(item)
                if type(item) in (list, dict, set) or type(item) is np.ndarray:
                    raise ProtocolError("unhashable set element")
            self._charge(items)
            try:
                return (set if code == _EXT_SET else frozenset)(items)
            except TypeError:
                raise ProtocolError("unhashable set element") from None
        if code == _EXT_COMPLEX:
            if len(data) != 16:
                raise ProtocolError("malformed complex number")
            return complex(*struct.unpack(">dd", data))
        if code == _EXT_BIGINT:
            if len(data) > 4001 or not re.fullmatch(rb"-?[0-9]+", data):
                raise ProtocolError("malformed integer")
            return int(data.decode("ascii"))
        raise ProtocolError(f"unknown extension type {code}")

    def unpack(self, data):
        # No dict is built inside msgpack's C code: pairs come back as a list and
        # are checked (and their hash-predictable keys counted) first.
        size = len(data)
        return msgpack.unpackb(data, raw=False, use_list=True, strict_map_key=False,
                               ext_hook=self.ext_hook, object_pairs_hook=self.pairs,
                               max_bin_len=size, max_str_len=size, max_ext_len=size,
                               max_array_len=size, max_map_len=size)


_PLAIN = (type(None), bool, int, float, complex, str, bytes, np.ndarray)


def _check_plain(value, depth=0, allow_refs=False):
    """Walk a decoded value and check every node is an exact plain type."""
    if depth > MAX_DEPTH:
        raise ProtocolError("nesting too deep")
    kind = type(value)
    if kind in (list, tuple, set, frozenset):
        for item in value:
            _check_plain(item, depth + 1, allow_refs)
    elif kind is dict:
        for key, item in value.items():
            _check_plain(key, depth + 1, allow_refs)
            _check_plain(item, depth + 1, allow_refs)
    elif allow_refs and callable(value):
        pass
    elif kind in _PLAIN:
        if kind is np.ndarray and (type(value.base) not in (type(None), np.ndarray)):
            raise ProtocolError("array with a foreign buffer")
    elif isinstance(value, np.generic) and kind.__module__ == "numpy":
        _check_dtype_or_raise(np.dtype(kind))
    else:
        raise ProtocolError(f"decoded a value of type {kind.__qualname__}")


def _check_dtype_or_raise(dtype):
    if not _DTYPE_RE.match(dtype.str):
        raise ProtocolError(f"refused dtype {dtype}")


def decode(data, make_ref=None):
    """Rebuild plain data from bytes produced by :func:`encode`.

    ``make_ref`` (sandbox side only) turns a callable reference into a local
    callable; without it (the trusted side) a reference is a ProtocolError.

    Raises
    ------
    ProtocolError
        If the bytes are not a well-formed message of plain data.
    """
    if type(data) is not bytes:
        raise ProtocolError("messages are bytes")
    if len(data) > MAX_MESSAGE_BYTES:
        raise ProtocolError("message too large")
    try:
        value = _Decoder(make_ref).unpack(data)
    except ProtocolError:
        raise
    except Exception as exc:  # msgpack raises a zoo of exception types
        raise ProtocolError(f"malformed message: {type(exc).__name__}: {exc}") from None
    _check_plain(value, allow_refs=make_ref is not None)
    return value


# -------------------------------------------------------------------- framing
def send_message(sock, value, refs=None):
    """Send one length-prefixed message (``value`` is encoded first)."""
    data = encode(value, refs)
    sock.sendall(_HEADER.pack(len(data)) + data)


def _recv_exact(sock, count, deadline_fn):
    chunks = []
    while count:
        deadline_fn()
        chunk = sock.recv(min(count, 1 << 20))
        if not chunk:
            raise EOFError("the other side closed the connection")
        chunks.append(chunk)
        count -= len(chunk)
    return b"".join(chunks)


def recv_message(sock, timeout=None, make_ref=None):
    """Receive and decode one message.

    Parameters
    ----------
    sock : socket.socket
    timeout : float or None
        Seconds to wait for the whole message; ``None`` waits forever.

    Raises
    ------
    TimeoutError, EOFError, ProtocolError
    """
    import time

    end = None if timeout is None else time.monotonic() + timeout

    def set_deadline():
        if end is None:
            sock.settimeout(None)
            return
        left = end - time.monotonic()
        if left <= 0:
            raise TimeoutError("no answer in time")
        sock.settimeout(left)

    try:
        header = _recv_exact(sock, _HEADER.size, set_deadline)
        (size,) = _HEADER.unpack(header)
        if size > MAX_MESSAGE_BYTES:
            raise ProtocolError(f"message of {size} bytes exceeds the limit")
        data = _recv_exact(sock, size, set_deadline)
    except socket.timeout:
        raise TimeoutError("no answer in time") from None
    return decode(data, make_ref)
