"""Shared fixtures: where the FMU is, its model description, and fmpy-driven instances.

The FMU under test is `dist/BicycleLPV.fmu`, written by the packaging step
(`bash packaging/build.sh`). Set RIDERLESS_DIST to test the FMUs of another
folder. A missing FMU fails every test that needs it: it is never skipped.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

sys.path.insert(0, str(Path(__file__).parent))

from driver import Bicycle  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parent.parent
DIST = Path(os.environ.get("RIDERLESS_DIST", REPO_ROOT / "dist"))
BICYCLE_FMU = DIST / "BicycleLPV.fmu"
# Every FMU the generic tests (memcheck, concurrency) run: the controller joins
# as "LPVController" once packaging builds it.
FMU_NAMES = ["BicycleLPV"]
BUILD_HINT = "build it first: `bash packaging/build.sh` (or `cargo run --release -p packaging`) in the repo root"


# --------------------------------------------------------------------------- the FMU file


@pytest.fixture(scope="session")
def fmu_path() -> Path:
    if not BICYCLE_FMU.is_file():
        pytest.fail(f"{BICYCLE_FMU} does not exist: {BUILD_HINT}", pytrace=False)
    return BICYCLE_FMU


@pytest.fixture(scope="session")
def model_description(fmu_path):
    return read_model_description(str(fmu_path))


@pytest.fixture(scope="session")
def unzipdir(fmu_path, tmp_path_factory) -> Path:
    return Path(extract(str(fmu_path), unzipdir=str(tmp_path_factory.mktemp("BicycleLPV"))))


@pytest.fixture(scope="session")
def shared_library(unzipdir, model_description) -> Path:
    return unzipdir / "binaries" / "linux64" / f"{model_description.coSimulation.modelIdentifier}.so"


@pytest.fixture(scope="session")
def value_refs(model_description) -> dict[str, int]:
    """Variable name -> valueReference, read from the FMU's own description."""
    return {v.name: v.valueReference for v in model_description.modelVariables}


@pytest.fixture
def new_bicycle(unzipdir, model_description):
    """Factory: `new_bicycle(**kw)` instantiates a Bicycle; all are freed at teardown."""
    made: list[Bicycle] = []

    def make(**kwargs) -> Bicycle:
        bike = Bicycle(unzipdir, model_description, **kwargs)
        made.append(bike)
        return bike

    yield make
    for bike in reversed(made):
        bike.close()
