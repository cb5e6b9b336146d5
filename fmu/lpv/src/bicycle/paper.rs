//! The seed paper's bicycle as printed: entries of rows 3–4 of `A(v)` in eq. (4),
//! `A[2..4, 0..2] = -M⁻¹ (g K0 + v² K2)`, `A[2..4, 2..4] = -M⁻¹ v C1`, and `B`.

use super::FirstOrder;

/// `-M⁻¹ g K0`: the speed-independent stiffness block.
pub const STIFFNESS_0: [[f64; 2]; 2] = [[13.67, 0.225], [4.857, 10.81]];
/// `-M⁻¹ K2`: the block multiplied by `v²` (only the steer column is non-zero).
pub const STIFFNESS_2: [[f64; 2]; 2] = [[0.0, -1.319], [0.0, -1.125]];
/// `-M⁻¹ C1`: the block multiplied by `v`.
pub const DAMPING_1: [[f64; 2]; 2] = [[-0.164, -0.552], [3.621, -2.388]];
/// Rows 3–4 of `B`: the second column of `M⁻¹` (steer torque input).
pub const STEER_INPUT: [f64; 2] = [-0.339, 7.457];
/// The gravity the canonical `K0` is given for (the paper does not print `g`).
pub const G: f64 = 9.81;

/// `(M⁻¹)₁₁`, the one entry of `M⁻¹` the paper does not print (see
/// [`FirstOrder::from_printed`], which computes it the same way).
pub const INVERSE_MASS_11: f64 = {
    let g = STIFFNESS_0;
    let [b, d] = STEER_INPUT;
    (d * g[0][1] - b * g[1][1] + b * g[0][0]) / g[1][0]
};

/// The paper's bicycle in first-order form.
pub const FIRST_ORDER: FirstOrder = FirstOrder {
    stiffness_0: STIFFNESS_0,
    stiffness_2: STIFFNESS_2,
    damping_1: DAMPING_1,
    steer_input: STEER_INPUT,
    roll_input: [INVERSE_MASS_11, STEER_INPUT[0]],
};
