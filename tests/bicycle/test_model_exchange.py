"""BicycleLPV through Model Exchange: fmpy integrates x' = A(v) x + B T_delta + E T_phi
with its own solvers, and the result is compared with the exact solution.

At constant v and constant torques the plant is linear time-invariant, so the exact
solution at time t is the zero-order-hold map of one segment of length t, computed
with scipy's expm from riderless.plant's matrices (support/reference.py) -- not from
the FMU. The initial state is set through the parameters phi_0 ... delta_dot_0.

Tolerances, stated before measuring and kept with margin over what was measured:
- CVode (BDF, variable order and step) at relative tolerance 1e-10: error control
  per step, so the global error over 5 s grows to a multiple of the local tolerance
  (fmpy also sets an absolute tolerance); bound 1e-6 of the largest |x|, measured
  1.8e-8.
- Euler with fmpy's step h = 1e-3 s (fmpy's Euler steps once per output interval):
  first order, global error ~ (h/2) |A|^2 t e^{|lambda| t} |x| with |lambda| up to
  3.7 1/s; bound 5e-2 of the largest |x| over 2 s, measured 9.6e-3; and halving h
  halves the error (ratio 2 within 10 %, measured 2.02), which a wrong derivative
  could not mimic.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from support.reference import Segment, zoh_step

X0 = {"phi_0": math.radians(2.0), "delta_0": math.radians(-1.0), "phi_dot_0": 0.05, "delta_dot_0": 0.0}
V = 4.5  # inside the self-stable window: the states stay of the order of X0
T_DELTA, T_PHI = 0.2, -0.5
STATES = ["phi", "delta", "phi_dot", "delta_dot"]


def exact(times: np.ndarray) -> np.ndarray:
    x0 = np.array(list(X0.values()))
    return np.array([zoh_step(x0, Segment(float(t), V, T_DELTA, T_PHI)) if t > 0 else x0 for t in times])


def run(fmu_path, solver: str, stop: float, **kw) -> tuple[np.ndarray, np.ndarray]:
    result = simulate_fmu(
        str(fmu_path),
        fmi_type="ModelExchange",
        solver=solver,
        start_values={**X0, "v": V, "T_delta": T_DELTA, "T_phi": T_PHI},
        stop_time=stop,
        output=STATES,
        **kw,
    )
    x = np.column_stack([result[name] for name in STATES])
    return result["time"], x


def relative_error(times, x) -> float:
    reference = exact(times)
    return float(np.abs(x - reference).max() / np.abs(reference).max())


def test_cvode_agrees_with_the_exact_solution(fmu_path):
    times, x = run(fmu_path, "CVode", 5.0, relative_tolerance=1e-10, output_interval=0.01)
    assert times[-1] == pytest.approx(5.0)
    error = relative_error(times, x)
    print(f"Model Exchange, CVode rtol 1e-10: max |x - exact| / max |x| = {error:.2e} over 5 s")
    assert error < 1e-6
    assert np.abs(x[-1] - x[0]).max() > 1e-3, "the run must move away from x0"


def test_euler_converges_to_the_exact_solution_at_first_order(fmu_path):
    errors = {}
    for h in (2e-3, 1e-3):
        # fmpy's Euler steps once per output interval.
        times, x = run(fmu_path, "Euler", 2.0, step_size=h, output_interval=h)
        errors[h] = relative_error(times, x)
        print(f"Model Exchange, Euler h = {h:g} s: max |x - exact| / max |x| = {errors[h]:.2e} over 2 s")
    assert errors[1e-3] < 5e-2
    assert errors[2e-3] / errors[1e-3] == pytest.approx(2.0, rel=0.1)


# --------------------------------------------------------------------------- the ME state machine, through the C ABI


@pytest.fixture
def me_instance(bicycle_fmu):
    """BicycleLPV instantiated for Model Exchange (fmpy's FMU2Model), in continuous-time mode."""
    from fmpy.fmi2 import FMU2Model

    from riderless.fmu_log import FmuLog
    from support.driver import unique_instance_name

    md = bicycle_fmu.model_description
    fmu = FMU2Model(guid=md.guid, unzipDirectory=str(bicycle_fmu.unzipdir),
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName=unique_instance_name("me"))
    fmu.instantiate(callbacks=FmuLog.callbacks)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([vr[n] for n in X0], list(X0.values()))
    fmu.setReal([vr["v"]], [V])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.newDiscreteStates()
    fmu.enterContinuousTimeMode()
    yield fmu, vr
    fmu.freeInstance()
    fmu.freeLibrary()


def raw_me(fmu, name, argtypes, *args):
    from ctypes import c_int, c_void_p

    function = getattr(fmu.dll, name)
    function.argtypes = [c_void_p, *argtypes]
    function.restype = c_int
    return function(fmu.component, *args)


def test_model_exchange_calls_follow_the_state_table_and_refusals_change_nothing(me_instance):
    from ctypes import c_double, c_int, c_size_t, c_void_p

    fmu, vr = me_instance

    def states():
        x = (c_double * 4)()
        fmu.getContinuousStates(x, 4)
        return np.array(x)

    x0 = np.array(list(X0.values()))
    assert np.array_equal(states(), x0), "the states from phi_0 ... in continuous-time mode"
    dx = (c_double * 4)()
    fmu.getDerivatives(dx, 4)
    dx = np.array(dx)
    assert np.allclose(dx, exact_derivative(x0, T_DELTA=0.0, T_PHI=0.0), rtol=0, atol=1e-15)
    saved = fmu.getFMUstate()
    before = bytes(fmu.serializeFMUstate(saved))
    three = (c_double * 3)(0.0, 0.0, 0.0)
    # Wrong length, a co-simulation call, and event indicators that do not exist: refused.
    assert raw_me(fmu, "fmi2SetContinuousStates", [c_void_p, c_size_t], three, 3) == 3
    assert raw_me(fmu, "fmi2DoStep", [c_double, c_double, c_int], 0.0, 0.01, 1) == 3
    assert raw_me(fmu, "fmi2GetEventIndicators", [c_void_p, c_size_t], three, 1) == 3
    probe = fmu.getFMUstate()
    assert bytes(fmu.serializeFMUstate(probe)) == before, "the refused calls changed the instance"
    fmu.freeFMUstate(probe)
    # An integrator step: time, states, derivatives; then the saved state comes back.
    fmu.setTime(0.5)
    fmu.setContinuousStates((c_double * 4)(0.1, 0.2, -0.3, 0.4), 4)
    enter_event, terminate = fmu.completedIntegratorStep()
    assert (enter_event, terminate) == (0, 0)
    fmu.setFMUstate(saved)
    assert np.array_equal(states(), x0)
    fmu.freeFMUstate(saved)
    # Continuous states may be set in continuous-time mode only.
    fmu.enterEventMode()
    assert raw_me(fmu, "fmi2SetContinuousStates", [c_void_p, c_size_t], (c_double * 4)(), 4) == 3
    fmu.terminate()


def exact_derivative(x, T_DELTA, T_PHI):
    from riderless.plant import a_matrix, b_matrix, e_matrix

    return a_matrix(V) @ x + b_matrix() * T_DELTA + e_matrix() * T_PHI
