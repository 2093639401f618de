"""animlib: the reference library of the computer-animation course.

One module per chapter of the review sheet; plots and widgets live apart in
:mod:`animlib.viz`. Submodules are imported on first use
(``animlib.rotations``), so ``import animlib`` stays cheap.

Conventions used everywhere: quaternions scalar-first ``(w, x, y, z)``, Hamilton
product; active rotations in right-handed frames, ``p' = R p`` and point sets
rotated as ``P @ R.T``; radians and SI units; batch dimensions lead and
components trail. See ``course/00_conventions.ipynb``.
"""

import importlib

__version__ = "0.1.0"

#: The chapter modules, in teaching order.
CHAPTERS = (
    "intro",
    "keyframes",
    "integrators",
    "rotations",
    "blending",
    "morphing",
    "latent",
    "morphing3d",
    "particles",
    "metaballs",
    "boids",
    "steering",
    "social_force",
    "rvo",
    "continuum",
    "cloth",
    "skeleton",
    "ik",
    "skinning",
    "mocap",
    "retarget",
    "motion_graph",
    "blendshapes",
    "deformation",
)
_SUBMODULES = CHAPTERS + ("simulation", "errors", "glossary", "quiz", "testing", "viz", "grader", "release", "cli")

__all__ = ["__version__", "CHAPTERS", *_SUBMODULES]


def __getattr__(name):
    if name in _SUBMODULES:
        module = importlib.import_module(f"{__name__}.{name}")
        globals()[name] = module
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_SUBMODULES))
