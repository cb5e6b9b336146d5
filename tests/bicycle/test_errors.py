"""Refused calls: fmi2Error (fmpy raises FMICallException), a log line, and nothing changed.

Each test checks, in order: the call is refused; the FMU logged, through our
logger, a message naming the function and the offending value or state; the
process is alive (we are still running); and the instance still steps and
gives exactly what an undisturbed run gives (bit for bit: "unchanged").
"""

from __future__ import annotations

import math
from ctypes import byref, c_double, c_int, c_size_t, c_void_p

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CoSimulation, fmi2False

from riderless.fmu_log import FmuLog
from support.driver import refused_instantiation, run_fresh, unique_instance_name
from support.reference import constant_segments

FMI2_ERROR = 3
START = dict(phi=math.radians(1.0), v=3.0)
SEGMENTS = constant_segments(20, 0.01, 3.0, T_delta=0.05)


def spellings(x: float) -> set[str]:
    """How a number may be printed (Rust `{}`/`{:?}`, C `%g`, Python repr)."""
    forms = {repr(x), f"{x:g}", f"{x}"}
    if math.isfinite(x) and x == int(x):
        forms.add(str(int(x)))
    if math.isnan(x):
        forms |= {"nan", "NaN"}
    if math.isinf(x):
        forms |= {"inf" if x > 0 else "-inf", "infinity" if x > 0 else "-infinity"}
    return forms


def mentions(message: str, *fragments) -> bool:
    """True when every fragment (a string, or a number in any usual spelling) occurs in the message."""
    text = message.lower()
    for fragment in fragments:
        options = spellings(fragment) if isinstance(fragment, float) else {fragment}
        if not any(option.lower() in text for option in options):
            return False
    return True


def assert_logged(records, *fragments):
    errors = [r for r in records if r.status >= FMI2_ERROR]
    assert any(mentions(r.message, *fragments) for r in errors), (
        f"no error-status log message mentions {fragments}; got {[(r.status, r.message) for r in records]}"
    )


def assert_refused(call, function: str):
    with pytest.raises(FMICallException) as refused:
        call()
    assert refused.value.function == function
    assert refused.value.status == FMI2_ERROR


def assert_steps_like_undisturbed_run(bike, unzipdir, model_description, done: int):
    """The instance, `done` steps into SEGMENTS, finishes them exactly like a fresh run."""
    expected = run_fresh(unzipdir, model_description, SEGMENTS, **START)
    assert np.array_equal(bike.state(), expected[done])
    assert np.array_equal(bike.run(SEGMENTS[done:]), expected[done:])


# --------------------------------------------------------------------------- fmi2Instantiate


def new_records(since: int):
    return FmuLog.records[since:]


def test_wrong_guid_is_refused(unzipdir, model_description):
    wrong_guid = "{00000000-0000-0000-0000-000000000000}"
    assert wrong_guid != model_description.guid
    records = refused_instantiation(
        FMU2Slave, unzipdir, model_description, wrong_guid, unique_instance_name("wrong-guid")
    )
    assert_logged(records, "fmi2Instantiate", wrong_guid)


@pytest.mark.parametrize("instance_name", [None, ""], ids=["NULL", "empty"])
def test_missing_instance_name_is_refused(unzipdir, model_description, instance_name):
    slave = FMU2Slave(
        guid=model_description.guid,
        unzipDirectory=str(unzipdir),
        modelIdentifier=model_description.coSimulation.modelIdentifier,
        instanceName="unused",
    )
    since = len(FmuLog.records)
    try:
        component = slave.fmi2Instantiate(
            None if instance_name is None else instance_name.encode(),
            fmi2CoSimulation,
            model_description.guid.encode(),
            (unzipdir / "resources").as_uri().encode(),
            byref(FmuLog.callbacks),
            fmi2False,
            fmi2False,
        )
    finally:
        slave.freeLibrary()
    assert component is None
    assert_logged(new_records(since), "fmi2Instantiate")


# Model Exchange functions refuse to work on a co-simulation instance (the same FMU
# instantiated for fmi2ModelExchange runs them: test_model_exchange.py).
MODEL_EXCHANGE_CALLS = {
    "fmi2SetTime": ([c_double], [0.0]),
    "fmi2EnterEventMode": ([], []),
    "fmi2EnterContinuousTimeMode": ([], []),
    "fmi2GetDerivatives": ([c_void_p, c_size_t], [(c_double * 4)(), 4]),
    "fmi2GetContinuousStates": ([c_void_p, c_size_t], [(c_double * 4)(), 4]),
    "fmi2SetContinuousStates": ([c_void_p, c_size_t], [(c_double * 4)(), 4]),
}


