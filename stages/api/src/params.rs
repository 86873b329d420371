//! Typed stage parameters and their range checks.

use serde::Serialize;
use serde::de::DeserializeOwned;
use std::fmt::Display;

/// A stage's parameter struct.
///
/// Deserialize it with `#[serde(deny_unknown_fields)]` (and `#[serde(default)]` where a default
/// exists); state every valid range in [`Params::validate`] so that a bad value is rejected, with
/// what is allowed, before anything runs.
pub trait Params: DeserializeOwned + Serialize {
    /// Range and consistency checks; record each violation on `v`.
    fn validate(&self, v: &mut Validator) {
        let _ = v;
    }
}

/// One problem with a parameter value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamIssue {
    /// Dotted path below the stage's `params` (`lvot.radius_mm`), empty for the whole mapping.
    pub path: String,
    pub message: String,
    /// What would have been accepted, when it can be said in a few words.
    pub allowed: Option<String>,
}

/// Collects [`ParamIssue`]s during [`Params::validate`].
#[derive(Debug, Default)]
pub struct Validator {
    issues: Vec<ParamIssue>,
}

impl Validator {
    /// Requires `lo <= value <= hi` (inclusive); `unit` is printed after the bounds (may be empty).
    pub fn range<T: PartialOrd + Display + Copy>(
        &mut self,
        path: &str,
        value: T,
        lo: T,
        hi: T,
        unit: &str,
    ) {
        // `!(a <= b)` also rejects NaN.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(lo <= value && value <= hi) {
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            self.issues.push(ParamIssue {
                path: path.to_string(),
                message: format!("{value} is out of range"),
                allowed: Some(format!("{lo} ≤ {path} ≤ {hi}{unit}")),
            });
        }
    }

    /// Requires `condition`; otherwise records `message` with what is `allowed`.
    pub fn require(
        &mut self,
        condition: bool,
        path: &str,
        message: impl Into<String>,
        allowed: &str,
    ) {
        if !condition {
            self.issues.push(ParamIssue {
                path: path.to_string(),
                message: message.into(),
                allowed: (!allowed.is_empty()).then(|| allowed.to_string()),
            });
        }
    }

    /// Requires a non-empty collection.
    pub fn non_empty<T>(&mut self, path: &str, items: &[T]) {
        self.require(
            !items.is_empty(),
            path,
            "must not be empty",
            "one or more entries",
        );
    }

    pub fn finish(self) -> Result<(), Vec<ParamIssue>> {
        if self.issues.is_empty() {
            Ok(())
        } else {
            Err(self.issues)
        }
    }
}

/// Deserializes typed parameters, reporting the dotted path of the offending field.
pub(crate) fn deserialize<P: DeserializeOwned>(
    value: serde_json::Value,
) -> Result<P, Vec<ParamIssue>> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        vec![ParamIssue {
            path,
            message: e.inner().to_string(),
            allowed: None,
        }]
    })
}
