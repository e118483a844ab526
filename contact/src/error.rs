use thiserror::Error;

/// A parameter of a contact law or material is outside its physical range.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ParamError {
    /// `field` of `law` has value `value`, which violates `expected`.
    #[error("{law}: {field} = {value} is invalid ({expected})")]
    OutOfRange {
        /// The law or material the parameter belongs to.
        law: &'static str,
        /// The parameter's name.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What was expected, in words.
        expected: &'static str,
    },
    /// `field` of `law` asks for `value`, which the law cannot give; `limit` is the nearest
    /// value it can.
    #[error("{law}: {field} = {value} cannot be reached ({reason}; the nearest reachable is {limit:.4})")]
    Unreachable {
        /// The law or material the parameter belongs to.
        law: &'static str,
        /// The parameter's name.
        field: &'static str,
        /// The value asked for.
        value: f64,
        /// The nearest value the law can give.
        limit: f64,
        /// Why, in words.
        reason: &'static str,
    },
}

pub(crate) fn check(
    law: &'static str,
    field: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), ParamError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            law,
            field,
            value,
            expected,
        })
    }
}
