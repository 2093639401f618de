"""Shared pytest set-up: headless rendering and the repository's paths."""

import os
import pathlib

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
os.environ.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")
# `make test` runs two pytest workers on two cores: one BLAS thread each (and in the
# notebook kernels they start) avoids oversubscription, which made a lecture notebook
# that runs in 7 s take over 120 s while another worker ran linear algebra.
for _threads in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_threads, "1")

import pytest  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def repo_root():
    """The repository's root folder."""
    return REPO
