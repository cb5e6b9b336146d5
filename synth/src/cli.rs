//! The `synth` command line: flags, the run, and what it prints.

use crate::error::SynthError;
use crate::settings::{self, Objective, Settings};
use crate::solve::{self, SolveOptions};
use crate::{lmi, verify};
use lpv::schedule::uncertainty::{self, GROUPS, GROUP_NAMES};
use lpv::schedule::{Check, Solver, Uncertainty, Verification};
use std::path::{Path, PathBuf};

/// What the command line asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// The synthesis inputs.
    pub settings: Settings,
    /// Where the schedule goes.
    pub out: PathBuf,
    /// Where to write the scaled problem data for the CVXPY reference, if anywhere.
    pub problem_out: Option<PathBuf>,
    /// Hide the solver's iteration log.
    pub quiet: bool,
    /// Which solver runs first.
    pub solver: Solver,
    /// Print the usage and stop.
    pub help: bool,
}

/// Default output file of `synth` with no arguments.
pub const DEFAULT_OUT: &str = "schedule.json";

/// How `--uncertainty` would be written for `u`: `none`, one bound for every group, or
/// `GROUP=X,...` for the groups with a nonzero bound.
fn uncertainty_spec(u: &Uncertainty) -> String {
    let bounds = u.bounds();
    if u.is_none() {
        return "none".to_string();
    }
    if bounds.iter().all(|&b| b == bounds[0]) {
        return format!("{}", bounds[0]);
    }
    GROUP_NAMES
        .iter()
        .zip(bounds)
        .filter(|(_, b)| *b != 0.0)
        .map(|(name, b)| format!("{name}={b}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// The usage text. Every default it states is formatted from the values a run without
/// that flag uses ([`Settings::default`], [`Solver::default`]), so the two cannot drift;
/// `tests/cli.rs` compares them with what the committed default schedule records.
pub fn usage() -> String {
    let d = Settings::default();
    let u = &d.uncertainty;
    let vertex_decay = match u.decay_rate {
        Some(rate) => format!("{rate}"),
        None => "--decay-rate".to_string(),
    };
    let (nominal_mark, vertex_mark) = if u.region {
        ("", " (default)")
    } else {
        (" (default)", "")
    };
    format!(
        "synth: LPV gain schedule for the riderless bicycle from the LMIs (9)-(11)\n\n\
         usage: synth [options]          (synth bicycle --help: analyse a bicycle)\n\
         \x20 --gamma X          upper speed gamma, m/s (default {})\n\
         \x20 --v-min X          lower speed v_min, m/s (default {})\n\
         \x20 --grid N           grid intervals N, h = (gamma - v_min)/N (default: h = {} m/s, {} on [v_min, gamma] = [{}, {}])\n\
         \x20 --rho X            bound on |dv/dt|, m/s^2 (default {})\n\
         \x20 --zeta X           minimum damping ratio in (0, 1) (default {})\n\
         \x20 --omega-n X        natural-frequency bound, rad/s; r = omega_n / sin(acos zeta) (default {})\n\
         \x20 --objective NAME   actuator-bound or feasibility (default {})\n\
         \x20 --decay-rate X     decay-rate margin alpha in (9), 1/s (default {})\n\
         \x20 --lmi-margin X     margin epsilon of every strict LMI, scaled coordinates (default {})\n\
         \x20 --regularization X weight of mean(mu_j + trace Y_j) next to the worst bound (default {})\n\
         \x20 --state-scale A,B,C,D  magnitudes of phi, delta (rad), phi_dot, delta_dot (rad/s) (default {})\n\
         \x20 --uncertainty SPEC relative model error to certify: X (every group), GROUP=X,... with groups\n\
         \x20                    gravity, speed_squared, speed, input, or 0 for none (default {})\n\
         \x20 --vertex-decay-rate X  decay rate alpha of (9) at the vertices, 1/s (default {vertex_decay})\n\
         \x20 --nominal-region   impose the pole region (10)-(11) on the nominal model only{nominal_mark}\n\
         \x20 --vertex-region    impose the pole region (10)-(11) at the vertices too{vertex_mark}\n\
         \x20 --sample-period X  controller period T, s: verification checks the loop sampled at T (default {})\n\
         \x20 --computation-delay  verify the sampled loop with u_k applied one period late\n\
         \x20 --bicycle NAME|FILE  the bicycle: paper, benchmark, paper-whipple, or a bicycle file (TOML; see\n\
         \x20                    synth bicycle) (default {})\n\
         \x20 --allow-uncontrollable  synthesize even if the range contains a (nearly) uncontrollable speed\n\
         \x20 --solver NAME      chain (banded interior point; Clarabel if it does not converge) or clarabel\n\
         \x20                    (default {})\n\
         \x20 --out FILE         schedule JSON (default {DEFAULT_OUT})\n\
         \x20 --problem-out FILE also write the scaled LMI data for bench/cvxpy_reference.py\n\
         \x20 --quiet            hide the solver's iteration log\n\
         \x20 --help             this text\n",
        d.gamma,
        d.v_min,
        settings::DEFAULT_SPACING,
        d.intervals,
        d.v_min,
        d.gamma,
        d.rho,
        d.zeta,
        d.omega_n,
        d.objective.name(),
        d.decay_rate,
        d.lmi_margin,
        d.regularization,
        d.state_scale.map(|x| x.to_string()).join(","),
        uncertainty_spec(u),
        d.sample_period,
        d.bicycle.name,
        Solver::default().name(),
    )
}

fn number(flag: &str, value: &str) -> Result<f64, SynthError> {
    value
        .parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| SynthError::InvalidSetting {
            flag: flag.to_string(),
            value: value.to_string(),
            why: "is not a finite number".to_string(),
        })
}

/// `X` (the same bound on every group) or `GROUP=X,...` (the groups named, others 0).
fn parse_uncertainty(flag: &str, spec: &str) -> Result<Uncertainty, SynthError> {
    let bad = |why: String| SynthError::InvalidSetting {
        flag: flag.to_string(),
        value: spec.to_string(),
        why,
    };
    if !spec.contains('=') {
        return Ok(Uncertainty::uniform(number(flag, spec)?));
    }
    let mut bounds = [0.0; GROUPS];
    for part in spec.split(',') {
        let (name, x) = part
            .split_once('=')
            .ok_or_else(|| bad(format!("{part:?} is not GROUP=X")))?;
        let g = GROUP_NAMES
            .iter()
            .position(|n| *n == name.trim())
            .ok_or_else(|| {
                bad(format!(
                    "unknown group {name:?}; the groups are {}",
                    GROUP_NAMES.join(", ")
                ))
            })?;
        bounds[g] = number(flag, x.trim())?;
    }
    Ok(Uncertainty::from_bounds(bounds))
}

/// Read the flags (without the program name).
pub fn parse(args: &[String]) -> Result<Command, SynthError> {
    let mut settings = Settings::default();
    let mut grid: Option<usize> = None;
    let mut out = PathBuf::from(DEFAULT_OUT);
    let mut problem_out = None;
    let (mut quiet, mut help) = (false, false);
    let mut solver = Solver::default();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| SynthError::Usage(format!("{flag} needs a value (see --help)")))
        };
        match flag.as_str() {
            "--gamma" => settings.gamma = number(flag, &value()?)?,
            "--v-min" => settings.v_min = number(flag, &value()?)?,
            "--rho" => settings.rho = number(flag, &value()?)?,
            "--zeta" => settings.zeta = number(flag, &value()?)?,
            "--omega-n" => settings.omega_n = number(flag, &value()?)?,
            "--decay-rate" => settings.decay_rate = number(flag, &value()?)?,
            "--lmi-margin" => settings.lmi_margin = number(flag, &value()?)?,
            "--regularization" => settings.regularization = number(flag, &value()?)?,
            "--state-scale" => {
                let v = value()?;
                let parts: Vec<&str> = v.split(',').collect();
                if parts.len() != 4 {
                    return Err(SynthError::InvalidSetting {
                        flag: flag.clone(),
                        value: v.clone(),
                        why: "needs 4 comma-separated magnitudes phi,delta,phi_dot,delta_dot"
                            .to_string(),
                    });
                }
                for (i, p) in parts.iter().enumerate() {
                    settings.state_scale[i] = number(flag, p)?;
                }
            }
            "--grid" => {
                let v = value()?;
                let n = v.parse::<usize>().map_err(|_| SynthError::InvalidSetting {
                    flag: flag.clone(),
                    value: v.clone(),
                    why: "is not a whole number of intervals".to_string(),
                })?;
                grid = Some(n);
            }
            "--objective" => {
                let v = value()?;
                settings.objective =
                    Objective::from_name(&v).ok_or_else(|| SynthError::InvalidSetting {
                        flag: flag.clone(),
                        value: v.clone(),
                        why: "must be actuator-bound or feasibility".to_string(),
                    })?;
            }
            "--solver" => {
                let v = value()?;
                solver = Solver::from_name(&v).ok_or_else(|| SynthError::InvalidSetting {
                    flag: flag.clone(),
                    value: v.clone(),
                    why: "must be chain or clarabel".to_string(),
                })?;
            }
            "--out" => out = PathBuf::from(value()?),
            "--problem-out" => problem_out = Some(PathBuf::from(value()?)),
            "--allow-uncontrollable" => settings.allow_uncontrollable = true,
            "--uncertainty" => {
                let bounds = parse_uncertainty(flag, &value()?)?;
                settings.uncertainty = Uncertainty {
                    decay_rate: settings.uncertainty.decay_rate,
                    region: settings.uncertainty.region,
                    ..bounds
                };
            }
            "--vertex-decay-rate" => {
                settings.uncertainty.decay_rate = Some(number(flag, &value()?)?)
            }
            "--nominal-region" => settings.uncertainty.region = false,
            "--vertex-region" => settings.uncertainty.region = true,
            "--sample-period" => settings.sample_period = number(flag, &value()?)?,
            "--computation-delay" => settings.computation_delay = true,
            "--bicycle" => settings.bicycle = crate::bicycle_cli::load(&value()?)?,
            "--quiet" => quiet = true,
            "--help" | "-h" => help = true,
            other => {
                return Err(SynthError::Usage(format!(
                    "unknown argument {other:?} (see --help)"
                )))
            }
        }
    }
    settings.intervals = grid
        .unwrap_or_else(|| settings::intervals_for_default_spacing(settings.v_min, settings.gamma));
    settings::validate(&settings)?;
    Ok(Command {
        settings,
        out,
        problem_out,
        quiet,
        solver,
        help,
    })
}

