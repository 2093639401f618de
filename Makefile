# The course's two entry points: `make course` and `make test`.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(abspath $(VENV))/bin
STAMP := $(VENV)/.installed
HOST ?= 127.0.0.1
PORT ?= 8888

# Headless rendering: VTK uses EGL (installed by tools/system-deps.sh) so no
# "bad X server connection" warnings reach notebook outputs; the tests draw
# with Matplotlib's Agg (JupyterLab keeps its inline backend). nbgrader runs
# `alembic` from PATH, so the venv's bin comes first.
export VTK_DEFAULT_OPENGL_WINDOW ?= vtkEGLRenderWindow
export PATH := $(BIN):$(PATH)
export PYDEVD_DISABLE_FILE_VALIDATION := 1
# Chinese glyphs in figures: the course's Matplotlib settings (CJK font fallback).
export MATPLOTLIBRC ?= $(CURDIR)/animlib/data/matplotlibrc

.PHONY: course test exercises student-copy env benchmark clean

env: $(STAMP)

# Reinstall only when the dependency list changes.
$(STAMP): pyproject.toml tools/system-deps.sh
	@bash tools/system-deps.sh
	@[ -x $(VENV)/bin/python ] || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	@touch $(STAMP)

# Instructors: regenerate exercises/ from solutions/. It never overwrites a
# released file that was edited (a student's work) unless FORCE=1.
exercises: $(STAMP)
	$(BIN)/python -m animlib.release $(if $(FORCE),--force)

# A copy of the course for students: no solutions/, no hidden tests.
student-copy: $(STAMP)
	@[ -n "$(DEST)" ] || { echo "usage: make student-copy DEST=/path/to/new/folder" >&2; exit 2; }
	$(BIN)/python -m animlib.release --student-copy "$(DEST)"

# Students and self-learners: serve the course. It never touches exercises/
# (the release is committed), so re-running it never loses work.
course: $(STAMP)
	@$(BIN)/jupyter labextension disable --level=sys_prefix "@jupyterlab/apputils-extension:announcements" >/dev/null 2>&1 || true
	@token=$$($(BIN)/python -c "import secrets; print(secrets.token_hex(16))"); \
	echo "Open the course at http://$(HOST):$(PORT)/lab/tree/course/index.ipynb?token=$$token"; \
	exec $(BIN)/jupyter lab --no-browser --ip=$(HOST) --port=$(PORT) --allow-root \
		--IdentityProvider.token=$$token --ServerApp.log_level=WARN \
		--ServerApp.root_dir=$(CURDIR) --LabApp.default_url=/lab/tree/course/index.ipynb

test: export MPLBACKEND := Agg
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadgroup

benchmark: $(STAMP)
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) submitted autograded feedback gradebook.db .pytest_cache
