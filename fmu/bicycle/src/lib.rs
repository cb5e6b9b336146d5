#![forbid(unsafe_code)]
//! BicycleLPV: the riderless bicycle's lateral dynamics as an FMI 2.0 co-simulation unit.
//!
//! - the plant, eq. (2)–(4) of the paper (`A(v)`, `B`, `E`), is [`lpv::plant`],
//!   the definition the synthesis uses too;
//! - [`lpv::discretization`]: the exact zero-order-hold step;
//! - [`model`]: the variables and the FMI model built from the two.

pub mod docs;
pub mod model;

pub use docs::equations_html;
pub use model::{description, Bicycle};
