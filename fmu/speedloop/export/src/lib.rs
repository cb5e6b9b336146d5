//! The SpeedLoop FMU binary: exports the 44 FMI 2.0 functions for [`speedloop::SpeedLoop`].

// `deny`, not `forbid`: see fmu/bicycle/export/src/lib.rs.
#![deny(unsafe_code)]

fmi2::export_fmi2!(speedloop::SpeedLoop);
