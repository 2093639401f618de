"""Decoding untrusted replies is linear in their size (issue 16.4): adversarial and property tests."""

import struct
import time

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from animlib.grader import protocol
from animlib.grader.protocol import ProtocolError, decode, encode

#: The time bound on decoding one reply, far below any test's deadline (seconds).
BOUND = 1.0
MERSENNE = 2**61 - 1  # hash(k * MERSENNE) == 0 for every int k


def _timed_decode(data):
    started = time.perf_counter()
    try:
        value = decode(data)
    except ProtocolError:
        value = ProtocolError
    return value, time.perf_counter() - started


def _colliding_ints(count):
    """Integers sharing one hash, as the wire carries them (beyond 64 bits: decimal text)."""
    return [msgpack.ExtType(protocol._EXT_BIGINT, str(k * MERSENNE + 2**64).encode())
            for k in range(1, count + 1)]


def test_colliding_ints_in_a_set_are_refused_fast():
    """50 000 integers sharing one hash in a set: refused in well under the bound."""
    items = _colliding_ints(50_000)
    assert len({hash(int(i.data)) for i in items[:100]}) == 1
    data = msgpack.packb(msgpack.ExtType(protocol._EXT_SET, msgpack.packb(items)))
    value, seconds = _timed_decode(data)
    assert value is ProtocolError and seconds < BOUND


def test_colliding_int_keys_in_a_dict_are_refused_fast():
    """A msgpack map of 50 000 colliding int keys never becomes a dict."""
    packer = msgpack.Packer()
    data = packer.pack_map_pairs([(k, 0) for k in _colliding_ints(50_000)])
    value, seconds = _timed_decode(data)
    assert value is ProtocolError and seconds < BOUND


def test_colliding_keys_under_the_caps_stay_within_the_bound():
    """The worst accepted message (every container at its cap) decodes under the bound."""
    per, count = protocol.MAX_HASHED_PER_CONTAINER, protocol.MAX_HASHED_PER_MESSAGE
    sets = [msgpack.ExtType(protocol._EXT_SET, msgpack.packb(_colliding_ints(per)))
            for _ in range(count // per)]
    value, seconds = _timed_decode(msgpack.packb(sets))
    assert value is not ProtocolError and seconds < BOUND
    over = sets + [msgpack.ExtType(protocol._EXT_SET, msgpack.packb([1]))]
    assert _timed_decode(msgpack.packb(over))[0] is ProtocolError


def test_string_keys_are_not_capped():
    """Strings hash with a per-process random key: a dict of 100 000 of them is fine."""
    value = {f"k{i}": i for i in range(100_000)}
    decoded, seconds = _timed_decode(encode(value))
    assert decoded == value and seconds < BOUND


@pytest.mark.parametrize("data", [
    b"\x91" * 100_000 + b"\xc0",                      # lists nested 100 000 deep
    b"\xdd\xff\xff\xff\xff",                          # an array header claiming 2**32 - 1 items
    b"\xdf\xff\xff\xff\xff",                          # a map header claiming 2**32 - 1 pairs
    b"\xc6\xff\xff\xff\xf0",                          # a bin header claiming 4 GB
    msgpack.packb(msgpack.ExtType(protocol._EXT_NDARRAY,
                                  msgpack.packb(["<f8", [2**40, 2**40], b""]))),
    msgpack.packb(msgpack.ExtType(protocol._EXT_BIGINT, b"9" * 100_000)),
    msgpack.packb(msgpack.ExtType(protocol._EXT_TUPLE, b"\x91" * 200 + b"\xc0") ),
], ids=["deep", "array-count", "map-count", "bin-count", "huge-shape", "bigint", "deep-tuple"])
def test_hostile_headers_are_refused_fast(data):
    """Deep nesting, huge counts and huge shapes are refused without allocating."""
    value, seconds = _timed_decode(data)
    assert value is ProtocolError and seconds < BOUND


def test_unhashable_keys_are_refused():
    """A list as a dict key or set element is a ProtocolError, not a TypeError."""
    packer = msgpack.Packer()
    data = packer.pack_map_pairs([([1, 2], 0)])
    assert _timed_decode(data)[0] is ProtocolError


_DTYPES = st.sampled_from(["b1", "i1", "i2", "i4", "i8", "u1", "u2", "u4", "u8",
                           "f2", "f4", "f8", "c8", "c16", ">f8", ">i4", "<u2"])


@st.composite
def _arrays(draw):
    dtype = np.dtype(draw(_DTYPES))
    shape = draw(hnp.array_shapes(min_dims=0, max_dims=4, min_side=0, max_side=5))
    return draw(hnp.arrays(dtype, shape))


_SCALARS = (st.none() | st.booleans() | st.integers(min_value=-(10**300), max_value=10**300)
            | st.floats(allow_nan=True, allow_infinity=True) | st.complex_numbers()
            | st.text(max_size=20) | st.binary(max_size=20) | _arrays())
_KEYS = st.text(max_size=8) | st.integers(min_value=-(2**70), max_value=2**70) | st.booleans()
_VALUES = st.recursive(
    _SCALARS,
    lambda inner: (st.lists(inner, max_size=6) | st.tuples(inner, inner)
                   | st.dictionaries(_KEYS, inner, max_size=6)
                   | st.frozensets(st.integers() | st.text(max_size=5), max_size=6)),
    max_leaves=30)


def _same(a, b):
    if type(a) is not type(b) and not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
        return False
    if isinstance(a, np.ndarray):
        return (a.shape == b.shape and a.dtype.newbyteorder("=") == b.dtype
                and np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"))
    if isinstance(a, float):
        return (np.isnan(a) and np.isnan(b)) or a == b
    if isinstance(a, complex):
        return np.array_equal(np.array(a), np.array(b), equal_nan=True)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_VALUES)
def test_plain_values_round_trip_exactly_and_fast(value):
    """Every plain value (all dtypes, NaN/inf, big ints, 0-d and empty arrays) round-trips."""
    decoded, seconds = _timed_decode(encode(value))
    assert seconds < BOUND and _same(value, decoded)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=2000))
def test_random_bytes_decode_or_are_refused_never_crash(data):
    """Arbitrary bytes give plain data or a ProtocolError, within the bound."""
    value, seconds = _timed_decode(data)
    assert seconds < BOUND
    if value is not ProtocolError:
        protocol._check_plain(value)


def test_framing_refuses_a_header_above_the_limit():
    """A length prefix above MAX_MESSAGE_BYTES is refused before reading the body."""
    import socket

    left, right = socket.socketpair()
    try:
        left.sendall(struct.pack(">Q", protocol.MAX_MESSAGE_BYTES + 1))
        with pytest.raises(ProtocolError):
            protocol.recv_message(right, timeout=2)
    finally:
        left.close()
        right.close()
