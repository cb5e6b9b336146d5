//! Typed FMI 2.0 model description, validated when written, written as XML with a
//! content-derived GUID.
//!
//! A model declares its variables once as a [`ModelDescription`]; [`ModelDescription::to_xml`]
//! checks it against the FMI 2.0 rules, derives `ModelStructure` from it and writes
//! `modelDescription.xml`; [`ModelDescription::guid`] is a hash of that text, so the FMU
//! binary and the file agree by construction. [`parse_xml`] reads the file back for tests.

mod guid;
mod names;
mod read;
mod rules;
mod structure;
mod types;
mod validate;
mod write;

#[cfg(test)]
mod fixture;

pub use read::parse_xml;
pub use rules::{initial_rule, InitialRule};
pub use structure::{ModelStructure, Unknown};
pub use types::*;

/// Why a model description is not a legal FMI 2.0 description.
#[derive(Clone, Debug, PartialEq)]
pub struct DescriptionError(pub String);

impl std::fmt::Display for DescriptionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DescriptionError {}
