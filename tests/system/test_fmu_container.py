"""fmu-manipulation-toolbox's container: both FMUs combined into one FMU
(`fmucontainer`), run by fmpy, equal the Jacobi master.

The container exposes T_phi and v as its inputs and wires the loop inside; with
`-auto-parameter` it exposes the plant's initial state as `bicyclelpv.phi_0` ...,
set here to start test C from a roll angle of 1.5 deg. Its
internal master is Jacobi (every embedded FMU reads the others' outputs of the
previous point), so it is compared with riderless.master's Jacobi run, to 1e-12:
the same FMU binaries compute the same floating-point operations.
"""

from __future__ import annotations

import dataclasses
import shutil
import subprocess
import sys
from pathlib import Path

import fmpy
import numpy as np

from riderless import scenarios
from support.units import BICYCLE_FMU, CONTROLLER_FMU, built

FMUCONTAINER = Path(sys.executable).parent / "fmucontainer"
STATES = ["phi", "delta", "phi_dot", "delta_dot"]
# The container's own interface: the speed and the disturbance in, roll and command out.
DESCRIPTION = "\n".join(
    ["rule;from_fmu;from_port;to_fmu;to_port", "FMU;BicycleLPV.fmu;;;", "FMU;LPVController.fmu;;;",
     "INPUT;;T_phi;BicycleLPV.fmu;T_phi", "INPUT;;v;BicycleLPV.fmu;v", "INPUT;;v;LPVController.fmu;v",
     "OUTPUT;BicycleLPV.fmu;phi;;phi", "OUTPUT;LPVController.fmu;T_delta;;T_delta"]
    + [f"LINK;BicycleLPV.fmu;{s};LPVController.fmu;{s}" for s in STATES]
    + ["LINK;LPVController.fmu;T_delta;BicycleLPV.fmu;T_delta", ""]
)


def test_the_container_of_both_fmus_equals_the_jacobi_master(tmp_path, closed_loop):
    for fmu in (BICYCLE_FMU, CONTROLLER_FMU):
        shutil.copy(built(fmu), tmp_path)
    (tmp_path / "loop.csv").write_text(DESCRIPTION)
    scenario = dataclasses.replace(scenarios.C, phi0_deg=1.5)
    run = subprocess.run([str(FMUCONTAINER), "-container", f"loop.csv:{scenario.h}", "-fmu-directory", str(tmp_path),
                          "-auto-parameter"],
                         capture_output=True, text=True, timeout=300)
    container = tmp_path / "loop.fmu"
    assert run.returncode == 0 and container.is_file(), run.stdout + run.stderr

    steps = int(round(scenario.duration / scenario.h))
    t = np.arange(steps + 1) * scenario.h
    signals = np.zeros(steps + 1, dtype=[("time", float), ("v", float), ("T_phi", float)])
    signals["time"], signals["v"] = t, [scenario.v(x) for x in t]
    signals["T_phi"] = [scenario.T_phi(x) for x in t]
    result = fmpy.simulate_fmu(str(container), stop_time=scenario.duration, step_size=scenario.h,
                               output_interval=scenario.h, input=signals, output=["phi", "T_delta"],
                               start_values={"bicyclelpv.phi_0": scenario.phi0})
    jacobi = closed_loop.run(scenario, master="jacobi")
    assert len(result) == len(jacobi.time) == steps + 1
    difference = np.abs(result["phi"] - jacobi.x[:, 0]).max()
    print(f"fmucontainer: max |phi - Jacobi master| = {difference:.3e} rad over {steps} steps")
    assert difference <= 1e-12
    assert result["phi"][0] == scenario.phi0, "the initial state set through the container's parameter"
    assert np.degrees(np.abs(result["phi"]).max()) > 1.0, "the slap must move the bicycle"
