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

/// An enumeration passed as an Integer parameter: its code, and the
/// enumeration of a code (an unknown code is an error naming the parameter).
#[macro_export]
macro_rules! int_enum {
    ($ty:ident, $name:literal, $rule:literal, $($code:literal => $v:ident),+) => {
        impl From<$ty> for i32 {
            fn from(v: $ty) -> i32 {
                v as i32
            }
        }

        impl TryFrom<i32> for $ty {
            type Error = $crate::ParamError;

            fn try_from(code: i32) -> Result<$ty, $crate::ParamError> {
                match code {
                    $($code => Ok($ty::$v),)+
                    _ => Err($crate::ParamError {
                        name: $name,
                        value: code as f64,
                        rule: $rule.into(),
                    }),
                }
            }
        }
    };
}
