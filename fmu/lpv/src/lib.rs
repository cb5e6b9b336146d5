//! The LPV core of riderless: the facts the synthesis, the controller and the
//! plant share, each written once.
//!
//! - [`bicycle`]: any bicycle, the linearized Whipple model from physical
//!   parameters or matrices, in canonical and first-order form, and its analysis;
//! - [`plant`]: the seed paper's bicycle, eq. (2)–(4): `A(v)`, `B`, `E` as printed;
//! - [`discretization`]: the exact zero-order hold of `x' = A x + G u`, the step
//!   the plant FMU takes and the sampled loop the verification checks;
//! - [`grid`]: the speed grid `v_j = v_min + j h` and where a speed falls on it;
//! - [`schedule`]: the gain schedule as data (grid, `Y_j`, `K_bar_j`, `K_j`, the
//!   settings it was made with, the solver's report, the verification's margins),
//!   and, with the `serde` feature, its JSON file;
//! - [`interpolation`]: the paper's `K(v) = K_bar(v) Y(v)⁻¹` with `Y` and `K_bar`
//!   linear between grid points, and `Y(v)⁻¹` factored per segment.
//!
//! Nothing here knows about FMI, solvers or BLAS.
#![forbid(unsafe_code)]

pub mod bicycle;
pub mod discretization;
pub mod error;
pub mod grid;
pub mod interpolation;
pub mod plant;
pub mod schedule;

pub use bicycle::Bicycle;
pub use error::LpvError;
pub use interpolation::{FactoredSchedule, GainSchedule, Gains, Segment};
pub use schedule::{Schedule, Settings};
