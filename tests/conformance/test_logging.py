"""What each FMU says through the logger: quiet by default, debug categories on and off,
only declared categories used, and messages passed as data, never as a printf format.

Every FMU is driven alike: phi(0) = 1 deg before initialization where it has a roll
angle (BicycleLPV's initial roll, LPVController's roll input; SpeedLoop has none),
then communication steps of 0.01 s with every Real input set before each (v = 3 m/s,
the others 0) and every Real output read after it.
"""

from __future__ import annotations

import math
from ctypes import byref, c_char_p, c_int, c_size_t, c_void_p

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from support.capi import DISCARD, ERROR, OK, raw, refused_without_change
from support.driver import refused_instantiation, unique_instance_name

STEPS, H = 3, 0.01


def start(fmu) -> dict[str, float]:
    """phi(0) = 1 deg, for the FMUs with a roll angle (an input or a state's parameter)."""
    names = {v.name for v in fmu.model_description.modelVariables}
    return {"phi": math.radians(1.0)} if names & {"phi", "phi_0"} else {}


def exercise(unit, fmu, steps: int = STEPS) -> None:
    """`steps` steps of H: every Real input set before each (v = 3 m/s, the rest 0), every Real output read after."""
    inputs = {v.name: 3.0 if v.name == "v" else 0.0 for v in fmu.reals("input")}
    outputs = [v.name for v in fmu.reals("output")]
    for _ in range(steps):
        unit.set(**inputs)
        unit.step(H)
        unit.get(*outputs)


def test_quiet_by_default(new_instance, fmu):
    # loggingOn = false: a run without errors logs nothing.
    unit = new_instance(fmu).initialize(**start(fmu))
    exercise(unit, fmu)
    assert unit.log() == []


def test_debug_logging_reports_steps_under_log_calls(new_instance, fmu):
    unit = new_instance(fmu, logging_on=True)
    unit.fmu.setDebugLogging(True, ["logCalls"])
    unit.initialize(**start(fmu))
    exercise(unit, fmu)
    calls = [r for r in unit.log() if r.category == "logCalls"]
    assert sum("fmi2DoStep" in r.message for r in calls) == STEPS, calls
    assert all(r.status == OK for r in calls)


def test_every_category_used_is_declared(new_instance, fmu):
    declared = {c.name for c in fmu.model_description.logCategories}
    unit = new_instance(fmu, logging_on=True)
    unit.fmu.setDebugLogging(True, sorted(declared))
    unit.initialize(**start(fmu))
    exercise(unit, fmu)
    output = fmu.reals("output")[0].name  # BicycleLPV: phi; LPVController, SpeedLoop: their torque
    for bad_call in (lambda: unit.set(v=math.nan), lambda: unit.step(-1.0), lambda: unit.set(**{output: 1.0})):
        with pytest.raises(FMICallException):
            bad_call()
    used = {r.category for r in unit.log()}
    assert used, "nothing was logged"
    assert used <= declared, f"undeclared categories: {used - declared}"
    assert {r.category for r in unit.log() if r.status == ERROR} == {"logStatusError"}


def set_debug_logging(unit, on: bool, *categories: str) -> int:
    names = (c_char_p * max(1, len(categories)))(*[c.encode() for c in categories])
    return raw(unit, "fmi2SetDebugLogging", [c_int, c_size_t, c_void_p], int(on), len(categories), names)


def test_debug_categories_switch_on_and_off_and_only_declared_ones_are_used(new_instance, fmu):
    unit = new_instance(fmu).initialize()
    declared = {getattr(c, "name", c) for c in unit.model_description.logCategories}
    assert "logCalls" in declared
    unit.step(0.01)
    unit.step(0.01)
    assert not [r for r in unit.log() if r.category == "logCalls"], "debug categories start off"
    assert set_debug_logging(unit, True, "logCalls") == 0
    unit.step(0.01)
    unit.step(0.01)
    calls = [r for r in unit.log() if r.category == "logCalls"]
    assert [r.message for r in calls] == ["fmi2DoStep(t=0.02, h=0.01)", "fmi2DoStep(t=0.03, h=0.01)"]
    assert set_debug_logging(unit, False, "logCalls") == 0
    unit.step(0.01)
    assert len([r for r in unit.log() if r.category == "logCalls"]) == 2
    refused_without_change(unit, lambda: set_debug_logging(unit, True, "logAll"), "unknown log category 'logAll'")
    assert {r.category for r in unit.log()} <= declared


def test_percent_signs_in_a_message_are_not_a_format(fmu):
    # The wrong GUID is echoed in the message. Passed as a printf format, "%%" would print "%"
    # and "%d" a number; the FMU must pass its message as the argument of "%s".
    # ("%s" or "%n" here could crash the process if the FMU got it wrong: not tried.)
    percent_guid = "{100%%-%d-sure}"
    records = refused_instantiation(
        FMU2Slave, fmu.unzipdir, fmu.model_description, percent_guid, unique_instance_name("percent-%%-%d")
    )
    messages = [r.message for r in records]
    assert any(percent_guid in m for m in messages), messages


def test_a_discarded_status_query_logs_under_log_status_discard(new_instance, fmu):
    # fmi2GetStatus(fmi2DoStepStatus) is not available (steps are synchronous): the call
    # returns fmi2Discard, and the one line it logs carries that status and category.
    unit = new_instance(fmu).initialize(**start(fmu))
    unit.step(H)
    before = len(unit.log())
    status = c_int(OK)
    assert raw(unit, "fmi2GetStatus", [c_int, c_void_p], 0, byref(status)) == DISCARD
    [record] = unit.log()[before:]
    assert (record.status, record.category) == (DISCARD, "logStatusDiscard"), record
    assert "fmi2GetStatus" in record.message