/// The scaled LMI data at every grid point, for the CVXPY reference (JSON).
pub fn problem_json(settings: &Settings) -> String {
    let v = lpv::grid::speeds(settings.v_min, settings.gamma, settings.intervals);
    let a: Vec<Vec<Vec<f64>>> = v
        .iter()
        .map(|&vj| {
            let m = lmi::scaled_a(settings, vj);
            (0..4)
                .map(|i| (0..4).map(|j| m[(i, j)]).collect())
                .collect()
        })
        .collect();
    let b: Vec<f64> = lmi::scaled_b(settings).iter().copied().collect();
    let doc = serde_json::json!({
        "v": v,
        "A_hat": a,
        "B_hat": b,
        "rho": settings.rho,
        "theta": settings.theta(),
        "r": settings.r(),
        "lmi_margin": settings.lmi_margin,
        "decay_rate": settings.decay_rate,
        "objective": settings.objective.name(),
        "regularization": settings.regularization,
        "tol_gap_abs": 1e-8,
        "tol_gap_rel": 1e-8,
        "tol_feas": 1e-8,
        "max_iter": 200,
    });
    doc.to_string()
}

fn write(path: &Path, text: &str) -> Result<(), SynthError> {
    std::fs::write(path, text).map_err(|e| SynthError::Io {
        path: path.to_path_buf(),
        why: format!("cannot write: {e}"),
    })
}

