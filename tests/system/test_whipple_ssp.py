"""BicycleWhippleClosedLoop.ssp: its SystemStructure.ssd, and its run in fmpy.ssp, libcosim
and ecos against the master of riderless.nonlinear.

The SSP wires BicycleWhipple (the nonlinear bicycle, its speed a state), LPVController and
SpeedLoop by name, with the paper's test B at constant speed: released at -2.25 deg of roll
and 1.7 m/s, the speed loop holding v_ref = 1.7 m/s, 15 s. The plant carries the packaged
bicycle's Whipple parameters (paper-whipple for the paper's bicycle), the speed loop its
effective mass and rear wheel radius from the same parameters.

As in test_ssp.py, the importers are Jacobi masters, so each is compared with the Jacobi
variant of our master under the importer's own first exchange (fmpy.ssp: zeros; libcosim
and ecos: the initialized outputs). The binaries receive the same doubles in the same order
except for the times: fmpy.ssp and ecos accumulate t += h, libcosim counts integer
nanoseconds, so each hands the FMUs communication points an ulp or so away from our k*h,
and BicycleWhipple's error-controlled integrator steps over [t, t + h] with the step that
difference gives. What is left is rounding carried through 15 s of integration: measured
4.4e-16 (libcosim), 3.3e-16 (ecos), 4.2e-16 (fmpy.ssp) in the states (below 0.05 rad), so
IMPORTER_TOLERANCE = 1e-12, as in test_ssp.py, leaves three orders of magnitude for another
platform's libm while any exchange out of order (one step of delay: 0.09 deg) fails it.
The Gauss-Seidel master, which has no delay, is compared only within the delay's effect,
r*h of max |phi|.

fmpy.ssp starts every connection at 0: in its first step the speed loop sees v = 0, a
speed error of 1.7 m/s, and the next step drives with about 100 N.m (r_R m 2p 1.7), which
throws the speed 0.14 m/s above v_ref for a few steps (back within 0.05 m/s from 0.17 s
on). The speed tracking is therefore asserted after FMPY_SETTLING there, from the start
for libcosim and ecos, whose first step sees the initialized outputs.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
import zipfile

import numpy as np
import pytest

from riderless.gain_schedule import GainSchedule
from riderless.master import FmuFile
from riderless.nonlinear import NonlinearClosedLoop, effective_mass_of, whipple_parameters
from support.ssp_runs import PARAMETER_SET, SystemStructure, fmpy_parameter_set
from support.units import CONTROLLER_FMU, DIST, REPO_ROOT, SPEED_LOOP_FMU, WHIPPLE_FMU, WHIPPLE_SSP, built
from support.whipple_ssp_runs import (
    CONTROLLER,
    PLANT,
    SPEED_LOOP,
    plant_parameters,
    run_ecos,
    run_fmpy,
    run_libcosim,
    scenario_of,
)

IMPORTER_TOLERANCE = 1e-12  # rad, rad/s, m/s: rounding, see the module's docstring
SPEED_TRACKING = 0.05  # m/s: the bound on following the profile
FMPY_SETTLING = 0.5  # s: fmpy.ssp's zero first exchange kicks the speed (see above)
# Upright: never more than 5 % beyond the release roll (measured 0.01 % for libcosim and
# ecos; 1.7 % for fmpy.ssp, whose first steps hold no steer torque and a drive kick).
ROLL_OVERSHOOT = 1.05
PAPER_WHIPPLE = REPO_ROOT / "fmu" / "lpv" / "bicycles" / "paper-whipple.toml"
WHIPPLE_NAMES = (
    "w", "c", "lambda", "g", "r_R", "m_R", "I_Rxx", "I_Ryy", "x_B", "z_B", "m_B", "I_Bxx", "I_Byy",
    "I_Bzz", "I_Bxz", "x_H", "z_H", "m_H", "I_Hxx", "I_Hyy", "I_Hzz", "I_Hxz", "r_F", "m_F", "I_Fxx", "I_Fyy",
)


@pytest.fixture(scope="module")
def ssp_path():
    return built(WHIPPLE_SSP)


@pytest.fixture(scope="module")
def ssd(ssp_path) -> SystemStructure:
    return SystemStructure.read(ssp_path)


@pytest.fixture(scope="module")
def scenario(ssd):
    return scenario_of(ssd)


@pytest.fixture(scope="module")
def loop():
    return NonlinearClosedLoop(
        FmuFile.open(built(WHIPPLE_FMU)), FmuFile.open(built(CONTROLLER_FMU)), FmuFile.open(built(SPEED_LOOP_FMU))
    )


@pytest.fixture(scope="module")
def bicycle(ssd):
    return plant_parameters(ssd)


@pytest.fixture(scope="module")
def jacobi(loop, scenario, bicycle):
    return loop.run(scenario, bicycle, master="jacobi", initial_exchange="initialized")


@pytest.fixture(scope="module")
def gauss_seidel(loop, scenario, bicycle):
    return loop.run(scenario, bicycle)


@pytest.fixture(scope="module")
def delay_tolerance(scenario) -> float:
    """Relative bound on the Jacobi master's one-step delay: r*h."""
    return GainSchedule.load(built(DIST / "schedule.json")).settings["r"] * scenario.h


