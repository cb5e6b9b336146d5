"""Median cost of one communication step of an fmpy-driven BicycleLPV loop.

Not a test: run `.venv/bin/python tests/bench/fmpy_loop.py [path/to/BicycleLPV.fmu]`.
Two loops, each repeated several times on a fresh instance:
  - doStep only (inputs fixed at v = 3.6 m/s, so the cached discretization is reused);
  - setReal(inputs) + doStep + getReal(states), with v changing every step
    (the FMU re-discretizes at every step: the expensive, realistic case),
    and the same with v constant.
Prints the median (and the spread) of the per-step cost over the repetitions.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

REPO_ROOT = Path(__file__).resolve().parents[2]
STATES = ("phi", "delta", "phi_dot", "delta_dot")
INPUTS = ("T_delta", "T_phi", "v")


def new_instance(unzipdir, md, name):
    fmu = FMU2Slave(
        guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu


def loop_do_step(fmu, vr, n_steps, h):
    fmu.setReal([vr["v"], vr["T_delta"]], [3.6, 0.01])
    t = 0.0
    start = time.perf_counter()
    for _ in range(n_steps):
        fmu.doStep(t, h)
        t += h
    return time.perf_counter() - start


def loop_set_step_get(fmu, vr, n_steps, h, vary_speed):
    input_vrs = [vr[n] for n in INPUTS]
    state_vrs = [vr[n] for n in STATES]
    t = 0.0
    start = time.perf_counter()
    for k in range(n_steps):
        # Inside the self-stable window (3.3-4.0 m/s), so the states stay bounded over long runs.
        v = 3.5 + 0.3 * (k % 1000) / 1000 if vary_speed else 3.6
        fmu.setReal(input_vrs, [0.01, 0.0, v])
        fmu.doStep(t, h)
        fmu.getReal(state_vrs)
        t += h
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("fmu", nargs="?", default=str(REPO_ROOT / "dist" / "BicycleLPV.fmu"))
    parser.add_argument("--steps", type=int, default=20_000, help="steps per repetition")
    parser.add_argument("--repetitions", type=int, default=7)
    args = parser.parse_args()

    if not Path(args.fmu).is_file():
        print(f"{args.fmu} not found: build it with `bash packaging/build.sh`", file=sys.stderr)
        return 2
    md = read_model_description(args.fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    h = 0.01
    loops = {
        "doStep only": lambda fmu: loop_do_step(fmu, vr, args.steps, h),
        "setReal + doStep + getReal, v constant": lambda fmu: loop_set_step_get(fmu, vr, args.steps, h, False),
        "setReal + doStep + getReal, v changing": lambda fmu: loop_set_step_get(fmu, vr, args.steps, h, True),
    }
    with tempfile.TemporaryDirectory() as tmp:
        unzipdir = extract(args.fmu, unzipdir=tmp)
        print(f"{args.fmu}: {args.repetitions} repetitions x {args.steps} steps, h = {h} s")
        for label, loop in loops.items():
            per_step = []
            for rep in range(args.repetitions):
                fmu = new_instance(unzipdir, md, f"bench-{rep}")
                per_step.append(loop(fmu) / args.steps)
                fmu.terminate()
                fmu.freeInstance()
            median = statistics.median(per_step)
            print(
                f"  {label:42s} median {median * 1e6:8.3f} us/step "
                f"(min {min(per_step) * 1e6:.3f}, max {max(per_step) * 1e6:.3f})"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
