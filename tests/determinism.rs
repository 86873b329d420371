//! The smoke study at 1 thread and at 2 threads (2 jobs) gives byte-identical artifacts, file by
//! file, for every stage instance (geometry, fibers, electrophysiology, metrics, …); only the log,
//! which records timings, may differ.

mod common;

use common::{BIN, mefi, repo};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

fn json(args: &[&str], cache: &Path) -> serde_json::Value {
    let out = Command::new(BIN)
        .args(args)
        .arg("--cache")
        .arg(cache)
        .current_dir(repo())
        .output()
        .expect("run mefi");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

/// instance → (file → blake3), without the log.
fn digests(cache: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
    let plan = json(&["plan", "--profile", "smoke", "--format", "json"], cache);
    let mut all = BTreeMap::new();
    for item in plan.as_array().expect("plan rows") {
        let instance = item["instance"].as_str().expect("instance").to_string();
        let show = json(
            &["show", &instance, "--profile", "smoke", "--format", "json"],
            cache,
        );
        let files = show["manifest"]["files"]
            .as_array()
            .expect("files")
            .iter()
            .filter(|f| f["path"] != "log.txt")
            .map(|f| {
                (
                    f["path"].as_str().unwrap_or_default().to_string(),
                    f["blake3"].as_str().unwrap_or_default().to_string(),
                )
            })
            .collect();
        all.insert(instance, files);
    }
    all
}

#[test]
fn artifacts_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().expect("tmp");
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    for (dir, threads) in [(&one, "1"), (&two, "2")] {
        let args = [
            "run",
            "--profile",
            "smoke",
            "-q",
            "--threads",
            threads,
            "--jobs",
            threads,
        ];
        mefi(&args, dir);
    }
    let (a, b) = (digests(&one.join("cache")), digests(&two.join("cache")));
    assert!(a.contains_key("electrophysiology/case1") && a.len() == b.len());
    for (instance, files) in &a {
        assert!(!files.is_empty(), "{instance} has no files");
        assert_eq!(
            Some(files),
            b.get(instance),
            "{instance} differs between 1 and 2 threads"
        );
    }
}
