"""The paper's controller on the nonlinear bicycle, through the FMUs: LPVController (the
default schedule, designed on the paper's printed A(v)) balancing BicycleWhipple with the
paper-whipple parameters (the Whipple bicycle fitted to that A(v), fmu/lpv/bicycles), the
speed now a state followed by a speed loop on T_drive (SpeedLoop.fmu, driven by riderless.nonlinear). Each test
prints its figures beside BicycleLPV's for the same scenario."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from riderless import metrics, scenarios
from riderless.master import ClosedLoop
from riderless.nonlinear import NonlinearClosedLoop
from support.units import CONTROLLER_FMU, DIST, REPO_ROOT, SPEED_LOOP_FMU, built

PAPER_WHIPPLE = REPO_ROOT / "fmu" / "lpv" / "bicycles" / "paper-whipple.toml"
# The speed loop follows the profiles within this (the bound).
SPEED_TRACKING = 0.05  # m/s


def paper_whipple() -> dict[str, float]:
    return tomllib.loads(PAPER_WHIPPLE.read_text())["whipple"]


@pytest.fixture(scope="module")
def nonlinear():
    from riderless.master import FmuFile

    return NonlinearClosedLoop(
        FmuFile.open(built(DIST / "BicycleWhipple.fmu")),
        FmuFile.open(built(CONTROLLER_FMU)),
        FmuFile.open(built(SPEED_LOOP_FMU)),
    )


@pytest.fixture(scope="module")
def linear():
    return ClosedLoop.from_dist(DIST)


def speed_error(r) -> float:
    return float(np.max(np.abs(r.v - r.v_ref)))


def test_a_uncontrolled_the_nonlinear_bicycle_does_not_balance(nonlinear, linear):
    """At 3 m/s, below paper-whipple's weave speed (3.32 m/s), the upright is unstable: the
    linear model diverges (|phi| passes 20 deg at 4.7 s); on the nonlinear bicycle, held at
    3 m/s by the speed loop, the weave grows tenfold and settles into a large oscillation
    (measured: a limit cycle of about 17 deg) instead. Either way it does not balance."""
    import dataclasses

    r = nonlinear.run(dataclasses.replace(scenarios.A, duration=30.0), paper_whipple())
    lin = linear.run(scenarios.A)
    late = np.abs(r.phi_deg[r.time >= 20.0])
    print(f"A: BicycleLPV passes 20 deg at {metrics.crossing_time(lin, 20.0):.2f} s; BicycleWhipple: "
          f"max |phi| {np.max(np.abs(r.phi_deg)):.2f} deg, from 20 s on {late.max():.2f} deg, fell at {r.fell_at}")
    assert np.max(np.abs(r.phi_deg)) > 10.0
    assert late.max() > 10.0  # it does not come back upright


def test_b_the_controller_balances_the_nonlinear_bicycle(nonlinear, linear):
    r = nonlinear.run(scenarios.B, paper_whipple())
    lin = linear.run(scenarios.B)
    late = float(np.max(np.abs(r.phi_deg[r.time >= 10.0])))
    torque = float(np.max(np.abs(r.T_delta)))
    print(f"B: max |phi| from 10 s {late:.2e} deg (BicycleLPV {metrics.max_abs_phi_deg(lin, 10.0):.2e}); "
          f"max |T_delta| {torque:.3f} N.m (BicycleLPV {np.max(np.abs(lin.T_delta)):.3f}); "
          f"speed error {speed_error(r):.4f} m/s; max |T_drive| {np.max(np.abs(r.T_drive)):.2f} N.m")
    assert r.fell_at is None
    assert late < 0.1  # the paper: about 0.1 deg after 10 s
    assert torque < 1.5  # never saturated
    assert speed_error(r) <= SPEED_TRACKING


def test_c_the_slap_on_the_nonlinear_bicycle(nonlinear, linear):
    r = nonlinear.run(scenarios.C, paper_whipple())
    lin = linear.run(scenarios.C)
    peak, at = metrics.peak_phi_deg(r)
    lin_peak, lin_at = metrics.peak_phi_deg(lin)
    late = float(np.max(np.abs(r.phi_deg[r.time >= 6.5])))
    print(f"C: peak phi {peak:.3f} deg at {at:.2f} s (BicycleLPV {lin_peak:.3f} deg at {lin_at:.2f} s); "
          f"|phi| from 6.5 s < {late:.2e} deg; max |T_delta| {np.max(np.abs(r.T_delta)):.3f} N.m; "
          f"speed error {speed_error(r):.4f} m/s")
    assert r.fell_at is None
    assert abs(peak) < 2.75  # the paper's peak
    assert late < 0.75  # the paper's bound at 6.5 s
    assert speed_error(r) <= SPEED_TRACKING


def test_worst_rate_on_the_nonlinear_bicycle(nonlinear):
    scenario = scenarios.by_name("worst-rate", DIST / "schedule.json")
    r = nonlinear.run(scenario, paper_whipple())
    print(f"worst-rate: max |phi| {np.max(np.abs(r.phi_deg)):.3f} deg; speed error {speed_error(r):.4f} m/s; "
          f"max |T_drive| {np.max(np.abs(r.T_drive)):.2f} N.m")
    assert r.fell_at is None
    assert speed_error(r) <= SPEED_TRACKING


@pytest.mark.parametrize("start, end", [(1.0, 5.0), (5.0, 1.0)])
def test_speeding_up_and_braking_at_rho_it_stays_upright(nonlinear, start, end):
    rho = 0.5
    over = abs(end - start) / rho
    scenario = scenarios.Scenario(
        name=f"ramp {start}-{end}",
        description=f"v {start} -> {end} m/s at {rho} m/s^2, then held",
        duration=over + 4.0,
        v=scenarios.ramp(start, end, over),
        phi0_deg=1.0,
    )
    r = nonlinear.run(scenario, paper_whipple())
    worst = float(np.max(np.abs(r.phi_deg)))
    print(f"{start} -> {end} m/s at {rho} m/s^2: max |phi| {worst:.3f} deg, speed error {speed_error(r):.4f} m/s, "
          f"max |T_drive| {np.max(np.abs(r.T_drive)):.2f} N.m")
    assert r.fell_at is None
    assert worst <= 1.5  # upright throughout: within 1.5 times the initial 1 deg
    assert speed_error(r) <= SPEED_TRACKING


def test_a_roll_angle_sensor_bias_makes_it_ride_a_circle(nonlinear):
    """0.5 deg of roll bias at 1.7 m/s: the controller balances a lean, the bicycle turns."""
    bias = math.radians(0.5)
    scenario = scenarios.Scenario(name="bias", description="0.5 deg roll bias at 1.7 m/s", duration=40.0,
                                  v=scenarios.constant(1.7))
    r = nonlinear.run(scenario, paper_whipple(), sensor=lambda k, t, x: [x[0] + bias, *x[1:]])
    late = r.time >= 30.0
    xy = r.pose[late][:, :2]
    # A circle through the late positions (least squares: x^2 + y^2 + D x + E y + F = 0).
    a = np.column_stack([xy[:, 0], xy[:, 1], np.ones(len(xy))])
    d, e, f = np.linalg.lstsq(a, -(xy**2).sum(axis=1), rcond=None)[0]
    radius = math.sqrt(d * d / 4 + e * e / 4 - f)
    lean = float(np.mean(r.phi_deg[late]))
    print(f"0.5 deg roll bias at 1.7 m/s: lean {lean:.3f} deg, steer {np.degrees(np.mean(r.x[late, 1])):.3f} deg, "
          f"circle radius {radius:.2f} m")
    assert r.fell_at is None
    assert 1.0 < radius < 1000.0
