//! Validation, XML writing and GUID of an [`Fmu`].
//!
//! The rules enforced by [`Fmu::validate`] are those of the FMI 2.0 standard
//! (section 2.2.7, the causality/variability/initial table, and 2.2.8, the
//! ModelStructure) that FMPy's `validate` and the XSD check, plus a few that
//! only make sense for this crate's data model (globally unique value
//! references, finite numbers, integral Integer starts).

use std::collections::{HashMap, HashSet};
use std::fmt;
use std::io;

use quick_xml::events::{BytesDecl, BytesText, Event};
use quick_xml::writer::ElementWriter;
use quick_xml::Writer;

use crate::{Causality, Fmu, Initial, VarType, Variability, Variable};

/// Why an [`Fmu`] cannot be written as a valid FMI 2.0 modelDescription.xml.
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
    /// More than one variable has causality="independent".
    MultipleIndependent { variable: String, other: String },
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
    /// The generationDateAndTime passed to [`Fmu::to_xml`] is not an xs:dateTime.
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
            MultipleIndependent { variable, other } => write!(
                f,
                "variable `{variable}`: a second independent variable (`{other}` is one already)"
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

// ---------------------------------------------------------------------------
// The FMI 2.0 causality/variability/initial table (standard, section 2.2.7).

/// The cell of the table for one (causality, variability) pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum InitialRule {
    /// initial = exact only (default exact).
    A,
    /// initial = approx or calculated (default calculated).
    B,
    /// initial = exact, approx or calculated (default calculated).
    C,
    /// no initial; start required (inputs).
    D,
    /// no initial; no start (independent).
    E,
}

fn initial_rule(c: Causality, v: Variability) -> Option<InitialRule> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::Parameter, V::Fixed | V::Tunable) => Some(InitialRule::A),
        (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => Some(InitialRule::B),
        (C::Output | C::Local, V::Constant) => Some(InitialRule::A),
        (C::Output | C::Local, V::Discrete | V::Continuous) => Some(InitialRule::C),
        (C::Input, V::Discrete | V::Continuous) => Some(InitialRule::D),
        (C::Independent, V::Continuous) => Some(InitialRule::E),
        _ => None,
    }
}

/// The default `initial` of a (causality, variability) pair, `None` where
/// no initial is allowed or the pair is illegal.
pub(crate) fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    match initial_rule(c, v)? {
        InitialRule::A => Some(Initial::Exact),
        InitialRule::B | InitialRule::C => Some(Initial::Calculated),
        InitialRule::D | InitialRule::E => None,
    }
}

fn initial_allowed(rule: InitialRule, initial: Initial) -> bool {
    match rule {
        InitialRule::A => initial == Initial::Exact,
        InitialRule::B => matches!(initial, Initial::Approx | Initial::Calculated),
        InitialRule::C => true,
        InitialRule::D | InitialRule::E => false,
    }
}

// ---------------------------------------------------------------------------
// Validation.

fn check_text(field: impl FnOnce() -> String, s: &str) -> Result<(), XmlError> {
    // XML 1.0 Char excludes C0 controls (tab/LF/CR are legal but an
    // attribute value normalises them to spaces, so refuse them too) and
    // U+FFFE / U+FFFF.
    if s.chars()
        .any(|c| c < ' ' || c == '\u{FFFE}' || c == '\u{FFFF}')
    {
        return Err(XmlError::InvalidText {
            field: field(),
            reason: "contains control characters, which an XML attribute cannot carry",
        });
    }
    Ok(())
}

fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c == '_' || c.is_ascii_alphabetic())
        && chars.all(|c| c == '_' || c.is_ascii_alphanumeric())
}

