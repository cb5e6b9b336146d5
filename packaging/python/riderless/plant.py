"""The paper's plant, eq. (2)-(4), in numpy: A(v), B and the derived roll-torque input E.

Andreo, Cerone, Dzung, Regruto, "Experimental results on LPV stabilization of a
riderless bicycle", with the roll-torque input E derived in docs/DESIGN.md:

    x' = A(v) x + B T_delta + E T_phi,    x = [phi, delta, phi_dot, delta_dot]

Written from the paper's numbers alone, not from the Rust code: the figures
(Figs. 2, 3) use it, and the test suite's references (tests/support/reference.py)
are built on it, so a wrong number in the Rust plant shows up as a difference.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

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
class FirstOrder:
    """Any bicycle's first-order form as the build packaged it (dist/bicycle.json, written by
    synth's bicycle analysis): rows 3-4 of A(v) = [S0 + v^2 S2, v D1], B and E.

    The paper's bicycle keeps the module-level functions above, written from the paper alone.
    """

    name: str
    stiffness_0: np.ndarray
    stiffness_2: np.ndarray
    damping_1: np.ndarray
    steer_input: np.ndarray
    roll_input: np.ndarray

    @classmethod
    def from_analysis(cls, path: Path) -> "FirstOrder":
        data = json.loads(Path(path).read_text())
        f = data["first_order"]
        return cls(data["bicycle"], *(np.array(f[k], dtype=float) for k in (
            "stiffness_0", "stiffness_2", "damping_1", "steer_input", "roll_input")))

    def a_matrix(self, v: float) -> np.ndarray:
        a = np.zeros((4, 4))
        a[0, 2] = 1.0
        a[1, 3] = 1.0
        a[2:, :2] = self.stiffness_0 + v * v * self.stiffness_2
        a[2:, 2:] = v * self.damping_1
        return a

    def b_matrix(self) -> np.ndarray:
        return np.array([0.0, 0.0, *self.steer_input])

    def e_matrix(self) -> np.ndarray:
        return np.array([0.0, 0.0, *self.roll_input])