/// A human-readable table of a verification's worst margins.
pub fn verification_report(ver: &Verification, sample_period: f64) -> String {
    let mut out = format!("verification on {} speeds:\n", ver.points);
    for check in Check::ALL {
        let Some(c) = ver.margin(check) else {
            continue;
        };
        let vertex = c
            .vertex
            .map(|f| format!(" (vertex {})", uncertainty::describe(&f)))
            .unwrap_or_default();
        out.push_str(&format!(
            "  {:<20} worst margin {:>11.4e} {:<29} at v = {:.4} m/s{vertex}\n",
            check.name(),
            c.margin,
            check.unit(),
            c.v
        ));
    }
    if let Some(c) = ver.sampled_decay {
        out.push_str(&format!(
            "  sampled loop: spectral radius {:.6} at v = {:.4} m/s ({} vertices checked)\n",
            (-c.margin * sample_period).exp(),
            c.v,
            ver.vertices
        ));
    }
    out.push_str(&format!(
        "  max |T_delta| over the box |x_i| <= state_scale: {:.3} N·m at v = {:.4} m/s\n",
        ver.max_box_torque.value, ver.max_box_torque.v
    ));
    let k = ver.max_abs_k;
    out.push_str(&format!(
        "  max |K|: phi {:.3} N·m/rad, delta {:.3} N·m/rad, phi_dot {:.3} N·m·s/rad, delta_dot {:.3} N·m·s/rad\n",
        k[0], k[1], k[2], k[3]
    ));
    out
}

