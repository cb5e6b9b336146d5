//! The model-specific part of LPVController's `documentation/index.html`.

use crate::schedule_data::{SETTINGS, SHA256};
use crate::EMBEDDED;

/// HTML for the control law and the embedded schedule.
pub fn equations_html() -> String {
    let (lo, hi) = EMBEDDED.range();
    let n = EMBEDDED.schedule.v.len();
    let mut rows = String::new();
    let step = (n / 8).max(1);
    for j in (0..n).step_by(step).chain(std::iter::once(n - 1)) {
        let v = EMBEDDED.schedule.v[j];
        let k = EMBEDDED.gains(v).k;
        rows.push_str(&format!(
            "<tr><td>{v:.3}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td></tr>\n",
            k[0], k[1], k[2], k[3]
        ));
        if j == n - 1 {
            break;
        }
    }
    format!(
        r#"<h2>Control law</h2>
<p>At every sample instant <code>t = startTime + k&middot;sample_period</code> the controller
samples <code>x = [phi, delta, phi_dot, delta_dot]</code> and <code>v</code> and sets</p>
<p><code>T_delta = sat(K(v) x, &plusmn;T_max)</code>, &nbsp;
<code>K(v) = K_bar(v) Y(v)&#8315;&sup1;</code></p>
<p>with <code>Y(v)</code> and <code>K_bar(v)</code> linearly interpolated between the grid points
of the schedule, as the paper does (eq. 7). The command is held between sample instants. A master
that sets the inputs at a sample instant reads the new command at that same instant (direct
feedthrough at sample instants), so a Gauss&ndash;Seidel master that updates the controller
before stepping the plant reproduces the sampled loop exactly. A communication step longer than
the sample period is honoured with a warning (the inputs are held over it).</p>
<p>Outside the verified range [{lo}, {hi}] m/s the gains of the nearest end are held,
<code>in_schedule</code> is false, and a warning is logged once per excursion.
<code>enabled = false</code> commands zero torque.</p>
<p><b>Co-Simulation only.</b> The controller is sampled: its command changes at sample instants
only, which is what a co-simulation step expresses; as a Model Exchange FMU it would need time
events and discrete states for the same thing. <code>fmi2Instantiate</code> with
<code>fmi2ModelExchange</code> returns NULL and logs why.</p>
<h2>Embedded schedule</h2>
<p>{n} grid points, v in [{lo}, {hi}] m/s; synthesis settings: {SETTINGS}.
Schedule file SHA-256: <code>{SHA256}</code>.</p>
<table><caption>K(v) at some grid speeds (u = K x)</caption>
<tr><th>v (m/s)</th><th>k_phi</th><th>k_delta</th><th>k_phi_dot</th><th>k_delta_dot</th></tr>
{rows}</table>"#
    )
}
