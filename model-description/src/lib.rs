//! Typed FMI 2.0 model description, validated when written, written as XML with a
//! content-derived GUID.
//!
//! NOTE: interface stub; the writer and reader land next.

// The `from_xml` parsers are for the reader, which lands next.
#[allow(dead_code)]
mod names;
mod rules;
mod types;
mod validate;

#[cfg(test)]
mod fixture;

pub use rules::{initial_rule, InitialRule};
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

impl ModelDescription {
    /// The GUID: a hash of the description's content, so it changes exactly when the interface does.
    pub fn guid(&self) -> Result<String, DescriptionError> {
        self.validate()?;
        Ok("{00000000-0000-0000-0000-000000000000}".to_owned())
    }

    /// The `modelDescription.xml` text.
    pub fn to_xml(&self) -> Result<String, DescriptionError> {
        self.validate()?;
        Ok(String::new())
    }
}
