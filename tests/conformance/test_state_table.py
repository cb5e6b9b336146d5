"""The FMI 2.0 co-simulation state table, checked call by call through the C ABI.

For every reachable state of an instance of each FMU and every one of the 44
functions, the call is made with valid arguments. Where the standard allows it
the call succeeds (or, for what the FMU declares it does not support, is refused
with a reason); where it does not, it returns fmi2Error, logs a line naming the
function and the state, and the instance's serialized FMU state -- time, values
and state-machine state -- is byte for byte what it was.

The table below is written from the standard (FMI 2.0.4, section 4.2.4), not
from the Rust code. stepInProgress, stepFailed, stepCanceled and fatal cannot
be reached (synchronous steps, no discard, no panics), nor can `error` for
LPVController (no input makes its step fail) or, by the absurd step used here, for
SpeedLoop (at its start values the speed error is 0).
"""

from __future__ import annotations

from ctypes import POINTER, byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p

import pytest

from support.capi import DISCARD, ERROR, FMI2_FUNCTIONS, FMI2_MODEL_EXCHANGE, OK, fingerprint, raw
from support.units import FMU_NAMES

STATES = ["instantiated", "initializationMode", "stepComplete", "terminated", "error"]
SETTABLE = set(STATES)  # get/set/free FMU state, reset, setDebugLogging: all reachable states
READABLE = {"initializationMode", "stepComplete", "terminated", "error"}
WRITABLE = {"instantiated", "initializationMode", "stepComplete"}
STATUS_QUERY = {"stepComplete", "terminated"}

# function -> (states where the standard allows it, status when allowed)
ALLOWED = {
    "fmi2SetDebugLogging": (SETTABLE, OK),
    "fmi2SetupExperiment": ({"instantiated"}, OK),
    "fmi2EnterInitializationMode": ({"instantiated"}, OK),
    "fmi2ExitInitializationMode": ({"initializationMode"}, OK),
    "fmi2Terminate": ({"stepComplete"}, OK),
    "fmi2Reset": (SETTABLE, OK),
    "fmi2GetReal": (READABLE, OK),
    "fmi2GetInteger": (READABLE, OK),
    "fmi2GetBoolean": (READABLE, OK),
    "fmi2GetString": (READABLE, OK),
    "fmi2SetReal": (WRITABLE, OK),
    "fmi2SetInteger": (WRITABLE, OK),
    "fmi2SetBoolean": (WRITABLE, OK),
    "fmi2SetString": (WRITABLE, OK),
    "fmi2GetFMUstate": (SETTABLE, OK),
    "fmi2SetFMUstate": (SETTABLE, OK),
    "fmi2FreeFMUstate": (SETTABLE, OK),
    "fmi2SerializedFMUstateSize": (SETTABLE, OK),
    "fmi2SerializeFMUstate": (SETTABLE, OK),
    "fmi2DeSerializeFMUstate": (SETTABLE, OK),
    # Declared unsupported (providesDirectionalDerivative, canInterpolateInputs,
    # maxOutputDerivativeOrder = 0, no asynchronous step): refused even where allowed.
    "fmi2GetDirectionalDerivative": (READABLE, ERROR),
    "fmi2SetRealInputDerivatives": (WRITABLE, ERROR),
    "fmi2GetRealOutputDerivatives": ({"stepComplete", "terminated", "error"}, ERROR),
    "fmi2CancelStep": (set(), ERROR),
    "fmi2DoStep": ({"stepComplete"}, OK),
    # Synchronous steps: only the last successful time and "not terminated" are known.
    "fmi2GetStatus": (STATUS_QUERY, DISCARD),
    "fmi2GetRealStatus": (STATUS_QUERY, OK),
    "fmi2GetIntegerStatus": (STATUS_QUERY, DISCARD),
    "fmi2GetBooleanStatus": (STATUS_QUERY, OK),
    "fmi2GetStringStatus": (STATUS_QUERY, DISCARD),
}
MODEL_EXCHANGE = list(FMI2_MODEL_EXCHANGE)


def first_input(bike) -> int:
    return next(v.valueReference for v in bike.model_description.modelVariables if v.causality == "input")


