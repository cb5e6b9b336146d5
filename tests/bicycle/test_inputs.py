"""Time-varying inputs through fmpy.simulate_fmu(..., input=...).

How fmpy applies `input` to a co-simulation FMU (fmpy 0.3.32, simulation.simulateCS):
before each fmi2DoStep(t_k, h_k) it sets every input to the table *linearly
interpolated* at t_k; at a time listed twice in the table (a jump) it takes
the value after the jump. A jump off the output grid is itself made a
communication point when the FMU declares canHandleVariableCommunicationStepSize.
So the FMU sees, over [t_k, t_k+1), the right limit of the piecewise-linear
signal at t_k, held constant. The reference below uses exactly that, computed
from the signal's own formula (not from fmpy's code), on the communication
points fmpy used (the result's time column).
"""

import math

import numpy as np
from fmpy import simulate_fmu

from riderless.plant import STATE_NAMES
from support.reference import Segment, simulate_expm, simulate_ode

STOP_TIME = 4.0
ROLL_PULSE = (0.505, 1.505, 0.5)  # T_phi = 0.5 N.m on [0.505, 1.505): both jumps off the 0.01 s grid
STEER_RAMP = (2.0, 3.0, 0.2)  # T_delta ramps 0 -> 0.2 N.m on [2, 3), then drops to 0 at 3 s
EVENT_TIMES = (ROLL_PULSE[0], ROLL_PULSE[1], STEER_RAMP[1])
# fmpy treats times within ~1e-9 of an event as the event (math.isclose); so do we.
EVENT_SLACK = 1e-9


def speed(t):
    return 2.0 + 0.75 * t  # m/s, 2 -> 5 over the run: unstable, self-stable window, then capsize


def held_inputs(t: float) -> dict[str, float]:
    """The values held from communication point t on: right limits of the signals at t."""
    after = lambda event: t > event - EVENT_SLACK  # noqa: E731
    start, end, torque = ROLL_PULSE
    T_phi = torque if after(start) and not after(end) else 0.0
    ramp_start, ramp_end, top = STEER_RAMP
    T_delta = top * (t - ramp_start) / (ramp_end - ramp_start) if after(ramp_start) and not after(ramp_end) else 0.0
    return {"v": speed(t), "T_phi": T_phi, "T_delta": T_delta}


def input_table() -> np.ndarray:
    """The signal table given to fmpy: breakpoints, with jumps as repeated times."""
    pulse_on, pulse_off, _ = ROLL_PULSE
    ramp_on, ramp_off, _ = STEER_RAMP
    times = [0.0, pulse_on, pulse_on, pulse_off, pulse_off, ramp_on, ramp_off, ramp_off, STOP_TIME]
    pulse = [0.0, 0.0, ROLL_PULSE[2], ROLL_PULSE[2], 0.0, 0.0, 0.0, 0.0, 0.0]
    ramp = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, STEER_RAMP[2], 0.0, 0.0]
    dtype = [("time", np.double), ("v", np.double), ("T_phi", np.double), ("T_delta", np.double)]
    return np.array([(t, speed(t), p, r) for t, p, r in zip(times, pulse, ramp, strict=True)], dtype=dtype)


def run_with_inputs(fmu_path):
    return simulate_fmu(
        str(fmu_path),
        start_time=0.0,
        stop_time=STOP_TIME,
        output_interval=0.01,
        start_values={"phi_0": math.radians(1.0)},
        input=input_table(),
        output=[*STATE_NAMES, "v", "T_phi", "T_delta"],
    )


def test_simulate_fmu_with_time_varying_speed_and_torques(fmu_path):
    result = run_with_inputs(fmu_path)
    times = result["time"]
    states = np.column_stack([result[name] for name in STATE_NAMES])

    # fmpy made each off-grid jump a communication point (variable step size).
    for event in EVENT_TIMES:
        assert np.min(np.abs(times - event)) < EVENT_SLACK, f"no communication point at {event}"
    assert len(np.unique(np.round(np.diff(times), 12))) > 1, "the step size never varied"

    held = [held_inputs(t) for t in times[:-1]]
    segments = [Segment(h=t1 - t0, **u) for t0, t1, u in zip(times[:-1], times[1:], held, strict=True)]

    # What the FMU received: its inputs read back after each step equal the held values.
    # fmpy's interpolation weights round differently from our formula: ~1e-16 * 5 m/s, so 1e-12.
    for name in ("v", "T_phi", "T_delta"):
        echoed = result[name][1:]
        expected = np.array([u[name] for u in held])
        assert np.max(np.abs(echoed - expected)) < 1e-12, name

    x0 = states[0]
    assert x0[0] == math.radians(1.0)
    # Same tolerances as the frozen-speed run (see test_open_loop.py): 1e-9 vs solve_ivp,
    # 1e-11 vs expm; the inputs differ from fmpy's by < 1e-15, which moves x by far less.
    ode_error = np.max(np.abs(states - simulate_ode(x0, segments)))
    expm_error = np.max(np.abs(states - simulate_expm(x0, segments)))
    print(f"{len(segments)} steps; max |FMU - solve_ivp| = {ode_error:.3e}, max |FMU - expm| = {expm_error:.3e}")
    assert ode_error < 1e-9
    assert expm_error < 1e-11


def test_inputs_change_the_trajectory(fmu_path):
    # Guards the test above against inputs that never reach the FMU: with them held at
    # their start values the end state differs by far more than the tolerances.
    result = run_with_inputs(fmu_path)
    times = result["time"]
    unforced = simulate_expm(
        [math.radians(1.0), 0, 0, 0], [Segment(h=t1 - t0, v=2.0) for t0, t1 in zip(times[:-1], times[1:], strict=True)]
    )
    end_state = np.array([result[name][-1] for name in STATE_NAMES])
    assert np.max(np.abs(end_state - unforced[-1])) > 1e-3
