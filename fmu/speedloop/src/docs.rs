//! The model-specific part of SpeedLoop's `documentation/index.html`.

use crate::model::{effective_mass, DEFAULT_POLE};
use lpv::bicycle::Whipple;

/// HTML for the equations section of SpeedLoop's documentation.
pub fn equations_html() -> String {
    let benchmark = Whipple::benchmark();
    format!(
        "<h2>The law</h2>\n\
<pre>T_drive = r_R m (a_ref + 2 pole e + pole&sup2; error_integral),   e = v_ref &minus; v,   \
der(error_integral) = e</pre>\n\
<p>Feed-forward of the reference's acceleration <code>a_ref</code> plus a PI on the speed \
error, for the effective mass <code>m</code> the drive torque accelerates at the rear contact \
(the bicycle's mass plus the wheels' spin inertias over their radii squared) and the rear wheel \
radius <code>r_R</code>. On straight running <code>m v' = T_drive / r_R</code>, so the error \
obeys <code>e'' + 2 pole e' + pole&sup2; e = 0</code> when <code>a_ref</code> is the \
reference's acceleration: a double pole at <code>&minus;pole</code> (default {DEFAULT_POLE} \
rad/s). Defaults: the benchmark bicycle of Meijaard et al. 2007, <code>m</code> = {:.6} kg, \
<code>r_R</code> = {} m; set both for another bicycle.</p>\n\
<p><code>T_drive</code> depends directly on the inputs: a get right after a set sees the new \
torque. <code>error_integral</code> is 0 at initialization.</p>\n\
<h2>Co-Simulation and Model Exchange</h2>\n\
<p>Co-Simulation holds the inputs over a communication step, so the error is constant over it \
and <code>fmi2DoStep</code> advances the integral by exactly <code>e h</code>: the exact \
solution of Model Exchange's <code>der(error_integral) = e</code>, which the same file \
offers (one continuous state, no event indicators).</p>\n\
<h2>Errors</h2>\n<p>A non-finite input or parameter, or <code>m</code>, <code>r_R</code>, \
<code>pole</code> below 0, is refused at the set; <code>m</code>, <code>r_R</code> or \
<code>pole</code> equal to 0 by <code>fmi2ExitInitializationMode</code>, naming the parameter \
and its value. Inputs whose torque is beyond the doubles are refused and nothing is set.</p>\n",
        effective_mass(&benchmark),
        benchmark.r_R
    )
}
