//! Validation, XML writing and GUID of an [`Fmu`](crate::Fmu).
//!
//! The rules enforced by [`Fmu::validate`](crate::Fmu::validate) are those of
//! the FMI 2.0 standard (section 2.2.7, the causality/variability/initial
//! table, and 2.2.8, the ModelStructure) that FMPy's `validate` and the XSD
//! check, plus a few that only make sense for this crate's data model
//! (globally unique value references, finite numbers, integral Integer
//! starts). [`Fmu::validate_fmi3`](crate::Fmu::validate_fmi3) adds what
//! FMI 3.0 asks beyond them.
//!
//! One file per step: [`error`] (what can be wrong), [`table`] (the FMI 2.0
//! table), [`lexical`] (names, text, dates), [`validate`] and [`validate3`],
//! [`write`](mod@write) and [`write3`] (the FMI 2.0 and 3.0 XML) and
//! [`guid`].

mod error;
mod guid;
mod lexical;
mod table;
mod validate;
mod validate3;
mod write;
mod write3;

pub use error::XmlError;
pub(crate) use table::default_initial;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests3;