/// FMI 2.0 "structured" name grammar, without quoted names:
/// `B-name [indices] {"." B-name [indices]}` or `der(` that `[, n] )`.
fn is_structured_name(s: &str) -> bool {
    fn identifier(s: &str) -> bool {
        !s.is_empty()
            && s.split('.').all(|part| {
                let (base, indices) = match part.find('[') {
                    Some(i) => (&part[..i], Some(&part[i..])),
                    None => (part, None),
                };
                is_c_identifier(base)
                    && indices.is_none_or(|ix| {
                        ix.len() > 2
                            && ix.ends_with(']')
                            && ix[1..ix.len() - 1]
                                .split(',')
                                .all(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
                    })
            })
    }
    if let Some(inner) = s.strip_prefix("der(").and_then(|r| r.strip_suffix(')')) {
        match inner.rsplit_once(',') {
            Some((id, n)) if !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()) => {
                identifier(id)
            }
            _ => identifier(inner),
        }
    } else {
        identifier(s)
    }
}

fn naming_convention(fmu: &Fmu) -> &'static str {
    if fmu.variables.iter().all(|v| is_structured_name(v.name)) {
        "structured"
    } else {
        "flat"
    }
}

fn is_leap(y: i64) -> bool {
    (y % 4 == 0 && y % 100 != 0) || y % 400 == 0
}

/// Lexical check of an xs:dateTime: `-?YYYY-MM-DDThh:mm:ss(.s+)?(Z|(+|-)hh:mm)?`
/// with field ranges (days per month, leap years) checked.
pub(crate) fn is_xs_date_time(s: &str) -> bool {
    fn num(s: &str, n: usize) -> Option<(i64, &str)> {
        if s.len() < n || !s.as_bytes()[..n].iter().all(u8::is_ascii_digit) {
            return None;
        }
        Some((s[..n].parse().ok()?, &s[n..]))
    }
    fn lit(s: &str, c: char) -> Option<&str> {
        s.strip_prefix(c)
    }
    let check = || -> Option<()> {
        let (neg, r) = match s.strip_prefix('-') {
            Some(r) => (true, r),
            None => (false, s),
        };
        let ylen = r.find('-')?;
        if ylen < 4 || (ylen > 4 && r.starts_with('0')) {
            return None;
        }
        let (year, r) = num(r, ylen)?;
        let year = if neg { -year } else { year };
        let (month, r) = num(lit(r, '-')?, 2)?;
        let (day, r) = num(lit(r, '-')?, 2)?;
        let (hour, r) = num(lit(r, 'T')?, 2)?;
        let (minute, r) = num(lit(r, ':')?, 2)?;
        let (second, mut r) = num(lit(r, ':')?, 2)?;
        if let Some(frac) = r.strip_prefix('.') {
            let digits = frac.bytes().take_while(u8::is_ascii_digit).count();
            if digits == 0 {
                return None;
            }
            r = &frac[digits..];
        }
        match r.chars().next() {
            None => {}
            Some('Z') if r.len() == 1 => {}
            Some('+' | '-') => {
                let (tzh, rr) = num(&r[1..], 2)?;
                let (tzm, rr) = num(lit(rr, ':')?, 2)?;
                if !rr.is_empty() || tzm > 59 || tzh > 14 || (tzh == 14 && tzm != 0) {
                    return None;
                }
            }
            _ => return None,
        }
        let days_in_month = match month {
            1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
            4 | 6 | 9 | 11 => 30,
            2 if is_leap(year) => 29,
            2 => 28,
            _ => return None,
        };
        (year != 0
            && (1..=days_in_month).contains(&day)
            && hour <= 23
            && minute <= 59
            && second <= 59)
            .then_some(())
    };
    check().is_some()
}

fn var_err_name(v: &Variable) -> String {
    v.name.to_string()
}

