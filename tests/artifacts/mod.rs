//! What a cache holds for the smoke study, instance by instance, for comparing two runs.

use crate::common::{BIN, repo};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// `mefi ARGS --cache CACHE` from the repository root, its stdout as JSON.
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

/// instance → (file → blake3) of the smoke study's manifests in `cache`, without the log.
pub fn smoke_digests(cache: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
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
