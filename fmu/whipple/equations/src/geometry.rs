//! Where the bicycle's parts are: its geometry in the rear frame, the four
//! orientations, and the pitch that keeps the front wheel on the ground.
//!
//! Frames and angles follow Meijaard et al. 2007: the inertial frame has `x`
//! forward, `y` right, `z` down; the rear frame is turned by yaw `psi` about `z`,
//! roll `phi` about the new `x` (positive: leaning right) and pitch `theta` about
//! the new `y` (positive: nose up), `R_B = R_z(psi) R_x(phi) R_y(theta)`; the front
//! frame by the steer angle `delta` about the steer axis (positive: to the right),
//! `R_H = R_B R_s(delta)`. At `psi = phi = theta = delta = 0` the body frames are
//! the inertial one and the parameters of Table 1 are their coordinates.

use crate::real::{sin_cos, Dual, Real};
use crate::vector::{M3, V3};
use crate::EquationsError;
use lpv::bicycle::Whipple;

/// The bicycle's geometry and mass distribution in its body frames, from the 26
/// parameters: what the kinematics need, computed once.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// Rear wheel radius `r_R`.
    pub r_rear: f64,
    /// Front wheel radius `r_F`.
    pub r_front: f64,
    /// Gravity `g` (along `+z`).
    pub g: f64,
    /// Rear frame centre of mass, from the rear wheel centre (rear body frame).
    pub rear_frame_centre: V3<f64>,
    /// The steer axis' ground point at the reference configuration, from the rear
    /// wheel centre (rear body frame): a point of both frames.
    pub steer_point: V3<f64>,
    /// The steer axis, pointing down (rear body frame).
    pub steer_axis: V3<f64>,
    /// Front frame centre of mass at `delta = 0`, from the rear wheel centre.
    pub front_frame_centre: V3<f64>,
    /// Front wheel centre at `delta = 0`, from the rear wheel centre.
    pub front_wheel_centre: V3<f64>,
    /// Masses: rear wheel, rear frame, front frame, front wheel.
    pub masses: [f64; 4],
    /// Inertia tensors about the centres of mass, in each body's frame (the wheels'
    /// in their frame's, which is the same for an axisymmetric wheel).
    pub inertias: [M3<f64>; 4],
}

/// The bodies, in the order of [`Geometry::masses`].
pub const BODIES: [&str; 4] = ["rear wheel", "rear frame", "front frame", "front wheel"];

impl Geometry {
    /// The geometry of a bicycle; parameters that describe no physical bicycle are
    /// refused, naming the parameter and its value.
    pub fn new(p: &Whipple) -> Result<Geometry, EquationsError> {
        p.validate().map_err(EquationsError::Parameters)?;
        let (sin_l, cos_l) = sin_cos(p.lambda);
        // Body coordinates from the rear wheel centre, which is r_R above the rear contact.
        let from_rear_centre = |x: f64, z: f64| V3::new(x, 0.0, z + p.r_R);
        let steer_point = from_rear_centre(p.w + p.c, 0.0);
        let geometry = Geometry {
            r_rear: p.r_R,
            r_front: p.r_F,
            g: p.g,
            rear_frame_centre: from_rear_centre(p.x_B, p.z_B),
            steer_point,
            steer_axis: V3::new(sin_l, 0.0, cos_l),
            front_frame_centre: from_rear_centre(p.x_H, p.z_H),
            front_wheel_centre: from_rear_centre(p.w, -p.r_F),
            masses: [p.m_R, p.m_B, p.m_H, p.m_F],
            inertias: [
                diagonal(p.I_Rxx, p.I_Ryy, p.I_Rxx),
                symmetric_xz(p.I_Bxx, p.I_Byy, p.I_Bzz, p.I_Bxz),
                symmetric_xz(p.I_Hxx, p.I_Hyy, p.I_Hzz, p.I_Hxz),
                diagonal(p.I_Fxx, p.I_Fyy, p.I_Fxx),
            ],
        };
        // The frames' centres of mass above the ground (the wheels' are by their radii).
        for (name, z) in [("z_B", p.z_B), ("z_H", p.z_H)] {
            // Finite here (validated above).
            if z >= 0.0 {
                return Err(EquationsError::Geometry(format!(
                    "{name} = {z} m: a centre of mass at or below the ground (z points down)"
                )));
            }
        }
        Ok(geometry)
    }
}

