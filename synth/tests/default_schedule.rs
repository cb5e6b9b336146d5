//! The committed default schedule is what the defaults synthesize, and it is verified.

use synth::{Schedule, Settings};

const COMMITTED: &str = include_str!("../schedule/default.json");

#[test]
fn default_synthesis_passes_verification_and_matches_the_committed_file() {
    let settings = Settings::default();
    let fresh = synth::synthesize(&settings).expect("the default synthesis succeeds and verifies");
    let ver = &fresh.verification;
    // The decay-rate margin is imposed on the grid (alpha on the nominal model, the
    // set's rate at its vertices, where the worst margin lies); between grid points
    // the interpolant may lose a little of it but must keep most.
    let vertex_rate = settings
        .uncertainty
        .decay_rate
        .expect("the default set has its own rate");
    assert_eq!(ver.vertices, 17, "16 vertices and the nominal model");
    for worst in [ver.lyapunov_plus_rho, ver.lyapunov_minus_rho] {
        assert!(worst.margin > 0.5 * vertex_rate, "{ver:?}");
        assert!(worst.vertex.is_some(), "{ver:?}");
    }
    assert!(ver.failures().is_empty(), "{ver:?}");
    assert!(
        ver.damping.margin >= 0.0 && ver.radius.margin >= 0.0,
        "{ver:?}"
    );
    // Y ⪰ S² holds at grid points and so, by convexity, on the interpolant.
    assert!(ver.y_positive.margin > 1.0 - 1e-6, "{ver:?}");
    assert!(ver.points >= 10 * settings.intervals, "{ver:?}");

    let committed = Schedule::from_json(COMMITTED).expect("the committed schedule parses");
    // The file is what the current writer writes: reading and writing it changes no byte.
    assert_eq!(
        committed.to_json().expect("a parsed schedule serializes"),
        COMMITTED
    );
    assert_eq!(
        committed.settings, settings,
        "regenerate schedule/default.json after changing defaults"
    );
    assert_eq!(committed.v, fresh.schedule.v);
    synth::verify(&committed, &settings).expect("the committed schedule verifies");
    // The solvers stop at a relative gap of 1e-8 and the regularized optimum is unique;
    // debug and release builds here agree bit for bit, the chain solver and Clarabel land
    // 2.5e-4 apart (tests/solvers.rs), and Clarabel's two configurations
    // (equilibration off / on) land 2e-4 apart. Another OpenBLAS build sums
    // in another order, a rounding-level change the interior-point path can amplify
    // by the conditioning of Y (up to ~1e3). 1e-3 of the largest gain at each speed
    // is far below anything the closed loop notices and far above those effects,
    // while any change of the problem or of the defaults moves gains by percents.
    for (j, (a, b)) in committed.k.iter().zip(&fresh.schedule.k).enumerate() {
        let scale = a.abs().max().max(1.0);
        assert!(
            (a - b).abs().max() < 1e-3 * scale,
            "K differs at v = {}: {a} vs {b}",
            committed.v[j]
        );
    }
}
