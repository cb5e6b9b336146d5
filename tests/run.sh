#!/usr/bin/env bash
# The project's test command: lint, Rust tests, build the FMUs, then drive them with real importers.
#
#   bash tests/run.sh [extra pytest arguments]
#
# Meant for a fresh Debian 12 machine, as root, with Rust, python3.11 and pip: it installs the
# Debian packages the importers need (only those missing), keeps a virtualenv in .venv
# (reinstalled only when tests/requirements.txt changes), and exits non-zero on any failure.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

step() { printf '\n==> %s\n' "$*"; }

# Debian packages and the Python venv (shared with the main job).
source tests/env.sh

# --------------------------------------------------------------------------- Rust
step "cargo fmt --check"
cargo fmt --all -- --check
step "cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings
step "cargo test"
cargo test --workspace

# --------------------------------------------------------------------------- build the FMUs
if [[ -f packaging/build.sh ]]; then
    step "bash packaging/build.sh"
    bash packaging/build.sh
else
    step "cargo run --release -p packaging (packaging/build.sh not found)"
    cargo run --release -p packaging
fi

# --------------------------------------------------------------------------- the FMUs through real importers
step "pytest tests"
.venv/bin/python -m pytest tests -q "$@"
