//! BicycleLPV: the riderless bicycle's lateral dynamics as an FMI 2.0 co-simulation unit.

pub mod plant;
