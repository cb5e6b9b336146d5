"""Sensor models between the plant's outputs and the controller's inputs.

The controller needs x = [phi, delta, phi_dot, delta_dot]; a bicycle measures them as

- phi: a roll-angle estimate (from the IMU) with a bias `phi_bias_deg` (gyro drift integrated
  into the attitude estimate) and white noise of std `phi_noise_deg`;
- phi_dot: the rate gyro, with a bias `gyro_bias_deg_s` and white noise of std `gyro_noise_deg_s`
  (per sample);
- delta: the steer encoder, quantized to `encoder_counts` counts per revolution (0: exact),
  q = 2 pi / counts, rounded to the nearest count;
- delta_dot: either exact (`steer_rate_tau_s` = 0) or the backward difference of the quantized
  encoder angle through a first-order low-pass of time constant tau, unit DC gain and the
  pole of 1/(tau s + 1) sampled at h: y_k = a y_{k-1} + (1 - a) (delta_k - delta_{k-1}) / h,
  a = exp(-h / tau); y starts at 0 (the bicycle starts with its steer at rest).

A model is data; `sensor(h)` makes the stateful function the master calls at each sample
(riderless.master.ClosedLoop.run(..., sensor=...)), with its own noise generator.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class SensorModel:
    phi_bias_deg: float = 0.0
    phi_noise_deg: float = 0.0
    gyro_bias_deg_s: float = 0.0
    gyro_noise_deg_s: float = 0.0
    encoder_counts: int = 0
    steer_rate_tau_s: float = 0.0

    @property
    def quantum(self) -> float:
        """The encoder's step (rad); 0 when exact."""
        return 2.0 * math.pi / self.encoder_counts if self.encoder_counts else 0.0

    def to_json(self) -> dict:
        return asdict(self)

    def sensor(self, h: float, seed) -> "Sensor":
        return Sensor(self, h, np.random.default_rng(seed))


# A plausible low-cost set (our choice, the paper gives none): a MEMS gyro of 0.01 deg/s/sqrt(Hz)
# noise density sampled at 100 Hz (0.07 deg/s per sample), a roll estimate good to 0.05 deg, a
# 4096-count steer encoder (0.088 deg) and the steer rate differentiated through a 20 ms filter.
NOMINAL = SensorModel(phi_noise_deg=0.05, gyro_noise_deg_s=0.07, encoder_counts=4096, steer_rate_tau_s=0.02)


class Sensor:
    """The measurement at each sample: call with (k, t, x_true), get x_measured."""

    def __init__(self, model: SensorModel, h: float, rng: np.random.Generator):
        self.model, self.h, self.rng = model, h, rng
        self.a = math.exp(-h / model.steer_rate_tau_s) if model.steer_rate_tau_s > 0.0 else 0.0
        self.last_delta: float | None = None
        self.rate = 0.0

    def quantize(self, delta: float) -> float:
        q = self.model.quantum
        return q * round(delta / q) if q else delta

    def __call__(self, k: int, t: float, x) -> list[float]:
        m = self.model
        phi = x[0] + math.radians(m.phi_bias_deg) + math.radians(m.phi_noise_deg) * self.rng.standard_normal()
        phi_dot = x[2] + math.radians(m.gyro_bias_deg_s) + math.radians(m.gyro_noise_deg_s) * self.rng.standard_normal()
        delta = self.quantize(x[1])
        if m.steer_rate_tau_s > 0.0:
            if self.last_delta is not None:
                self.rate = self.a * self.rate + (1.0 - self.a) * (delta - self.last_delta) / self.h
            self.last_delta = delta
            delta_dot = self.rate
        else:
            delta_dot = x[3]
        return [phi, delta, phi_dot, delta_dot]


# --------------------------------------------------------------------------- campaigns

BIAS_SPEEDS = (1.0, 1.7, 2.0, 3.0, 4.0, 5.0)
ROLL_BIAS_DEG = 0.5
GYRO_BIAS_DEG_S = 0.5
STEADY_DURATION = 20.0  # s: the loop settles at >= 2 1/s, so the end is the steady state


def steady_state(design, v: float, measured_offset: np.ndarray) -> np.ndarray:
    """The sampled loop's equilibrium when the controller sees x + offset: x = (I - Phi)^-1 Bd K offset."""
    from riderless.analysis.design import zoh  # noqa: PLC0415

    ad, bd = zoh(design.coefficients.a([v]), design.coefficients.b(), design.h)
    k = design.gains_at([v])[0]
    phi = ad[0] + np.outer(bd[0], k)
    return np.linalg.solve(np.eye(4) - phi, bd[0] * (k @ measured_offset))


def summarize_bias(design, run, result) -> dict:
    m = run.sensor
    offset = np.radians([m.phi_bias_deg, 0.0, m.gyro_bias_deg_s, 0.0])
    equilibrium = steady_state(design, run.v[1], offset)
    predicted = np.degrees(equilibrium)
    # within 1 % (+ 1e-4 deg): a slow design (decay rate 0.1 1/s) is still closing in after 20 s
    settled = bool(np.all(np.abs(np.degrees(result.x[-1]) - predicted) <= 0.01 * np.abs(predicted) + 1e-4))
    return {
        # False when the run is not at the equilibrium after STEADY_DURATION: the equilibrium's
        # command may lie beyond T_max (then the bicycle falls)
        "settled": settled,
        "equilibrium_T_delta": float(design.gains_at([run.v[1]])[0] @ (equilibrium + offset)),
        "v": run.v[1],
        "sensor": m.to_json(),
        "steady_phi_deg": float(result.phi_deg[-1]),
        "steady_delta_deg": float(np.degrees(result.x[-1, 1])),
        "steady_T_delta": float(result.T_delta[-1]),
        "predicted_phi_deg": float(predicted[0]),
        "predicted_delta_deg": float(predicted[1]),
    }


NOISE_SPEEDS = (1.0, 1.7, 3.0, 5.0)
NOISE_DURATION = 20.0


def summarize_noise(design, run, result) -> dict:
    held = result.T_delta[:-1]
    settled = result.time >= 2.0
    test = "C" if run.slap else "B" if run.v[0] == "ramp" else None
    return {
        "test": test,
        "profile": list(run.v),
        "slap": list(run.slap),
        "sensor": run.sensor.to_json() if run.sensor else None,
        "rms_phi_deg": float(np.sqrt(np.mean(result.phi_deg[settled] ** 2))),
        "max_abs_phi_deg": float(np.max(np.abs(result.phi_deg))),
        "rms_T_delta": float(np.sqrt(np.mean(held[settled[:-1]] ** 2))),
        "max_abs_T_delta": float(np.max(np.abs(held))),
        "saturated_s": float(np.count_nonzero(np.abs(held) >= design.T_max * (1.0 - 1e-12)) * design.h),
    }
