//! The model-specific part of `documentation/index.html`: the equations and
//! where their numbers come from, rendered from the same constants the plant uses.

use lpv::plant::{inverse_mass_11, paper};

/// HTML for the equations section of BicycleLPV's documentation.
pub fn equations_html() -> String {
    let k0 = paper::STIFFNESS_0;
    let k2 = paper::STIFFNESS_2;
    let c1 = paper::DAMPING_1;
    let [b3, b4] = paper::STEER_INPUT;
    let term = |c0: f64, c2: f64, tag: &str| {
        if c2 == 0.0 {
            format!("{c0}")
        } else {
            format!(
                "{c0} {} {}{tag}",
                if c2 < 0.0 { "&minus;" } else { "+" },
                c2.abs()
            )
        }
    };
    let row = |i: usize| {
        format!(
            "<tr><td>{}</td><td>{}</td><td>{}&middot;v</td><td>{}&middot;v</td></tr>",
            term(k0[i][0], k2[i][0], "&middot;v&sup2;"),
            term(k0[i][1], k2[i][1], "&middot;v&sup2;"),
            c1[i][0],
            c1[i][1]
        )
    };
    format!(
        r#"<h2>Equations</h2>
<p>The linearized Whipple bicycle of Meijaard, Papadopoulos, Ruina and Schwab,
<code>M q&#776; + v C&#8321; q&#775; + (K&#8320; + v&sup2; K&#8322;) q = f</code> with
<code>q = [phi, delta]</code> and <code>f = [T_phi, T_delta]</code>, in the state-space
form of Andreo, Cerone, Dzung and Regruto, <em>Experimental results on LPV stabilization
of a riderless bicycle</em>, eq. (2)&ndash;(4):</p>
<p><code>x' = A(v) x + B T_delta + E T_phi</code>, &nbsp; <code>x = [phi, delta, phi_dot, delta_dot]</code></p>
<table class="matrix"><caption>Rows 3&ndash;4 of A(v) (rows 1&ndash;2 are [0 0 1 0] and [0 0 0 1])</caption>
{}{}</table>
<p><code>B = [0, 0, {b3}, {b4}]&#7488;</code> (steer torque, eq. 4).</p>
<p><code>E = [0, 0, {e3:.6}, {b3}]&#7488;</code> (roll torque). The paper does not print E.
E is the first column of M&#8315;&sup1;; its second entry equals B's third because M&#8315;&sup1;
is symmetric, and its first entry (M&#8315;&sup1;)&#8321;&#8321; = {e3:.6} follows from the
symmetry of K&#8320; in the Whipple model, which makes the off-diagonal entries of
M (&minus;M&#8315;&sup1;K&#8320;)&hellip; equal: a linear equation in the one unknown. The
resulting M is positive definite.</p>
<h2>Stepping</h2>
<p>Inputs are constant over a communication step (FMI 2.0 co-simulation), and for a fixed
speed the plant is linear and time-invariant, so each step is the exact zero-order-hold
solution <code>x(t+h) = &Phi; x(t) + &Gamma; [T_delta, T_phi]&#7488;</code> with
<code>[&Phi; &Gamma;] </code> the top rows of <code>exp([[A(v), [B E]], [0, 0]] h)</code>.
The pair is cached while <code>v</code> and <code>h</code> stay the same. There is no
solver tolerance: the result is exact to rounding for any step size, and the step size
may change from one step to the next.</p>
<p>The speed <code>v</code> is an input held over the step like the torques, declared in
[0, 10] m/s (the model linearizes forward riding). Open loop the bicycle is unstable below
about 3.3 m/s (weave) and above about 4.0 m/s (capsize).</p>
<h2>Initial state</h2>
<p>The outputs <code>phi</code>, <code>delta</code>, <code>phi_dot</code>, <code>delta_dot</code>
are the state, calculated at initialization from the fixed parameters <code>phi_0</code>,
<code>delta_0</code>, <code>phi_dot_0</code>, <code>delta_dot_0</code> (start 0).</p>
<h2>Model Exchange</h2>
<p>The same file offers Model Exchange: the importer integrates the continuous states
<code>x</code> from <code>der(phi)</code> &hellip; <code>der(delta_dot)</code> =
<code>A(v) x + B T_delta + E T_phi</code>; there are no event indicators.</p>"#,
        row(0),
        row(1),
        e3 = inverse_mass_11(),
    )
}
