//! The model-specific part of `documentation/index.html`: the equations and
//! where their numbers come from, rendered from the same constants the plant uses.

use crate::model::packaged_bicycle;
use lpv::bicycle::analysis::{capsize_speed, weave_speed};
use lpv::bicycle::MATRICES;

/// A coefficient as printed: the paper's few digits as they are, others to 5 significant.
fn short(x: f64) -> String {
    let plain = format!("{x}");
    if plain.len() <= 8 {
        plain
    } else {
        format!("{x:.5e}")
    }
}

/// HTML for the equations section of BicycleLPV's documentation.
pub fn equations_html() -> String {
    let bicycle = packaged_bicycle();
    let f = &bicycle.first_order;
    let (k0, k2, c1) = (f.stiffness_0, f.stiffness_2, f.damping_1);
    let [b3, b4] = f.steer_input.map(short);
    let [e3, e4] = f.roll_input.map(short);
    let term = |c0: f64, c2: f64, tag: &str| {
        if c2 == 0.0 {
            short(c0)
        } else {
            format!(
                "{} {} {}{tag}",
                short(c0),
                if c2 < 0.0 { "&minus;" } else { "+" },
                short(c2.abs())
            )
        }
    };
    let speed = |v: Option<f64>| {
        v.map_or_else(|| "none below 10 m/s".to_owned(), |v| format!("{v:.3} m/s"))
    };
    let (weave, capsize) = (
        speed(weave_speed(&bicycle, 0.0, 10.0)),
        speed(capsize_speed(&bicycle, 0.0, 10.0)),
    );
    let parameters = MATRICES
        .iter()
        .map(|(m, unit, what)| {
            format!("<code>{m}_11</code> &hellip; <code>{m}_22</code> ({what}, {unit})")
        })
        .collect::<Vec<_>>()
        .join(", ");
    let row = |i: usize| {
        format!(
            "<tr><td>{}</td><td>{}</td><td>{}&middot;v</td><td>{}&middot;v</td></tr>",
            term(k0[i][0], k2[i][0], "&middot;v&sup2;"),
            term(k0[i][1], k2[i][1], "&middot;v&sup2;"),
            short(c1[i][0]),
            short(c1[i][1])
        )
    };
    format!(
        r#"<h2>Equations</h2>
<p>The linearized Whipple bicycle of Meijaard, Papadopoulos, Ruina and Schwab,
<code>M q&#776; + v C&#8321; q&#775; + (g K&#8320; + v&sup2; K&#8322;) q = f</code> with
<code>q = [phi, delta]</code> and <code>f = [T_phi, T_delta]</code>, in the state-space
form of Andreo, Cerone, Dzung and Regruto, <em>Experimental results on LPV stabilization
of a riderless bicycle</em>, eq. (2)&ndash;(4). The packaged bicycle is
<strong>{name}</strong>; its canonical matrices are the fixed parameters {parameters} and
<code>g</code>, so an importer can set another bicycle before initialization without
rebuilding. While they keep their start values the plant steps with the packaged
first-order form below; otherwise with <code>A(v)</code>, <code>B</code>, <code>E</code>
computed from them (<code>M&#8315;&sup1;</code> times each matrix).</p>
<p><code>x' = A(v) x + B T_delta + E T_phi</code>, &nbsp; <code>x = [phi, delta, phi_dot, delta_dot]</code></p>
<table class="matrix"><caption>Rows 3&ndash;4 of A(v) (rows 1&ndash;2 are [0 0 1 0] and [0 0 0 1])</caption>
{}{}</table>
<p><code>B = [0, 0, {b3}, {b4}]&#7488;</code> (steer torque, the second column of
M&#8315;&sup1;).</p>
<p><code>E = [0, 0, {e3}, {e4}]&#7488;</code> (roll torque, the first column of
M&#8315;&sup1;). For the seed paper's bicycle, which prints no E, its second entry equals
B's third because M&#8315;&sup1; is symmetric, and its first entry (M&#8315;&sup1;)&#8321;&#8321;
follows from the symmetry of K&#8320; in the Whipple model: a linear equation in the one
unknown, whose solution gives a positive definite M.</p>
<h2>Stepping</h2>
<p>Inputs are constant over a communication step (FMI 2.0 co-simulation), and for a fixed
speed the plant is linear and time-invariant, so each step is the exact zero-order-hold
solution <code>x(t+h) = &Phi; x(t) + &Gamma; [T_delta, T_phi]&#7488;</code> with
<code>[&Phi; &Gamma;] </code> the top rows of <code>exp([[A(v), [B E]], [0, 0]] h)</code>.
The pair is cached while <code>v</code> and <code>h</code> stay the same. There is no
solver tolerance: the result is exact to rounding for any step size, and the step size
may change from one step to the next.</p>
<p>The speed <code>v</code> is an input held over the step like the torques, declared in
[0, 10] m/s (the model linearizes forward riding). Open loop the {name} bicycle's weave mode
becomes stable at {weave} (weave speed) and its capsize mode unstable at {capsize} (capsize
speed).</p>
<h2>Initial state</h2>
<p>The outputs <code>phi</code>, <code>delta</code>, <code>phi_dot</code>, <code>delta_dot</code>
are the state, calculated at initialization from the fixed parameters <code>phi_0</code>,
<code>delta_0</code>, <code>phi_dot_0</code>, <code>delta_dot_0</code> (start 0).</p>
<h2>Model Exchange</h2>
<p>The same file offers Model Exchange: the importer integrates the continuous states
<code>x</code> from <code>der(phi)</code> &hellip; <code>der(delta_dot)</code> =
<code>A(v) x + B T_delta + E T_phi</code> (the bicycle its parameters describe); there are no
event indicators.</p>"#,
        row(0),
        row(1),
        name = bicycle.name,
    )
}
