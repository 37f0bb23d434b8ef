//! Why an [`Fmu`](crate::Fmu) cannot be written: [`XmlError`] and its messages.

use std::fmt;
use std::io;

use crate::{Causality, Initial, VarType, Variability};

/// Why an [`Fmu`](crate::Fmu) cannot be written as a valid FMI 2.0 (or,
/// for the variants that say so, FMI 3.0) modelDescription.xml.
///
/// Every variable-level variant names the variable (`variable`); the
/// `Display` text is a complete sentence suitable for an error message.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum XmlError {
    /// A name is empty or is not usable as an FMI name.
    InvalidName {
        variable: String,
        reason: &'static str,
    },
    /// Two variables have the same name.
    DuplicateName { variable: String },
    /// Two variables have the same value reference.
    DuplicateValueReference {
        variable: String,
        other: String,
        value_reference: u32,
    },
    /// The (causality, variability, initial) triple is not one that the FMI
    /// 2.0 table allows.
    IllegalCombination {
        variable: String,
        causality: Causality,
        variability: Variability,
        initial: Option<Initial>,
    },
    /// A non-Real variable declared continuous.
    ContinuousNonReal { variable: String, ty: VarType },
    /// A start value is required (input, parameter, initial exact/approx) but absent.
    MissingStart { variable: String },
    /// A start value is given where the standard forbids one (initial
    /// calculated, the independent variable).
    ForbiddenStart { variable: String },
    /// A start value that cannot be written for this type (NaN, a
    /// non-integral Integer, a Boolean other than 0/1) or outside [min, max].
    InvalidStart { variable: String, reason: String },
    /// min/max not allowed for the type, not finite, or min > max.
    InvalidRange { variable: String, reason: String },
    /// `unit` or `displayUnit` on a non-Real variable.
    UnitOnNonReal { variable: String },
    /// `unit` is not declared in UnitDefinitions.
    UndeclaredUnit { variable: String, unit: String },
    /// `displayUnit` is not declared as a DisplayUnit of the variable's unit.
    UndeclaredDisplayUnit {
        variable: String,
        unit: String,
        display_unit: String,
    },
    /// `displayUnit` given without `unit`.
    DisplayUnitWithoutUnit {
        variable: String,
        display_unit: String,
    },
    /// A `derivative` attribute that does not name a state: the index is
    /// outside ModelVariables, names the variable itself, or either is not
    /// a continuous Real; or two derivatives name the same state.
    InvalidDerivative { variable: String, reason: String },
    /// More than one variable has causality="independent".
    MultipleIndependent { variable: String, other: String },
    /// FMI 3.0 only: no variable has causality="independent" (FMI 3.0
    /// wants exactly one).
    MissingIndependent,
    /// FMI 3.0 only: a continuous state (the variable a `derivative`
    /// names) that is neither local nor an output.
    InvalidState {
        variable: String,
        causality: Causality,
    },
    /// FMI 3.0 only: an event indicator that is not a local continuous
    /// Real, or that is a state or a state derivative.
    InvalidEventIndicator { variable: String, reason: String },
    /// FMI 3.0 only: the ModelExchange element declares a number of event
    /// indicators other than the number of event-indicator variables.
    EventIndicatorCount { declared: usize, variables: usize },
    /// A UnitDefinitions entry is malformed (empty or duplicate name,
    /// duplicate display unit, factor zero or not finite ...).
    InvalidUnit { unit: String, reason: String },
    /// A LogCategories entry is malformed (empty or duplicate name).
    InvalidLogCategory { category: String, reason: String },
    /// A text field contains characters XML 1.0 cannot carry in an attribute.
    InvalidText { field: String, reason: &'static str },
    /// The modelIdentifier is not a C identifier (it prefixes the binary's
    /// file name and, in FMI, may prefix its symbols).
    InvalidModelIdentifier { model_identifier: String },
    /// modelName is empty.
    EmptyModelName,
    /// DefaultExperiment values are not finite, or start >= stop, or
    /// tolerance / stepSize not positive.
    InvalidDefaultExperiment { reason: String },
    /// The generationDateAndTime passed to [`Fmu::to_xml`](crate::Fmu::to_xml)
    /// is not an xs:dateTime.
    InvalidDateTime { value: String },
    /// The XML writer failed (should not happen: it writes to memory).
    Write(String),
}