def start_values(fmu_path, names) -> dict[str, float]:
    from fmpy import read_model_description

    md = read_model_description(str(fmu_path))
    return {v.name: float(v.start) for v in md.modelVariables if v.name in names}


def assert_agrees(run, master_run, gauss_seidel_run, delay_tolerance: float, settling: float = 0.0) -> None:
    """Equal to the Jacobi master to rounding, to the Gauss-Seidel one within the delay's
    effect; the speed within SPEED_TRACKING of v_ref from `settling` on and the bicycle
    upright throughout."""
    to_master = float(np.max(np.abs(run.x - master_run.x)))
    speed_to_master = float(np.max(np.abs(run.v - master_run.v)))
    held = ~np.isnan(run.T_delta)  # libcosim observes no input after the last step
    torques = float(np.max(np.abs(run.T_delta[held] - master_run.T_delta[held])))
    drive = float(np.max(np.abs(run.T_drive[held] - master_run.T_drive[held])))
    phi_deg = np.degrees(run.x[:, 0])
    to_gs = float(np.max(np.abs(phi_deg - gauss_seidel_run.phi_deg)))
    scale = float(np.max(np.abs(gauss_seidel_run.phi_deg)))
    tracking = float(np.max(np.abs(run.v - master_run.v_ref)[run.time >= settling]))
    late = float(np.max(np.abs(phi_deg[run.time >= 10.0])))
    print(
        f"{run.importer}: max |x - Jacobi master| = {to_master:.3e}, |v - Jacobi| {speed_to_master:.3e}, "
        f"|T_delta - Jacobi| {torques:.3e} N.m, |T_drive - Jacobi| {drive:.3e} N.m; "
        f"max |phi - Gauss-Seidel master| = {to_gs:.4f} deg ({to_gs / scale:.2%} of max |phi|); "
        f"max |v - v_ref| from {settling} s {tracking:.4f} m/s; max |phi| {np.max(np.abs(phi_deg)):.4f} deg, from 10 s {late:.2e} deg"
    )
    for note in run.notes:
        print(f"  {note}")
    assert to_master <= IMPORTER_TOLERANCE
    assert speed_to_master <= IMPORTER_TOLERANCE
    assert torques <= 100 * IMPORTER_TOLERANCE  # T_delta = K x, |K| below 100 N.m/rad
    # T_drive = r_R m (2 p e + p² ∫e): r_R m 2p is 59.6 N.s for paper-whipple, below 100.
    assert drive <= 100 * IMPORTER_TOLERANCE
    assert to_gs <= delay_tolerance * scale
    assert tracking <= SPEED_TRACKING
    assert np.max(np.abs(phi_deg)) <= ROLL_OVERSHOOT * abs(math.degrees(master_run.scenario.phi0))
    assert late < 0.1  # upright: the paper's "about 0.1 deg after 10 s"


# --------------------------------------------------------------------------- the SSD


def test_ssd_validates_against_the_ssp_schema(ssp_path):
    from fmpy.ssp.ssd import read_ssd

    read_ssd(str(ssp_path), validate=True)


def test_components_are_the_built_fmus(ssp_path, ssd):
    files = {PLANT: WHIPPLE_FMU, CONTROLLER: CONTROLLER_FMU, SPEED_LOOP: SPEED_LOOP_FMU}
    assert ssd.components == {name: f"resources/{path.name}" for name, path in files.items()}
    with zipfile.ZipFile(ssp_path) as archive:
        for name, dist_file in files.items():
            embedded = hashlib.sha256(archive.read(ssd.components[name])).hexdigest()
            assert embedded == hashlib.sha256(built(dist_file).read_bytes()).hexdigest(), name


def test_every_connection_is_by_name(ssd, loop):
    descriptions = {
        PLANT: loop.plant.model_description,
        CONTROLLER: loop.controller.model_description,
        SPEED_LOOP: loop.speed_loop.model_description,
    }

    def names(component, causality):
        return {v.name for v in descriptions[component].modelVariables if v.causality == causality}

    by_name = {
        (a, var, b, var)
        for a in descriptions
        for b in descriptions
        if a != b
        for var in names(a, "output") & names(b, "input")
    }
    expected = {
        *((PLANT, s, CONTROLLER, s) for s in ("phi", "delta", "phi_dot", "delta_dot", "v")),
        (CONTROLLER, "T_delta", PLANT, "T_delta"),
        (PLANT, "v", SPEED_LOOP, "v"),
        (SPEED_LOOP, "T_drive", PLANT, "T_drive"),
    }
    assert by_name == expected
    assert ssd.connections == expected
    # Only wired variables are connectors (fmpy.ssp wires an undriven input connector to a
    # stale connection): v_ref and a_ref keep their parameter-set and start values.
    assert ssd.connectors[SPEED_LOOP] == {"v": "input", "T_drive": "output"}


