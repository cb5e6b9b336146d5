//! Load the committed default schedule, verify it, and print `K(v)` at a few speeds.
//!
//! `cargo run -p synth --example gain_at_speed`

use synth::{Schedule, SynthError};

fn main() -> Result<(), SynthError> {
    let schedule = Schedule::from_json(include_str!("../schedule/default.json"))?;
    // The file carries the settings it was made with; verify against those.
    let verification = synth::verify(&schedule, &schedule.settings)?;
    print!(
        "{}",
        synth::cli::verification_report(&verification, schedule.settings.sample_period)
    );
    for v in [1.0, 1.7, 2.1, 3.0, 5.0] {
        if let Some(k) = schedule.gain(v) {
            println!(
                "v = {v:.1} m/s: K = [{:.3}, {:.3}, {:.3}, {:.3}]",
                k[0], k[1], k[2], k[3]
            );
        }
    }
    Ok(())
}
