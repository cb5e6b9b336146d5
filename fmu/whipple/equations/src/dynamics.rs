//! Kane's equations of the Whipple bicycle, evaluated numerically.
//!
//! The independent speeds are `u = [phi_dot, delta_dot, theta_R_dot]` (roll, steer
//! and rear wheel rate). The front wheel's point at the ground does not move (three
//! equations: no slip forward and sideways, and the time derivative of the contact
//! height), which fixes the dependent rates `[psi_dot, theta_dot, theta_F_dot] =
//! D(q) u`; the rear wheel's does not move by construction of the kinematics. Every
//! velocity is then `J(q) u`, and Kane's equations read
//!
//! ```text
//! M u' = f,   M = Σ_i m_i J_vᵢᵀ J_vᵢ + J_ωᵢᵀ I_i J_ωᵢ,
//!             f = Σ_i J_vᵢᵀ (m_i g e_z − m_i a0_i) − J_ωᵢᵀ (I_i α0_i + ω_i × I_i ω_i) + Q,
//! ```
//!
//! where `a0_i`, `α0_i` are the accelerations at `u' = 0`: the time derivatives of
//! `J(q(t)) u` at fixed `u`, which the same kinematics give in dual numbers
//! ([`crate::real::Dual`]). The applied torques' generalized forces are exact by
//! the choice of speeds: `Q = [T_phi, T_delta, −T_drive]`.

use crate::geometry::{rate, Geometry, Kinematics, Twists};
use crate::real::{sin_cos, Dual, Real};
use crate::vector::{inverse3, solve3, M3, V3};
use crate::EquationsError;

/// Where the bicycle is and how it moves: the configuration the equations depend on
/// (the rear contact `x`, `y` and the wheel angles do not enter) and the three
/// independent speeds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State {
    /// Yaw `psi` (rad): the heading, from `x` toward `y`.
    pub psi: f64,
    /// Roll `phi` (rad): positive leaning right.
    pub phi: f64,
    /// Steer `delta` (rad): positive to the right.
    pub delta: f64,
    /// Roll rate (rad/s).
    pub phi_dot: f64,
    /// Steer rate (rad/s).
    pub delta_dot: f64,
    /// Rear wheel rate relative to the rear frame (rad/s; negative riding forward).
    pub theta_r_dot: f64,
}

/// The applied torques.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Torques {
    /// Steer torque between the rear and front frame, about the steer axis (N m).
    pub t_delta: f64,
    /// Roll torque on the rear frame about the horizontal heading axis (N m).
    pub t_phi: f64,
    /// Drive torque between the rear frame and the rear wheel, positive forward (N m).
    pub t_drive: f64,
}

/// Everything the equations give at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// The rear frame pitch `theta` that keeps the front wheel on the ground (rad).
    pub pitch: f64,
    /// The rates `[psi, phi, theta, theta_R, delta, theta_F]'` (rad/s).
    pub rates: [f64; 6],
    /// Their second derivatives (rad/s²).
    pub accelerations: [f64; 6],
    /// The rear contact's forward speed `v = −r_R (theta_R' + theta')` (m/s).
    pub speed: f64,
    /// The rear contact's velocity `[x', y']` in the inertial frame (m/s): the speed
    /// along the heading.
    pub rear_contact_velocity: [f64; 2],
    /// The front contact from the rear one, inertial frame `[x, y]` (m).
    pub front_contact: [f64; 2],
    /// Kinetic plus potential energy, the ground at zero height (J).
    pub energy: f64,
    /// The accelerations of the four centres of mass ([`crate::geometry::BODIES`]
    /// order), inertial frame (m/s²).
    pub centre_accelerations: [[f64; 3]; 4],
}

const INDEPENDENT: [usize; 3] = [rate::ROLL, rate::STEER, rate::REAR_WHEEL];
const DEPENDENT: [usize; 3] = [rate::YAW, rate::PITCH, rate::FRONT_WHEEL];

/// The nonlinear Whipple bicycle of one set of parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Bicycle {
    geometry: Geometry,
}

/// `[x, y, z]` of a vector, for indexing.
fn components<T: Real>(v: V3<T>) -> [T; 3] {
    [v.x, v.y, v.z]
}