fn check_variable(fmu: &Fmu, v: &Variable) -> Result<(), XmlError> {
    let name = || var_err_name(v);
    if v.name.is_empty() {
        return Err(XmlError::InvalidName {
            variable: format!("(value reference {})", v.value_reference),
            reason: "empty",
        });
    }
    if v.name.trim() != v.name {
        return Err(XmlError::InvalidName {
            variable: name(),
            reason: "leading or trailing whitespace",
        });
    }
    check_text(|| format!("variable `{}`: name", v.name), v.name)?;
    check_text(
        || format!("variable `{}`: description", v.name),
        v.description,
    )?;
    check_text(|| format!("variable `{}`: unit", v.name), v.unit)?;
    check_text(
        || format!("variable `{}`: displayUnit", v.name),
        v.display_unit,
    )?;

    // Type / variability.
    if v.ty != VarType::Real && v.variability == Variability::Continuous {
        return Err(XmlError::ContinuousNonReal {
            variable: name(),
            ty: v.ty,
        });
    }
    if v.causality == Causality::Independent && v.ty != VarType::Real {
        return Err(XmlError::IllegalCombination {
            variable: name(),
            causality: v.causality,
            variability: v.variability,
            initial: v.initial,
        });
    }

    // The (causality, variability, initial) table.
    let illegal = || XmlError::IllegalCombination {
        variable: name(),
        causality: v.causality,
        variability: v.variability,
        initial: v.initial,
    };
    let rule = initial_rule(v.causality, v.variability).ok_or_else(illegal)?;
    if let Some(initial) = v.initial {
        if !initial_allowed(rule, initial) {
            return Err(illegal());
        }
    }

    // Start presence.
    let initial = v.effective_initial();
    let needs_start = v.causality == Causality::Input
        || matches!(initial, Some(Initial::Exact | Initial::Approx));
    let forbids_start =
        v.causality == Causality::Independent || initial == Some(Initial::Calculated);
    match v.start {
        None if needs_start => return Err(XmlError::MissingStart { variable: name() }),
        Some(_) if forbids_start => return Err(XmlError::ForbiddenStart { variable: name() }),
        _ => {}
    }

    // Units.
    if v.ty != VarType::Real {
        if !v.unit.is_empty() || !v.display_unit.is_empty() {
            return Err(XmlError::UnitOnNonReal { variable: name() });
        }
    } else if !v.unit.is_empty() {
        let unit = fmu.units.iter().find(|u| u.name == v.unit).ok_or_else(|| {
            XmlError::UndeclaredUnit {
                variable: name(),
                unit: v.unit.to_string(),
            }
        })?;
        if !v.display_unit.is_empty()
            && !unit.display_units.iter().any(|d| d.name == v.display_unit)
        {
            return Err(XmlError::UndeclaredDisplayUnit {
                variable: name(),
                unit: v.unit.to_string(),
                display_unit: v.display_unit.to_string(),
            });
        }
    } else if !v.display_unit.is_empty() {
        return Err(XmlError::DisplayUnitWithoutUnit {
            variable: name(),
            display_unit: v.display_unit.to_string(),
        });
    }

    // min / max.
    let range_err = |reason: String| XmlError::InvalidRange {
        variable: name(),
        reason,
    };
    if v.ty == VarType::Boolean && (v.min.is_some() || v.max.is_some()) {
        return Err(range_err("a Boolean has no min/max".into()));
    }
    for (what, x) in [("min", v.min), ("max", v.max)] {
        if let Some(x) = x {
            if x.is_nan() {
                return Err(range_err(format!("{what} is NaN")));
            }
            if v.ty == VarType::Integer && !is_i32(x) {
                return Err(range_err(format!("{what} = {x} is not a 32-bit integer")));
            }
        }
    }
    if let (Some(lo), Some(hi)) = (v.min, v.max) {
        if lo > hi {
            return Err(range_err(format!("min = {lo} > max = {hi}")));
        }
    }

    // Start value.
    if let Some(x) = v.start {
        let start_err = |reason: String| XmlError::InvalidStart {
            variable: name(),
            reason,
        };
        match v.ty {
            VarType::Real if !x.is_finite() => {
                return Err(start_err(format!("{x} is not finite")));
            }
            VarType::Integer if !is_i32(x) => {
                return Err(start_err(format!("{x} is not a 32-bit integer")));
            }
            VarType::Boolean if x != 0.0 && x != 1.0 => {
                return Err(start_err(format!("{x} is not 0 (false) or 1 (true)")));
            }
            _ => {}
        }
        if v.min.is_some_and(|lo| x < lo) || v.max.is_some_and(|hi| x > hi) {
            return Err(start_err(format!(
                "{x} is outside [{}, {}]",
                v.min.map_or("-inf".into(), |m| m.to_string()),
                v.max.map_or("inf".into(), |m| m.to_string()),
            )));
        }
    }
    Ok(())
}

