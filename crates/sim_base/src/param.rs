//! Parameter errors, one type for every model and the glue.

/// A parameter refused by a model's rules or a table's range: names the
/// parameter, its value and the rule it broke.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    pub name: &'static str,
    pub value: f64,
    pub rule: String,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {:?} is invalid: {}",
            self.name, self.value, self.rule
        )
    }
}

impl std::error::Error for ParamError {}

/// `Ok` if `value` is finite and `ok` holds; else the error with `rule`.
pub fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    rule: impl Into<String>,
) -> Result<(), ParamError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            rule: rule.into(),
        })
    }
}
