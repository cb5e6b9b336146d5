"""Reference solutions for BicycleLPV, built from the paper's numbers alone.

The plant is eq. (2)-(4) of Andreo, Cerone, Dzung, Regruto, "Experimental
results on LPV stabilization of a riderless bicycle", with the roll-torque
input E derived in docs/DESIGN.md:

    x' = A(v) x + B T_delta + E T_phi,    x = [phi, delta, phi_dot, delta_dot]

Nothing here reads the Rust code: a wrong number there must show up as a
difference here.

A run is described as a list of `Segment`s, one per communication step: the
FMI 2.0 master holds the inputs constant over a step, so the exact solution of
the linear system over that step is what both the FMU and the references
compute.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

STATE_NAMES = ("phi", "delta", "phi_dot", "delta_dot")
INPUT_NAMES = ("T_delta", "T_phi", "v")

# Rows 3-4 of A(v) in eq. (4): constant part, the part times v**2 and the part times v.
_STIFFNESS_0 = np.array([[13.67, 0.225], [4.857, 10.81]])
_STIFFNESS_2 = np.array([[0.0, -1.319], [0.0, -1.125]])
_DAMPING_1 = np.array([[-0.164, -0.552], [3.621, -2.388]])
# Rows 3-4 of B in eq. (4): the second column of M^-1.
_STEER_INPUT = np.array([-0.339, 7.457])


def inverse_mass_11() -> float:
    """(M^-1)_11, fixed by the symmetry of M^-1 and of K0 (docs/DESIGN.md).

    With N = M^-1 = [[a, b], [b, d]] and G = -M^-1 K0, K0 = -N^-1 G is symmetric
    iff d*G12 - b*G22 = a*G21 - b*G11, which is linear in a.
    """
    g = _STIFFNESS_0
    b, d = _STEER_INPUT
    return (d * g[0, 1] - b * g[1, 1] + b * g[0, 0]) / g[1, 0]


def a_matrix(v: float) -> np.ndarray:
    """State matrix A(v) of eq. (4) at forward speed v (m/s)."""
    a = np.zeros((4, 4))
    a[0, 2] = 1.0
    a[1, 3] = 1.0
    a[2:, :2] = _STIFFNESS_0 + v * v * _STIFFNESS_2
    a[2:, 2:] = v * _DAMPING_1
    return a


def b_matrix() -> np.ndarray:
    """Steer-torque input B of eq. (4) (T_delta in N.m)."""
    return np.array([0.0, 0.0, *_STEER_INPUT])


def e_matrix() -> np.ndarray:
    """Roll-torque disturbance input E = [0, 0, (M^-1)_11, (M^-1)_21] (T_phi in N.m)."""
    return np.array([0.0, 0.0, inverse_mass_11(), _STEER_INPUT[0]])


@dataclass(frozen=True)
class Segment:
    """One communication step: its length and the inputs held over it."""

    h: float
    v: float
    T_delta: float = 0.0
    T_phi: float = 0.0


def constant_segments(n_steps: int, h: float, v: float, T_delta: float = 0.0, T_phi: float = 0.0):
    """`n_steps` equal steps with the same inputs."""
    return [Segment(h, v, T_delta, T_phi)] * n_steps


def initial_state(phi_deg: float = 0.0, delta_deg: float = 0.0) -> np.ndarray:
    """x(0) from angles in degrees, at rest."""
    return np.array([math.radians(phi_deg), math.radians(delta_deg), 0.0, 0.0])


def zoh_step(x: np.ndarray, seg: Segment) -> np.ndarray:
    """Exact step with inputs held: expm of the augmented 6x6 system [[A, B, E], [0, 0, 0]]."""
    m = np.zeros((6, 6))
    m[:4, :4] = a_matrix(seg.v)
    m[:4, 4] = b_matrix()
    m[:4, 5] = e_matrix()
    phi_gamma = expm(m * seg.h)[:4]
    return phi_gamma @ np.array([*x, seg.T_delta, seg.T_phi])


def simulate_expm(x0: np.ndarray, segments: Iterable[Segment]) -> np.ndarray:
    """States at every communication point (row 0 is x0), by the matrix exponential."""
    rows = [np.asarray(x0, dtype=float)]
    for seg in segments:
        rows.append(zoh_step(rows[-1], seg))
    return np.array(rows)


def simulate_ode(
    x0: np.ndarray,
    segments: Iterable[Segment],
    method: str = "DOP853",
    rtol: float = 1e-12,
    atol: float = 1e-14,
) -> np.ndarray:
    """States at every communication point (row 0 is x0), by a numerical ODE solver.

    Each communication interval is integrated on its own with its inputs held,
    so the solver never steps across an input discontinuity.
    """
    b, e = b_matrix(), e_matrix()
    rows = [np.asarray(x0, dtype=float)]
    for seg in segments:
        a = a_matrix(seg.v)
        forcing = b * seg.T_delta + e * seg.T_phi

        def rhs(_t, x, a=a, forcing=forcing):
            return a @ x + forcing

        sol = solve_ivp(rhs, (0.0, seg.h), rows[-1], method=method, rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed on {seg}: {sol.message}")
        rows.append(sol.y[:, -1])
    return np.array(rows)


def communication_times(segments: Sequence[Segment], t0: float = 0.0) -> np.ndarray:
    """The communication points t0, t0 + h0, ... (as the master accumulates them)."""
    times = [t0]
    for seg in segments:
        times.append(times[-1] + seg.h)
    return np.array(times)


def first_crossing_time(times: np.ndarray, values: np.ndarray, level: float) -> float:
    """First time |value| reaches `level`, linearly interpolated between samples; inf if never."""
    above = np.flatnonzero(np.abs(values) >= level)
    if above.size == 0:
        return math.inf
    k = int(above[0])
    if k == 0:
        return float(times[0])
    y0, y1 = abs(values[k - 1]), abs(values[k])
    return float(times[k - 1] + (level - y0) / (y1 - y0) * (times[k] - times[k - 1]))


def max_real_eigenvalue(v: float) -> float:
    """Largest real part of the open-loop poles at frozen speed v."""
    return float(np.max(np.linalg.eigvals(a_matrix(v)).real))
