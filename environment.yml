# Conda / Binder description of the course environment.
# It mirrors pyproject.toml (the one dependency list): tests/test_environment.py
# fails when the two disagree. Packages without a conda-forge build of the same
# name come through pip.
name: animlib-course
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - numpy>=2.0
  - scipy>=1.14
  - matplotlib>=3.8
  - ipywidgets>=8.1
  - pyvista>=0.44
  - nbgrader>=0.9.6
  - jupyterlab>=4.2
  - nbclient>=0.10
  - nbformat>=5.10
  - ipykernel>=6.29
  - tqdm>=4.66
  - scikit-image>=0.24
  - dask>=2024.8
  - distributed>=2024.8
  - msgpack-python>=1.0
  - scikit-learn>=1.5
  - plotly>=5.24
  - traitlets>=5.9
  # test extra
  - pytest>=8
  - pytest-timeout>=2.3
  - pytest-xdist>=3.6
  - pytransform3d>=3.6
  - scikit-fmm>=2024.5
  - threadpoolctl>=3.5
  - pyyaml>=6
  - hypothesis>=6.100
  - import-linter>=2.0
  - shapely>=2.0
  - pip:
      - libigl>=2.6
      - playwright>=1.45
      - pyrvo>=0.4.3
      - copydetect>=0.5
      - ikpy>=4.2
      - cholespy>=2.2
      - python-dateutil>=2.8
      - -e .
