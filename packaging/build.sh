#!/usr/bin/env bash
# The main job: the gain schedule, the FMUs, the SSP and the figures into dist/, with a summary.
# Usage: bash packaging/build.sh [packaging options, e.g. --dist DIR, --rho 0.3 --omega-n 15]
set -euo pipefail
cd "$(dirname "$0")/.."

# Debian packages (BLAS/LAPACK for the synthesis) and the Python venv (for the figures).
source tests/env.sh

cargo run --release -p packaging -- "$@"