fn is_i32(x: f64) -> bool {
    x.is_finite() && x.fract() == 0.0 && x >= i32::MIN as f64 && x <= i32::MAX as f64
}

impl Fmu {
    /// Checks everything [`Fmu::to_xml`] checks, without writing: the
    /// first violation found is returned.
    pub fn validate(&self) -> Result<(), XmlError> {
        if self.model_name.is_empty() {
            return Err(XmlError::EmptyModelName);
        }
        for (field, s) in [
            ("modelName", self.model_name),
            ("description", self.description),
            ("author", self.author),
            ("version", self.version),
            ("generationTool", self.generation_tool),
        ] {
            check_text(|| field.to_string(), s)?;
        }
        let mi = self.co_simulation.model_identifier;
        if !is_c_identifier(mi) {
            return Err(XmlError::InvalidModelIdentifier {
                model_identifier: mi.to_string(),
            });
        }

        let mut unit_names = HashSet::new();
        for u in &self.units {
            let err = |reason: String| XmlError::InvalidUnit {
                unit: u.name.to_string(),
                reason,
            };
            if u.name.is_empty() {
                return Err(err("empty name".into()));
            }
            check_text(|| format!("unit `{}`", u.name), u.name)?;
            if !unit_names.insert(u.name) {
                return Err(err("declared more than once".into()));
            }
            if let Some(b) = &u.base {
                if !b.factor.is_finite() || b.factor == 0.0 {
                    return Err(err(format!(
                        "BaseUnit factor {} must be finite and non-zero",
                        b.factor
                    )));
                }
                if !b.offset.is_finite() {
                    return Err(err(format!("BaseUnit offset {} is not finite", b.offset)));
                }
            }
            let mut display_names = HashSet::new();
            for d in &u.display_units {
                if d.name.is_empty() {
                    return Err(err("a DisplayUnit has an empty name".into()));
                }
                check_text(
                    || format!("unit `{}`: DisplayUnit `{}`", u.name, d.name),
                    d.name,
                )?;
                if !display_names.insert(d.name) {
                    return Err(err(format!(
                        "DisplayUnit `{}` declared more than once",
                        d.name
                    )));
                }
                if !d.factor.is_finite() || d.factor == 0.0 || !d.offset.is_finite() {
                    return Err(err(format!(
                        "DisplayUnit `{}`: factor must be finite and non-zero, offset finite",
                        d.name
                    )));
                }
            }
        }

        let mut category_names = HashSet::new();
        for c in &self.log_categories {
            let err = |reason: &str| XmlError::InvalidLogCategory {
                category: c.name.to_string(),
                reason: reason.to_string(),
            };
            if c.name.is_empty() {
                return Err(err("empty name"));
            }
            check_text(|| format!("log category `{}`", c.name), c.name)?;
            check_text(
                || format!("log category `{}`: description", c.name),
                c.description,
            )?;
            if !category_names.insert(c.name) {
                return Err(err("declared more than once"));
            }
        }

        let de = &self.default_experiment;
        let de_err = |reason: String| Err(XmlError::InvalidDefaultExperiment { reason });
        for (what, x) in [
            ("startTime", de.start_time),
            ("stopTime", de.stop_time),
            ("tolerance", de.tolerance),
            ("stepSize", de.step_size),
        ] {
            if !x.is_finite() {
                return de_err(format!("{what} = {x} is not finite"));
            }
        }
        if de.start_time >= de.stop_time {
            return de_err(format!(
                "startTime = {} is not before stopTime = {}",
                de.start_time, de.stop_time
            ));
        }
        if de.tolerance <= 0.0 {
            return de_err(format!("tolerance = {} is not positive", de.tolerance));
        }
        if de.step_size <= 0.0 {
            return de_err(format!("stepSize = {} is not positive", de.step_size));
        }

        let mut by_name: HashSet<&str> = HashSet::with_capacity(self.variables.len());
        let mut by_vr: HashMap<u32, &str> = HashMap::with_capacity(self.variables.len());
        let mut independent: Option<&str> = None;
        for v in &self.variables {
            check_variable(self, v)?;
            if !by_name.insert(v.name) {
                return Err(XmlError::DuplicateName {
                    variable: v.name.to_string(),
                });
            }
            if let Some(other) = by_vr.insert(v.value_reference, v.name) {
                return Err(XmlError::DuplicateValueReference {
                    variable: v.name.to_string(),
                    other: other.to_string(),
                    value_reference: v.value_reference,
                });
            }
            if v.causality == Causality::Independent {
                if let Some(other) = independent {
                    return Err(XmlError::MultipleIndependent {
                        variable: v.name.to_string(),
                        other: other.to_string(),
                    });
                }
                independent = Some(v.name);
            }
        }
        Ok(())
    }

