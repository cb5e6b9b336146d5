//! The BicycleLPV FMU binary: exports the 44 FMI 2.0 functions for [`bicycle::Bicycle`].

fmi2::export_fmi2!(bicycle::Bicycle);
