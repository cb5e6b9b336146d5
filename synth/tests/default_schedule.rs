//! The committed default schedule is what the defaults synthesize, and it is verified.

use synth::{Schedule, Settings};

const COMMITTED: &str = include_str!("../schedule/default.json");

#[test]
fn default_synthesis_passes_verification_and_matches_the_committed_file() {
    let settings = Settings::default();
    let fresh = synth::synthesize(&settings).expect("the default synthesis succeeds and verifies");
    let ver = &fresh.verification;
    // The decay-rate margin alpha = 0.1 1/s is imposed on the grid; between grid
    // points the interpolant may lose a little of it but must keep most.
    assert!(
        ver.lyapunov_plus_rho.margin > 0.5 * settings.decay_rate,
        "{ver:?}"
    );
    assert!(
        ver.lyapunov_minus_rho.margin > 0.5 * settings.decay_rate,
        "{ver:?}"
    );
    assert!(
        ver.damping.margin >= 0.0 && ver.radius.margin >= 0.0,
        "{ver:?}"
    );
    // Y ⪰ S² holds at grid points and so, by convexity, on the interpolant.
    assert!(ver.y_positive.margin > 1.0 - 1e-6, "{ver:?}");
    assert!(ver.points >= 10 * settings.intervals, "{ver:?}");

    let committed = Schedule::from_json(COMMITTED).expect("the committed schedule parses");
    assert_eq!(
        committed.settings, settings,
        "regenerate schedule/default.json after changing defaults"
    );
    assert_eq!(committed.v, fresh.schedule.v);
    synth::verify(&committed, &settings).expect("the committed schedule verifies");
    // The optimum is made unique by a regularization of weight 1e-3 relative to the
    // objective, and Clarabel stops at a relative gap of 1e-8: the solution can then
    // drift along the flat directions by about sqrt(1e-8 / 1e-3) = 3e-3 relative, and
    // does (debug and release builds differ by 4e-3 at v = 1.1 m/s). 2e-2 of the
    // largest gain at each speed allows that on any machine and still catches any
    // change of the problem, which moves gains by tens of percent.
    for (j, (a, b)) in committed.k.iter().zip(&fresh.schedule.k).enumerate() {
        let scale = a.abs().max().max(1.0);
        assert!(
            (a - b).abs().max() < 2e-2 * scale,
            "K differs at v = {}: {a} vs {b}",
            committed.v[j]
        );
    }
}