/// All six rates from the independent speeds `u` and the dependent rates `d`.
fn all_rates<T: Real>(u: [T; 3], d: [T; 3]) -> [T; 6] {
    let mut r = [T::constant(0.0); 6];
    for (j, &i) in INDEPENDENT.iter().enumerate() {
        r[i] = u[j];
    }
    for (m, &i) in DEPENDENT.iter().enumerate() {
        r[i] = d[m];
    }
    r
}

/// The constraints' matrix of the dependent rates: the front contact's velocity per
/// unit of each, as the columns.
fn constraint_matrix(contact: &[V3<f64>; rate::COUNT]) -> M3<f64> {
    M3::from_rows(DEPENDENT.map(|i| contact[i])).transpose()
}

/// Why the dependent rates cannot be had.
fn singular_constraints(state: &State) -> EquationsError {
    EquationsError::Contact(format!(
        "the front wheel's rolling constraints are singular at roll phi = {} rad, steer delta = {} rad",
        state.phi, state.delta
    ))
}

/// The dependent rates for the independent speeds `u` (zero velocity of the front
/// wheel's point at the ground), or the error when the constraints are singular.
fn dependent_rates(
    k: &Kinematics<f64>,
    u: [f64; 3],
    state: &State,
) -> Result<[f64; 3], EquationsError> {
    let contact = k.contact_partials();
    let b = -k.front_contact(&all_rates(u, [0.0; 3]));
    solve3(&constraint_matrix(&contact), b)
        .map(components)
        .ok_or_else(|| singular_constraints(state))
}

impl Bicycle {
    /// The bicycle of these parameters; refused, with the parameter and its value,
    /// when they describe no physical bicycle.
    pub fn new(parameters: &lpv::bicycle::Whipple) -> Result<Bicycle, EquationsError> {
        Ok(Bicycle {
            geometry: Geometry::new(parameters)?,
        })
    }

    /// Its geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The pitch at roll `phi` and steer `delta` ([`Geometry::pitch`]).
    pub fn pitch(&self, phi: f64, delta: f64) -> Result<f64, EquationsError> {
        self.geometry.pitch(phi, delta)
    }

    /// The rear wheel rate that gives the rear contact the forward speed `v` at the
    /// configuration and roll and steer rates of `state` (its `theta_r_dot` unused).
    pub fn rear_wheel_rate_for_speed(&self, state: &State, v: f64) -> Result<f64, EquationsError> {
        let theta = self.pitch(state.phi, state.delta)?;
        let k = Kinematics::<f64>::new(&self.geometry, 0.0, state.phi, theta, state.delta);
        // The pitch rate is linear in the speeds: theta' = p0 + p1 theta_R'.
        let pitch_rate = |theta_r_dot: f64| -> Result<f64, EquationsError> {
            Ok(dependent_rates(&k, [state.phi_dot, state.delta_dot, theta_r_dot], state)?[1])
        };
        let p0 = pitch_rate(0.0)?;
        let p1 = pitch_rate(1.0)? - p0;
        // v = −r_R (theta_R' + theta')
        Ok((-v / self.geometry.r_rear - p0) / (1.0 + p1))
    }

