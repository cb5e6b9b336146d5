"""The same FMU, the same inputs and steps, run by libcosim (libcosimpy) and ecos (ecospy).

Tolerance 1e-12 against the fmpy run: all three load the same binary and ask
for the same steps with the same inputs, so the results should be identical;
1e-12 leaves room only for an importer that represents time differently
(libcosim counts integer nanoseconds) and so hands the FMU a step size a few
ulps away from fmpy's, which moves states of size ~1 by ~1e-16 per step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from riderless.plant import STATE_NAMES
from support.reference import Segment

H = 0.01
START_PHI = math.radians(1.0)
# Every input changes during the run; v changes at every step (the FMU re-discretizes each time).
SEGMENTS = [
    Segment(h=H, v=2.5 + 0.01 * k, T_phi=0.2 if k < 100 else 0.0, T_delta=0.03 if k >= 150 else 0.0) for k in range(250)
]
IMPORTER_TOLERANCE = 1e-12
INPUTS = ("v", "T_phi", "T_delta")


@pytest.fixture(scope="module")
def fmpy_states(unzipdir, model_description):
    from support.driver import run_fresh

    return run_fresh(unzipdir, model_description, SEGMENTS, phi=START_PHI)[1:]


def run_libcosim(fmu_path, vr) -> np.ndarray:
    from libcosimpy.CosimEnums import CosimExecutionState
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    # libcosim's clock is integer nanoseconds.
    execution = CosimExecution.from_step_size(step_size=round(H * 1e9))
    slave = CosimLocalSlave(fmu_path=str(fmu_path), instance_name="bicycle")
    index = execution.add_local_slave(local_slave=slave)
    assert index >= 0, "libcosim refused the FMU"
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    override = CosimManipulator.create_override()
    assert execution.add_manipulator(manipulator=override)
    assert execution.real_initial_value(index, vr["phi_0"], START_PHI)  # the initial state is a parameter

    states = []
    for seg in SEGMENTS:
        # The override manipulator sets the inputs before the next doStep.
        assert override.slave_real_values(index, [vr[n] for n in INPUTS], [getattr(seg, n) for n in INPUTS])
        assert execution.step(), f"libcosim step failed: {execution.status()}"
        states.append(observer.last_real_values(index, [vr[n] for n in STATE_NAMES]))
    status = execution.status()
    assert status.error_code == 0 and status.state == CosimExecutionState.STOPPED.value, status
    assert status.current_time == len(SEGMENTS) * round(H * 1e9)
    return np.array(states)


def run_ecos(fmu_path) -> np.ndarray:
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

    EcosLib.set_log_level("warn")
    structure = EcosSimulationStructure()
    structure.add_model("bicycle", str(fmu_path))  # raises on failure
    structure.add_parameter_set("initial", {"bicycle::phi_0": START_PHI})

    states = []
    with EcosSimulation(structure=structure, step_size=H) as sim:
        assert sim.init(parameter_set="initial"), EcosLib.get_last_error()
        for seg in SEGMENTS:
            for name in INPUTS:
                sim.set_real(f"bicycle::{name}", getattr(seg, name))
            sim.step()
            states.append([sim.get_real(f"bicycle::{name}") for name in STATE_NAMES])
        assert math.isclose(sim.get_time(), len(SEGMENTS) * H, rel_tol=1e-12)
        sim.terminate()
    return np.array(states)


def test_libcosim_agrees_with_fmpy(fmu_path, value_refs, fmpy_states):
    states = run_libcosim(fmu_path, value_refs)
    difference = np.max(np.abs(states - fmpy_states))
    print(f"libcosim: max |libcosim - fmpy| = {difference:.3e} over {len(SEGMENTS)} steps")
    assert difference <= IMPORTER_TOLERANCE


def test_ecos_agrees_with_fmpy(fmu_path, fmpy_states):
    states = run_ecos(fmu_path)
    difference = np.max(np.abs(states - fmpy_states))
    print(f"ecos: max |ecos - fmpy| = {difference:.3e} over {len(SEGMENTS)} steps")
    assert difference <= IMPORTER_TOLERANCE


def test_the_run_is_not_trivial(fmpy_states):
    # Guards the two comparisons: the bicycle must have moved well beyond the tolerance.
    assert np.max(np.abs(fmpy_states)) > 1e-2
