"""Each FMU's shared library: exactly the 44 fmi2* functions, only the C runtime, platform and version."""

from __future__ import annotations

import subprocess
from pathlib import Path

from fmpy.fmi2 import FMU2Slave

from support.capi import FMI2_FUNCTIONS

# The C runtime: the only libraries an FMU binary may need on a stock Linux. libpthread and
# libdl are parts of glibc that were separate files before 2.34; the linux64 binary is linked
# against glibc 2.17's symbols (packaging/src/platform.rs), so it names them.
C_RUNTIME = ("linux-vdso.so", "libc.so", "libm.so", "libgcc_s.so", "ld-linux", "libpthread.so", "libdl.so")


def defined_dynamic_symbols(library: Path) -> set[str]:
    out = subprocess.run(["nm", "-D", "--defined-only", str(library)], check=True, capture_output=True, text=True)
    return {line.split()[-1].split("@")[0] for line in out.stdout.splitlines() if line.strip()}


def test_library_exports_exactly_the_44_fmi2_functions(fmu):
    assert len(FMI2_FUNCTIONS) == 44
    fmi_symbols = {s for s in defined_dynamic_symbols(fmu.shared_library) if s.startswith("fmi2")}
    assert sorted(FMI2_FUNCTIONS - fmi_symbols) == [], "missing FMI 2.0 functions"
    assert sorted(fmi_symbols - FMI2_FUNCTIONS) == [], "extra fmi2* symbols"


def test_library_links_only_the_c_runtime(fmu):
    out = subprocess.run(["ldd", str(fmu.shared_library)], check=True, capture_output=True, text=True).stdout
    print(out)
    libraries = [Path(line.split()[0]).name for line in out.splitlines() if line.strip()]
    assert libraries, "ldd listed nothing"
    foreign = [lib for lib in libraries if not lib.startswith(C_RUNTIME)]
    assert foreign == [], f"dependencies outside the C runtime: {foreign}"
    assert "not found" not in out


def test_types_platform_and_version(fmu):
    slave = FMU2Slave(
        guid=fmu.model_description.guid,
        unzipDirectory=str(fmu.unzipdir),
        modelIdentifier=fmu.model_description.coSimulation.modelIdentifier,
        instanceName="version-check",
    )
    try:
        assert slave.getTypesPlatform() == "default"
        assert slave.getVersion() == "2.0"
    finally:
        slave.freeLibrary()
