//! The equations against the field's published numbers: Basu-Mandal, Chatterjee
//! and Papadopoulos 2007 (Proc. R. Soc. A 463, Table 1: the nonlinear accelerations
//! of the benchmark bicycle at a general state, to 13 decimals) and the linearized
//! benchmark (Meijaard et al. 2007), here through the LPV core's canonical matrices,
//! which its own tests hold to Table 2.
// The published numbers are written as printed.
#![allow(clippy::excessive_precision)]

use crate::{Bicycle, State, Torques};
use lpv::bicycle::Whipple;
use std::f64::consts::PI;

fn benchmark() -> Bicycle {
    Bicycle::new(&Whipple::benchmark()).expect("the benchmark is a bicycle")
}

/// Basu-Mandal et al.'s Table 1, their coordinates: rear wheel centre `(x, y, z)`
/// (`z` up, `x` backward), heading `theta`, lean from the vertical `psi`, rear frame
/// angle `phi` (π at the reference configuration, measured from the steer axis),
/// steer `psi_f`, wheel angles `beta_r`, `beta_f`; each angle's sense opposite to
/// Meijaard's. The mapping to ours: yaw = −theta, roll = π/2 − psi, pitch =
/// π − phi (our pitch is 0 at the reference configuration), steer = −psi_f, wheel
/// rates = −beta'. The rear wheel centre's acceleration: `(−x'', y'', −z'')`.
mod table_1 {
    pub const PSI: f64 = 0.9501292851472;
    pub const PHI: f64 = 3.1257073014894;
    pub const PSI_F: f64 = 0.2311385135743;
    pub const THETA_D: f64 = 0.7830033527065;
    pub const PSI_D: f64 = 0.6068425835418;
    pub const PHI_D: f64 = -0.0119185528069;
    pub const PSI_F_D: f64 = 0.4859824687093;
    pub const BETA_R_D: f64 = 8.9129896614890;
    pub const BETA_F_D: f64 = 8.0133620584155;
    pub const X_DD: f64 = -0.5041626315047;
    pub const Y_DD: f64 = -0.3449706619454;
    pub const Z_DD: f64 = -1.4604528332980;
    pub const THETA_DD: f64 = 0.8353281706379;
    pub const PSI_DD: f64 = -7.8555281128244;
    pub const PHI_DD: f64 = 0.1205543897884;
    pub const PSI_F_DD: f64 = -4.6198904039403;
    pub const BETA_R_DD: f64 = 1.8472554144217;
    pub const BETA_F_DD: f64 = 2.4548072904550;
}

/// Printed to 13 decimals, and so are the state's values they follow from: the
/// inputs' rounding (±5e-14) reaches the accelerations amplified by their
/// sensitivities (≲ 10 here), so agreement is asked to 1e-12 absolute (the values
/// are of order 1), which is also within 1e-10 relative for every value.
fn agrees(name: &str, ours: f64, published: f64) {
    let difference = (ours - published).abs();
    println!("{name}: ours {ours:.15}, published {published:.13}, difference {difference:.1e}");
    assert!(
        difference <= 1e-12 && difference <= 1e-10 * published.abs(),
        "{name}: ours {ours:.15}, published {published:.13}, difference {difference:e}"
    );
}

#[test]
fn basu_mandals_table_1_to_the_printed_digits() {
    use table_1::*;
    let bicycle = benchmark();
    let state = State {
        psi: 0.0,
        phi: PI / 2.0 - PSI,
        delta: -PSI_F,
        phi_dot: -PSI_D,
        delta_dot: -PSI_F_D,
        theta_r_dot: -BETA_R_D,
    };
    let m = bicycle
        .motion(&state, &Torques::default())
        .expect("a state on the ground");
    // The published state satisfies the contact constraints: our pitch and our
    // dependent rates are theirs.
    agrees("pitch", m.pitch, PI - PHI);
    agrees("yaw rate", m.rates[0], -THETA_D);
    agrees("pitch rate", m.rates[2], -PHI_D);
    agrees("front wheel rate", m.rates[5], -BETA_F_D);
    for (name, ours, published) in [
        ("yaw", m.accelerations[0], -THETA_DD),
        ("roll", m.accelerations[1], -PSI_DD),
        ("pitch", m.accelerations[2], -PHI_DD),
        ("rear wheel", m.accelerations[3], -BETA_R_DD),
        ("steer", m.accelerations[4], -PSI_F_DD),
        ("front wheel", m.accelerations[5], -BETA_F_DD),
        (
            "x of the rear wheel centre",
            m.centre_accelerations[0][0],
            -X_DD,
        ),
        (
            "y of the rear wheel centre",
            m.centre_accelerations[0][1],
            Y_DD,
        ),
        (
            "z of the rear wheel centre",
            m.centre_accelerations[0][2],
            -Z_DD,
        ),
    ] {
        agrees(&format!("{name} acceleration"), ours, published);
    }
}