    /// The motion at `state` under `torques`: the pitch, every rate, the
    /// accelerations, the speed, the front contact and the energy.
    pub fn motion(&self, state: &State, torques: &Torques) -> Result<Motion, EquationsError> {
        let g = &self.geometry;
        let at = g.roll_steer(state.phi, state.delta);
        let theta = g.pitch_at(&at)?;
        // The equations do not depend on the heading: evaluate at yaw 0.
        let k = Kinematics::at_zero_yaw(g, &at, theta);
        let u = [state.phi_dot, state.delta_dot, state.theta_r_dot];
        // The constraints A_d d + B u = 0, whose columns are the front contact's
        // velocity per unit rate; D = −A_d⁻¹ B column by column (one matrix
        // inverted for the three), and the partial velocities, the twists of
        // those rates.
        let units = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let contact = k.contact_partials();
        let a_d_inverse =
            inverse3(&constraint_matrix(&contact)).ok_or_else(|| singular_constraints(state))?;
        let d_columns: [[f64; 3]; 3] =
            INDEPENDENT.map(|i| components(a_d_inverse.apply(-contact[i])));
        let partials: [Twists<f64>; 3] =
            std::array::from_fn(|j| k.twists(&all_rates(units[j], d_columns[j])));
        let d: [f64; 3] = std::array::from_fn(|m| (0..3).map(|j| d_columns[j][m] * u[j]).sum());
        let rates = all_rates(u, d);

        // The same velocities along the motion, in dual numbers: their ε parts are
        // the accelerations at u' = 0. The constraints hold along it, so at fixed
        // u the dependent rates change by A_d d' = −(A_d' d + B' u): the ε part of
        // the contact velocity at constant rates.
        let kd = k.moving(g, &rates);
        let drift = kd.front_contact(&rates.map(Dual::constant)).derivative();
        let d_drift = components(a_d_inverse.apply(-drift));
        let dd: [Dual; 3] = std::array::from_fn(|m| Dual::new(d[m], d_drift[m]));
        let twists = kd.twists(&all_rates(u.map(Dual::constant), dd));

        let mut mass = [[0.0; 3]; 3];
        let mut force = generalized_forces(torques);
        let mut centre_a0 = [V3::zero(); 4];
        let mut kinetic = 0.0;
        let mut potential = 0.0;
        let e_z = V3::new(0.0, 0.0, 1.0);
        for (body, centre_a0) in centre_a0.iter_mut().enumerate() {
            let m = g.masses[body];
            let orientation = if body < 2 { k.rear } else { k.front };
            let inertia = orientation * g.inertias[body] * orientation.transpose();
            let (omega, alpha0) = (
                twists.angular[body].value(),
                twists.angular[body].derivative(),
            );
            let (velocity, a0) = (
                twists.linear[body].value(),
                twists.linear[body].derivative(),
            );
            let spin = inertia.apply(omega);
            let applied_force = e_z.times(m * g.g) - a0.times(m);
            let inertial_torque = inertia.apply(alpha0) + omega.cross(spin);
            let pv: [V3<f64>; 3] = std::array::from_fn(|j| partials[j].linear[body]);
            let pw: [V3<f64>; 3] = std::array::from_fn(|j| partials[j].angular[body]);
            let ipw: [V3<f64>; 3] = pw.map(|w| inertia.apply(w));
            for j in 0..3 {
                // Symmetric: the lower triangle is mirrored below.
                for l in j..3 {
                    mass[j][l] += m * pv[j].dot(pv[l]) + pw[j].dot(ipw[l]);
                }
                force[j] += pv[j].dot(applied_force) - pw[j].dot(inertial_torque);
            }
            *centre_a0 = a0;
            kinetic += 0.5 * (m * velocity.dot(velocity) + omega.dot(spin));
            potential -= m * g.g * k.centres[body].z;
        }
        let mass = M3::from_rows([
            V3::new(mass[0][0], mass[0][1], mass[0][2]),
            V3::new(mass[0][1], mass[1][1], mass[1][2]),
            V3::new(mass[0][2], mass[1][2], mass[2][2]),
        ]);
        let u_dot = solve3(&mass, V3::new(force[0], force[1], force[2])).ok_or_else(|| {
            EquationsError::Contact(format!(
                "the mass matrix is singular at roll phi = {} rad, steer delta = {} rad",
                state.phi, state.delta
            ))
        })?;
        let u_dot = components(u_dot);
        // Dependent accelerations: d' = D u' + (D' u), the latter the ε part of dd.
        let d_dot: [f64; 3] = std::array::from_fn(|m| {
            (0..3).map(|j| d_columns[j][m] * u_dot[j]).sum::<f64>() + dd[m].du
        });
        let accelerations = all_rates(u_dot, d_dot);
        let front = k.centres[3] + k.to_front_contact;
        let (s, c) = sin_cos(state.psi);
        let heading = |v: V3<f64>| [c * v.x - s * v.y, s * v.x + c * v.y, v.z];
        let centre_accelerations: [[f64; 3]; 4] = std::array::from_fn(|body| {
            let p = |j: usize| partials[j].linear[body].times(u_dot[j]);
            heading(centre_a0[body] + p(0) + p(1) + p(2))
        });
        let speed = -g.r_rear * (rates[rate::REAR_WHEEL] + rates[rate::PITCH]);
        Ok(Motion {
            pitch: theta,
            rates,
            accelerations,
            speed,
            rear_contact_velocity: [speed * c, speed * s],
            front_contact: [c * front.x - s * front.y, s * front.x + c * front.y],
            energy: kinetic + potential,
            centre_accelerations,
        })
    }
}

/// The generalized forces of the applied torques, `[T_phi, T_delta, −T_drive]`.
fn generalized_forces(t: &Torques) -> [f64; 3] {
    [t.t_phi, t.t_delta, -t.t_drive]
}