    /// The complete FMI 2.0 co-simulation modelDescription.xml of this
    /// interface, after [`Fmu::validate`].
    ///
    /// `generation_date_and_time` must be an xs:dateTime such as
    /// `2024-01-31T12:00:00Z`; an empty string omits the (optional)
    /// attribute, which makes the output reproducible.
    pub fn to_xml(&self, generation_date_and_time: &str) -> Result<String, XmlError> {
        self.validate()?;
        if !generation_date_and_time.is_empty() && !is_xs_date_time(generation_date_and_time) {
            return Err(XmlError::InvalidDateTime {
                value: generation_date_and_time.to_string(),
            });
        }
        let mut w = Writer::new_with_indent(Vec::with_capacity(64 * 1024), b' ', 2);
        w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
        self.write_root(&mut w, generation_date_and_time)?;
        let mut bytes = w.into_inner();
        bytes.push(b'\n');
        String::from_utf8(bytes).map_err(|e| XmlError::Write(e.to_string()))
    }

    fn write_root(&self, w: &mut Writer<Vec<u8>>, date: &str) -> io::Result<()> {
        let guid = self.guid();
        let mut attrs: Vec<(&str, String)> = vec![
            ("fmiVersion", "2.0".into()),
            ("modelName", self.model_name.into()),
            ("guid", guid),
        ];
        let optional = [
            ("description", self.description),
            ("author", self.author),
            ("version", self.version),
            ("generationTool", self.generation_tool),
            ("generationDateAndTime", date),
        ];
        attrs.extend(
            optional
                .into_iter()
                .filter(|(_, v)| !v.is_empty())
                .map(|(k, v)| (k, v.to_string())),
        );
        attrs.push(("variableNamingConvention", naming_convention(self).into()));
        attrs.push(("numberOfEventIndicators", "0".into()));

        element(w, "fmiModelDescription", &attrs, true).write_inner_content(|w| {
            let cs = &self.co_simulation;
            let cs_attrs: Vec<(&str, String)> = vec![
                ("modelIdentifier", cs.model_identifier.into()),
                ("needsExecutionTool", bool_str(false)),
                (
                    "canHandleVariableCommunicationStepSize",
                    bool_str(cs.can_handle_variable_communication_step_size),
                ),
                ("canInterpolateInputs", bool_str(cs.can_interpolate_inputs)),
                (
                    "maxOutputDerivativeOrder",
                    cs.max_output_derivative_order.to_string(),
                ),
                ("canRunAsynchronuously", bool_str(false)),
                ("canBeInstantiatedOnlyOncePerProcess", bool_str(false)),
                ("canNotUseMemoryManagementFunctions", bool_str(true)),
                (
                    "canGetAndSetFMUstate",
                    bool_str(cs.can_get_and_set_fmu_state),
                ),
                ("canSerializeFMUstate", bool_str(cs.can_serialize_fmu_state)),
                ("providesDirectionalDerivative", bool_str(false)),
            ];
            element(w, "CoSimulation", &cs_attrs, true).write_empty()?;

            if !self.units.is_empty() {
                w.create_element("UnitDefinitions")
                    .write_inner_content(|w| self.write_units(w))?;
            }
            if !self.log_categories.is_empty() {
                w.create_element("LogCategories").write_inner_content(|w| {
                    for c in &self.log_categories {
                        let mut a = vec![("name", c.name.to_string())];
                        if !c.description.is_empty() {
                            a.push(("description", c.description.to_string()));
                        }
                        element(w, "Category", &a, false).write_empty()?;
                    }
                    Ok(())
                })?;
            }
            let de = &self.default_experiment;
            element(
                w,
                "DefaultExperiment",
                &[
                    ("startTime", real_str(de.start_time)),
                    ("stopTime", real_str(de.stop_time)),
                    ("tolerance", real_str(de.tolerance)),
                    ("stepSize", real_str(de.step_size)),
                ],
                false,
            )
            .write_empty()?;
            w.create_element("ModelVariables")
                .write_inner_content(|w| self.write_variables(w))?;
            let outputs = self.output_indices();
            let initial_unknowns = self.initial_unknown_indices();
            if outputs.is_empty() && initial_unknowns.is_empty() {
                w.create_element("ModelStructure").write_empty()?;
            } else {
                w.create_element("ModelStructure")
                    .write_inner_content(|w| {
                        write_unknowns(w, "Outputs", &outputs)?;
                        write_unknowns(w, "InitialUnknowns", &initial_unknowns)
                    })?;
            }
            Ok(())
        })?;
        Ok(())
    }