fn diagonal(xx: f64, yy: f64, zz: f64) -> M3<f64> {
    symmetric_xz(xx, yy, zz, 0.0)
}

fn symmetric_xz(xx: f64, yy: f64, zz: f64, xz: f64) -> M3<f64> {
    M3::from_rows([
        V3::new(xx, 0.0, xz),
        V3::new(0.0, yy, 0.0),
        V3::new(xz, 0.0, zz),
    ])
}

/// Rotation by `angle` about the unit vector `axis` (Rodrigues).
fn rotation_about<T: Real>(axis: V3<f64>, sin: T, cos: T) -> M3<T> {
    let one_minus = T::constant(1.0) - cos;
    let a = V3::<T>::constant(axis);
    let outer = |u: T, v: T| u * v * one_minus;
    M3::from_rows([
        V3::new(
            cos + outer(a.x, a.x),
            outer(a.x, a.y) - a.z * sin,
            outer(a.x, a.z) + a.y * sin,
        ),
        V3::new(
            outer(a.y, a.x) + a.z * sin,
            cos + outer(a.y, a.y),
            outer(a.y, a.z) - a.x * sin,
        ),
        V3::new(
            outer(a.z, a.x) - a.y * sin,
            outer(a.z, a.y) + a.x * sin,
            cos + outer(a.z, a.z),
        ),
    ])
}

/// The height equation of the front contact as a function of the pitch, for a
/// given roll and steer: `F(theta) = 0` when the front wheel touches the ground.
/// `z` components only, so the yaw (about `z`) drops out.
struct FrontHeight {
    sin_phi: f64,
    cos_phi: f64,
    /// Front wheel centre from the rear one, rear body frame, at this steer.
    centre: V3<f64>,
    /// Front wheel axle, rear body frame, at this steer.
    axle: V3<f64>,
    r_rear: f64,
    r_front: f64,
}

impl FrontHeight {
    /// `z` of the rear-frame vector `v` in the inertial frame at pitch `(s, c)`.
    fn z_of(&self, v: V3<f64>, s: f64, c: f64) -> f64 {
        self.sin_phi * v.y + self.cos_phi * (c * v.z - s * v.x)
    }

    /// Its derivative with respect to the pitch: the roll's term `sin_phi v.y` does
    /// not turn with the pitch.
    fn dz_of(&self, v: V3<f64>, s: f64, c: f64) -> f64 {
        self.cos_phi * (-s * v.z - c * v.x)
    }

    /// `F(theta)` and `F'(theta)`; `None` when the front wheel plane is horizontal.
    fn residual(&self, theta: f64) -> Option<(f64, f64)> {
        let (s, c) = sin_cos(theta);
        let a_z = self.z_of(self.axle, s, c);
        let da_z = self.dz_of(self.axle, s, c);
        let radial = 1.0 - a_z * a_z;
        if radial.is_nan() || radial <= 0.0 {
            return None;
        }
        let radial = radial.sqrt();
        let f = -self.r_rear * self.cos_phi + self.z_of(self.centre, s, c) + self.r_front * radial;
        let df = self.dz_of(self.centre, s, c) - self.r_front * a_z * da_z / radial;
        Some((f, df))
    }
}

impl Geometry {
    /// The rear-frame vector `v` of the front frame at steer `(sin, cos)`, about the
    /// steer axis through [`Geometry::steer_point`].
    fn steered_point<T: Real>(&self, rotation: &M3<T>, v: V3<f64>) -> V3<T> {
        let s = V3::<T>::constant(self.steer_point);
        s + rotation.apply(V3::constant(v - self.steer_point))
    }

