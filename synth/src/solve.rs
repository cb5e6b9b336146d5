//! Solving the assembled LMIs with Clarabel and reading back `Y_j`, `K_bar_j`.

use crate::controllability::{self, Pbh};
use crate::error::SynthError;
use crate::grid;
use crate::lmi::{self, Layout};
use crate::psd;
use crate::schedule::Schedule;
pub use crate::schedule::SolverReport;
use crate::settings::Settings;
use crate::verify::{self, Verification};
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus};
use nalgebra::{Matrix4, RowVector4};
use std::time::Instant;

/// How to run the solver (not an input of the mathematics).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolveOptions {
    /// Print Clarabel's iteration log on standard output while it runs.
    pub verbose: bool,
}

/// A verified schedule and what was learned on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct Synthesis {
    /// The schedule, with its verification filled in.
    pub schedule: Schedule,
    /// The least controllable speed in the range.
    pub controllability: Pbh,
    /// The verification (also stored in the schedule).
    pub verification: Verification,
}

/// Solve, then verify: the schedule is returned only if it passes.
pub fn synthesize(settings: &Settings) -> Result<Synthesis, SynthError> {
    synthesize_with(settings, &SolveOptions::default())
}

/// [`synthesize`] with solver options.
pub fn synthesize_with(
    settings: &Settings,
    options: &SolveOptions,
) -> Result<Synthesis, SynthError> {
    let (mut schedule, controllability) = solve(settings, options)?;
    let verification = verify::verify(&schedule, settings)?;
    schedule.verification = Some(verification.clone());
    Ok(Synthesis {
        schedule,
        controllability,
        verification,
    })
}

/// Clarabel's settings used here; the CVXPY reference passes the same tolerances.
pub fn clarabel_settings(verbose: bool) -> DefaultSettings<f64> {
    DefaultSettings {
        verbose,
        max_iter: 200,
        // Clarabel's defaults, stated so that the benchmark can match them:
        // looser gaps (1e-7) stop at objectives 1 % off the optimum here.
        tol_gap_abs: 1e-8,
        tol_gap_rel: 1e-8,
        tol_feas: 1e-8,
        ..DefaultSettings::default()
    }
}

/// Check controllability, assemble (9)–(11), solve; the schedule is not yet verified.
pub fn solve(settings: &Settings, options: &SolveOptions) -> Result<(Schedule, Pbh), SynthError> {
    settings.validate()?;
    let pbh = controllability::check(settings)?;
    let v = grid::speeds(settings.v_min, settings.gamma, settings.intervals);
    let start = Instant::now();
    let (program, layout) = lmi::build(settings, &v);
    let (p, a) = program.matrices();
    let build_time = start.elapsed().as_secs_f64();
    let mut solver = DefaultSolver::new(
        &p,
        &program.q,
        &a,
        &program.b,
        &program.cones,
        clarabel_settings(options.verbose),
    )
    .map_err(|e| SynthError::Solver(format!("{e:?}")))?;
    solver.solve();
    let info = &solver.info;
    let sol = &solver.solution;
    let report = SolverReport {
        status: format!("{:?}", sol.status),
        iterations: sol.iterations,
        build_time,
        solve_time: sol.solve_time,
        res_primal: info.res_primal,
        res_dual: info.res_dual,
        gap_rel: info.gap_rel,
        objective: sol.obj_val,
        variables: program.n_vars,
        rows: program.n_rows(),
    };
    match sol.status {
        SolverStatus::Solved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return Err(SynthError::Infeasible {
                status: report.status,
                iterations: report.iterations,
                hint: format!(
                    "no Y_j ⪰ S², K_bar_j put every closed-loop pole in the region (zeta = {}, r = {:.3} rad/s, \
                     omega_n = {} rad/s) with the rate bound rho = {} m/s² on [{}, {}] m/s; \
                     relax omega_n or zeta, lower rho, or shrink the range",
                    settings.zeta,
                    settings.r(),
                    settings.omega_n,
                    settings.rho,
                    settings.v_min,
                    settings.gamma
                ),
            })
        }
        _ => {
            return Err(SynthError::Inaccurate {
                status: report.status,
                iterations: report.iterations,
                res_primal: report.res_primal,
                res_dual: report.res_dual,
                gap_rel: report.gap_rel,
            })
        }
    }
    Ok((extract(settings, &layout, &sol.x, v, report), pbh))
}

/// Undo the scaling: `Y = S Ŷ S`, `K_bar = u_max K̂_bar S`, `K = K_bar Y⁻¹`.
fn extract(
    settings: &Settings,
    layout: &Layout,
    x: &[f64],
    v: Vec<f64>,
    solver: SolverReport,
) -> Schedule {
    let s = settings.state_scale;
    let mut y = Vec::with_capacity(v.len());
    let mut k_bar = Vec::with_capacity(v.len());
    let mut k = Vec::with_capacity(v.len());
    for j in 0..v.len() {
        let yj = Matrix4::from_fn(|a, b| x[layout.y(j) + psd::index(a, b)] * s[a] * s[b]);
        let kbj = RowVector4::from_fn(|_, i| x[layout.k_bar(j) + i] * settings.u_max * s[i]);
        let kj = yj
            .cholesky()
            .map(|c| c.solve(&kbj.transpose()).transpose())
            .unwrap_or_else(|| RowVector4::repeat(f64::NAN));
        y.push(yj);
        k_bar.push(kbj);
        k.push(kj);
    }
    Schedule {
        v,
        y,
        k_bar,
        k,
        settings: settings.clone(),
        solver,
        verification: None,
    }
}
