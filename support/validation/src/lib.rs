//! `mefi-validation`: what a verification case is and what it reports.
//!
//! A [`Case`] is a named verification (`nagumo-front-speed`, `ap-cell`, …) owned by the solver
//! crate it verifies. It runs at a [`Size`] (`test`: small enough for the test suite; `full`: the
//! resolution `mefi validate` reports) and returns [`Row`]s, one per checked quantity, each with
//! its reference, where the reference comes from, the tolerance and the [`Criterion`] that decides
//! `passed`. `mefi validate` prints the rows, and writes them to `reports/validation.json`, which
//! the report's verification table reads; the tests assert `passed` on the same rows.

use serde::{Deserialize, Serialize};

/// How large a verification run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Size {
    /// Small meshes and few refinements: seconds, for the test suite.
    Test,
    /// The resolution `mefi validate` reports (minutes at most on two cores).
    Full,
}

impl Size {
    /// `"test"` or `"full"`.
    pub fn name(self) -> &'static str {
        match self {
            Size::Test => "test",
            Size::Full => "full",
        }
    }
}

/// JSON has no NaN or ∞: they are written as `null` and read back as NaN, so a file with a failed
/// row still round-trips.
mod finite_or_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// How a row's value is judged against its reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    /// `|value − reference| ≤ tolerance · |reference|`.
    Relative,
    /// `|value − reference| ≤ tolerance` (in the row's unit).
    Absolute,
    /// `value ≤ reference + tolerance` (a bound, e.g. the peak potential).
    AtMost,
    /// `value ≥ reference − tolerance` (a bound, e.g. an observed convergence order).
    AtLeast,
    /// A value reported for the table (one entry of a refinement study); the study's verdict is
    /// in the rows that check its convergence. Always `passed`.
    Reported,
}

/// One checked quantity of a verification case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The case, as `mefi validate NAME` selects it.
    pub name: String,
    /// What is compared, with the resolution when a case reports several (`speed@h=0.1mm`).
    pub quantity: String,
    /// The unit of `reference`, `value` and an absolute tolerance.
    pub unit: String,
    #[serde(with = "finite_or_null")]
    pub reference: f64,
    /// `null` in JSON when the case produced NaN or ±∞ (then `passed` is false).
    #[serde(with = "finite_or_null")]
    pub value: f64,
    /// `|value − reference| / |reference|` (`null` in JSON when the reference is 0).
    #[serde(with = "finite_or_null")]
    pub rel_error: f64,
    #[serde(with = "finite_or_null")]
    pub abs_error: f64,
    /// In the sense of `criterion`: a fraction for `relative`, the row's unit otherwise.
    pub tolerance: f64,
    pub criterion: Criterion,
    pub passed: bool,
    /// Where the reference comes from (an analytic formula, a published table, an independent
    /// integration).
    pub source: String,
    /// Anything else a reader needs: the mesh, the time step, why the tolerance.
    #[serde(default)]
    pub note: String,
    /// The size the case ran at.
    pub size: Size,
}

impl Row {
    /// A row judged by `criterion`; `passed` and the errors are computed here.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        name: &str,
        quantity: impl Into<String>,
        unit: &str,
        reference: f64,
        value: f64,
        tolerance: f64,
        criterion: Criterion,
        source: impl Into<String>,
        size: Size,
    ) -> Row {
        let abs_error = (value - reference).abs();
        let rel_error = abs_error / reference.abs();
        let passed = value.is_finite()
            && match criterion {
                Criterion::Relative => abs_error <= tolerance * reference.abs(),
                Criterion::Absolute => abs_error <= tolerance,
                Criterion::AtMost => value <= reference + tolerance,
                Criterion::AtLeast => value >= reference - tolerance,
                Criterion::Reported => true,
            };
        Row {
            name: name.to_string(),
            quantity: quantity.into(),
            unit: unit.to_string(),
            reference,
            value,
            rel_error,
            abs_error,
            tolerance,
            criterion,
            passed,
            source: source.into(),
            note: String::new(),
            size,
        }
    }

    /// Adds the note (mesh, time step, why the tolerance).
    pub fn note(mut self, note: impl Into<String>) -> Row {
        self.note = note.into();
        self
    }
}

/// Why a case could not produce its rows (a solver error, a bad set-up): distinct from a row
/// that ran and did not pass.
#[derive(Debug, thiserror::Error)]
#[error("{case}: {message}")]
pub struct CaseError {
    pub case: String,
    pub message: String,
}

impl CaseError {
    pub fn new(case: &str, message: impl std::fmt::Display) -> CaseError {
        CaseError {
            case: case.to_string(),
            message: message.to_string(),
        }
    }
}

/// A named verification case.
pub trait Case: Send + Sync {
    /// The name `mefi validate NAME` selects (kebab-case, e.g. `nagumo-front-speed`).
    fn name(&self) -> &'static str;
    /// One line: what is compared with what.
    fn description(&self) -> &'static str;
    /// Runs the case on the current rayon pool. Results must not depend on the thread count.
    fn run(&self, size: Size) -> Result<Vec<Row>, CaseError>;
}