    fn write_units(&self, w: &mut Writer<Vec<u8>>) -> io::Result<()> {
        for u in &self.units {
            element(w, "Unit", &[("name", u.name.to_string())], false).write_inner_content(
                |w| {
                    if let Some(b) = &u.base {
                        let mut a: Vec<(&str, String)> =
                            [("kg", b.kg), ("m", b.m), ("s", b.s), ("rad", b.rad)]
                                .into_iter()
                                .filter(|(_, e)| *e != 0)
                                .map(|(k, e)| (k, e.to_string()))
                                .collect();
                        if b.factor != 1.0 {
                            a.push(("factor", real_str(b.factor)));
                        }
                        if b.offset != 0.0 {
                            a.push(("offset", real_str(b.offset)));
                        }
                        element(w, "BaseUnit", &a, false).write_empty()?;
                    }
                    for d in &u.display_units {
                        let mut a = vec![("name", d.name.to_string())];
                        if d.factor != 1.0 {
                            a.push(("factor", real_str(d.factor)));
                        }
                        if d.offset != 0.0 {
                            a.push(("offset", real_str(d.offset)));
                        }
                        element(w, "DisplayUnit", &a, false).write_empty()?;
                    }
                    Ok(())
                },
            )?;
        }
        Ok(())
    }

