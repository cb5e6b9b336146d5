#!/usr/bin/env python3
"""The same LMIs as `synth`, written in CVXPY and solved with Clarabel.

Reads the scaled plant data that `synth --problem-out FILE` writes (so the
plant has one definition, in fmu/bicycle/src/plant.rs) and poses, on the same
grid with the same margins, normalization, objective and tolerances:
  Y_j >= I, (10) and (11) with margin eps at every grid point,
  (9) with +-rho at both ends of every segment, plus 2*alpha*Y,
  and for the actuator-bound objective [[mu_j, K_j], [K_j', Y_j]] >= 0,
  minimize 1/(N+1) * sum_j (mu_j + reg * trace Y_j)   (synth's lmi::build).
Prints one JSON line: status, times (build = CVXPY modelling + compilation),
iterations and the objective.
"""
import json
import sys
import time

T_START = time.perf_counter()
import cvxpy as cp  # noqa: E402
import numpy as np  # noqa: E402

T_IMPORTED = time.perf_counter()


def main(path):
    with open(path) as f:
        d = json.load(f)
    v = d["v"]
    n_points = len(v)
    a_hat = [np.array(a) for a in d["A_hat"]]
    b_hat = np.array(d["B_hat"]).reshape(4, 1)
    rho, theta, r = d["rho"], d["theta"], d["r"]
    eps, alpha = d["lmi_margin"], d["decay_rate"]
    bound = d["objective"] == "actuator-bound"
    t0 = time.perf_counter()
    eye4, eye8 = np.eye(4), np.eye(8)
    y = [cp.Variable((4, 4), symmetric=True) for _ in range(n_points)]
    k = [cp.Variable((1, 4)) for _ in range(n_points)]
    m = [a_hat[j] @ y[j] + b_hat @ k[j] for j in range(n_points)]
    cons = []
    if bound:
        mu = cp.Variable(n_points)
    for j in range(n_points):
        mj = m[j]
        cons.append(y[j] - eye4 >> 0)
        cons.append(cp.bmat([[-r * y[j], mj], [mj.T, -r * y[j]]]) << -eps * eye8)
        s, c = np.sin(theta), np.cos(theta)
        cons.append(
            cp.bmat([[s * (mj + mj.T), c * (mj - mj.T)], [c * (mj.T - mj), s * (mj + mj.T)]])
            << -eps * eye8
        )
        if bound:
            cons.append(cp.bmat([[cp.reshape(mu[j], (1, 1), order="F"), k[j]], [k[j].T, y[j]]]) >> 0)
        if j + 1 < n_points:
            dy = (y[j + 1] - y[j]) * (rho / (v[j + 1] - v[j]))
            for end in (j, j + 1):
                base = m[end] + m[end].T + 2 * alpha * y[end]
                for sign in (1.0, -1.0):
                    cons.append(base + sign * dy << -eps * eye4)
    if bound:
        reg = d["regularization"]
        objective = cp.Minimize((cp.sum(mu) + reg * sum(cp.trace(yj) for yj in y)) / n_points)
    else:
        objective = cp.Minimize(0)
    problem = cp.Problem(objective, cons)
    problem.solve(
        solver="CLARABEL",
        tol_gap_abs=d["tol_gap_abs"],
        tol_gap_rel=d["tol_gap_rel"],
        tol_feas=d["tol_feas"],
        max_iter=d["max_iter"],
        verbose=False,
    )
    t1 = time.perf_counter()
    stats = problem.solver_stats
    out = {
        "status": problem.status,
        "iterations": stats.num_iters,
        "objective": problem.value,
        "solve_time_s": stats.solve_time,
        "build_and_solve_s": t1 - t0,
        "import_s": T_IMPORTED - T_START,
        "points": n_points,
    }
    print(json.dumps(out))
    return 0 if problem.status == "optimal" else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
