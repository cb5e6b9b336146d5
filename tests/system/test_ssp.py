"""BicycleClosedLoop.ssp: its SystemStructure.ssd, and its run in fmpy.ssp, libcosim and ecos
against the master of riderless.master.

All three importers are Jacobi masters (see tests/ssp_runs.py): the plant holds
over [t_k, t_k + h) the command computed from x(t_{k-1}). So each importer is
compared with the Jacobi variant of our master under the importer's own
semantics, where the same binaries receive the same doubles in the same order:
tolerance 1e-12 rad (the states are below 0.05 rad; what is left is libcosim's
integer-nanosecond clock, which hands the FMUs times an ulp away from k*h, as in
bicycle/test_importers.py). The Gauss-Seidel master, which has no delay, is
compared with them only within the delay's effect: r*h of max |phi| (r the
schedule's eigenvalue radius, h the step; see test_closed_loop.py).

The initial state is the plant's parameter bicycle.phi_0: libcosim applies SSD
values to inputs and parameters only, so with it every importer starts where the
SSD says. fmpy.ssp wires an unconnected input to a stale connection, so the SSD
lists connectors for connected variables only.
"""

from __future__ import annotations

import hashlib
import math
import zipfile

import numpy as np
import pytest

from riderless.gain_schedule import GainSchedule
from support.ssp_runs import (
    CONTROLLER,
    PARAMETER_SET,
    PLANT,
    SystemStructure,
    fmpy_parameter_set,
    run_ecos,
    run_fmpy,
    run_libcosim,
)
from support.units import BICYCLE_FMU, CONTROLLER_FMU

IMPORTER_TOLERANCE = 1e-12  # rad, rad/s


@pytest.fixture(scope="module")
def ssd(ssp_path) -> SystemStructure:
    return SystemStructure.read(ssp_path)


@pytest.fixture(scope="module")
def scenario(ssd):
    return ssd.scenario()


@pytest.fixture(scope="module")
def jacobi(closed_loop, scenario):
    return closed_loop.run(scenario, master="jacobi", initial_exchange="initialized")


@pytest.fixture(scope="module")
def gauss_seidel(closed_loop, scenario):
    return closed_loop.run(scenario)


@pytest.fixture(scope="module")
def delay_tolerance(schedule_json, scenario) -> float:
    """Relative bound on the Jacobi master's one-step delay: r*h."""
    return GainSchedule.load(schedule_json).settings["r"] * scenario.h


def assert_agrees(run, jacobi_run, gauss_seidel_run, delay_tolerance: float) -> None:
    """Equal to the Jacobi master to rounding; to the Gauss-Seidel one within the delay's effect."""
    to_jacobi = float(np.max(np.abs(run.x - jacobi_run.x)))
    held = ~np.isnan(run.T_delta)  # libcosim observes no command after the last step
    torque_to_jacobi = float(np.max(np.abs(run.T_delta[held] - jacobi_run.T_delta[held])))
    to_gs = float(np.max(np.abs(np.degrees(run.x[:, 0]) - gauss_seidel_run.phi_deg)))
    scale = float(np.max(np.abs(gauss_seidel_run.phi_deg)))
    print(
        f"{run.importer}: max |x - Jacobi master| = {to_jacobi:.3e}, |T_delta - Jacobi| {torque_to_jacobi:.3e}; "
        f"max |phi - Gauss-Seidel master| = {to_gs:.4f} deg ({to_gs / scale:.2%} of max |phi|)"
    )
    for note in run.notes:
        print(f"  {note}")
    assert to_jacobi <= IMPORTER_TOLERANCE
    assert torque_to_jacobi <= 100 * IMPORTER_TOLERANCE  # T_delta = K x, |K| below 100 N.m/rad
    assert to_gs <= delay_tolerance * scale


# --------------------------------------------------------------------------- the SSD


def test_ssd_validates_against_the_ssp_schema(ssp_path):
    from fmpy.ssp.ssd import read_ssd

    read_ssd(str(ssp_path), validate=True)  # raises with the schema's message


