#!/usr/bin/env python3
"""Time synth against the same LMIs in CVXPY + Clarabel, side by side in one run.

usage: compare.py [--grids 100 1000] [--reps 3] [--synth PATH] [--python PATH]

For each grid N it first runs `synth --problem-out` once (warm-up, and the
scaled plant data the CVXPY script reads), then alternates the two tools
--reps times. Both are timed end to end as a user runs them: a fresh process,
wall clock, from start to exit. synth's run includes the controllability
scan, the build, the solve, the verification and writing the schedule;
the CVXPY run includes starting Python and importing CVXPY, modelling,
compiling and solving (its in-script build + solve time is shown too).
Prints medians and ratios as a Markdown table.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def timed(cmd, env):
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    return time.perf_counter() - start, proc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grids", type=int, nargs="+", default=[100, 1000])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--synth", default=os.path.join(HERE, "..", "..", "target", "release", "synth"))
    ap.add_argument("--python", default=sys.executable)
    args = ap.parse_args()
    # One BLAS thread for both: the dense blocks are 4x4 to 8x8, where threads only add overhead.
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.grids:
            problem = os.path.join(tmp, f"problem-{n}.json")
            out = os.path.join(tmp, f"schedule-{n}.json")
            synth_cmd = [args.synth, "--grid", str(n), "--quiet", "--out", out]
            _, warm = timed(synth_cmd + ["--problem-out", problem], env)
            if warm.returncode != 0:
                sys.exit(f"synth --grid {n} failed:\n{warm.stderr}")
            ref_cmd = [args.python, os.path.join(HERE, "cvxpy_reference.py"), problem]
            s_wall, s_solve, s_iter, c_wall, c_inner, c_solve, c_iter, c_status = [], [], [], [], [], [], [], set()
            for rep in range(args.reps):
                wall, proc = timed(synth_cmd, env)
                if proc.returncode != 0:
                    sys.exit(f"synth --grid {n} failed:\n{proc.stderr}")
                m = re.search(r"clarabel (\w+) in (\d+) iterations, build ([\d.]+) s, solve ([\d.]+) s", proc.stderr)
                s_wall.append(wall)
                s_solve.append(float(m.group(4)))
                s_iter.append(int(m.group(2)))
                wall, proc = timed(ref_cmd, env)
                res = json.loads(proc.stdout.strip().splitlines()[-1])
                c_wall.append(wall)
                c_inner.append(res["build_and_solve_s"])
                c_solve.append(res["solve_time_s"])
                c_iter.append(res["iterations"])
                c_status.add(res["status"])
                print(
                    f"N={n} rep {rep + 1}: synth {s_wall[-1]:.2f} s (solve {s_solve[-1]:.2f} s, {s_iter[-1]} it); "
                    f"cvxpy {c_wall[-1]:.2f} s (build+solve {c_inner[-1]:.2f} s, solve {c_solve[-1]:.2f} s, "
                    f"{c_iter[-1]} it, {res['status']})",
                    file=sys.stderr,
                    flush=True,
                )
            med = statistics.median
            rows.append(
                (n, med(s_wall), med(s_solve), med(s_iter), med(c_wall), med(c_inner), med(c_solve), med(c_iter),
                 "/".join(sorted(c_status)))
            )
    print(f"medians of {args.reps} runs, OPENBLAS_NUM_THREADS=1, {os.cpu_count()} cores\n")
    print("| N | synth end to end (s) | synth Clarabel solve (s) | synth iterations | CVXPY end to end (s) "
          "| CVXPY build + solve in script (s) | CVXPY Clarabel solve (s) | CVXPY iterations | CVXPY status "
          "| speed-up end to end | speed-up vs in-script |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|")
    for n, sw, ss, si, cw, ci, cs, cit, st in rows:
        print(f"| {n} | {sw:.2f} | {ss:.2f} | {si:.0f} | {cw:.2f} | {ci:.2f} | {cs:.2f} | {cit:.0f} | {st} "
              f"| {cw / sw:.1f}× | {ci / sw:.1f}× |")


if __name__ == "__main__":
    main()
