"""What an importer pays per FMI call, through the C ABI: BicycleLPV and LPVController against the
Reference-FMUs' Dahlquist (../shared/yardsticks/Dahlquist, a minimal C FMU) in the same run.

Not a test: `.venv/bin/python tests/bench/c_abi.py [--dist dist] [--rounds 5] [--calls 1000000]`.
Compiles tests/bench/c_abi.c, loads each unit's linux64 binary with dlopen as an importer does,
and times in thread CPU time, per call: a cached fmi2DoStep (inputs held: BicycleLPV at 3.7 m/s,
inside the paper bicycle's self-stable window, with a constant steer torque, so the state sits
at a nonzero equilibrium and no subnormal numbers are timed); fmi2SetReal of a new speed and
fmi2DoStep (a new exact discretization every step, as test C); the same with an unchanged speed;
fmi2SetReal of one input; fmi2GetReal of one output and of every Real. Each (unit, scenario) runs
once per round in a fresh process, the rounds alternating the units; the table gives the median
and minimum over the rounds and the median as a ratio to Dahlquist's doStep of the same run
(the machines here are shared: ratios measured side by side, not absolute times, are the figure).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description

REPO_ROOT = Path(__file__).resolve().parents[2]
YARDSTICK = REPO_ROOT.parent / "shared" / "yardsticks" / "Dahlquist"


@dataclass
class Unit:
    name: str
    library: Path
    guid: str
    vr: dict[str, int]
    reals: int
    start: dict[str, float] = field(default_factory=dict)
    step: float = 0.01

    def args(self, scenario: str, calls: int, *extra: str) -> list[str]:
        values = [f"{self.vr[n]}={x!r}" for n, x in self.start.items()]
        return [str(self.library), self.guid, scenario, str(calls), *values, "step", repr(self.step),
                "all", str(self.reals), *extra]


def unit_from(path: Path, folder: Path, start: dict[str, float], step: float = 0.01) -> Unit:
    """A unit's linux64 binary extracted from its .fmu (or an extracted folder), with its GUID."""
    md = read_model_description(str(path))
    identifier = md.coSimulation.modelIdentifier
    library = folder / f"{identifier}.so"
    if path.is_dir():
        library = path / "binaries" / "linux64" / f"{identifier}.so"
    else:
        with zipfile.ZipFile(path) as archive:
            library.write_bytes(archive.read(f"binaries/linux64/{identifier}.so"))
    reals = [v.valueReference for v in md.modelVariables if v.type == "Real"]
    if sorted(reals) != list(range(len(reals))):
        raise SystemExit(f"{path}: the Real value references are not 0..{len(reals) - 1}; get_all assumes they are")
    return Unit(identifier, library, md.guid, {v.name: v.valueReference for v in md.modelVariables}, len(reals),
                start, step)


def cases(dahlquist: Unit, bicycle: Unit, controller: Unit) -> list[tuple[str, Unit, str, list[str]]]:
    """(label, unit, scenario, extra arguments): what is timed."""
    out = [("Dahlquist doStep", dahlquist, "do_step", ["output", str(dahlquist.vr["x"])]),
           ("Dahlquist getReal one", dahlquist, "get_one", ["output", str(dahlquist.vr["x"])]),
           ("Dahlquist getReal all", dahlquist, "get_all", ["output", str(dahlquist.vr["x"])])]
    b = bicycle.vr
    out += [("BicycleLPV doStep (cached)", bicycle, "do_step", ["output", str(b["phi"])]),
            ("BicycleLPV setReal v (same) + doStep", bicycle, "same_input", ["input", str(b["v"]), "output", str(b["phi"])]),
            ("BicycleLPV setReal v (new) + doStep", bicycle, "new_input",
             ["input", str(b["v"]), "span", "0.6", "output", str(b["phi"])]),
            ("BicycleLPV setReal T_delta", bicycle, "set_one", ["input", str(b["T_delta"]), "output", str(b["phi"])]),
            ("BicycleLPV getReal one", bicycle, "get_one", ["output", str(b["phi"])]),
            (f"BicycleLPV getReal all ({bicycle.reals})", bicycle, "get_all", ["output", str(b["phi"])])]
    c = controller.vr
    out += [("LPVController doStep (cached)", controller, "do_step", ["output", str(c["T_delta"])]),
            ("LPVController setReal phi", controller, "set_one", ["input", str(c["phi"]), "output", str(c["T_delta"])]),
            ("LPVController getReal one", controller, "get_one", ["output", str(c["T_delta"])]),
            (f"LPVController getReal all ({controller.reals})", controller, "get_all", ["output", str(c["T_delta"])])]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dist", type=Path, default=REPO_ROOT / "dist", help="the built FMUs (default %(default)s)")
    parser.add_argument("--yardstick", type=Path, default=YARDSTICK, help="the extracted Dahlquist FMU (default %(default)s)")
    parser.add_argument("--rounds", type=int, default=5, help="processes per (unit, scenario) (default %(default)s)")
    parser.add_argument("--calls", type=int, default=1_000_000, help="calls timed per process (default %(default)s)")
    args = parser.parse_args(argv)
    for path in (args.dist / "BicycleLPV.fmu", args.dist / "LPVController.fmu", args.yardstick / "modelDescription.xml"):
        if not path.exists():
            print(f"c_abi: error: {path} does not exist (build with `bash packaging/build.sh`; the yardstick "
                  f"is described in ../shared/yardsticks/README.md)", file=sys.stderr)
            return 2
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        harness = folder / "c_abi"
        subprocess.run(["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(harness),
                        str(Path(__file__).with_name("c_abi.c")), "-ldl"], check=True)
        dahlquist = unit_from(args.yardstick, folder, {}, step=0.1)  # its own fixed solver step
        bicycle = unit_from(args.dist / "BicycleLPV.fmu", folder, {"v": 3.7, "T_delta": 0.01})
        controller = unit_from(args.dist / "LPVController.fmu", folder, {"phi": 0.01, "v": 2.0})
        timed = cases(dahlquist, bicycle, controller)
        results: dict[str, list[float]] = {label: [] for label, *_ in timed}
        for r in range(args.rounds):
            for label, unit, scenario, extra in timed:
                run = subprocess.run([str(harness), *unit.args(scenario, args.calls, *extra)],
                                     capture_output=True, text=True, timeout=600)
                if run.returncode != 0:
                    print(f"c_abi: error: {label}: exit {run.returncode}: {run.stderr.strip()}", file=sys.stderr)
                    return 1
                results[label].append(float(run.stdout.split()[0]))
            print(f"round {r + 1}/{args.rounds} done", file=sys.stderr)
    yardstick = statistics.median(results["Dahlquist doStep"])
    print(f"{args.calls} calls per process, {args.rounds} rounds, thread CPU time per call (ns)")
    print(f"{'':44} {'median':>9} {'min':>9} {'median / Dahlquist doStep':>26}")
    for label, times in results.items():
        print(f"{label:44} {statistics.median(times):9.1f} {min(times):9.1f} {statistics.median(times) / yardstick:26.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