@pytest.mark.parametrize("function", sorted(MODEL_EXCHANGE_CALLS))
def test_model_exchange_functions_return_error(new_bicycle, unzipdir, model_description, function):
    bike = new_bicycle().initialize(**START)
    argtypes, args = MODEL_EXCHANGE_CALLS[function]
    c_function = getattr(bike.fmu.dll, function)
    c_function.argtypes = [c_void_p, *argtypes]
    c_function.restype = c_int
    assert c_function(bike.fmu.component, *args) == FMI2_ERROR
    assert_steps_like_undisturbed_run(bike, unzipdir, model_description, done=0)


# --------------------------------------------------------------------------- out of sequence


def test_do_step_before_initialization_is_refused(new_bicycle, unzipdir, model_description):
    bike = new_bicycle()
    assert_refused(lambda: bike.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01), "fmi2DoStep")
    assert_logged(bike.log(), "fmi2DoStep", "instantiated")
    # The state machine still allows initialization, and then stepping.
    bike.initialize(**START)
    assert_steps_like_undisturbed_run(bike, unzipdir, model_description, done=0)


def test_setting_an_output_after_initialization_is_refused(new_bicycle, unzipdir, model_description):
    bike = new_bicycle().initialize(**START)
    bike.run(SEGMENTS[:5])
    assert_refused(lambda: bike.set(phi=0.5), "fmi2SetReal")
    assert_logged(bike.log(), "fmi2SetReal", "phi")
    assert_steps_like_undisturbed_run(bike, unzipdir, model_description, done=5)


def test_do_step_after_terminate_is_refused(new_bicycle):
    bike = new_bicycle().initialize(**START)
    bike.run(SEGMENTS[:3])
    bike.fmu.terminate()
    bike.initialized = False  # terminated: nothing left to terminate at teardown
    assert_refused(lambda: bike.step(0.01), "fmi2DoStep")
    assert_logged(bike.log(), "fmi2DoStep", "terminated")


# --------------------------------------------------------------------------- bad values


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("name", ["T_delta", "T_phi", "v"])
def test_non_finite_input_is_refused(new_bicycle, unzipdir, model_description, name, value):
    bike = new_bicycle().initialize(**START)
    bike.run(SEGMENTS[:5])
    assert_refused(lambda: bike.set(**{name: value}), "fmi2SetReal")
    assert_logged(bike.log(), "fmi2SetReal", value)
    assert_steps_like_undisturbed_run(bike, unzipdir, model_description, done=5)


def test_refused_set_real_changes_none_of_its_values(new_bicycle):
    # One call, a good value first and a NaN second: neither is applied.
    bike = new_bicycle().initialize(**START)
    assert_refused(lambda: bike.set(v=4.0, T_delta=math.nan), "fmi2SetReal")
    assert bike.inputs() == {"T_delta": 0.0, "T_phi": 0.0, "v": START["v"]}


@pytest.mark.parametrize("h", [0.0, -0.01, math.nan], ids=["zero", "negative", "nan"])
def test_non_positive_step_size_is_refused(new_bicycle, unzipdir, model_description, h):
    bike = new_bicycle().initialize(**START)
    bike.run(SEGMENTS[:5])
    assert_refused(lambda: bike.fmu.doStep(currentCommunicationPoint=bike.time, communicationStepSize=h), "fmi2DoStep")
    assert_logged(bike.log(), "fmi2DoStep", h)
    assert_steps_like_undisturbed_run(bike, unzipdir, model_description, done=5)


def test_wrong_communication_point_is_refused(new_bicycle, unzipdir, model_description):
    bike = new_bicycle().initialize(**START)
    bike.run(SEGMENTS[:2])
    assert bike.time == 0.02  # 0.01 + 0.01 is exact in binary
    assert_refused(lambda: bike.fmu.doStep(currentCommunicationPoint=0.5, communicationStepSize=0.01), "fmi2DoStep")
    # "currentCommunicationPoint is 0.5 but the instance is at 0.02": both numbers.
    assert_logged(bike.log(), "fmi2DoStep", 0.5, 0.02)
    assert_steps_like_undisturbed_run(bike, unzipdir, model_description, done=2)


def test_unknown_value_reference_is_refused(new_bicycle, unzipdir, model_description, value_refs):
    bike = new_bicycle().initialize(**START)
    unknown = max(value_refs.values()) + 1000
    assert_refused(lambda: bike.fmu.getReal([unknown]), "fmi2GetReal")
    assert_logged(bike.log(), "fmi2GetReal", str(unknown))
    assert_steps_like_undisturbed_run(bike, unzipdir, model_description, done=0)
