"""The hardened autograder behind ``animlib grade`` and ``animlib check``.

Student code runs in a sandboxed process (:mod:`.sandbox`, :mod:`._child`);
tests run in the trusted process (:mod:`.engine`); only plain data crosses
(:mod:`.protocol`). :mod:`.runner` grades many submissions in parallel and
:mod:`.gradebook` writes nbgrader's gradebook, autograded notebooks and
feedback; :mod:`.report` and :mod:`.similarity` are the instructor's reports. See ``docs/grading.md`` for the threat model.
"""

from .engine import (FailureReason, GradingLimits, NotebookResult, SetupError, TestResult,
                     grade_notebook)
from .notebook import load_source, read_submission
from .runner import (CourseError, discover, grade_assignment, grade_task, list_assignments,
                     load_course_config)
from .sandbox import IsolationError, Sandbox, SandboxConfig, bwrap_available

__all__ = [
    "CourseError",
    "FailureReason",
    "GradingLimits",
    "IsolationError",
    "NotebookResult",
    "SetupError",
    "TestResult",
    "list_assignments",
    "load_course_config",
    "Sandbox",
    "SandboxConfig",
    "bwrap_available",
    "discover",
    "grade_assignment",
    "grade_notebook",
    "grade_task",
    "load_source",
    "read_submission",
]
