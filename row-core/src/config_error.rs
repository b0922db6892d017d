//! The error every configuration check returns.

/// A configuration value is out of range or not finite; names the field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConfigError {
    /// Name of the offending field, as spelled in the config struct.
    pub field: &'static str,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "configuration value `{}` is out of range or not finite",
            self.field
        )
    }
}

/// Shorthand used by the `validate` methods.
pub(crate) fn check(ok: bool, field: &'static str) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError { field })
    }
}

/// True for a finite value above zero.
pub(crate) fn positive(v: f32) -> bool {
    v.is_finite() && v > 0.0
}

/// True for a finite value at or above zero.
pub(crate) fn non_negative(v: f32) -> bool {
    v.is_finite() && v >= 0.0
}
