"""BicycleWhippleClosedLoop.ssp: the experiment its SSD describes, and its runs in fmpy.ssp,
libcosim and ecos, read as the plant's state, speed and held torques at t_k = k*h.

How each importer runs an SSP, and what that means for the first step, is in
support/ssp_runs.py (the same three Jacobi masters run BicycleClosedLoop.ssp); here the
plant is BicycleWhipple and a third unit, the speed loop, closes the loop on T_drive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from riderless.plant import STATE_NAMES
from riderless.scenarios import SAMPLE_PERIOD, Scenario, constant
from support.ssp_runs import PARAMETER_SET, SystemStructure, steps_of

PLANT, CONTROLLER, SPEED_LOOP = "bicycle", "controller", "speed_loop"
# The plant's parameters the SSD sets that are its initial state, not its bicycle.
INITIAL_STATE = ("phi_0", "v_0")


def scenario_of(ssd: SystemStructure) -> Scenario:
    """The experiment the SSD describes, for riderless.nonlinear's master: released at the
    plant's v_0 and phi_0, the speed loop holding its v_ref, until the stop time."""
    v0, v_ref = ssd.parameters[PLANT]["v_0"], ssd.parameters[SPEED_LOOP]["v_ref"]
    if v0 != v_ref:
        raise ValueError(f"the SSD releases the bicycle at v_0 = {v0} but the speed loop holds v_ref = {v_ref}")
    phi0_deg = math.degrees(ssd.parameters[PLANT]["phi_0"])
    return Scenario(
        name="WhippleSSP",
        description=f"BicycleWhippleClosedLoop.ssp: v = {v0} m/s, phi(0) = {phi0_deg:.4g} deg",
        duration=ssd.stop_time,
        v=constant(v0),
        phi0_deg=phi0_deg,
    )


def plant_parameters(ssd: SystemStructure) -> dict[str, float]:
    """The bicycle's parameters the SSD sets (its 26 physical ones), without the initial state."""
    return {n: x for n, x in ssd.parameters[PLANT].items() if n not in INITIAL_STATE}


@dataclass(frozen=True)
class WhippleRun:
    importer: str
    time: np.ndarray  # t_k
    x: np.ndarray  # [phi, delta, phi_dot, delta_dot] at t_k
    v: np.ndarray  # forward speed at t_k
    T_delta: np.ndarray  # what the plant held over [t_k, t_k + h) (NaN where not observed)
    T_drive: np.ndarray  # likewise
    notes: tuple[str, ...] = ()


def run_fmpy(ssp: Path, scenario: Scenario, parameter_set) -> WhippleRun:
    """fmpy.ssp: row k carries the values at the end of step k; the inputs a row shows are
    those the next step sets. Every connection starts at 0, so step 0 holds zero torques."""
    from fmpy.ssp.simulation import simulate_ssp

    n = steps_of(scenario)
    rows = simulate_ssp(
        str(ssp), start_time=0.0, stop_time=scenario.duration, step_size=SAMPLE_PERIOD, parameter_set=parameter_set
    )
    notes = (f"simulate_ssp returned {len(rows)} rows for {n} steps (its clock accumulates t += h)",)
    rows = rows[:n]
    x0 = [scenario.phi0, 0.0, 0.0, 0.0]
    x = np.vstack([x0, np.column_stack([rows[f"{PLANT}.{name}"] for name in STATE_NAMES])])
    v = np.concatenate([[scenario.v(0.0)], rows[f"{PLANT}.v"]])
    T_delta = np.concatenate([[0.0], rows[f"{PLANT}.T_delta"]])
    T_drive = np.concatenate([[0.0], rows[f"{PLANT}.T_drive"]])
    return WhippleRun("fmpy.ssp", SAMPLE_PERIOD * np.arange(n + 1), x, v, T_delta, T_drive, notes)


def run_libcosim(ssp: Path, scenario: Scenario) -> WhippleRun:
    """libcosim (integer-nanosecond clock), observed after each step through a last-value
    observer: the plant's outputs at the step's end and the inputs it held over the step."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    n = steps_of(scenario)
    execution = CosimExecution.from_ssp_file(str(ssp), step_size=round(SAMPLE_PERIOD * 1e9))
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    index = {info.name.decode(): info.index for info in execution.slave_infos()}
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(index[PLANT])}
    plant = index[PLANT]
    outputs = [refs[name] for name in (*STATE_NAMES, "v")]
    inputs = [refs["T_delta"], refs["T_drive"]]
    observed, held = [], []
    for _ in range(n):
        assert execution.step(), f"libcosim step failed: {execution.status()}"
        observed.append(observer.last_real_values(plant, outputs))
        held.append(observer.last_real_values(plant, inputs))
    status = execution.status()
    assert status.error_code == 0, status
    observed, held = np.array(observed), np.vstack([held, [np.nan, np.nan]])
    x = np.vstack([[scenario.phi0, 0.0, 0.0, 0.0], observed[:, :4]])
    v = np.concatenate([[scenario.v(0.0)], observed[:, 4]])
    time = SAMPLE_PERIOD * np.arange(n + 1)
    notes = (f"libcosim stopped at {status.current_time} ns",)
    return WhippleRun("libcosim", time, x, v, held[:, 0], held[:, 1], notes)


def run_ecos(ssp: Path, scenario: Scenario) -> WhippleRun:
    """ecos with the SSD's inline parameter set; the plant read before each step."""
    from ecospy import EcosLib, EcosSimulation

    EcosLib.set_log_level("warn")
    n = steps_of(scenario)
    rows = []
    with EcosSimulation(step_size=SAMPLE_PERIOD, ssp_path=str(ssp)) as sim:
        if not sim.init(parameter_set=PARAMETER_SET):
            raise RuntimeError(f"ecos init failed: {EcosLib.get_last_error()}")
        for k in range(n + 1):
            rows.append([sim.get_real(f"{PLANT}::{name}") for name in (*STATE_NAMES, "v", "T_delta", "T_drive")])
            if k < n:
                sim.step()
        end = sim.get_time()
        sim.terminate()
    rows = np.array(rows)
    time = SAMPLE_PERIOD * np.arange(n + 1)
    return WhippleRun("ecos", time, rows[:, :4], rows[:, 4], rows[:, 5], rows[:, 6], (f"ecos stopped at t = {end}",))
