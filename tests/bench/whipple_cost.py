"""The cost of BicycleWhipple where campaigns feel it: 12 s of Co-Simulation at h = 10 ms (test
C's length) and one Model Exchange derivative evaluation, through the C ABI as fmpy calls it.

Not a test: run `.venv/bin/python tests/bench/whipple_cost.py [path/to/BicycleWhipple.fmu]`.
- Co-Simulation: the benchmark bicycle from 5 m/s, slapped with 26 N.m for 0.05 s (it is
  self-stable there, so no controller is needed to stay upright), 1200 doSteps; CPU time of
  the whole loop (the fmpy calls included), median and minimum of REPS runs on fresh instances,
  and the integrator's right-hand-side evaluations per step as the FMU cannot report them:
  12 per DOP853 step, one step per communication step at 10 ms (the integrator's tests).
- Model Exchange: fmi2SetContinuousStates + fmi2GetDerivatives, against a bare fmpy call
  (fmi2GetContinuousStates) in the same run, best of REPS; their difference bounds the
  derivative evaluation from above. fmpy's ctypes calls cost about a microsecond each, so
  the difference is rough: tests/bench/whipple_me.c times the same calls from C.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from ctypes import c_double
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave

REPO_ROOT = Path(__file__).resolve().parents[2]


def co_simulation(unzipdir, md, vr) -> float:
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="bench-cs")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.setReal([vr["v_0"]], [5.0])
    s.enterInitializationMode()
    s.exitInitializationMode()
    start = time.process_time()
    for k in range(1200):
        s.setReal([vr["T_phi"]], [26.0 if k < 5 else 0.0])
        s.doStep(k * 0.01, 0.01)
    spent = time.process_time() - start
    s.terminate()
    s.freeInstance()
    return spent


def model_exchange(unzipdir, md, reps: int, n: int = 20000) -> tuple[float, float]:
    m = FMU2Model(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.modelExchange.modelIdentifier,
                  instanceName="bench-me")
    m.instantiate()
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.exitInitializationMode()
    m.newDiscreteStates()
    m.enterContinuousTimeMode()
    x = (c_double * 10)(0.0, 0.0, 0.0, 0.1, 0.05, 0.0, 0.0, 0.2, -0.1, -7.0)
    dx = (c_double * 10)()
    evaluation, bare = [], []
    for _ in range(reps):
        start = time.perf_counter()
        for _ in range(n):
            m.setContinuousStates(x, 10)
            m.getDerivatives(dx, 10)
        evaluation.append((time.perf_counter() - start) / n)
        start = time.perf_counter()
        for _ in range(n):
            m.getContinuousStates(x, 10)
        bare.append((time.perf_counter() - start) / n)
    m.terminate()
    m.freeInstance()
    return min(evaluation), min(bare)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("fmu", nargs="?", type=Path, default=REPO_ROOT / "dist" / "BicycleWhipple.fmu")
    parser.add_argument("--reps", type=int, default=5)
    args = parser.parse_args()
    md = read_model_description(str(args.fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(str(args.fmu), unzipdir=tempfile.mkdtemp(prefix="whipple-bench-"))
    runs = [co_simulation(unzipdir, md, vr) for _ in range(args.reps)]
    print(f"Co-Simulation, 12 s at h = 10 ms: CPU median {statistics.median(runs) * 1e3:.1f} ms, "
          f"min {min(runs) * 1e3:.1f} ms over {args.reps} runs (target <= 60 ms)")
    evaluation, bare = model_exchange(unzipdir, md, args.reps)
    print(f"Model Exchange, setContinuousStates + getDerivatives: {evaluation * 1e6:.2f} us; a bare fmpy call "
          f"{bare * 1e6:.2f} us; so one evaluation costs at most {(evaluation - bare) * 1e6:.2f} us (target <= 2 us)")


if __name__ == "__main__":
    main()
