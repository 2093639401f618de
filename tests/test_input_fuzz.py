"""Every public function of animlib rejects bad input with a clear error that names the argument.

How it works, with no hand-written list of valid calls to go stale: each public function is
called by its own docstring Examples; running a module's doctests with the public functions
wrapped records, for each function, the first valid call. Hypothesis then breaks one
argument of that call at a time -- NaN or an infinity in a float array or scalar (or in a
float field of a State/Params dataclass), a string, ``None`` or a complex number in place of
numbers -- and the function must raise ``ValueError`` or ``TypeError`` whose message names
that argument in backticks (``Expected `q` to ...``; a field may be named as `state.x` or
`x`; an element as `matrices[1]`). Nothing may be accepted silently, turned into NaN, or
fail deep inside NumPy with a message that names nothing. ``None`` is not fed to an
argument whose documented default is ``None`` (it is a valid input there); a ``*args``
tuple is broken one element at a time.

``ALLOWED`` lists the few arguments whose documented meaning admits such a value (with the
reason); ``UNCALLED`` the functions whose Examples do not call them, which must stay few.
"""

from __future__ import annotations

import copy
import dataclasses
import doctest
import functools
import importlib
import inspect
import numbers
import re
import sys
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import animlib

#: Modules checked: every chapter plus the shared helpers students call.
MODULES = [f"animlib.{name}" for name in animlib.CHAPTERS]

#: (module, function, argument) -> why a non-finite or odd value is a valid input there.
ALLOWED = {
    ("animlib.mocap", "fill_gaps", "positions"): "NaN marks a dropout (a frame where the marker was not seen)",
    ("animlib.mocap", "clean_markers", "positions"): "NaN marks a dropout (a frame where the marker was not seen)",
    ("animlib.continuum", "unit_cost", "speeds"):
        "speed_field marks faces whose neighbour is off the grid with NaN (inside the grid NaN is refused)",
    ("animlib.continuum", "velocity_field", "speeds"):
        "speed_field marks faces whose neighbour is off the grid with NaN (inside the grid NaN is refused)",
}

#: (module, argument or dataclass field) -> why an infinity is a valid value there.
INFINITY_ALLOWED = {
    ("animlib.ik", "limits"): "joint limits of +-inf mean no limit on that side",
    ("animlib.continuum", "phi_x"): "+inf marks an unknown neighbour of the upwind update",
    ("animlib.continuum", "phi_y"): "+inf marks an unknown neighbour of the upwind update",
    ("animlib.continuum", "cost_x"): "+inf is the cost of a blocked or off-grid face",
    ("animlib.continuum", "cost_y"): "+inf is the cost of a blocked or off-grid face",
    ("animlib.continuum", "cost"): "+inf is the cost of a blocked or off-grid face",
    ("animlib.continuum", "potential"): "+inf marks a cell that cannot reach the goal",
}

#: Functions no docstring example calls (so the fuzzer has no valid call to break).
UNCALLED = {}

_BAD_VALUES = {
    "nan": np.nan,
    "inf": np.inf,
    "-inf": -np.inf,
}
_BAD_OBJECTS = {
    "string": "abc",
    "none": None,
    "complex": 1.0 + 2.0j,
}


def _public_functions(module):
    return {n: getattr(module, n) for n in getattr(module, "__all__", [])
            if inspect.isfunction(getattr(module, n, None))}


@functools.lru_cache(maxsize=None)
def recorded_calls(module_name):
    """``{function name: (function, bound arguments or None)}`` from the module's doctests."""
    module = importlib.import_module(module_name)
    functions = _public_functions(module)
    calls = {}
    patched = []

    def wrap(name, function):
        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            if name not in calls:
                try:
                    calls[name] = inspect.signature(function).bind(*copy.deepcopy(args),
                                                                  **copy.deepcopy(kwargs))
                except (TypeError, copy.Error):
                    pass
            return function(*args, **kwargs)
        return wrapper

    for name, function in functions.items():
        wrapper = wrap(name, function)
        for home in {module, sys.modules[function.__module__]}:
            if getattr(home, name, None) is function:
                patched.append((home, name, function))
                setattr(home, name, wrapper)
    try:
        runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
        tests = doctest.DocTestFinder().find(module)
        for sub in {sys.modules[f.__module__] for f in functions.values()} - {module}:
            tests += doctest.DocTestFinder().find(sub)
        for test in tests:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                runner.run(test, out=lambda text: None)
    finally:
        for home, name, function in patched:
            setattr(home, name, function)
    return {name: (function, calls.get(name)) for name, function in functions.items()}


def _numeric_kind(value):
    """'float' / 'int' for numeric data a user passes (arrays, lists, scalars), else None."""
    if isinstance(value, bool) or isinstance(value, (str, bytes)) or callable(value):
        return None
    if isinstance(value, numbers.Integral):
        return "int"
    if isinstance(value, numbers.Real):
        return "float"
    if isinstance(value, np.ndarray):
        if value.size == 0 or value.dtype.kind not in "fiu":
            return None
        return "float" if value.dtype.kind == "f" else "int"
    if isinstance(value, (list, tuple)) and value:
        try:
            array = np.asarray(value)
        except (ValueError, TypeError):
            return None
        if array.dtype.kind in "fiu" and array.size:
            return "float" if array.dtype.kind == "f" else "int"
    return None


