"""Docstring quality: numpydoc sections on the public API, See Also everywhere, no control characters.

``MODULES`` is every module of animlib but the grader's internals and private helpers: their
public functions and classes are held to the full standard (summary, Parameters, Returns,
Raises where the function validates, See Also). The control-character check runs over every
module of animlib.
"""

import importlib
import inspect
import pkgutil
import re
import textwrap

import pytest

import animlib

def _all_modules():
    names = ["animlib"]
    for info in pkgutil.walk_packages(animlib.__path__, "animlib."):
        names.append(info.name)
    return names


def _held_to_the_standard(name):
    """Every module of the library, except the grader's internals and private helper modules."""
    parts = name.split(".")
    return "grader" not in parts and not any(part.startswith("_") for part in parts[1:])


#: The modules held to the full standard: every chapter module, its parts, the pictures and
#: the tools, found by walking the package (a new module is checked from its first commit).
#: Not held: animlib.grader.* (instructor tooling, documented in docs/grading.md) and private
#: modules (``_validation``, ``_kernels``, ...), except those listed in ``PRIVATE_HELD``.
PRIVATE_HELD = ["animlib.viz._common"]
MODULES = [name for name in _all_modules() if _held_to_the_standard(name)] + PRIVATE_HELD

# Any ASCII control character except newline: a "\t" in "\tau" or a "\f" in "\frac"
# inside a non-raw docstring turns into one.
CONTROL = re.compile(r"[\x00-\x09\x0b-\x1f\x7f]")
SECTION_RULE = re.compile(r"^-{3,}$")


def _sections(doc):
    lines = textwrap.dedent("\n".join(doc.splitlines()[1:])).splitlines()
    return {lines[i].strip() for i in range(len(lines) - 1)
            if lines[i].strip() and SECTION_RULE.match(lines[i + 1].strip())}


def _public(module):
    for name in getattr(module, "__all__", []):
        obj = getattr(module, name, None)
        if (inspect.isfunction(obj) or inspect.isclass(obj)) and obj.__module__ == module.__name__:
            yield name, obj


def _problems(obj):
    doc = obj.__doc__ or ""
    if not doc.strip():
        return ["no docstring"]
    found = _sections(doc)
    missing = [] if "See Also" in found else ["See Also"]
    if inspect.isfunction(obj):
        params = [p for p in inspect.signature(obj).parameters if p not in ("self", "cls")]
        if params and "Parameters" not in found:
            missing.append("Parameters")
        if not {"Returns", "Yields"} & found:
            missing.append("Returns")
        source = inspect.getsource(obj)
        if ("raise " in source or "check_" in source) and "Raises" not in found:
            missing.append("Raises")
    return missing


@pytest.mark.parametrize("name", MODULES)
def test_public_docstrings_have_the_numpydoc_sections(name):
    """Every public function has Parameters, Returns, Raises (if it validates) and See Also; classes See Also."""
    module = importlib.import_module(name)
    bad = {obj_name: p for obj_name, obj in _public(module) if (p := _problems(obj))}
    assert not bad, bad


def _docstrings(module):
    yield module.__name__, module.__doc__
    for name, obj in vars(module).items():
        if getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(obj) or inspect.isclass(obj):
            yield f"{module.__name__}.{name}", obj.__doc__
        if inspect.isclass(obj):
            for attr, member in vars(obj).items():
                function = getattr(member, "__func__", member)
                if inspect.isfunction(function) or isinstance(member, property):
                    yield f"{module.__name__}.{name}.{attr}", getattr(member, "__doc__", None)


def test_no_control_characters_in_any_docstring():
    """No docstring of animlib holds a tab, form feed or other control character (a non-raw backslash)."""
    bad = []
    for name in _all_modules():
        module = importlib.import_module(name)
        for where, doc in _docstrings(module):
            if doc and CONTROL.search(doc):
                bad.append(where)
    assert not bad, bad


def test_the_checks_can_fail():
    """A docstring with a form feed and without See Also is caught (the checks are live)."""
    def sample(x):
        "One line.\n\n    .. math:: \frac{1}{2}\n\n    Parameters\n    ----------\n    x : float\n"
    assert CONTROL.search(sample.__doc__)
    assert {"See Also", "Returns"} <= set(_problems(sample))
