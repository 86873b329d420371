//! The smoke study through a real Slurm (`mefi run --executor slurm`; a one-node cluster on
//! localhost, `.ci/slurm up`) gives artifacts byte-identical to a local run's, file by file, for
//! every instance. Skipped, with a message, only where slurmctld is not installed.

mod common;

use common::{BIN, mefi, repo};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

fn slurm() -> bool {
    let installed = Command::new("sh")
        .args(["-c", "command -v slurmctld || test -x /usr/sbin/slurmctld"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !installed {
        eprintln!("skipped: slurmctld is not installed (`.ci/slurm install && .ci/slurm up`)");
        return false;
    }
    let answers = Command::new("sinfo")
        .args(["--noheader", "--format=%T"])
        .output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    assert!(
        answers,
        "slurmctld is installed but no cluster answers `sinfo`: start one with `.ci/slurm up`"
    );
    true
}

/// instance → the manifest's files (path → blake3), without the log.
fn files(cache: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
    let json = |args: &[&str]| -> serde_json::Value {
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
    };
    let plan = json(&["plan", "--profile", "smoke", "--format", "json"]);
    let mut all = BTreeMap::new();
    for row in plan.as_array().expect("plan rows") {
        let instance = row["instance"].as_str().expect("instance").to_string();
        let show = json(&["show", &instance, "--profile", "smoke", "--format", "json"]);
        let files = show["manifest"]["files"]
            .as_array()
            .expect("files")
            .iter()
            .filter(|f| f["path"] != "log.txt")
            .map(|f| {
                let path = f["path"].as_str().unwrap_or_default().to_string();
                (path, f["blake3"].as_str().unwrap_or_default().to_string())
            })
            .collect();
        all.insert(instance, files);
    }
    all
}

#[test]
fn the_smoke_study_through_slurm_gives_the_local_artifacts() {
    if !slurm() {
        return;
    }
    let tmp = tempfile::tempdir().expect("tmp");
    let (local, cluster) = (tmp.path().join("local"), tmp.path().join("slurm"));
    mefi(&["run", "--profile", "smoke", "-q"], &local);
    let out = mefi(
        &[
            "run",
            "--profile",
            "smoke",
            "--executor",
            "slurm",
            "--poll-s",
            "0.5",
        ],
        &cluster,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    let jobs = stderr
        .lines()
        .filter(|l| l.starts_with("Slurm job "))
        .count();
    let (a, b) = (files(&local.join("cache")), files(&cluster.join("cache")));
    assert!(a.contains_key("electromechanics/case1"), "{a:?}");
    assert_eq!(a.len(), b.len());
    // The big stages get a job per case; the small ones are packed.
    assert!(
        jobs > 0 && jobs < a.len(),
        "{jobs} jobs for {} instances:\n{stderr}",
        a.len()
    );
    for (instance, files) in &a {
        assert!(!files.is_empty(), "{instance} has no files");
        assert_eq!(
            Some(files),
            b.get(instance),
            "{instance} differs between local and Slurm"
        );
    }
}
