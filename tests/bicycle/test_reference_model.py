"""The Python reference itself, checked against the paper and against itself.

If these fail, every comparison with the FMU means nothing. They need no FMU.
"""

import math

import numpy as np

from riderless.plant import a_matrix, b_matrix, e_matrix, inverse_mass_11
from support.reference import (
    Segment,
    constant_segments,
    initial_state,
    max_real_eigenvalue,
    simulate_expm,
    simulate_ode,
)


def test_roll_torque_input_matches_design_note():
    # DESIGN.md: E = [0, 0, 0.1458, -0.339]. Exact arithmetic on the printed numbers gives
    # 0.14582767...; the README prints 7 digits, 0.1458277, so half a unit of the 7th: 5e-8.
    assert abs(inverse_mass_11() - 0.1458277) < 5e-8
    assert np.array_equal(e_matrix()[[0, 1, 3]], [0.0, 0.0, -0.339])
    assert np.array_equal(b_matrix(), [0.0, 0.0, -0.339, 7.457])


def test_implied_mass_matrix_is_symmetric_positive_definite_and_k0_symmetric():
    m_inv = np.array([[inverse_mass_11(), -0.339], [-0.339, 7.457]])
    m = np.linalg.inv(m_inv)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    k0 = -m @ a_matrix(0.0)[2:, :2]
    # The symmetry condition fixed (M^-1)_11, so K0 is symmetric to rounding (1e-12 on entries ~ 10).
    assert abs(k0[0, 1] - k0[1, 0]) < 1e-12


def test_open_loop_poles_at_standstill_match_paper():
    poles = np.sort(np.linalg.eigvals(a_matrix(0.0)).real)
    # Paper: +-3.23 and +-3.74 (rounded); DESIGN.md recomputes +-3.24. Two printed digits: 0.02.
    assert np.allclose(poles, [-3.74, -3.24, 3.24, 3.74], atol=0.02)


def test_self_stable_window_lies_between_weave_and_capsize_speeds():
    # DESIGN.md: weave stabilises near 3.3 m/s, capsize near 4.0 m/s (paper: 3.4 and 4.1).
    assert max_real_eigenvalue(3.0) > 0
    assert max_real_eigenvalue(3.6) < 0
    assert max_real_eigenvalue(4.5) > 0


def test_expm_and_ode_references_agree():
    # Two independent methods on a run with all three inputs active and a step-size change;
    # solve_ivp at rtol 1e-12 over a few seconds of |x| <~ 1 stays well inside 1e-10.
    segments = (
        constant_segments(100, 0.01, 3.0, T_phi=0.3)
        + constant_segments(150, 0.004, 3.5, T_delta=-0.05)
        + constant_segments(50, 0.02, 4.2, T_delta=0.02, T_phi=-0.1)
    )
    x0 = initial_state(phi_deg=1.0)
    exact = simulate_expm(x0, segments)
    assert np.max(np.abs(exact - simulate_ode(x0, segments, method="DOP853"))) < 1e-10
    assert np.max(np.abs(exact - simulate_ode(x0, segments, method="Radau"))) < 1e-10


def test_zero_step_inputs_give_free_response():
    # A sanity check that can fail: with no input and x0 = 0 the bicycle stays upright exactly.
    states = simulate_expm(np.zeros(4), [Segment(0.01, 3.0)] * 10)
    assert np.array_equal(states, np.zeros((11, 4)))
    assert math.isclose(initial_state(1.0)[0], math.pi / 180)
