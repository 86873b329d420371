//! The errors of `mefi-cardiac`.

use mefi_fem::FemError;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum CardiacError {
    /// A parameter outside its valid range.
    #[error("parameter `{key}` = {value}: expected {allowed}")]
    Parameter {
        key: String,
        value: f64,
        allowed: &'static str,
    },
    /// A stimulus region that selects no node of the mesh.
    #[error("stimulus region `{name}` selects no node of the mesh ({detail})")]
    EmptyRegion { name: String, detail: String },
    /// The mesh lacks something the solver needs (a field, a surface tag).
    #[error("mesh: {0}")]
    Mesh(String),
    /// Assembly or a linear solve failed.
    #[error(transparent)]
    Fem(#[from] FemError),
    /// The solution stopped being finite or bounded, or a linear solve did not converge.
    #[error("diverged at step {step} (t = {t_ms} ms): {detail} (residual {residual:e})")]
    Diverged {
        step: u64,
        t_ms: f64,
        residual: f64,
        detail: String,
    },
}

/// Turns range issues into the first [`CardiacError::Parameter`], prefixing keys with `section`.
pub(crate) fn first_issue(
    section: &str,
    issues: Vec<crate::kinetics::RangeIssue>,
) -> Result<(), CardiacError> {
    match issues.into_iter().next() {
        None => Ok(()),
        Some((key, value, allowed)) => Err(CardiacError::Parameter {
            key: format!("{section}.{key}"),
            value,
            allowed,
        }),
    }
}
