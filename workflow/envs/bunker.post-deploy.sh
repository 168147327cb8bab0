#!/usr/bin/env bash
# Install the bunker package (without dependencies: bunker.yaml has them) into the rule environment.
# Snakemake runs this once after creating the environment, in its working directory: the repository.
set -euo pipefail
if ! grep -q '^name = "bunker"' pyproject.toml 2>/dev/null; then
    echo "bunker.post-deploy.sh: run snakemake from the bunker repository (no bunker pyproject.toml in $PWD)" >&2
    exit 1
fi
python -m pip install --no-deps .
