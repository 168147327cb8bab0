# Software of every rule when run with `snakemake --software-deployment-method conda` (--use-conda).
# The versions follow pyproject.toml; the bunker package itself is installed from the working directory
# (the repository root) by bunker.post-deploy.sh. Without --use-conda the rules run in the current
# Python environment (pip install -e '.[dev]').
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python =3.11
  - pip
  - numpy >=2.0,<3
  - numba >=0.60,<1
  - scipy >=1.11,<2
  - pandas >=2.1,<4
  - pyyaml >=6,<7
  - matplotlib-base >=3.8,<4
  - jsonschema >=4,<5
  - pip:
      - exudyn >=1.13.6,<1.14
      - rerun-sdk >=0.41,<0.42
      - rosbags >=0.10,<0.12
      - pymap3d >=3,<4
      - pynmea2 >=1.19,<2