    fn write_variables(&self, w: &mut Writer<Vec<u8>>) -> io::Result<()> {
        for (i, v) in self.variables.iter().enumerate() {
            w.write_event(Event::Comment(BytesText::from_escaped(format!(
                " index {} ",
                i + 1
            ))))?;
            let mut a: Vec<(&str, String)> = vec![
                ("name", v.name.to_string()),
                ("valueReference", v.value_reference.to_string()),
            ];
            if !v.description.is_empty() {
                a.push(("description", v.description.to_string()));
            }
            a.push(("causality", v.causality.as_str().into()));
            a.push(("variability", v.variability.as_str().into()));
            if let Some(initial) = v.initial {
                a.push(("initial", initial.as_str().into()));
            }
            element(w, "ScalarVariable", &a, false).write_inner_content(|w| {
                let mut t: Vec<(&str, String)> = Vec::new();
                match v.ty {
                    VarType::Real => {
                        if !v.unit.is_empty() {
                            t.push(("unit", v.unit.into()));
                        }
                        if !v.display_unit.is_empty() {
                            t.push(("displayUnit", v.display_unit.into()));
                        }
                        t.extend(v.min.map(|x| ("min", real_str(x))));
                        t.extend(v.max.map(|x| ("max", real_str(x))));
                        t.extend(v.start.map(|x| ("start", real_str(x))));
                    }
                    VarType::Integer => {
                        t.extend(v.min.map(|x| ("min", int_str(x))));
                        t.extend(v.max.map(|x| ("max", int_str(x))));
                        t.extend(v.start.map(|x| ("start", int_str(x))));
                    }
                    VarType::Boolean => {
                        t.extend(v.start.map(|x| ("start", bool_str(x != 0.0))));
                    }
                }
                element(w, v.ty.as_str(), &t, false).write_empty()?;
                Ok(())
            })?;
        }
        Ok(())
    }
}

/// One list of the ModelStructure (omitted when empty: the XSD wants at
/// least one Unknown in it).
fn write_unknowns(w: &mut Writer<Vec<u8>>, list: &str, indices: &[usize]) -> io::Result<()> {
    if indices.is_empty() {
        return Ok(());
    }
    w.create_element(list).write_inner_content(|w| {
        for i in indices {
            element(w, "Unknown", &[("index", i.to_string())], false).write_empty()?;
        }
        Ok(())
    })?;
    Ok(())
}

/// A start tag with `attrs` (values are escaped by quick-xml); with
/// `multiline` every attribute goes on its own line.
fn element<'w>(
    w: &'w mut Writer<Vec<u8>>,
    name: &'w str,
    attrs: &'w [(&'w str, String)],
    multiline: bool,
) -> ElementWriter<'w, Vec<u8>> {
    let mut e = w.create_element(name);
    for (k, v) in attrs {
        if multiline {
            e = e.new_line();
        }
        e = e.with_attribute((*k, v.as_str()));
    }
    e
}

fn bool_str(b: bool) -> String {
    if b { "true" } else { "false" }.to_string()
}

/// An xs:double that parses back to exactly `x`: Rust's shortest
/// round-trip representation (`{:?}`: `1500.0`, `0.08`, `1e-6`, `2.35e6`),
/// with the XSD spellings of the special values.
pub(crate) fn real_str(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x == f64::INFINITY {
        "INF".into()
    } else if x == f64::NEG_INFINITY {
        "-INF".into()
    } else {
        format!("{x:?}")
    }
}

/// An integral value (checked by validation) without a decimal point.
fn int_str(x: f64) -> String {
    (x as i64).to_string()
}

// ---------------------------------------------------------------------------
// GUID: 128-bit FNV-1a over a canonical byte encoding of the interface.

const FNV128_OFFSET: u128 = 0x6c62272e_07bb0142_62b82175_6295c58d;
const FNV128_PRIME: u128 = 0x00000000_01000000_00000000_0000013b;

/// Streaming 128-bit FNV-1a over the canonical encoding: integers and
/// float bit patterns as 8 little-endian bytes, strings length-prefixed,
/// options and booleans tagged. The encoding is fixed, so the hash is the
/// same on every platform, and field boundaries are unambiguous.
struct Fnv128(u128);