    /// A roll and steer angle with their trigonometry, for [`Geometry::pitch_at`]
    /// and [`Kinematics::at_zero_yaw`] to share.
    pub fn roll_steer(&self, phi: f64, delta: f64) -> RollSteer {
        let (sin_delta, cos_delta) = sin_cos(delta);
        RollSteer {
            phi,
            delta,
            roll: sin_cos(phi),
            steer: rotation_about(self.steer_axis, sin_delta, cos_delta),
        }
    }

    /// The rear frame's pitch that puts the front wheel on the ground at roll `phi`
    /// and steer `delta`, to the last bits (Newton's method from the reference
    /// pitch 0, so the answer depends on the configuration only). An error when no
    /// pitch near the reference one does (the bicycle lies on the ground, or the
    /// front wheel cannot reach it).
    pub fn pitch(&self, phi: f64, delta: f64) -> Result<f64, EquationsError> {
        self.pitch_at(&self.roll_steer(phi, delta))
    }

    /// [`Geometry::pitch`] at a roll and steer whose trigonometry is done.
    pub fn pitch_at(&self, at: &RollSteer) -> Result<f64, EquationsError> {
        let (phi, delta, steer) = (at.phi, at.delta, &at.steer);
        let (sin_phi, cos_phi) = at.roll;
        let height = FrontHeight {
            sin_phi,
            cos_phi,
            centre: self.steered_point(steer, self.front_wheel_centre),
            axle: steer.apply(V3::new(0.0, 1.0, 0.0)),
            r_rear: self.r_rear,
            r_front: self.r_front,
        };
        let none = || {
            EquationsError::Contact(format!(
                "no pitch puts the front wheel on the ground at roll phi = {phi} rad and steer delta = {delta} rad"
            ))
        };
        let mut theta = 0.0_f64;
        for _ in 0..50 {
            let (f, df) = height.residual(theta).ok_or_else(none)?;
            if df.is_nan() || df == 0.0 {
                return Err(none());
            }
            let step = f / df;
            theta -= step;
            if theta.is_nan() || theta.abs() >= std::f64::consts::FRAC_PI_2 {
                return Err(none());
            }
            // Newton converges quadratically: once the step is at the rounding
            // level, one more changes nothing that matters.
            if step.abs() <= 4.0 * f64::EPSILON * (1.0 + theta.abs()) {
                return Ok(theta);
            }
        }
        Err(none())
    }
}

/// A roll `phi` and steer `delta` with the roll's sine and cosine and the steer
/// rotation: the trigonometry the pitch and the kinematics both need, done once.
#[derive(Clone, Copy, Debug)]
pub struct RollSteer {
    phi: f64,
    delta: f64,
    roll: (f64, f64),
    steer: M3<f64>,
}

/// The rates of the configuration, in the order the kinematics use them.
pub mod rate {
    /// Yaw rate `psi_dot`.
    pub const YAW: usize = 0;
    /// Roll rate `phi_dot`.
    pub const ROLL: usize = 1;
    /// Pitch rate `theta_dot`.
    pub const PITCH: usize = 2;
    /// Rear wheel rate `theta_R_dot`, relative to the rear frame.
    pub const REAR_WHEEL: usize = 3;
    /// Steer rate `delta_dot`.
    pub const STEER: usize = 4;
    /// Front wheel rate `theta_F_dot`, relative to the front frame.
    pub const FRONT_WHEEL: usize = 5;
    /// How many.
    pub const COUNT: usize = 6;
}

/// The configuration's effect on velocities: the axes of the six rates and the
/// lever arms, from which [`Kinematics::twists`] gives every velocity for given rates
/// (the velocities are linear in the rates).
#[derive(Clone, Copy, Debug)]
pub struct Kinematics<T> {
    /// Rear frame orientation `R_B`.
    pub rear: M3<T>,
    /// Front frame orientation `R_H`.
    pub front: M3<T>,
    /// Centres of mass from the rear contact, inertial frame (bodies in [`BODIES`] order).
    pub centres: [V3<T>; 4],
    /// From the front wheel centre to its ground contact, inertial frame.
    pub to_front_contact: V3<T>,
    roll_axis: V3<T>,
    pitch_axis: V3<T>,
    steer_axis: V3<T>,
    front_axle: V3<T>,
    to_rear_centre: V3<T>,
    /// From the rear wheel centre: the rear frame's centre, the steer point.
    frame: V3<T>,
    steer_point: V3<T>,
    /// From the steer point: the front frame's centre, the front wheel centre.
    front_frame: V3<T>,
    front_centre: V3<T>,
}

