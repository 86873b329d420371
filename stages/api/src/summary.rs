//! The summary a stage returns: a flat map of named metrics, units in the names (`edv_ml`).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One metric value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Metric {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
}

impl From<f64> for Metric {
    fn from(v: f64) -> Self {
        Metric::Float(v)
    }
}
impl From<i64> for Metric {
    fn from(v: i64) -> Self {
        Metric::Int(v)
    }
}
impl From<usize> for Metric {
    fn from(v: usize) -> Self {
        Metric::Int(i64::try_from(v).unwrap_or(i64::MAX))
    }
}
impl From<bool> for Metric {
    fn from(v: bool) -> Self {
        Metric::Bool(v)
    }
}
impl From<&str> for Metric {
    fn from(v: &str) -> Self {
        Metric::Text(v.to_string())
    }
}
impl From<String> for Metric {
    fn from(v: String) -> Self {
        Metric::Text(v)
    }
}

impl std::fmt::Display for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Metric::Bool(v) => write!(f, "{v}"),
            Metric::Int(v) => write!(f, "{v}"),
            Metric::Float(v) => write!(f, "{v}"),
            Metric::Text(v) => write!(f, "{v}"),
        }
    }
}

/// A metric that cannot be stored.
#[derive(Debug, thiserror::Error)]
#[error(
    "summary metric `{name}` is {value}: a stage must fail instead of reporting a non-finite number"
)]
pub struct SummaryError {
    pub name: String,
    pub value: f64,
}

/// A flat, sorted map of named metrics.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Summary(pub BTreeMap<String, Metric>);

impl Summary {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a metric (builder form).
    pub fn with(mut self, name: &str, value: impl Into<Metric>) -> Self {
        self.insert(name, value);
        self
    }

    pub fn insert(&mut self, name: &str, value: impl Into<Metric>) {
        self.0.insert(name.to_string(), value.into());
    }

    pub fn get(&self, name: &str) -> Option<&Metric> {
        self.0.get(name)
    }

    /// A numeric metric as `f64` (integers convert).
    pub fn number(&self, name: &str) -> Option<f64> {
        match self.0.get(name)? {
            Metric::Float(v) => Some(*v),
            Metric::Int(v) => Some(*v as f64),
            _ => None,
        }
    }

    /// Rejects NaN and infinities.
    pub fn check_finite(&self) -> Result<(), SummaryError> {
        for (name, m) in &self.0 {
            if let Metric::Float(v) = m
                && !v.is_finite()
            {
                return Err(SummaryError {
                    name: name.clone(),
                    value: *v,
                });
            }
        }
        Ok(())
    }
}
