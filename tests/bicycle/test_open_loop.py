"""Open loop at frozen speed, driven step by step through fmpy's FMU2Slave.

Tolerances:
- vs the solve_ivp reference: 1e-9 (rad, rad/s). The FMU's step is exact, so the
  difference is the integrator's error, ~1e-13 here at rtol=1e-12; 1e-9 is the
  contract's bound.
- vs the expm reference: 1e-11. Both sides compute the same exact step in
  floating point; each of the ~500 steps adds rounding of ~1e-16 * |x| (|x| < 2),
  amplified at most by the growth of the unstable weave (e^(0.58 * 5) ~ 18):
  ~1e-12 in the worst case, so 1e-11 only fails on a real difference.
"""

import math

import numpy as np

from riderless.metrics import first_crossing_time
from support.reference import communication_times, constant_segments, initial_state, simulate_expm, simulate_ode

ODE_TOLERANCE = 1e-9
EXPM_TOLERANCE = 1e-11
CAPSIZE_ANGLE = math.radians(20.0)
FROZEN_SPEED = 3.0  # m/s: below the weave speed (~3.3 m/s), so the bicycle falls over


def assert_matches_references(states, segments, x0):
    ode_error = np.max(np.abs(states - simulate_ode(x0, segments)))
    expm_error = np.max(np.abs(states - simulate_expm(x0, segments)))
    print(f"max |FMU - solve_ivp| = {ode_error:.3e}, max |FMU - expm| = {expm_error:.3e}")
    assert ode_error < ODE_TOLERANCE
    assert expm_error < EXPM_TOLERANCE


def assert_falls_over(states, segments, x0):
    times = communication_times(segments)
    crossing = first_crossing_time(times, states[:, 0], CAPSIZE_ANGLE)
    expected = first_crossing_time(times, simulate_expm(x0, segments)[:, 0], CAPSIZE_ANGLE)
    print(f"|phi| passes 20 deg at t = {crossing:.6f} s (reference {expected:.6f} s)")
    # "Within a few seconds": the weave at 3 m/s grows as e^(0.58 t) from 1 deg.
    assert 1.0 < crossing < 5.0
    # States agree to 1e-9 rad, |phi_dot| > 0.1 rad/s there: the crossing agrees to ~1e-8 s.
    assert abs(crossing - expected) < 1e-6


def test_initial_state_is_set_through_the_parameters(new_bicycle):
    bike = new_bicycle().initialize(phi_0=math.radians(1.0), v=FROZEN_SPEED)
    assert np.array_equal(bike.state(), initial_state(phi_deg=1.0))
    assert bike.inputs() == {"T_delta": 0.0, "T_phi": 0.0, "v": FROZEN_SPEED}


def test_start_values_are_the_contract_defaults(new_bicycle):
    bike = new_bicycle().initialize()
    assert np.array_equal(bike.state(), np.zeros(4))
    assert bike.inputs() == {"T_delta": 0.0, "T_phi": 0.0, "v": 2.0}


def test_falls_over_at_3_mps_and_matches_references(new_bicycle):
    x0 = initial_state(phi_deg=1.0)
    segments = constant_segments(500, 0.01, FROZEN_SPEED)
    bike = new_bicycle().initialize(phi=x0[0], v=FROZEN_SPEED)
    states = bike.run(segments)
    assert_falls_over(states, segments, x0)
    assert_matches_references(states, segments, x0)


def test_step_size_changes_mid_run(new_bicycle):
    # 0.01 s for 1 s, then 0.003 s for 1.2 s, then 0.02 s to 5.2 s: the cached discretization must follow h.
    x0 = initial_state(phi_deg=1.0)
    segments = (
        constant_segments(100, 0.01, FROZEN_SPEED)
        + constant_segments(400, 0.003, FROZEN_SPEED)
        + constant_segments(150, 0.02, FROZEN_SPEED)
    )
    bike = new_bicycle().initialize(phi=x0[0], v=FROZEN_SPEED)
    states = bike.run(segments)
    assert_falls_over(states, segments, x0)
    assert_matches_references(states, segments, x0)
    assert math.isclose(bike.time, 5.2, rel_tol=1e-12)


def test_each_input_acts_through_its_own_column(new_bicycle):
    # T_delta through B, T_phi through E, v through A(v): one second of each, from rest.
    segments = (
        constant_segments(100, 0.01, 3.5, T_delta=0.2)
        + constant_segments(100, 0.01, 3.5, T_phi=0.5)
        + constant_segments(100, 0.01, 4.5)
    )
    bike = new_bicycle().initialize(v=3.5)
    states = bike.run(segments)
    assert np.max(np.abs(states[100])) > 1e-3, "T_delta moved nothing"
    assert_matches_references(states, segments, np.zeros(4))
