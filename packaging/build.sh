#!/usr/bin/env bash
# The main job: synthesis, FMUs and SSP into dist/, with a summary.
# Usage: bash packaging/build.sh [packaging options, e.g. --dist DIR]
set -euo pipefail
cd "$(dirname "$0")/.."

# Clarabel's SDP support (used by synth) links BLAS/LAPACK from Debian.
need=()
for pkg in libopenblas-dev libgfortran-12-dev; do
    dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
    echo "installing ${need[*]} ..."
    if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}"
fi

cargo run --release -p packaging -- "$@"