impl Fnv128 {
    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u128::from(b);
            self.0 = self.0.wrapping_mul(FNV128_PRIME);
        }
    }
    fn u64(&mut self, x: u64) {
        self.bytes(&x.to_le_bytes());
    }
    fn i(&mut self, x: i64) {
        self.u64(x as u64);
    }
    fn s(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.bytes(s.as_bytes());
    }
    fn f(&mut self, x: f64) {
        self.u64(x.to_bits());
    }
    fn of(&mut self, x: Option<f64>) {
        match x {
            Some(x) => {
                self.bytes(&[1]);
                self.f(x);
            }
            None => self.bytes(&[0]),
        }
    }
    fn b(&mut self, x: bool) {
        self.bytes(&[u8::from(x)]);
    }
}

impl Fmu {
    /// A deterministic GUID of the interface (everything but the generation
    /// date), `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`, lower-case hex.
    ///
    /// It is a 128-bit FNV-1a hash of a canonical byte encoding of every
    /// field (floats by their bit patterns), with the version and variant
    /// bits of an RFC 9562 UUIDv8 set: the same on every platform, compiler
    /// and build, and different when any variable, unit, capability,
    /// default or text changes. Cheap (tens of microseconds for a hundred
    /// variables, unoptimised far more): still, an FMU that checks it at
    /// every instantiate may keep it in a `LazyLock`.
    pub fn guid(&self) -> String {
        let mut x = self.interface_hash();
        x = (x & !(0xF << 76)) | (0x8 << 76); // version 8 (custom)
        x = (x & !(0x3 << 62)) | (0x2 << 62); // variant 10
        format!(
            "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
            (x >> 96) as u32,
            (x >> 80) as u16,
            (x >> 64) as u16,
            (x >> 48) as u16,
            x & 0xffff_ffff_ffff
        )
    }

    fn interface_hash(&self) -> u128 {
        let mut h = Fnv128(FNV128_OFFSET);
        h.s("fmi2-cs-interface/1");
        h.s(self.model_name);
        h.s(self.description);
        h.s(self.author);
        h.s(self.version);
        h.s(self.generation_tool);
        let cs = &self.co_simulation;
        h.s(cs.model_identifier);
        h.b(cs.can_handle_variable_communication_step_size);
        h.b(cs.can_interpolate_inputs);
        h.i(i64::from(cs.max_output_derivative_order));
        h.b(cs.can_get_and_set_fmu_state);
        h.b(cs.can_serialize_fmu_state);
        h.u64(self.units.len() as u64);
        for u in &self.units {
            h.s(u.name);
            h.b(u.base.is_some());
            if let Some(b) = &u.base {
                for e in [b.kg, b.m, b.s, b.rad] {
                    h.i(i64::from(e));
                }
                h.f(b.factor);
                h.f(b.offset);
            }
            h.u64(u.display_units.len() as u64);
            for d in &u.display_units {
                h.s(d.name);
                h.f(d.factor);
                h.f(d.offset);
            }
        }
        h.u64(self.log_categories.len() as u64);
        for c in &self.log_categories {
            h.s(c.name);
            h.s(c.description);
        }
        let de = &self.default_experiment;
        for x in [de.start_time, de.stop_time, de.tolerance, de.step_size] {
            h.f(x);
        }
        h.u64(self.variables.len() as u64);
        for v in &self.variables {
            h.s(v.name);
            h.i(i64::from(v.value_reference));
            h.s(v.ty.as_str());
            h.s(v.causality.as_str());
            h.s(v.variability.as_str());
            h.s(v.initial.map_or("", Initial::as_str));
            h.of(v.start);
            h.s(v.unit);
            h.s(v.display_unit);
            h.s(v.description);
            h.of(v.min);
            h.of(v.max);
        }
        h.0
    }
}

#[cfg(test)]
mod tests;