def test_components_are_the_built_fmus(ssp_path, ssd):
    assert ssd.components == {PLANT: "resources/BicycleLPV.fmu", CONTROLLER: "resources/LPVController.fmu"}
    with zipfile.ZipFile(ssp_path) as archive:
        for name, dist_file in ((PLANT, BICYCLE_FMU), (CONTROLLER, CONTROLLER_FMU)):
            embedded = hashlib.sha256(archive.read(ssd.components[name])).hexdigest()
            built = hashlib.sha256(dist_file.read_bytes()).hexdigest()
            assert embedded == built, f"{name} is not dist/{dist_file.name}"


def test_every_output_is_wired_to_the_same_named_input(ssd, closed_loop):
    descriptions = {PLANT: closed_loop.plant.model_description, CONTROLLER: closed_loop.controller.model_description}

    def names(component, causality):
        return {v.name for v in descriptions[component].modelVariables if v.causality == causality}

    expected = {
        (a, var, b, var)
        for a, b in ((PLANT, CONTROLLER), (CONTROLLER, PLANT))
        for var in names(a, "output") & names(b, "input")
    }
    assert expected == {
        *((PLANT, s, CONTROLLER, s) for s in ("phi", "delta", "phi_dot", "delta_dot")),
        (CONTROLLER, "T_delta", PLANT, "T_delta"),
    }
    assert ssd.connections == expected


def test_parameter_set_and_experiment(ssd):
    assert ssd.parameter_set_names == {PARAMETER_SET}
    assert math.isclose(ssd.parameters[PLANT]["phi_0"], math.radians(-2.25), rel_tol=1e-15)
    assert ssd.parameters[PLANT]["v"] == 1.7 and ssd.parameters[CONTROLLER]["v"] == 1.7
    assert ssd.stop_time == 15.0


# --------------------------------------------------------------------------- the importers


def test_ecos_agrees_with_the_masters(ssp_path, scenario, jacobi, gauss_seidel, delay_tolerance):
    assert_agrees(run_ecos(ssp_path, scenario), jacobi, gauss_seidel, delay_tolerance)


def test_libcosim_agrees_with_the_masters(ssp_path, scenario, jacobi, gauss_seidel, delay_tolerance):
    assert_agrees(run_libcosim(ssp_path, scenario), jacobi, gauss_seidel, delay_tolerance)


def test_libcosim_applies_the_ssd_initial_roll_angle(ssp_path, scenario):
    # The SSD sets bicycle.phi_0, a parameter, which libcosim applies (it refused the
    # output phi before the initial state became parameters).
    run = run_libcosim(ssp_path, scenario)
    assert abs(run.x[1, 0] - scenario.phi0) < 0.01 * abs(scenario.phi0)


def test_fmpy_ssp_agrees_with_the_masters(ssp_path, scenario, closed_loop, gauss_seidel, delay_tolerance):
    """fmpy.ssp with the SSD's own values as `parameter_set` (simulate_ssp ignores inline bindings).

    simulate_ssp starts every connection at 0, so the first step sees zeros: it is
    compared with the Jacobi master whose first exchange is zeros.
    """
    run = run_fmpy(ssp_path, scenario, parameter_set=fmpy_parameter_set(ssp_path))
    same_semantics = closed_loop.run(scenario, master="jacobi", initial_exchange="zeros")
    assert_agrees(run, same_semantics, gauss_seidel, delay_tolerance)


def test_gauss_seidel_and_jacobi_masters_differ_by_the_delay_only(jacobi, gauss_seidel, delay_tolerance):
    difference = float(np.max(np.abs(jacobi.phi_deg - gauss_seidel.phi_deg)))
    scale = float(np.max(np.abs(gauss_seidel.phi_deg)))
    late = float(np.max(np.abs(gauss_seidel.phi_deg[gauss_seidel.time >= 10.0])))
    print(
        f"SSP scenario: Gauss-Seidel vs Jacobi max |delta phi| {difference:.4f} deg ({difference / scale:.2%}); "
        f"Gauss-Seidel |phi| after 10 s <= {late:.4f} deg"
    )
    assert 1e-6 < difference <= delay_tolerance * scale