/// `[phi', delta', phi'', delta'']` of the nonlinear equations at the state
/// `x = [phi, delta, phi_dot, delta_dot]`, riding at `v` (rear wheel rate −v/r_R).
fn reduced(bicycle: &Bicycle, v: f64, x: [f64; 4]) -> [f64; 4] {
    let state = State {
        psi: 0.3,
        phi: x[0],
        delta: x[1],
        phi_dot: x[2],
        delta_dot: x[3],
        theta_r_dot: -v / bicycle.geometry().r_rear,
    };
    let m = bicycle
        .motion(&state, &Torques::default())
        .expect("near upright");
    [x[2], x[3], m.accelerations[1], m.accelerations[4]]
}

#[test]
fn linearized_about_upright_it_is_the_benchmarks_a_of_v() {
    let bicycle = benchmark();
    let linear = Whipple::benchmark()
        .canonical()
        .and_then(|c| c.first_order())
        .expect("the benchmark's first-order form");
    let mut worst: f64 = 0.0;
    for v in [0.0, 1.0, 2.5, 4.3, 6.0, 10.0] {
        let a = linear.a(v);
        for j in 0..4 {
            // Fourth-order central differences: truncation ~h⁴, rounding ~ε/h.
            let h = 1e-4;
            let at = |s: f64| {
                let mut x = [0.0; 4];
                x[j] = s;
                reduced(&bicycle, v, x)
            };
            let (p1, m1, p2, m2) = (at(h), at(-h), at(2.0 * h), at(-2.0 * h));
            for i in 0..4 {
                let derivative = (8.0 * (p1[i] - m1[i]) - (p2[i] - m2[i])) / (12.0 * h);
                let scale = a.abs().max();
                worst = worst.max((derivative - a[(i, j)]).abs() / scale);
            }
        }
    }
    println!("largest Jacobian difference from A(v), relative to max|A|: {worst:e}");
    assert!(worst < 1e-10, "{worst:e}");
}

#[test]
fn without_torques_the_energy_is_conserved_and_with_them_it_changes_by_their_power() {
    let bicycle = benchmark();
    let state = State {
        psi: 0.2,
        phi: 0.4,
        delta: -0.3,
        phi_dot: 0.7,
        delta_dot: -1.1,
        theta_r_dot: -15.0,
    };
    for torques in [
        Torques::default(),
        Torques {
            t_delta: 2.0,
            t_phi: -5.0,
            t_drive: 3.0,
        },
    ] {
        // dE/dt along the motion by central differences of E at x ± h x'.
        let energy_along = |s: f64| {
            let m = bicycle.motion(&state, &torques).unwrap();
            let moved = State {
                psi: state.psi + s * m.rates[0],
                phi: state.phi + s * m.rates[1],
                delta: state.delta + s * m.rates[4],
                phi_dot: state.phi_dot + s * m.accelerations[1],
                delta_dot: state.delta_dot + s * m.accelerations[4],
                theta_r_dot: state.theta_r_dot + s * m.accelerations[3],
            };
            bicycle.motion(&moved, &torques).unwrap().energy
        };
        let h = 1e-4;
        let power = (8.0 * (energy_along(h) - energy_along(-h))
            - (energy_along(2.0 * h) - energy_along(-2.0 * h)))
            / (12.0 * h);
        let applied = torques.t_phi * state.phi_dot + torques.t_delta * state.delta_dot
            - torques.t_drive * state.theta_r_dot;
        let e = bicycle.motion(&state, &torques).unwrap().energy;
        assert!(
            (power - applied).abs() < 1e-9 * e.abs(),
            "dE/dt = {power}, power of the torques {applied}, E = {e}"
        );
    }
}

#[test]
fn the_rear_wheel_rate_for_a_speed_gives_that_speed() {
    let bicycle = benchmark();
    let state = State {
        psi: 0.0,
        phi: 0.3,
        delta: 0.2,
        phi_dot: 0.5,
        delta_dot: -0.4,
        theta_r_dot: 0.0,
    };
    let rate = bicycle.rear_wheel_rate_for_speed(&state, 4.5).unwrap();
    let m = bicycle
        .motion(
            &State {
                theta_r_dot: rate,
                ..state
            },
            &Torques::default(),
        )
        .unwrap();
    assert!((m.speed - 4.5).abs() < 1e-13, "{}", m.speed);
}

#[test]
fn parameters_of_no_bicycle_are_refused_by_name() {
    let mut p = Whipple::benchmark();
    p.m_B = -85.0;
    let e = Bicycle::new(&p).unwrap_err().to_string();
    assert!(e.contains("m_B") && e.contains("-85"), "{e}");
    let mut p = Whipple::benchmark();
    p.z_H = 0.2;
    let e = Bicycle::new(&p).unwrap_err().to_string();
    assert!(e.contains("z_H = 0.2"), "{e}");
    let mut p = Whipple::benchmark();
    p.I_Bxz = 6.0; // I_Bxx I_Bzz − I_Bxz² < 0
    assert!(Bicycle::new(&p).is_err());
}
