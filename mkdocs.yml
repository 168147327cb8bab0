# The documentation site: docs/ and the docstrings (Google style). Build with `mkdocs build --strict`
# (in .ci/run); the tools are the `docs` extra of pyproject.toml.
site_name: bunker
site_description: Open, validated simulator of the AgileX Bunker Pro tracked robot
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - pymdownx.arithmatex:
      generic: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            members_order: source
            show_root_heading: true
            heading_level: 3
extra_javascript:
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js
hooks:
  - docs/hooks/cli_reference.py
nav:
  - Getting started: index.md
  - Install and your own parameters: install.md
  - The model: model.md
  - Parameters and provenance: parameters.md
  - Command line: cli.md
  - Pipeline and config: pipeline.md
  - Calibration: calibration.md
  - Benchmarks: benchmarks.md
  - API reference: reference.md