def call(bike, name) -> int:
    """`name` with valid arguments for an instance (its first Real input as the variable)."""
    vr = (c_uint * 1)(first_input(bike))
    reals = (c_double * 1)(0.0)
    ints = (c_int * 1)(0)
    strings = (c_char_p * 1)(b"")
    state = c_void_p()
    size = c_size_t()
    buffer = (c_int * 1)()
    if name == "fmi2SetDebugLogging":
        return raw(bike, name, [c_int, c_size_t, c_void_p], 0, 0, None)
    if name == "fmi2SetupExperiment":
        return raw(bike, name, [c_int, c_double, c_double, c_int, c_double], 0, 0.0, 0.0, 0, 0.0)
    if name in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
                "fmi2Reset", "fmi2CancelStep", "fmi2EnterEventMode", "fmi2EnterContinuousTimeMode"):
        return raw(bike, name, [])
    if name in ("fmi2GetReal", "fmi2SetReal"):
        return raw(bike, name, [c_void_p, c_size_t, c_void_p], vr, 1, reals)
    if name in ("fmi2GetInteger", "fmi2SetInteger", "fmi2GetBoolean", "fmi2SetBoolean"):
        return raw(bike, name, [c_void_p, c_size_t, c_void_p], None, 0, ints)  # no such variables
    if name in ("fmi2GetString", "fmi2SetString"):
        return raw(bike, name, [c_void_p, c_size_t, c_void_p], None, 0, strings)
    if name == "fmi2GetFMUstate":
        status = raw(bike, name, [POINTER(c_void_p)], byref(state))
        bike.fmu.freeFMUstate(state) if status == OK else None
        return status
    if name in ("fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize",
                "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate"):
        saved = bike.fmu.getFMUstate()  # allowed in every reachable state
        try:
            if name == "fmi2SetFMUstate":
                return raw(bike, name, [c_void_p], saved)
            if name == "fmi2FreeFMUstate":
                handle = c_void_p(saved.value)
                status = raw(bike, name, [POINTER(c_void_p)], byref(handle))
                saved = None if status == OK else saved
                return status
            if name == "fmi2SerializedFMUstateSize":
                return raw(bike, name, [c_void_p, POINTER(c_size_t)], saved, byref(size))
            data = bike.fmu.serializeFMUstate(saved)
            if name == "fmi2SerializeFMUstate":
                out = (c_int * ((len(data) + 3) // 4))()
                return raw(bike, name, [c_void_p, c_void_p, c_size_t], saved, out, len(data))
            restored = c_void_p()
            status = raw(bike, name, [c_void_p, c_size_t, POINTER(c_void_p)], bytes(data), len(data), byref(restored))
            if status == OK:
                bike.fmu.freeFMUstate(restored)
            return status
        finally:
            if saved is not None:
                bike.fmu.freeFMUstate(saved)
    if name == "fmi2GetDirectionalDerivative":
        return raw(bike, name, [c_void_p, c_size_t, c_void_p, c_size_t, c_void_p, c_void_p],
                   vr, 1, vr, 1, reals, reals)
    if name in ("fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives"):
        return raw(bike, name, [c_void_p, c_size_t, c_void_p, c_void_p], vr, 1, ints, reals)
    if name == "fmi2DoStep":
        return raw(bike, name, [c_double, c_double, c_int], bike.time, 0.01, 1)
    if name == "fmi2GetStatus":
        return raw(bike, name, [c_int, c_void_p], 0, ints)  # fmi2DoStepStatus
    if name == "fmi2GetRealStatus":
        return raw(bike, name, [c_int, c_void_p], 2, reals)  # fmi2LastSuccessfulTime
    if name == "fmi2GetIntegerStatus":
        return raw(bike, name, [c_int, c_void_p], 1, ints)  # fmi2PendingStatus
    if name == "fmi2GetBooleanStatus":
        return raw(bike, name, [c_int, c_void_p], 3, ints)  # fmi2Terminated
    if name == "fmi2GetStringStatus":
        return raw(bike, name, [c_int, c_void_p], 1, strings)  # fmi2PendingStatus
    if name == "fmi2NewDiscreteStates":
        return raw(bike, name, [c_void_p], buffer)
    if name == "fmi2CompletedIntegratorStep":
        return raw(bike, name, [c_int, c_void_p, c_void_p], 1, ints, ints)
    if name == "fmi2SetTime":
        return raw(bike, name, [c_double], 0.0)
    if name in ("fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2GetEventIndicators",
                "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates"):
        return raw(bike, name, [c_void_p, c_size_t], reals, 1)
    raise AssertionError(f"no call written for {name}")


def bring_to(bike, state: str) -> None:
    if state == "instantiated":
        return
    bike.fmu.setupExperiment(startTime=0.0)
    bike.fmu.enterInitializationMode()
    if state == "initializationMode":
        return
    bike.fmu.exitInitializationMode()
    bike.initialized = True
    if state == "stepComplete":
        return
    if state == "terminated":
        bike.fmu.terminate()
        bike.initialized = False
        return
    # A finite but absurd step overflows A(v) h: the model's step fails -> error state.
    # (An absurd speed no longer gets that far: fmi2SetReal refuses it, v being ranged.)
    assert raw(bike, "fmi2DoStep", [c_double, c_double, c_int], 0.0, 1e300, 1) == ERROR
    bike.initialized = False


def test_the_table_covers_all_44_functions():
    # The four not in the table take no instance or always succeed; tested elsewhere.
    untabled = {"fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2Instantiate", "fmi2FreeInstance"}
    assert set(ALLOWED) | set(MODEL_EXCHANGE) | untabled == FMI2_FUNCTIONS
    assert len(FMI2_FUNCTIONS) == 44


# (FMU, state) pairs: LPVController's error state cannot be reached, so it has no row; nor
# SpeedLoop's by bring_to's absurd step: at its start values the speed error is 0, and so the
# integral's step e*h (its step fails only when that leaves the doubles; fmu/speedloop's
# Rust tests reach its error state through a refused parameter instead).
UNREACHABLE = {("LPVController", "error"), ("SpeedLoop", "error")}
CASES = [(fmu, state) for fmu in FMU_NAMES for state in STATES if (fmu, state) not in UNREACHABLE]


@pytest.mark.parametrize(("fmu", "state"), CASES, indirect=["fmu"])
@pytest.mark.parametrize("function", sorted(ALLOWED) + MODEL_EXCHANGE)
def test_state_table(new_instance, fmu, function, state):
    check_state_table(new_instance(fmu), function, state)


def check_state_table(bike, function, state):
    bring_to(bike, state)
    allowed, when_allowed = ALLOWED.get(function, (set(), ERROR))
    before = fingerprint(bike)
    logged = len(bike.log())
    status = call(bike, function)
    if state in allowed:
        assert status == when_allowed, f"{function} in {state}: status {status}, want {when_allowed}"
        if when_allowed != OK:
            messages = [r.message for r in bike.log()[logged:]]
            assert any(function in m for m in messages), messages
        return
    assert status == ERROR, f"{function} in {state} must be refused, got status {status}"
    messages = [r.message for r in bike.log()[logged:]]
    assert any(m.startswith(function) for m in messages), messages
    if function not in MODEL_EXCHANGE:
        assert any(f"state {state}" in m for m in messages), messages
    assert fingerprint(bike) == before, f"refused {function} changed the instance in {state}"
