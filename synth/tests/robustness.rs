//! Uncertainty in the LMIs and the sampled loop in the verification.

use lpv::schedule::{Check, Uncertainty};
use synth::{Settings, SynthError};

fn nominal() -> Settings {
    Settings {
        uncertainty: Uncertainty::default(),
        ..Settings::default()
    }
}

#[test]
fn a_schedule_whose_sampled_loop_is_unstable_is_rejected_naming_the_speed() {
    let settings = nominal();
    let fresh = synth::synthesize(&settings).expect("the nominal design verifies at 0.01 s");
    let at_period = fresh
        .verification
        .sampled_decay
        .expect("the sampled loop is checked");
    // Held for 0.01 s the loop keeps most of its continuous decay (at least 2 1/s is
    // imposed by (9)); at 0.25 s, about 10 times the period of the fastest closed-loop
    // poles, the hold destabilizes it.
    assert!(at_period.margin > 1.5, "{at_period:?}");
    let slow = Settings {
        sample_period: 0.25,
        ..settings
    };
    let err = synth::verify(&fresh.schedule, &slow).expect_err("0.25 s is too slow");
    let SynthError::VerificationFailed { failures } = &err else {
        panic!("not a verification failure: {err}");
    };
    let sampled = failures
        .iter()
        .find(|f| f.check == Check::SampledDecay)
        .expect("the sampled check fails");
    assert!(sampled.worst.margin < 0.0);
    assert!((1.0..=5.0).contains(&sampled.worst.v), "{sampled}");
    // The continuous-time checks do not depend on the period and still pass.
    assert_eq!(failures.len(), 1, "{failures:?}");
    let message = err.to_string();
    assert!(
        message.contains("sampled_decay")
            && message.contains(&format!("{:.4} m/s", sampled.worst.v)),
        "{message}"
    );
}

#[test]
fn one_sample_of_computation_delay_is_checked_on_the_augmented_loop() {
    let settings = nominal();
    let fresh = synth::synthesize(&settings).expect("the nominal design verifies");
    let delayed = Settings {
        computation_delay: true,
        ..settings
    };
    let ver = synth::verify(&fresh.schedule, &delayed).expect("one 0.01 s delay is tolerated");
    let with = ver.sampled_decay.expect("checked").margin;
    let without = fresh.verification.sampled_decay.expect("checked").margin;
    // The delay changes the loop, so the figure must move; both stay near the
    // continuous design's 2 1/s because 0.01 s is short against its poles.
    assert_ne!(with, without);
    assert!(with > 1.5 && without > 1.5, "{with} {without}");
    // Ten periods of delay are not tolerated.
    let slow = Settings {
        sample_period: 0.1,
        computation_delay: true,
        ..delayed
    };
    assert!(synth::verify(&fresh.schedule, &slow).is_err());
}

#[test]
fn a_design_for_ten_percent_verifies_at_every_vertex_and_the_nominal_one_does_not_claim_it() {
    let robust = Settings {
        uncertainty: Uncertainty::uniform(0.1),
        ..Settings::default()
    };
    let fresh = synth::synthesize(&robust).expect("±10 % on every group is feasible");
    let ver = &fresh.verification;
    assert_eq!(ver.vertices, 16);
    assert!(ver.failures().is_empty());
    // The worst margins are found at vertices, which they name.
    assert!(ver.lyapunov_plus_rho.vertex.is_some(), "{ver:?}");
    assert!(
        ver.sampled_decay.and_then(|m| m.vertex).is_some(),
        "{ver:?}"
    );
    assert_eq!(fresh.schedule.settings.uncertainty, robust.uncertainty);
    // Certifying the set costs gain: the nominal design's gains are smaller.
    let nominal = synth::synthesize(&nominal()).expect("nominal design");
    assert!(ver.max_box_torque.value > nominal.verification.max_box_torque.value);
}

#[test]
fn twenty_percent_at_every_vertex_with_the_full_region_is_refused_as_infeasible() {
    // The measured trade-off (synth/README.md): with the pole region and alpha = 2 at
    // all 16 vertices and one Y(v), ±20 % has no solution.
    let strict = Settings {
        uncertainty: Uncertainty::uniform(0.2),
        ..Settings::default()
    };
    let err = synth::synthesize(&strict).expect_err("infeasible");
    assert!(matches!(err, SynthError::Infeasible { .. }), "{err}");
}
