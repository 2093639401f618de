"""Test helper: the layout rule of a chapter package (docs/library.md)."""

import importlib
import pkgutil


def assert_package_is_union_of_its_parts(package, chapter, reexported=()):
    """Each public name of ``package`` is defined in exactly one public submodule whose
    docstring names ``chapter``, and the package exports exactly those names (plus
    ``reexported``, names defined elsewhere); returns the submodules."""
    parts = [importlib.import_module(f"{package.__name__}.{m.name}")
             for m in pkgutil.iter_modules(package.__path__) if not m.name.startswith("_")]
    names = [name for part in parts for name in part.__all__]
    assert len(names) == len(set(names)) and set(names) | set(reexported) == set(package.__all__)
    for part in parts:
        assert part.__doc__ and chapter in part.__doc__, part.__name__
        for name in part.__all__:
            obj = getattr(part, name)
            assert getattr(package, name) is obj
            assert not callable(obj) or obj.__module__ == part.__name__, (part.__name__, name)
    return parts