def test_the_bicycle_is_the_packaged_ones_whipple_parameters(ssd):
    expected = whipple_parameters(DIST)
    assert expected is not None, "the SSP is written only for a bicycle with Whipple parameters"
    if not expected:  # the benchmark: BicycleWhipple's own defaults
        expected = start_values(WHIPPLE_FMU, WHIPPLE_NAMES)
    assert set(expected) == set(WHIPPLE_NAMES)
    bicycle = plant_parameters(ssd)
    assert bicycle == expected  # the very doubles: the SSD writes shortest round-trip decimals
    if json_bicycle_is_paper():
        assert bicycle == tomllib.loads(PAPER_WHIPPLE.read_text())["whipple"]


def json_bicycle_is_paper() -> bool:
    import json

    analysis = DIST / "bicycle.json"
    return not analysis.exists() or json.loads(analysis.read_text())["bicycle"] == "paper"


def test_the_speed_loop_has_the_bicycles_mass_and_radius(ssd):
    bicycle = plant_parameters(ssd)
    speed_loop = ssd.parameters[SPEED_LOOP]
    # Computed in Rust by packaging (speedloop::effective_mass), equal to the double the
    # Python master computes (riderless.nonlinear.effective_mass_of): one arithmetic.
    assert speed_loop["m"] == effective_mass_of(bicycle)
    assert 15.0 < speed_loop["m"] < 100.0  # kg: a bicycle (paper-whipple: 19.35 kg, 21.86 with its wheels' spin)
    assert speed_loop["r_R"] == bicycle["r_R"]
    assert speed_loop["v_ref"] == 1.7
    assert set(speed_loop) == {"m", "r_R", "v_ref"}


def test_speed_loops_defaults_are_the_benchmark_bicycles():
    benchmark = start_values(WHIPPLE_FMU, WHIPPLE_NAMES)  # BicycleWhipple's defaults: the benchmark
    defaults = start_values(SPEED_LOOP_FMU, ("m", "r_R", "pole"))
    assert defaults["m"] == effective_mass_of(benchmark)
    assert defaults["r_R"] == benchmark["r_R"] == 0.3
    assert defaults["pole"] == 4.0


def test_parameter_set_and_experiment(ssd):
    assert ssd.parameter_set_names == {PARAMETER_SET}
    assert math.isclose(ssd.parameters[PLANT]["phi_0"], math.radians(-2.25), rel_tol=1e-15)
    assert ssd.parameters[PLANT]["v_0"] == 1.7
    assert CONTROLLER not in ssd.parameters or not ssd.parameters[CONTROLLER]  # its v is wired
    assert ssd.stop_time == 15.0


# --------------------------------------------------------------------------- the importers


def test_libcosim_agrees_with_the_masters(ssp_path, scenario, jacobi, gauss_seidel, delay_tolerance):
    assert_agrees(run_libcosim(ssp_path, scenario), jacobi, gauss_seidel, delay_tolerance)


def test_ecos_agrees_with_the_masters(ssp_path, scenario, jacobi, gauss_seidel, delay_tolerance):
    assert_agrees(run_ecos(ssp_path, scenario), jacobi, gauss_seidel, delay_tolerance)


def test_fmpy_ssp_agrees_with_the_masters(ssp_path, scenario, loop, bicycle, gauss_seidel, delay_tolerance):
    """fmpy.ssp with the SSD's own values as `parameter_set` (simulate_ssp ignores inline
    bindings), compared with the Jacobi master whose first exchange is zeros: step 0 holds
    no torque, and the speed loop sees v = 0 there (hence FMPY_SETTLING)."""
    run = run_fmpy(ssp_path, scenario, parameter_set=fmpy_parameter_set(ssp_path))
    same_semantics = loop.run(scenario, bicycle, master="jacobi", initial_exchange="zeros")
    assert_agrees(run, same_semantics, gauss_seidel, delay_tolerance, settling=FMPY_SETTLING)


def test_gauss_seidel_and_jacobi_masters_differ_by_the_delay_only(jacobi, gauss_seidel, delay_tolerance):
    difference = float(np.max(np.abs(jacobi.phi_deg - gauss_seidel.phi_deg)))
    scale = float(np.max(np.abs(gauss_seidel.phi_deg)))
    speed = float(np.max(np.abs(jacobi.v - gauss_seidel.v)))
    tracking = float(np.max(np.abs(gauss_seidel.v - gauss_seidel.v_ref)))
    print(
        f"nonlinear SSP scenario: Gauss-Seidel vs Jacobi max |delta phi| {difference:.4f} deg "
        f"({difference / scale:.2%}), max |delta v| {speed:.2e} m/s; Gauss-Seidel max |v - v_ref| {tracking:.2e} m/s"
    )
    assert 1e-6 < difference <= delay_tolerance * scale
    assert gauss_seidel.fell_at is None and jacobi.fell_at is None
    assert tracking <= SPEED_TRACKING