/// The velocities for given rates.
#[derive(Clone, Copy, Debug)]
pub struct Twists<T> {
    /// Each body's angular velocity ([`BODIES`] order), inertial frame.
    pub angular: [V3<T>; 4],
    /// Each body's centre-of-mass velocity.
    pub linear: [V3<T>; 4],
}

impl<T: Real> Kinematics<T> {
    /// The kinematics at yaw `psi`, roll `phi`, pitch `theta` and steer `delta`.
    pub fn new(g: &Geometry, psi: T, phi: T, theta: T, delta: T) -> Kinematics<T> {
        let (sd, cd) = delta.sin_cos();
        let steer = rotation_about(g.steer_axis, sd, cd);
        Kinematics::of_rotations(g, psi.sin_cos(), phi.sin_cos(), theta.sin_cos(), steer)
    }

    /// The kinematics from the sines and cosines of yaw, roll and pitch and the
    /// steer rotation.
    fn of_rotations(
        g: &Geometry,
        (sy, cy): (T, T),
        (sr, cr): (T, T),
        (sp, cp): (T, T),
        steer: M3<T>,
    ) -> Kinematics<T> {
        let (zero, one) = (T::constant(0.0), T::constant(1.0));
        let yaw = M3::from_rows([
            V3::new(cy, -sy, zero),
            V3::new(sy, cy, zero),
            V3::new(zero, zero, one),
        ]);
        let roll = M3::from_rows([
            V3::new(one, zero, zero),
            V3::new(zero, cr, -sr),
            V3::new(zero, sr, cr),
        ]);
        let pitch = M3::from_rows([
            V3::new(cp, zero, sp),
            V3::new(zero, one, zero),
            V3::new(-sp, zero, cp),
        ]);
        let yaw_roll = yaw * roll;
        let rear = yaw_roll * pitch;
        let front = rear * steer;
        let front_axle = front.column(1);
        // From the rear contact to the rear wheel centre: r_R up in the wheel plane.
        let to_rear_centre = -yaw_roll.column(2).times(T::constant(g.r_rear));
        let in_rear = |v: V3<T>| rear.apply(v);
        let frame = in_rear(V3::constant(g.rear_frame_centre));
        let steer_point = in_rear(V3::constant(g.steer_point));
        let front_frame = in_rear(g.steered_point(&steer, g.front_frame_centre));
        let front_centre = in_rear(g.steered_point(&steer, g.front_wheel_centre));
        let to_front_contact = lowest_point(front_axle, g.r_front);
        Kinematics {
            rear,
            front,
            centres: [
                to_rear_centre,
                to_rear_centre + frame,
                to_rear_centre + front_frame,
                to_rear_centre + front_centre,
            ],
            to_front_contact,
            roll_axis: yaw.column(0),
            pitch_axis: yaw_roll.column(1),
            steer_axis: in_rear(V3::constant(g.steer_axis)),
            front_axle,
            to_rear_centre,
            frame,
            steer_point,
            front_frame: front_frame - steer_point,
            front_centre: front_centre - steer_point,
        }
    }

