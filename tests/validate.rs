//! `mefi validate` through the real binary: JSON rows with the documented fields, the rows merged
//! into `reports/validation.json` (running one case keeps the others' rows), the report's
//! verification table built from them, and clear errors for an unknown case.

mod common;

use common::{BIN, mefi, repo};
use std::process::Command;

#[test]
fn validate_writes_rows_the_report_shows() {
    let tmp = tempfile::tempdir().expect("tmp");
    let out = mefi(
        &["validate", "ap-cell", "--size", "test", "--format", "json"],
        tmp.path(),
    );
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).expect("JSON rows");
    assert!(!rows.is_empty());
    for r in &rows {
        for k in [
            "name",
            "quantity",
            "reference",
            "value",
            "rel_error",
            "tolerance",
            "passed",
        ] {
            assert!(r.get(k).is_some(), "row without `{k}`: {r}");
        }
        assert_eq!(r["name"], "ap-cell");
        assert_eq!(r["passed"], true, "{r}");
    }
    mefi(
        &["validate", "nagumo-front-speed", "--size", "test"],
        tmp.path(),
    );
    let file = tmp.path().join("reports/validation.json");
    let saved: Vec<serde_json::Value> =
        serde_json::from_slice(&std::fs::read(&file).expect("validation.json")).expect("JSON");
    let names: std::collections::BTreeSet<&str> =
        saved.iter().filter_map(|r| r["name"].as_str()).collect();
    assert_eq!(
        names,
        ["ap-cell", "nagumo-front-speed"].into_iter().collect(),
        "running one case keeps the other's rows"
    );
    mefi(&["report", "--profile", "smoke"], tmp.path());
    let html = std::fs::read_to_string(tmp.path().join("reports/index.html")).expect("report");
    assert!(html.contains("table-verification") && html.contains("nagumo-front-speed"));
}

#[test]
fn an_unknown_case_is_refused_with_the_list() {
    let tmp = tempfile::tempdir().expect("tmp");
    let out = Command::new(BIN)
        .args(["validate", "no-such-case", "--reports"])
        .arg(tmp.path())
        .current_dir(repo())
        .output()
        .expect("run mefi");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no verification case `no-such-case`") && err.contains("lv-activation"),
        "{err}"
    );
}
