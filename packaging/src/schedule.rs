//! The gain schedule the controller embeds: synthesized for the user's bounds,
//! or the committed default after checking it.

use std::path::{Path, PathBuf};

/// The schedule for this build and what was done to get it.
pub struct Prepared {
    /// The file the controller build embeds (`dist/schedule.json`).
    pub path: PathBuf,
    /// One line for the summary.
    pub summary: String,
    /// The bicycle it is for, which the plant is built for too.
    pub bicycle: lpv::Bicycle,
}

/// With synthesis flags: runs the synthesis (verified) into `dist/schedule.json`.
/// Without: verifies `synth/schedule/default.json` and copies it there.
pub fn prepare(workspace: &Path, dist: &Path, synth_args: &[String]) -> Result<Prepared, String> {
    let path = dist.join("schedule.json");
    if synth_args.is_empty() {
        let default = workspace.join("synth/schedule/default.json");
        let text = std::fs::read_to_string(&default)
            .map_err(|e| format!("cannot read {}: {e}", default.display()))?;
        let schedule =
            synth::Schedule::from_json(&text).map_err(|e| format!("{}: {e}", default.display()))?;
        let verification = synth::verify(&schedule, &schedule.settings)
            .map_err(|e| format!("the committed default schedule fails verification: {e}"))?;
        println!(
            "{}",
            synth::cli::verification_report(&verification, schedule.settings.sample_period)
        );
        // Rewritten only when it changed: the controller's build script reruns when the
        // file's time changes, and that would relink the controller for every platform.
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
            std::fs::write(&path, &text)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        let summary = format!("default schedule ({}), verified", default.display());
        let bicycle = schedule.settings.bicycle;
        return Ok(Prepared {
            path,
            summary,
            bicycle,
        });
    }
    let mut args = synth_args.to_vec();
    args.extend(["--out".to_owned(), path.display().to_string()]);
    let command = synth::cli::parse(&args).map_err(|e| e.to_string())?;
    synth::cli::run(&command).map_err(|e| e.to_string())?;
    let summary = format!("synthesized for {} and verified", synth_args.join(" "));
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let bicycle = synth::Schedule::from_json(&text)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .settings
        .bicycle;
    Ok(Prepared {
        path,
        summary,
        bicycle,
    })
}