impl fmt::Display for XmlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use XmlError::*;
        match self {
            InvalidName { variable, reason } => {
                write!(f, "variable `{variable}`: invalid name: {reason}")
            }
            DuplicateName { variable } => {
                write!(
                    f,
                    "variable `{variable}`: name used by more than one variable"
                )
            }
            DuplicateValueReference {
                variable,
                other,
                value_reference,
            } => write!(
                f,
                "variable `{variable}`: value reference {value_reference} already used by `{other}`"
            ),
            IllegalCombination {
                variable,
                causality,
                variability,
                initial,
            } => write!(
                f,
                "variable `{variable}`: causality=\"{}\" variability=\"{}\" initial={} is not \
                 allowed by FMI 2.0",
                causality.as_str(),
                variability.as_str(),
                match initial {
                    Some(i) => format!("\"{}\"", i.as_str()),
                    None => "(none)".to_string(),
                }
            ),
            ContinuousNonReal { variable, ty } => write!(
                f,
                "variable `{variable}`: a {} variable cannot be continuous (use discrete)",
                ty.as_str()
            ),
            MissingStart { variable } => write!(
                f,
                "variable `{variable}`: a start value is required (input, parameter or \
                 initial exact/approx)"
            ),
            ForbiddenStart { variable } => write!(
                f,
                "variable `{variable}`: a start value is not allowed (initial calculated or \
                 independent variable)"
            ),
            InvalidStart { variable, reason } => {
                write!(f, "variable `{variable}`: invalid start value: {reason}")
            }
            InvalidRange { variable, reason } => {
                write!(f, "variable `{variable}`: invalid min/max: {reason}")
            }
            UnitOnNonReal { variable } => write!(
                f,
                "variable `{variable}`: unit/displayUnit are only allowed on Real variables"
            ),
            UndeclaredUnit { variable, unit } => write!(
                f,
                "variable `{variable}`: unit `{unit}` is not declared in UnitDefinitions"
            ),
            UndeclaredDisplayUnit {
                variable,
                unit,
                display_unit,
            } => write!(
                f,
                "variable `{variable}`: displayUnit `{display_unit}` is not declared for unit \
                 `{unit}`"
            ),
            DisplayUnitWithoutUnit {
                variable,
                display_unit,
            } => write!(
                f,
                "variable `{variable}`: displayUnit `{display_unit}` given without a unit"
            ),
            InvalidDerivative { variable, reason } => {
                write!(f, "variable `{variable}`: invalid derivative: {reason}")
            }
            MultipleIndependent { variable, other } => write!(
                f,
                "variable `{variable}`: a second independent variable (`{other}` is one already)"
            ),
            MissingIndependent => write!(
                f,
                "no variable has causality=\"independent\" (FMI 3.0 wants exactly one)"
            ),
            InvalidState {
                variable,
                causality,
            } => write!(
                f,
                "variable `{variable}`: a continuous state with causality=\"{}\" (FMI 3.0 \
                 wants a state local or output)",
                causality.as_str()
            ),
            InvalidEventIndicator { variable, reason } => {
                write!(
                    f,
                    "variable `{variable}`: invalid event indicator: {reason}"
                )
            }
            EventIndicatorCount {
                declared,
                variables,
            } => write!(
                f,
                "ModelExchange declares {declared} event indicators, but {variables} \
                 variables are marked as event indicators"
            ),
            InvalidUnit { unit, reason } => write!(f, "unit `{unit}`: {reason}"),
            InvalidLogCategory { category, reason } => {
                write!(f, "log category `{category}`: {reason}")
            }
            InvalidText { field, reason } => write!(f, "{field}: {reason}"),
            InvalidModelIdentifier { model_identifier } => write!(
                f,
                "modelIdentifier `{model_identifier}` is not a C identifier \
                 ([A-Za-z_][A-Za-z0-9_]*)"
            ),
            EmptyModelName => write!(f, "modelName is empty"),
            InvalidDefaultExperiment { reason } => write!(f, "DefaultExperiment: {reason}"),
            InvalidDateTime { value } => write!(
                f,
                "generationDateAndTime `{value}` is not an xs:dateTime \
                 (e.g. 2024-01-31T12:00:00Z)"
            ),
            Write(e) => write!(f, "writing the XML failed: {e}"),
        }
    }
}

impl std::error::Error for XmlError {}

impl From<io::Error> for XmlError {
    fn from(e: io::Error) -> Self {
        XmlError::Write(e.to_string())
    }
}