    /// The rear frame's angular velocity, and the rear wheel centre's and the steer
    /// point's velocities: the chain both [`Kinematics::twists`] and
    /// [`Kinematics::front_contact`] start from.
    fn rear_chain(&self, r: &[T; rate::COUNT]) -> (V3<T>, V3<T>, V3<T>, V3<T>) {
        let w_frame = V3::new(T::constant(0.0), T::constant(0.0), r[rate::YAW])
            + self.roll_axis.times(r[rate::ROLL])
            + self.pitch_axis.times(r[rate::PITCH]);
        // The rear axle is the pitch axis. The wheel's point at the ground is at rest.
        let w_rear_wheel = w_frame + self.pitch_axis.times(r[rate::REAR_WHEEL]);
        let v_rear_centre = w_rear_wheel.cross(self.to_rear_centre);
        let v_steer_point = v_rear_centre + w_frame.cross(self.steer_point);
        (w_frame, w_rear_wheel, v_rear_centre, v_steer_point)
    }

    /// The velocity of the front wheel's material point at the ground per unit of each
    /// rate ([`rate`] order): the rate's axis crossed with the arm from that axis to
    /// the contact, so that [`Kinematics::front_contact`] is their sum weighted by the
    /// rates. The contact constraints' coefficients, without a call per rate.
    pub fn contact_partials(&self) -> [V3<T>; rate::COUNT] {
        let (zero, one) = (T::constant(0.0), T::constant(1.0));
        // From the steer point, and from the rear contact (on the yaw, roll and pitch axes).
        let wheel = self.front_centre + self.to_front_contact;
        let arm = self.to_rear_centre + self.steer_point + wheel;
        let mut p = [V3::new(zero, zero, zero); rate::COUNT];
        p[rate::YAW] = V3::new(zero, zero, one).cross(arm);
        p[rate::ROLL] = self.roll_axis.cross(arm);
        p[rate::PITCH] = self.pitch_axis.cross(arm);
        // The rear wheel turns about its axle through the rear wheel centre.
        p[rate::REAR_WHEEL] = self.pitch_axis.cross(self.to_rear_centre);
        p[rate::STEER] = self.steer_axis.cross(wheel);
        p[rate::FRONT_WHEEL] = self.front_axle.cross(self.to_front_contact);
        p
    }

    /// The velocity of the front wheel's material point at the ground for rates `r`.
    pub fn front_contact(&self, r: &[T; rate::COUNT]) -> V3<T> {
        let (w_frame, _, _, v_steer_point) = self.rear_chain(r);
        let w_front_frame = w_frame + self.steer_axis.times(r[rate::STEER]);
        let w_front_wheel = w_front_frame + self.front_axle.times(r[rate::FRONT_WHEEL]);
        v_steer_point
            + w_front_frame.cross(self.front_centre)
            + w_front_wheel.cross(self.to_front_contact)
    }

    /// Every body's angular and centre-of-mass velocity for rates `r`.
    pub fn twists(&self, r: &[T; rate::COUNT]) -> Twists<T> {
        let (w_frame, w_rear_wheel, v_rear_centre, v_steer_point) = self.rear_chain(r);
        let w_front_frame = w_frame + self.steer_axis.times(r[rate::STEER]);
        let w_front_wheel = w_front_frame + self.front_axle.times(r[rate::FRONT_WHEEL]);
        Twists {
            angular: [w_rear_wheel, w_frame, w_front_frame, w_front_wheel],
            linear: [
                v_rear_centre,
                v_rear_centre + w_frame.cross(self.frame),
                v_steer_point + w_front_frame.cross(self.front_frame),
                v_steer_point + w_front_frame.cross(self.front_centre),
            ],
        }
    }
}

/// From the centre of a wheel of `radius` with this `axle` to its lowest point: down,
/// projected on the wheel's plane.
fn lowest_point<T: Real>(axle: V3<T>, radius: f64) -> V3<T> {
    let e_z = V3::new(T::constant(0.0), T::constant(0.0), T::constant(1.0));
    let down = e_z - axle.times(axle.z);
    down.times(T::constant(radius) / down.dot(down).sqrt())
}

/// The vector `v` turning at the angular velocity `w`: its time derivative is `w × v`.
fn turning(v: V3<f64>, w: V3<f64>) -> V3<Dual> {
    V3::moving(v, w.cross(v))
}