def targets(module_name):
    """Every (function, argument path) the fuzzer breaks, with the recorded call.

    A path is ``(argument,)``, ``(argument, field)`` for a field of a dataclass
    argument, or ``(argument, index)`` for one element of a ``*args`` tuple.
    """
    found = []
    for name, (function, bound) in recorded_calls(module_name).items():
        if bound is None:
            continue
        parameters = inspect.signature(function).parameters
        for arg, value in bound.arguments.items():
            if parameters[arg].kind is inspect.Parameter.VAR_POSITIONAL:
                found.extend((name, (arg, i)) for i, item in enumerate(value)
                             if _numeric_kind(item) is not None)
            elif _numeric_kind(value) is not None:
                found.append((name, (arg,)))
            elif dataclasses.is_dataclass(value) and not isinstance(value, type):
                for field in dataclasses.fields(value):
                    if _numeric_kind(getattr(value, field.name)) == "float":
                        found.append((name, (arg, field.name)))
    return found


def _broken(value, bad, position):
    if isinstance(value, numbers.Number) and not isinstance(value, np.ndarray):
        return bad
    if not isinstance(bad, float):
        return bad  # a non-number in place of the whole array
    array = np.array(value, dtype=float, copy=True)
    array.flat[position % array.size] = bad
    return array


def _names_argument(message, path):
    arg = path[0]
    if len(path) == 1 or isinstance(path[1], int):
        return re.search(rf"`{re.escape(arg)}(\[[^\]]*\])?`", message) is not None
    field = path[1]
    return re.search(rf"`({re.escape(arg)}\.)?{re.escape(field)}(\[[^\]]*\])?`", message) is not None


def _call_broken(module_name, name, path, bad, position):
    function, bound = recorded_calls(module_name)[name]
    call = copy.deepcopy(bound)
    if len(path) == 1:
        call.arguments[path[0]] = _broken(call.arguments[path[0]], bad, position)
    elif isinstance(path[1], int):  # one element of *args
        items = list(call.arguments[path[0]])
        items[path[1]] = _broken(items[path[1]], bad, position)
        call.arguments[path[0]] = tuple(items)
    else:
        holder = call.arguments[path[0]]
        field_value = _broken(getattr(holder, path[1]), bad, position)
        try:
            holder = dataclasses.replace(holder, **{path[1]: field_value})
        except (ValueError, TypeError) as exc:  # validated when built: that is a clear error too
            return exc
        call.arguments[path[0]] = holder
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with np.errstate(all="ignore"):
            try:
                function(*call.args, **call.kwargs)
            except (ValueError, TypeError) as exc:
                return exc
            except Exception as exc:  # noqa: BLE001 - reported as what it is
                return exc
    return None


def _none_is_documented(module_name, name, path):
    """Whether ``None`` is the documented default of the argument (or field) at ``path``."""
    function, bound = recorded_calls(module_name)[name]
    parameter = inspect.signature(function).parameters[path[0]]
    if len(path) == 1:
        return parameter.default is None
    if isinstance(path[1], int):
        return False
    holder = bound.arguments[path[0]]
    field = {f.name: f for f in dataclasses.fields(holder)}[path[1]]
    return field.default is None


def _problem(module_name, name, path, kind, bad, position):
    if kind == "none" and _none_is_documented(module_name, name, path):
        return None  # None is this argument's documented default: a valid input
    if kind in ("inf", "-inf") and (module_name, str(path[-1])) in INFINITY_ALLOWED:
        return None
    outcome = _call_broken(module_name, name, path, bad, position)
    label = ".".join(str(part) for part in path)
    if outcome is None:
        return f"{name}({label}={kind}): accepted silently"
    if not isinstance(outcome, (ValueError, TypeError)):
        return f"{name}({label}={kind}): {type(outcome).__name__}: {str(outcome)[:120]}"
    if not _names_argument(str(outcome), path):
        return f"{name}({label}={kind}): {type(outcome).__name__} does not name `{label}`: {str(outcome)[:120]}"
    return None


@pytest.mark.parametrize("module_name", MODULES)
def test_every_public_function_has_a_recorded_call(module_name):
    """Each public function is called by the Examples of its docstring (or listed in UNCALLED)."""
    uncalled = sorted(n for n, (_, bound) in recorded_calls(module_name).items()
                      if bound is None and (module_name, n) not in UNCALLED)
    assert not uncalled, f"no docstring example calls {uncalled}: add one that runs"


@pytest.mark.parametrize("module_name", MODULES)
@settings(max_examples=60, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_bad_values_are_rejected_naming_the_argument(module_name, data):
    """A NaN, an infinity, a string, None or a complex number in any argument is refused by name."""
    candidates = [t for t in targets(module_name)
                  if (module_name, t[0], t[1][0]) not in ALLOWED]
    if not candidates:
        return
    name, path = data.draw(st.sampled_from(candidates), label="target")
    kind = data.draw(st.sampled_from(sorted(_BAD_VALUES) + sorted(_BAD_OBJECTS)), label="kind")
    bad = {**_BAD_VALUES, **_BAD_OBJECTS}[kind]
    position = data.draw(st.integers(0, 10_000), label="position")
    problem = _problem(module_name, name, path, kind, bad, position)
    assert problem is None, problem


@pytest.mark.parametrize("module_name", MODULES)
def test_nan_in_each_argument_is_rejected(module_name):
    """Exhaustively: a NaN in each numeric argument of each function raises an error naming it."""
    problems = [p for name, path in targets(module_name)
                if (module_name, name, path[0]) not in ALLOWED
                for p in [_problem(module_name, name, path, "nan", np.nan, 0)] if p]
    assert not problems, "\n".join(problems)
