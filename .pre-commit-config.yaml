# The linters of .ci/run before every commit: `pre-commit install` once (the dev extra brings pre-commit),
# or `pre-commit run --all-files`. Local hooks installed from PyPI at the versions the dev extra pins
# (pyproject.toml: ruff==0.17.7, snakefmt==2.1.0), so a hook, .ci/run and a shell format alike; the
# settings (line length 110 for both) are in pyproject.toml's [tool.ruff] and [tool.snakefmt].
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: python
        additional_dependencies: ["ruff==0.17.7"]
        types_or: [python, pyi]
        require_serial: true
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: python
        additional_dependencies: ["ruff==0.17.7"]
        types_or: [python, pyi, markdown]  # ruff formats the Python blocks of the READMEs too
        require_serial: true
      - id: snakefmt
        name: snakefmt
        entry: snakefmt
        language: python
        additional_dependencies: ["snakefmt==2.1.0"]
        files: (^|/)Snakefile$|\.smk$
        require_serial: true