/// The rotation `m` of a frame turning at `w`: each column turns.
fn turning_frame(m: &M3<f64>, w: V3<f64>) -> M3<Dual> {
    let columns = [0, 1, 2].map(|j| turning(m.column(j), w));
    M3::from_rows(columns).transpose()
}

impl Kinematics<f64> {
    /// [`Kinematics::new`] at yaw 0, roll and steer `at` and pitch `theta`, bit for
    /// bit, without their trigonometry again.
    pub fn at_zero_yaw(g: &Geometry, at: &RollSteer, theta: f64) -> Kinematics<f64> {
        Kinematics::of_rotations(g, (0.0, 1.0), at.roll, sin_cos(theta), at.steer)
    }

    /// These kinematics moving at the rates `r`, each vector with its time derivative
    /// in the ε part: what [`Kinematics::new`] gives in dual numbers for angles
    /// moving at `r`, from the frames' angular velocities instead (a vector fixed in
    /// a frame turning at `w` changes by `w × v`), without the trigonometry and the
    /// rotations again.
    pub fn moving(&self, g: &Geometry, r: &[f64; rate::COUNT]) -> Kinematics<Dual> {
        // The frames of the rotation sequence yaw, roll, pitch, steer.
        let w_yaw = V3::new(0.0, 0.0, r[rate::YAW]);
        let w_yaw_roll = w_yaw + self.roll_axis.times(r[rate::ROLL]);
        let w_rear = w_yaw_roll + self.pitch_axis.times(r[rate::PITCH]);
        let w_front = w_rear + self.steer_axis.times(r[rate::STEER]);
        let to_rear_centre = turning(self.to_rear_centre, w_yaw_roll);
        let frame = turning(self.frame, w_rear);
        let steer_point = turning(self.steer_point, w_rear);
        let front_frame = turning(self.front_frame, w_front);
        let front_centre = turning(self.front_centre, w_front);
        let front_axle = turning(self.front_axle, w_front);
        Kinematics {
            rear: turning_frame(&self.rear, w_rear),
            front: turning_frame(&self.front, w_front),
            centres: {
                let rear_centre = to_rear_centre.derivative();
                let steer_point = rear_centre + steer_point.derivative();
                let derivatives = [
                    rear_centre,
                    rear_centre + frame.derivative(),
                    steer_point + front_frame.derivative(),
                    steer_point + front_centre.derivative(),
                ];
                std::array::from_fn(|i| V3::moving(self.centres[i], derivatives[i]))
            },
            to_front_contact: lowest_point(front_axle, g.r_front),
            roll_axis: turning(self.roll_axis, w_yaw),
            pitch_axis: turning(self.pitch_axis, w_yaw_roll),
            steer_axis: turning(self.steer_axis, w_rear),
            front_axle,
            to_rear_centre,
            frame,
            steer_point,
            front_frame,
            front_centre,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upright_and_straight_the_pitch_is_zero_and_the_contacts_are_table_1s() {
        let g = Geometry::new(&Whipple::benchmark()).unwrap();
        assert_eq!(g.pitch(0.0, 0.0).unwrap(), 0.0);
        let k = Kinematics::<f64>::new(&g, 0.0, 0.0, 0.0, 0.0);
        let front_contact = k.centres[3] + k.to_front_contact;
        assert!(
            (front_contact - V3::new(1.02, 0.0, 0.0))
                .value()
                .dot(V3::new(1.0, 1.0, 1.0))
                .abs()
                < 1e-15
        );
        assert!((k.centres[1] - V3::new(0.3, 0.0, -0.9)).x.abs() < 1e-15);
    }

    #[test]
    fn the_pitch_puts_the_front_wheel_on_the_ground_to_the_last_bits() {
        let g = Geometry::new(&Whipple::benchmark()).unwrap();
        // Leaning far with a little steer too: Newton's method converges there only
        // with the height's true derivative.
        for (phi, delta) in [
            (0.3, 0.0),
            (0.62, -0.23),
            (-0.9, 0.8),
            (0.1, 1.2),
            (1.2, 0.1),
            (-1.3, -0.05),
        ] {
            let theta = g.pitch(phi, delta).unwrap();
            let k = Kinematics::<f64>::new(&g, 0.4, phi, theta, delta);
            let height = (k.centres[3] + k.to_front_contact).z;
            assert!(
                height.abs() < 1e-15,
                "phi {phi} delta {delta}: height {height:e}"
            );
        }
        // Lying on the ground, the front wheel cannot be put on it by pitching.
        assert!(g.pitch(std::f64::consts::FRAC_PI_2, 0.0).is_err());
    }

    /// A general configuration and general rates (yaw, roll, pitch, rear wheel, steer,
    /// front wheel).
    fn general() -> (Geometry, Kinematics<f64>, [f64; rate::COUNT]) {
        let g = Geometry::new(&Whipple::benchmark()).unwrap();
        let (phi, delta) = (0.62, -0.23);
        let theta = g.pitch(phi, delta).unwrap();
        let k = Kinematics::<f64>::new(&g, 0.4, phi, theta, delta);
        (g, k, [0.3, -0.7, 0.05, -9.0, 1.1, -8.0])
    }

    #[test]
    fn the_contact_partials_are_the_front_contact_velocity_per_unit_rate() {
        let (_, k, r) = general();
        let partials = k.contact_partials();
        let mut sum = V3::zero();
        for (i, p) in partials.into_iter().enumerate() {
            let mut unit = [0.0; rate::COUNT];
            unit[i] = 1.0;
            let e = p - k.front_contact(&unit);
            assert!(e.dot(e).sqrt() < 1e-15, "rate {i}: {e:?}");
            sum = sum + p.times(r[i]);
        }
        let e = sum - k.front_contact(&r);
        assert!(e.dot(e).sqrt() < 1e-14, "{e:?}");
    }

    /// Every vector of the kinematics: the orientations' rows and all the arms and axes.
    fn vectors<T: Real>(k: &Kinematics<T>) -> Vec<V3<T>> {
        let mut v = vec![];
        v.extend(k.rear.rows);
        v.extend(k.front.rows);
        v.extend(k.centres);
        v.extend([
            k.to_front_contact,
            k.roll_axis,
            k.pitch_axis,
            k.steer_axis,
            k.front_axle,
            k.to_rear_centre,
            k.frame,
            k.steer_point,
            k.front_frame,
            k.front_centre,
        ]);
        v
    }

    #[test]
    fn at_zero_yaw_the_shared_trigonometry_changes_no_bit() {
        let g = Geometry::new(&Whipple::benchmark()).unwrap();
        let (phi, delta) = (0.62, -0.23);
        let at = g.roll_steer(phi, delta);
        let theta = g.pitch_at(&at).unwrap();
        assert_eq!(theta, g.pitch(phi, delta).unwrap());
        assert_eq!(
            vectors(&Kinematics::at_zero_yaw(&g, &at, theta)),
            vectors(&Kinematics::<f64>::new(&g, 0.0, phi, theta, delta))
        );
    }

    #[test]
    fn moving_kinematics_are_those_of_the_angles_in_dual_numbers() {
        let (g, k, r) = general();
        let (psi, phi, delta) = (0.4, 0.62, -0.23);
        let theta = g.pitch(phi, delta).unwrap();
        let at = |x: f64, i: usize| Dual::new(x, r[i]);
        let dual = Kinematics::<Dual>::new(
            &g,
            at(psi, rate::YAW),
            at(phi, rate::ROLL),
            at(theta, rate::PITCH),
            at(delta, rate::STEER),
        );
        let moving = k.moving(&g, &r);
        for (i, (m, d)) in vectors(&moving).into_iter().zip(vectors(&dual)).enumerate() {
            // The same operations on the values; the derivatives by another road.
            assert_eq!(m.value(), d.value(), "vector {i}");
            let e = m.derivative() - d.derivative();
            assert!(e.dot(e).sqrt() < 1e-14, "vector {i}: {e:?}");
        }
    }
}
