//! The LPVController FMU binary: exports the 44 FMI 2.0 functions for [`controller::Controller`].

fmi2::export_fmi2!(controller::Controller);
