"""BicycleLPV's interface contract (the README's variable table): variables, experiment, outputs.

The FMI 2.0 rules both FMUs obey (validation, XSD, archive, library, capabilities,
units) are in tests/conformance.
"""

from __future__ import annotations

import pytest

ANY = object()  # the contract leaves this attribute free
# name -> (causality, variability, initial, start, unit, displayUnit), from the interface contract;
# start None: the variable has none (initial="calculated").
CONTRACT_VARIABLES = {
    "T_delta": ("input", "continuous", None, 0.0, "N.m", ANY),
    "T_phi": ("input", "continuous", None, 0.0, "N.m", ANY),
    "v": ("input", "continuous", None, 2.0, "m/s", ANY),
    "phi": ("output", "continuous", "calculated", None, "rad", "deg"),
    "delta": ("output", "continuous", "calculated", None, "rad", "deg"),
    "phi_dot": ("output", "continuous", "calculated", None, "rad/s", "deg/s"),
    "delta_dot": ("output", "continuous", "calculated", None, "rad/s", "deg/s"),
    "phi_0": ("parameter", "fixed", "exact", 0.0, "rad", "deg"),
    "delta_0": ("parameter", "fixed", "exact", 0.0, "rad", "deg"),
    "phi_dot_0": ("parameter", "fixed", "exact", 0.0, "rad/s", "deg/s"),
    "delta_dot_0": ("parameter", "fixed", "exact", 0.0, "rad/s", "deg/s"),
    # Model Exchange: the state derivatives.
    "der(phi)": ("local", "continuous", "calculated", None, "rad/s", ANY),
    "der(delta)": ("local", "continuous", "calculated", None, "rad/s", ANY),
    "der(phi_dot)": ("local", "continuous", "calculated", None, "rad/s2", ANY),
    "der(delta_dot)": ("local", "continuous", "calculated", None, "rad/s2", ANY),
}
# The bicycle's canonical matrices (start values: the packaged bicycle's, checked in
# test_bicycle_parameters.py).
_MATRIX_UNITS = {"M": "kg.m2", "C1": "kg.m", "K0": "kg.m", "K2": "kg"}
CONTRACT_VARIABLES |= {
    f"{m}_{i}{j}": ("parameter", "fixed", "exact", ANY, unit, ANY)
    for m, unit in _MATRIX_UNITS.items()
    for i in (1, 2)
    for j in (1, 2)
}
CONTRACT_VARIABLES["g"] = ("parameter", "fixed", "exact", 9.81, "m/s2", ANY)


@pytest.fixture(scope="module")
def scalar_variables(bicycle_fmu) -> dict[str, tuple[dict, dict]]:
    """name -> (ScalarVariable attributes, Real attributes), as written in the XML (no defaults filled in)."""
    return {
        sv.get("name"): (dict(sv.attrib), dict(sv.find("Real").attrib) if sv.find("Real") is not None else {})
        for sv in bicycle_fmu.description_xml().iter("ScalarVariable")
    }


@pytest.mark.parametrize("name", sorted(CONTRACT_VARIABLES))
def test_variable_matches_contract(scalar_variables, name):
    assert name in scalar_variables, f"no variable {name!r}; have {sorted(scalar_variables)}"
    attributes, real = scalar_variables[name]
    causality, variability, initial, start, unit, display_unit = CONTRACT_VARIABLES[name]
    assert real, f"{name} is not a Real"
    assert attributes.get("causality") == causality
    assert attributes.get("variability", "continuous") == variability
    assert attributes.get("initial") == initial  # inputs must have no initial attribute at all
    if start is None:
        assert "start" not in real
    else:
        assert "start" in real and (start is ANY or float(real["start"]) == start)
    assert real.get("unit") == unit
    if display_unit is not ANY:
        assert real.get("displayUnit") == display_unit


def test_no_variables_beyond_contract(model_description):
    assert sorted(v.name for v in model_description.modelVariables) == sorted(CONTRACT_VARIABLES)


def test_default_experiment_and_log_categories(model_description):
    experiment = model_description.defaultExperiment
    # fmpy keeps the attributes as the XML strings.
    assert [float(experiment.startTime), float(experiment.stopTime), float(experiment.stepSize)] == [0.0, 5.0, 0.01]
    categories = {c.name for c in model_description.logCategories}
    assert categories == {"logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal", "logEvents", "logCalls"}


def test_outputs_are_listed_in_model_structure(model_description):
    outputs = {o.variable.name for o in model_description.outputs}
    assert outputs == {"phi", "delta", "phi_dot", "delta_dot"}
    # initial="calculated" outputs are InitialUnknowns (FMI 2.0 section 2.2.8), with their
    # dependencies omitted: "depends on all knowns", true of phi on phi_0 and the rest.
    unknowns = model_description.initialUnknowns
    assert [u.variable.name for u in unknowns][:4] == ["phi", "delta", "phi_dot", "delta_dot"]
    assert all(u.dependencies is None for u in unknowns[:4])


def test_no_output_depends_directly_on_an_input(bicycle_fmu):
    # The README: dependencies="". A missing attribute would mean "depends on everything" (FMI 2.0 2.2.8).
    unknowns = bicycle_fmu.description_xml().findall("ModelStructure/Outputs/Unknown")
    assert len(unknowns) == 4
    assert [u.get("dependencies") for u in unknowns] == [""] * 4
