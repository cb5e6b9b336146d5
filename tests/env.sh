# Sourced by tests/run.sh and packaging/build.sh: installs what the project needs
# on a fresh Debian machine, only what is missing, and keeps the Python venv.
#
#   source tests/env.sh    (from the repository root)

env_step() { printf '\n==> %s\n' "$*"; }

# libopenblas-dev, libgfortran-12-dev: BLAS/LAPACK for the synthesis tool (Clarabel SDP).
# libtbb12, libatomic1, libstdc++6: needed by ecospy's libecosc.so and libcosimpy's libcosimc.so.
# binutils: nm, used to check the FMU's exported symbols.
# valgrind, gcc, libc6-dev: tests/test_memcheck.py compiles its C harness and runs it under memcheck.
# g++: libfuzzer-sys compiles libFuzzer (C++) for the fuzz smoke.
RIDERLESS_DEBIAN_PACKAGES=(libopenblas-dev libgfortran-12-dev libtbb12 libatomic1 libstdc++6 binutils
    valgrind gcc libc6-dev g++)
# Debian's python3.11 needs python3.11-venv for `python3.11 -m venv` (ensurepip).
if ! python3.11 -c 'import ensurepip' >/dev/null 2>&1; then
    RIDERLESS_DEBIAN_PACKAGES+=(python3.11-venv)
fi
riderless_missing=()
for package in "${RIDERLESS_DEBIAN_PACKAGES[@]}"; do
    if ! dpkg -s "$package" >/dev/null 2>&1; then
        riderless_missing+=("$package")
    fi
done
if ((${#riderless_missing[@]})); then
    env_step "installing Debian packages: ${riderless_missing[*]}"
    if [[ "$(id -u)" -eq 0 ]]; then riderless_sudo=(); else riderless_sudo=(sudo); fi
    "${riderless_sudo[@]}" apt-get update
    DEBIAN_FRONTEND=noninteractive "${riderless_sudo[@]}" apt-get install -y --no-install-recommends "${riderless_missing[@]}"
fi

# The virtualenv in .venv, reinstalled only when tests/requirements.txt or Python changes.
riderless_requirements=tests/requirements.txt
riderless_stamp=.venv/.requirements.sha256
riderless_wanted="$(sha256sum "$riderless_requirements" | cut -d' ' -f1) $(python3.11 -c 'import sys; print(sys.version.split()[0])')"
if [[ ! -x .venv/bin/python ]] || ! .venv/bin/python -c 'import sys' >/dev/null 2>&1; then
    env_step "creating .venv"
    rm -rf .venv
    python3.11 -m venv .venv
fi
if [[ "$(cat "$riderless_stamp" 2>/dev/null || true)" != "$riderless_wanted" ]]; then
    env_step "installing $riderless_requirements into .venv"
    .venv/bin/python -m pip install --disable-pip-version-check --no-input -r "$riderless_requirements"
    echo "$riderless_wanted" >"$riderless_stamp"
fi