/// Run the command; every line of the report goes to standard error, Clarabel's log to standard output.
pub fn run(cmd: &Command) -> Result<(), SynthError> {
    if cmd.help {
        print!("{}", usage());
        return Ok(());
    }
    let s = &cmd.settings;
    if let Some(path) = &cmd.problem_out {
        write(path, &problem_json(s))?;
    }
    eprintln!(
        "synth: v in [{}, {}] m/s, N = {} (h = {:.4} m/s), rho = {} m/s², zeta = {} (theta = {:.4} rad), \
         omega_n = {} rad/s (r = {:.4} rad/s), objective {}",
        s.v_min,
        s.gamma,
        s.intervals,
        s.h(),
        s.rho,
        s.zeta,
        s.theta(),
        s.omega_n,
        s.r(),
        s.objective.name()
    );
    let (mut schedule, pbh) = solve::solve(
        s,
        &SolveOptions {
            verbose: !cmd.quiet,
            solver: cmd.solver,
        },
    )?;
    if pbh.distance < s.controllability_tol {
        eprintln!(
            "synth: warning: v = {:.4} m/s is (nearly) uncontrollable (PBH distance {:.3e}, mode {:.4}); \
             synthesizing anyway because of --allow-uncontrollable",
            pbh.v, pbh.distance, pbh.lambda
        );
    } else {
        eprintln!(
            "synth: least controllable speed {:.4} m/s (PBH distance {:.4})",
            pbh.v, pbh.distance
        );
    }
    let r = &schedule.solver;
    if let Some(why) = &r.fallback {
        eprintln!("synth: {why}");
    }
    let attempt = if r.name == Solver::Clarabel {
        format!(
            "; attempt {} (equilibration {})",
            r.attempts,
            if r.equilibrated { "on" } else { "off" }
        )
    } else {
        String::new()
    };
    eprintln!(
        "synth: {} {} in {} iterations, build {:.3} s, solve {:.3} s; residuals primal {:.2e}, dual {:.2e}, \
         relative gap {:.2e}; objective {:.6}; {} variables, {} rows{attempt}",
        r.name.name(), r.status, r.iterations, r.build_time, r.solve_time, r.res_primal, r.res_dual, r.gap_rel, r.objective,
        r.variables, r.rows
    );
    let ver = verify::margins(&schedule, s)?;
    eprint!("{}", verification_report(&ver, s.sample_period));
    let failures = ver.failures();
    if !failures.is_empty() {
        return Err(SynthError::VerificationFailed { failures });
    }
    schedule.verification = Some(ver);
    write(&cmd.out, &schedule.to_json()?)?;
    eprintln!("synth: verified schedule written to {}", cmd.out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parsed(args: &[&str]) -> Command {
        let args: Vec<String> = args.iter().map(|a| a.to_string()).collect();
        match parse(&args) {
            Ok(c) => c,
            Err(e) => panic!("{args:?}: {e}"),
        }
    }

    #[test]
    fn the_region_flags_choose_where_the_pole_region_is_imposed() {
        // The default design imposes it on the nominal model only; --vertex-region is the
        // only way to ask for it at every vertex as well.
        assert!(!parsed(&[]).settings.uncertainty.region);
        assert!(parsed(&["--vertex-region"]).settings.uncertainty.region);
        assert!(
            !parsed(&["--vertex-region", "--nominal-region"])
                .settings
                .uncertainty
                .region
        );
    }

    #[test]
    fn an_uncertainty_box_keeps_the_documented_vertex_decay_rate() {
        let c = parsed(&["--uncertainty", "gravity=0.1"]);
        assert_eq!(
            c.settings.uncertainty.decay_rate,
            Settings::default().uncertainty.decay_rate
        );
        assert_eq!(c.settings.uncertainty.bounds(), [0.1, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn the_uncertainty_spec_reads_back() {
        for spec in ["0.2", "gravity=0.1,input=0.3"] {
            let u = parse_uncertainty("--uncertainty", spec).unwrap_or_default();
            assert_eq!(uncertainty_spec(&u), spec);
        }
        assert_eq!(uncertainty_spec(&Uncertainty::default()), "none");
    }
}