/// Rows as a fixed-width text table (one line per row, failures marked).
pub fn render_table(rows: &[Row]) -> String {
    let header = [
        "case",
        "quantity",
        "reference",
        "value",
        "error",
        "tolerance",
        "result",
    ];
    let mut lines: Vec<[String; 7]> = vec![header.map(str::to_string)];
    for r in rows {
        let (err, tol) = match r.criterion {
            Criterion::Relative => (
                format!("{:.3}%", 100.0 * r.rel_error),
                format!("{}%", fmt_num(100.0 * r.tolerance)),
            ),
            Criterion::Absolute => (
                format!("{} {}", fmt_num(r.abs_error), r.unit),
                format!("{} {}", fmt_num(r.tolerance), r.unit),
            ),
            Criterion::AtMost => (
                format!("{:+} {}", fmt_num(r.value - r.reference), r.unit),
                format!("≤ +{} {}", fmt_num(r.tolerance), r.unit),
            ),
            Criterion::AtLeast => (
                format!("{:+} {}", fmt_num(r.value - r.reference), r.unit),
                format!("≥ −{} {}", fmt_num(r.tolerance), r.unit),
            ),
            Criterion::Reported => ("—".into(), "—".into()),
        };
        let result = match (r.criterion, r.passed) {
            (Criterion::Reported, _) => "reported",
            (_, true) => "ok",
            (_, false) => "FAILED",
        };
        lines.push([
            r.name.clone(),
            r.quantity.clone(),
            format!("{} {}", fmt_num(r.reference), r.unit),
            format!("{} {}", fmt_num(r.value), r.unit),
            err,
            tol,
            result.to_string(),
        ]);
    }
    let mut widths = [0usize; 7];
    for l in &lines {
        for (w, c) in widths.iter_mut().zip(l) {
            *w = (*w).max(c.chars().count());
        }
    }
    let mut out = String::new();
    for l in &lines {
        let cells: Vec<String> = l
            .iter()
            .zip(widths)
            .map(|(c, w)| format!("{c}{}", " ".repeat(w - c.chars().count())))
            .collect();
        out.push_str(cells.join("  ").trim_end());
        out.push('\n');
    }
    out
}

/// Up to 6 significant digits, without trailing zeros.
fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let digits = (6 - 1 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Replaces the rows of the cases in `fresh` inside `previous` (keeping the other cases' rows,
/// in their order) and appends the new ones: running one case updates only its rows of
/// `reports/validation.json`.
pub fn merge_rows(previous: Vec<Row>, fresh: &[Row]) -> Vec<Row> {
    let fresh_names: std::collections::BTreeSet<&str> =
        fresh.iter().map(|r| r.name.as_str()).collect();
    let mut out: Vec<Row> = previous
        .into_iter()
        .filter(|r| !fresh_names.contains(r.name.as_str()))
        .collect();
    out.extend(fresh.iter().cloned());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(c: Criterion, reference: f64, value: f64, tol: f64) -> Row {
        Row::new("c", "q", "mV", reference, value, tol, c, "s", Size::Test)
    }

    #[test]
    fn criteria_decide_passed() {
        assert!(row(Criterion::Relative, 10.0, 10.19, 0.02).passed);
        assert!(!row(Criterion::Relative, 10.0, 10.21, 0.02).passed);
        assert!(row(Criterion::Absolute, -80.0, -80.4, 0.5).passed);
        assert!(!row(Criterion::Absolute, -80.0, -80.6, 0.5).passed);
        assert!(row(Criterion::AtMost, 20.0, 20.9, 1.0).passed);
        assert!(!row(Criterion::AtMost, 20.0, 21.1, 1.0).passed);
        assert!(row(Criterion::AtLeast, -80.0, -80.9, 1.0).passed);
        assert!(!row(Criterion::AtLeast, 2.0, 1.4, 0.5).passed);
        assert!(!row(Criterion::Relative, 1.0, f64::NAN, 0.5).passed);
        assert!(row(Criterion::Reported, 1.0, 3.0, 0.0).passed);
    }

    #[test]
    fn merge_replaces_only_the_cases_that_ran() {
        let mut a = row(Criterion::Relative, 1.0, 1.0, 0.1);
        a.name = "a".into();
        let mut b = a.clone();
        b.name = "b".into();
        let mut b2 = b.clone();
        b2.value = 2.0;
        let merged = merge_rows(vec![a.clone(), b], &[b2.clone()]);
        assert_eq!(merged, vec![a, b2]);
    }

    #[test]
    fn json_has_the_documented_fields() {
        let v = serde_json::to_value(row(Criterion::Absolute, 0.0, 0.1, 0.5)).unwrap();
        for k in [
            "name",
            "quantity",
            "reference",
            "value",
            "rel_error",
            "tolerance",
            "passed",
        ] {
            assert!(v.get(k).is_some(), "missing {k}");
        }
        assert!(
            v["rel_error"].is_null(),
            "a zero reference has no relative error"
        );
        assert!(render_table(&[row(Criterion::Absolute, 0.0, 0.1, 0.5)]).contains("ok"));
        let back: Row = serde_json::from_value(v).unwrap();
        assert!(back.rel_error.is_nan() && back.passed);
    }
}
