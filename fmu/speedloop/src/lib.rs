#![forbid(unsafe_code)]
//! SpeedLoop: the speed loop that drives a bicycle's rear wheel, as an FMI unit.
//!
//! `T_drive = r_R m (a_ref + 2 p e + p² ∫e)`, `e = v_ref − v`: feed-forward of the
//! reference's acceleration plus a PI on the speed error, for the effective mass `m`
//! the drive accelerates at the rear contact; the closed speed loop `m v' = T_drive / r_R`
//! has a double pole at `−p`.
//!
//! - [`model`]: the variables, the law and its integral (co-simulation and Model Exchange).

pub mod docs;
pub mod model;

pub use docs::equations_html;
pub use model::{description, effective_mass, SpeedLoop};
