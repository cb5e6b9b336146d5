"""Each FMU's modelDescription.xml against FMI 2.0: fmpy's validation, the standard's XSD,
fmutool -check, the co-simulation capabilities and the unit definitions.

Static checks; the variables each unit promises are checked against its own contract in
bicycle/test_bicycle_contract.py and controller/test_controller_contract.py.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import fmpy
from fmpy.validation import validate_fmu
from lxml import etree

FMI2_XSD = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
DEGREES_PER_RADIAN = 57.29577951308232  # 180/pi to double precision


def test_fmpy_validation_finds_no_problem(fmu):
    problems = validate_fmu(str(fmu.path))
    assert problems == [], "\n".join(problems)


def test_model_description_validates_against_fmi2_xsd(fmu):
    schema = etree.XMLSchema(etree.parse(str(FMI2_XSD)))
    document = fmu.description_xml()
    assert schema.validate(document), "\n".join(str(e) for e in schema.error_log)


def test_fmutool_check_reports_compliant(fmu):
    fmutool = Path(sys.executable).parent / "fmutool"
    result = subprocess.run(
        [str(fmutool), "-input", str(fmu.path), "-check"], capture_output=True, text=True, timeout=120
    )
    output = re.sub(r"\x1b\[[0-9;]*m", "", result.stdout + result.stderr)
    print(output)
    # fmutool exits 7 (CHECK_FAILED) when a checker logged an error; 0 means every check passed.
    assert result.returncode == 0, output
    assert "This FMU seems to be compliant with FMI-2.0" in output  # XSD check
    assert "No semantic error against the FMI-2 standard" in output  # causality/variability/initial/structure
    assert not [line for line in output.splitlines() if line.startswith(("ERROR", "CRITICAL"))], output


def test_co_simulation_capabilities(fmu):
    model_description = fmu.model_description
    cs = model_description.coSimulation
    assert model_description.fmiVersion == "2.0"
    # BicycleLPV, BicycleWhipple and SpeedLoop offer Model Exchange in the same file;
    # LPVController is sampled, so co-simulation only.
    me = model_description.modelExchange
    if fmu.name == "BicycleLPV":
        assert me is not None and me.modelIdentifier == cs.modelIdentifier
        assert me.canGetAndSetFMUstate and me.canSerializeFMUstate and me.canNotUseMemoryManagementFunctions
        assert [u.variable.name for u in model_description.derivatives] == [
            "der(phi)", "der(delta)", "der(phi_dot)", "der(delta_dot)"]
        assert [u.variable.derivative.name for u in model_description.derivatives] == [
            "phi", "delta", "phi_dot", "delta_dot"]
        assert model_description.numberOfEventIndicators == 0
    elif fmu.name == "BicycleWhipple":
        # The nonlinear plant: ten continuous states, and the fall (roll or steer) as state events.
        assert me is not None and me.modelIdentifier == cs.modelIdentifier
        assert me.canGetAndSetFMUstate and me.canSerializeFMUstate and me.canNotUseMemoryManagementFunctions
        states = ["x", "y", "psi", "phi", "delta", "theta_R", "theta_F", "phi_dot", "delta_dot", "theta_R_dot"]
        assert [u.variable.derivative.name for u in model_description.derivatives] == states
        assert [u.variable.name for u in model_description.derivatives] == [f"der({s})" for s in states]
        assert model_description.numberOfEventIndicators == 2
    elif fmu.name == "SpeedLoop":
        # One continuous state, the integral of the speed error, der = v_ref - v; no events.
        assert me is not None and me.modelIdentifier == cs.modelIdentifier
        assert me.canGetAndSetFMUstate and me.canSerializeFMUstate and me.canNotUseMemoryManagementFunctions
        assert [u.variable.name for u in model_description.derivatives] == ["der(error_integral)"]
        assert [u.variable.derivative.name for u in model_description.derivatives] == ["error_integral"]
        assert model_description.numberOfEventIndicators == 0
    else:
        assert me is None
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate
    assert cs.canSerializeFMUstate
    assert cs.canNotUseMemoryManagementFunctions
    assert not cs.canBeInstantiatedOnlyOncePerProcess


def test_units_and_display_units_are_declared(fmu):
    """Every Real's unit and display unit is declared (a degree display unit with the exact factor);
    a variable of another type has no unit."""
    model_description = fmu.model_description
    declared = {u.name: {d.name: d for d in u.displayUnits} for u in model_description.unitDefinitions}
    for var in model_description.modelVariables:
        if var.type != "Real":
            assert var.unit is None, f"{var.name} is a {var.type} with a unit"
            continue
        assert var.unit in declared, f"{var.name}: unit {var.unit} is not in UnitDefinitions"
        if var.displayUnit is not None:
            display = declared[var.unit].get(var.displayUnit)
            assert display is not None, f"{var.name}: displayUnit {var.displayUnit} is not declared under {var.unit}"
            if display.name.startswith("deg"):
                # A degree display unit off by more than rounding of 180/pi is a typo.
                assert abs(display.factor - DEGREES_PER_RADIAN) < 1e-12
                assert display.offset == 0.0
