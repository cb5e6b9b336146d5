"""BicycleWhipple in libcosim (libcosimpy) and ecos (ecospy), against the same run in fmpy.

All three load the same binary and ask for the same 10 ms steps with the same inputs, so the
states should agree to rounding. Tolerance 1e-12 (rad, rad/s, m/s, m): libcosim counts time
in integer nanoseconds and fmpy's driver accumulates t += h, so the FMU is handed step ends a few
ulps apart; its integrator then ends a step a few ulps earlier or later, which moves states of
size ~1 (x reaches ~11 m) by ~1e-15 per step. The run is 2.5 s of steer, roll and drive torques
that change during it, from 1 deg of roll at 4.5 m/s (the benchmark is self-stable there).

The fall, as libcosim meets it: BicycleWhipple ends the step at the fall with fmi2Discard and
fmi2Terminated; libcosim must stop there, in its error state, not step on or hang (fmpy's
simulate_fmu ending at the fall is tests/whipple/test_dynamics.py's).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from support.driver import Instance

H = 0.01
STEPS = 250
START = {"phi_0": math.radians(1.0), "v_0": 4.5}
OBSERVED = ("phi", "delta", "phi_dot", "delta_dot", "v", "x", "y", "psi")
INPUTS = ("T_delta", "T_phi", "T_drive")
IMPORTER_TOLERANCE = 1e-12


def inputs(k: int) -> tuple[float, float, float]:
    """Every input changes during the run: a slap, then a steer torque, a push and a brake."""
    return (0.2 if k >= 150 else 0.0, 5.0 if k < 20 else 0.0, 4.0 if k < 120 else -3.0)


@pytest.fixture(scope="module")
def fmpy_states(whipple_fmu) -> np.ndarray:
    unit = Instance(whipple_fmu.unzipdir, whipple_fmu.model_description, "whipple-fmpy")
    try:
        unit.initialize(**START)
        states = []
        for k in range(STEPS):
            unit.set(**dict(zip(INPUTS, inputs(k), strict=True)))
            unit.step(H)
            states.append(unit.get(*OBSERVED))
        return np.array(states)
    finally:
        unit.close()


def libcosim_execution(path, start: dict[str, float]):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(step_size=round(H * 1e9))  # integer ns
    index = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(path), instance_name="whipple"))
    assert index >= 0, "libcosim refused BicycleWhipple.fmu"
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    override = CosimManipulator.create_override()
    assert execution.add_manipulator(manipulator=override)
    vr = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    for name, value in start.items():
        assert execution.real_initial_value(index, vr[name], value)
    return execution, index, observer, override, vr


def test_libcosim_agrees_with_fmpy(whipple_fmu, fmpy_states):
    from libcosimpy.CosimEnums import CosimExecutionState

    execution, index, observer, override, vr = libcosim_execution(whipple_fmu.path, START)
    states = []
    for k in range(STEPS):
        assert override.slave_real_values(index, [vr[n] for n in INPUTS], list(inputs(k)))
        assert execution.step(), f"libcosim step {k} failed: {execution.status()}"
        states.append(observer.last_real_values(index, [vr[n] for n in OBSERVED]))
    status = execution.status()
    assert status.error_code == 0 and status.state == CosimExecutionState.STOPPED.value, status
    difference = float(np.max(np.abs(np.array(states) - fmpy_states)))
    print(f"libcosim: max |libcosim - fmpy| = {difference:.3e} over {STEPS} steps")
    assert difference <= IMPORTER_TOLERANCE


def test_ecos_agrees_with_fmpy(whipple_fmu, fmpy_states):
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

    EcosLib.set_log_level("warn")
    structure = EcosSimulationStructure()
    structure.add_model("whipple", str(whipple_fmu.path))  # raises on failure
    structure.add_parameter_set("initial", {f"whipple::{n}": x for n, x in START.items()})
    states = []
    with EcosSimulation(structure=structure, step_size=H) as sim:
        assert sim.init(parameter_set="initial"), EcosLib.get_last_error()
        for k in range(STEPS):
            for name, value in zip(INPUTS, inputs(k), strict=True):
                sim.set_real(f"whipple::{name}", value)
            sim.step()
            states.append([sim.get_real(f"whipple::{name}") for name in OBSERVED])
        sim.terminate()
    difference = float(np.max(np.abs(np.array(states) - fmpy_states)))
    print(f"ecos: max |ecos - fmpy| = {difference:.3e} over {STEPS} steps")
    assert difference <= IMPORTER_TOLERANCE


def test_the_run_is_not_trivial(fmpy_states):
    """Guards the comparisons: every observed variable moved far beyond the tolerance."""
    moved = np.ptp(fmpy_states, axis=0)
    print(dict(zip(OBSERVED, np.round(moved, 4), strict=True)))
    assert np.all(moved > 1e-3), dict(zip(OBSERVED, moved, strict=True))


def fmpy_fall_time(whipple_fmu, start: dict[str, float]) -> float:
    """Where fmpy's FMU2Slave sees the step end: fmi2Discard, then fmi2LastSuccessfulTime."""
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2Discard, fmi2LastSuccessfulTime, fmi2Terminated

    unit = Instance(whipple_fmu.unzipdir, whipple_fmu.model_description, "whipple-fall")
    try:
        unit.initialize(**start)
        for _ in range(1000):
            try:
                unit.step(H)
            except FMICallException as error:
                assert error.status == fmi2Discard and unit.fmu.getBooleanStatus(fmi2Terminated)
                return unit.fmu.getRealStatus(fmi2LastSuccessfulTime)
        raise AssertionError("the uncontrolled bicycle did not fall in 10 s")
    finally:
        unit.close()


def test_libcosim_stops_at_the_fall(whipple_fmu):
    """At 2 m/s from 10 deg the uncontrolled benchmark falls in under a second: libcosim's
    step across the fall fails (the FMU ended it with fmi2Discard, terminated) and the
    execution goes to its error state there, neither stepping on nor hanging."""
    from libcosimpy.CosimEnums import CosimExecutionState

    start = {"phi_0": math.radians(10.0), "v_0": 2.0}
    fall = fmpy_fall_time(whipple_fmu, start)
    execution, index, observer, _, vr = libcosim_execution(whipple_fmu.path, start)
    steps = 0
    while steps < 1000 and execution.step():
        steps += 1
    status = execution.status()
    phi = observer.last_real_values(index, [vr["phi"]])[0]
    print(f"fmpy: the fall at t = {fall:.6f} s; libcosim: {steps} steps, then {status.state}, "
          f"phi {math.degrees(phi):.2f} deg at {status.current_time} ns")
    assert status.state == CosimExecutionState.ERROR.value
    assert steps == math.floor(fall / H), "libcosim's last successful step is not the one before the fall"
