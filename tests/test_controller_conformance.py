"""LPVController.fmu against the FMI 2.0 rules and its interface contract.

The generic checks are those of test_bicycle_conformance.py (fmpy validation, the
FMI 2.0 XSD, fmutool -check, zip rules, exactly the 44 fmi2* exports, ldd, the
platform and version, capabilities), imported and run here with this
module's fixtures, which point at the controller instead of the bicycle. The
BicycleLPV-specific tests stay where they are.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from lxml import etree

from test_bicycle_conformance import (  # noqa: F401  (collected here, on the controller)
    test_archive_entries_are_stored_or_deflated_plain_files,
    test_archive_paths_are_relative_and_portable,
    test_co_simulation_capabilities,
    test_fmpy_validation_finds_no_problem,
    test_fmutool_check_reports_compliant,
    test_library_exports_exactly_the_44_fmi2_functions,
    test_library_links_only_the_c_runtime,
    test_model_description_validates_against_fmi2_xsd,
    test_types_platform_and_version,
)

STATES = ("phi", "delta", "phi_dot", "delta_dot")
GAINS = ("k_phi", "k_delta", "k_phi_dot", "k_delta_dot")
# name -> (type, causality, variability, start) from the interface contract; None: no start attribute
CONTRACT_VARIABLES = {
    **{name: ("Real", "input", "continuous", 0.0) for name in STATES},
    "v": ("Real", "input", "continuous", 2.0),
    "T_delta": ("Real", "output", "discrete", None),
    **{name: ("Real", "output", "discrete", None) for name in GAINS},
    "in_schedule": ("Boolean", "output", "discrete", None),
    "T_max": ("Real", "parameter", "tunable", 1.5),
    "sample_period": ("Real", "parameter", "fixed", 0.01),
    "enabled": ("Boolean", "parameter", "tunable", True),
}


# --------------------------------------------------------------------------- this module's FMU


@pytest.fixture(scope="module")
def fmu_path(controller_fmu_path) -> Path:
    return controller_fmu_path


@pytest.fixture(scope="module")
def model_description(fmu_path):
    return read_model_description(str(fmu_path))


@pytest.fixture(scope="module")
def unzipdir(fmu_path, tmp_path_factory) -> Path:
    return Path(extract(str(fmu_path), unzipdir=str(tmp_path_factory.mktemp("LPVController"))))


@pytest.fixture(scope="module")
def shared_library(unzipdir, model_description) -> Path:
    return unzipdir / "binaries" / "linux64" / f"{model_description.coSimulation.modelIdentifier}.so"


@pytest.fixture(scope="module")
def scalar_variables(fmu_path) -> dict[str, etree._Element]:
    with zipfile.ZipFile(fmu_path) as archive:
        root = etree.fromstring(archive.read("modelDescription.xml"))
    return {sv.get("name"): sv for sv in root.iter("ScalarVariable")}


# --------------------------------------------------------------------------- the controller's own contract


def test_archive_layout(fmu_path, model_description):
    assert model_description.coSimulation.modelIdentifier == "LPVController"
    with zipfile.ZipFile(fmu_path) as archive:
        names = set(archive.namelist())
        documentation = archive.read("documentation/index.html").decode("utf-8")
    assert {"modelDescription.xml", "binaries/linux64/LPVController.so", "documentation/index.html"} <= names
    assert "<html" in documentation.lower()


@pytest.mark.parametrize("name", sorted(CONTRACT_VARIABLES))
def test_variable_matches_contract(scalar_variables, name):
    assert name in scalar_variables, f"no variable {name!r}; have {sorted(scalar_variables)}"
    sv = scalar_variables[name]
    kind, causality, variability, start = CONTRACT_VARIABLES[name]
    typed = sv.find(kind)
    assert typed is not None, f"{name} is not a {kind}"
    assert sv.get("causality") == causality
    assert sv.get("variability", "continuous") == variability
    if start is None:
        assert "start" not in typed.attrib, f"{name}: an output computed by the FMU has no start"
    elif kind == "Boolean":
        assert typed.get("start") == str(start).lower()
    else:
        assert float(typed.get("start")) == start


def test_units_of_the_reals_are_declared(model_description):
    declared = {u.name: {d.name for d in u.displayUnits} for u in model_description.unitDefinitions}
    for var in model_description.modelVariables:
        if var.type != "Real":
            assert var.unit is None, f"{var.name} is a {var.type} with a unit"
            continue
        assert var.unit in declared, f"{var.name}: unit {var.unit} is not in UnitDefinitions"
        assert var.displayUnit is None or var.displayUnit in declared[var.unit], var.name


def test_no_variables_beyond_contract(model_description):
    assert sorted(v.name for v in model_description.modelVariables) == sorted(CONTRACT_VARIABLES)


def test_outputs_and_their_dependencies(model_description):
    dependencies = {o.variable.name: sorted(d.name for d in o.dependencies) for o in model_description.outputs}
    assert set(dependencies) == {"T_delta", *GAINS, "in_schedule"}
    # direct feedthrough at sample instants: T_delta depends on every input
    assert dependencies["T_delta"] == sorted((*STATES, "v"))
    for name in (*GAINS, "in_schedule"):
        assert dependencies[name] == ["v"], name


def test_default_experiment_is_the_paper_run(model_description):
    experiment = model_description.defaultExperiment
    assert [float(experiment.startTime), float(experiment.stopTime), float(experiment.stepSize)] == [0.0, 15.0, 0.01]
