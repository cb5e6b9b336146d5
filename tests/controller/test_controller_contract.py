"""LPVController's interface contract (the README's variable table): variables, outputs and their
dependencies (direct feedthrough at sample instants), the default experiment.

The FMI 2.0 rules both FMUs obey (validation, XSD, archive, library, capabilities,
units) are in tests/conformance.
"""

from __future__ import annotations

import hashlib
import zipfile

import pytest
from lxml import etree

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


@pytest.fixture(scope="module")
def scalar_variables(controller_fmu) -> dict[str, etree._Element]:
    return {sv.get("name"): sv for sv in controller_fmu.description_xml().iter("ScalarVariable")}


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


def test_no_variables_beyond_contract(controller_fmu):
    assert sorted(v.name for v in controller_fmu.model_description.modelVariables) == sorted(CONTRACT_VARIABLES)


def test_outputs_and_their_dependencies(controller_fmu):
    outputs = controller_fmu.model_description.outputs
    dependencies = {o.variable.name: sorted(d.name for d in o.dependencies) for o in outputs}
    assert set(dependencies) == {"T_delta", *GAINS, "in_schedule"}
    # direct feedthrough at sample instants: T_delta depends on every input
    assert dependencies["T_delta"] == sorted((*STATES, "v"))
    for name in (*GAINS, "in_schedule"):
        assert dependencies[name] == ["v"], name


def test_default_experiment_is_the_paper_run(controller_fmu):
    experiment = controller_fmu.model_description.defaultExperiment
    assert [float(experiment.startTime), float(experiment.stopTime), float(experiment.stepSize)] == [0.0, 15.0, 0.01]


def test_description_and_documentation_name_the_embedded_schedule(controller_fmu, schedule_json):
    # The schedule's SHA-256 is in the description (so the content-derived GUID changes with it)
    # and in documentation/index.html; dist/schedule.json is the file the binary embeds.
    sha256 = hashlib.sha256(schedule_json.read_bytes()).hexdigest()
    assert f"sha256 {sha256}" in controller_fmu.model_description.description
    with zipfile.ZipFile(controller_fmu.path) as archive:
        assert sha256 in archive.read("documentation/index.html").decode("utf-8")


def test_description_and_documentation_name_the_certified_uncertainty_set(controller_fmu, schedule_json):
    """What most distinguishes a robust design, the model-error box it is certified for and what
    holds at its vertices, is stated where a user looks, as the schedule records it."""
    import json

    settings = json.loads(schedule_json.read_text())["settings"]
    uncertainty = settings.get("uncertainty", {})
    bounds = [uncertainty.get(g, 0.0) for g in ("gravity", "speed_squared", "speed", "input")]
    with zipfile.ZipFile(controller_fmu.path) as archive:
        page = archive.read("documentation/index.html").decode("utf-8")
    for text in (controller_fmu.model_description.description, page):
        if not any(bounds):
            assert "no model error certified" in text
            continue
        assert all(b == bounds[0] for b in bounds), "the default design's box is uniform"
        assert f"certified for +-{bounds[0] * 100:g} % on each of gravity, speed_squared, speed, input" in text
        assert f"decay rate >= {uncertainty.get('decay_rate', settings['decay_rate']):g} 1/s at the vertices" in text
        region = "at every vertex too" if uncertainty.get("region", True) else "on the nominal model only"
        assert f"the pole region (10)-(11) {region}" in text
