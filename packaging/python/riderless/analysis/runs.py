"""Closed-loop runs through the real FMUs, described as plain data so a worker can build them.

A Run names its speed profile, its disturbance and its sensors; `execute` builds the
scenario on the worker and runs it with riderless.master's Gauss-Seidel master on the
worker's FMUs (riderless.analysis.campaign.closed_loop).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from riderless import scenarios
from riderless.analysis.campaign import closed_loop
from riderless.analysis.sensors import SensorModel

# A run has recovered when |phi| over its last second stays below this (deg): a recovered
# run decays at the design's rate (>= 2 1/s), so after seconds it is orders of magnitude below.
RECOVERED_DEG = 0.01


@dataclass(frozen=True)
class Run:
    dist: str
    duration: float  # s
    h: float  # s, the communication step: the controller's period
    v: tuple  # ("constant", v) | ("triangle", low, high, rate) | ("switching", low, high, dwell) | ("ramp", start, end, over)
    phi0_deg: float = 0.0
    slap: tuple = ()  # (torque N.m, width s, start s), or none
    sensor: SensorModel | None = None
    seed: object = None  # a SeedSequence for the sensor noise

    def scenario(self) -> scenarios.Scenario:
        kind, *p = self.v
        if kind == "constant":
            v = scenarios.constant(p[0])
        elif kind == "triangle":
            v = scenarios.triangle(*p)
        elif kind == "switching":
            v = switching(*p)
        elif kind == "ramp":
            v = scenarios.ramp(*p)
        else:
            raise ValueError(f"unknown speed profile {kind!r}")
        T_phi = scenarios.pulse_train(self.slap[0], self.slap[1], (self.slap[2],)) if self.slap else scenarios.constant(0.0)
        return scenarios.Scenario(
            name="analysis",
            description=repr(self),
            duration=self.duration,
            v=v,
            T_phi=T_phi,
            phi0_deg=self.phi0_deg,
            h=self.h,
            slap_times=(self.slap[2],) if self.slap else (),
        )


def switching(low: float, high: float, dwell: float):
    """`low` for `dwell` seconds, then `high` for `dwell`, repeatedly (a step change each time)."""

    def value(t: float) -> float:
        return low if (t + 1e-9) % (2.0 * dwell) < dwell else high

    return value


def execute(run: Run):
    """The run on this worker's FMUs: a riderless.master.Result."""
    sensor = run.sensor.sensor(run.h, run.seed) if run.sensor is not None else None
    return closed_loop(run.dist).run(run.scenario(), sensor=sensor)


def recovered(result) -> bool:
    phi = result.phi_deg
    last = result.time >= result.time[-1] - 1.0
    return bool(np.all(np.isfinite(phi)) and np.max(np.abs(phi[last])) < RECOVERED_DEG)
