//! The Slurm executor against the local one, whole process, on a cold cache each time:
//!
//! (a) the smoke study (`mefi run --profile smoke`), local against `--executor slurm`;
//! (b) 24 independent trivial instances (`command` stages, `sh -c echo`), packed (the default for
//!     small stages) and one job each (`resources: {pack: false}`): the overhead per instance.
//!
//! Needs a cluster that answers `sinfo` (`.ci/slurm up` makes a one-node one on localhost); says
//! so and measures nothing otherwise. Run with `cargo bench --bench slurm`. Each figure is the
//! median of `REPEATS` runs.

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_mefi");
const REPEATS: usize = 3;
const FAN: usize = 24;

fn fan_pipeline(pack: bool) -> String {
    let mut y = String::from("study: bench-slurm\ncases:\n");
    for c in 0..FAN {
        let _ = writeln!(y, "  c{c:02}: {{}}");
    }
    let _ = write!(
        y,
        "stages:\n  leaf:\n    kind: command\n    over: [cases]\n    resources: {{pack: {pack}, memory_mb: 100}}\n    params: {{argv: [sh, -c, 'echo {{case}} > {{out}}/x.txt']}}\n"
    );
    y
}

/// Wall time of one `mefi ARGS` in `dir` (the repository for the smoke study) with a fresh cache,
/// and the number of Slurm jobs it printed.
fn timed(dir: &Path, args: &[&str]) -> (Duration, usize) {
    let cache = tempfile::tempdir().expect("tmp");
    let start = Instant::now();
    let out = Command::new(BIN)
        .args(args)
        .arg("--cache")
        .arg(cache.path().join("cache"))
        .arg("--reports")
        .arg(cache.path().join("reports"))
        .current_dir(dir)
        .output()
        .expect("run mefi");
    let elapsed = start.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "mefi {args:?} failed: {stderr}");
    let jobs = stderr
        .lines()
        .filter(|l| l.starts_with("Slurm job "))
        .count();
    (elapsed, jobs)
}

fn median(dir: &Path, args: &[&str]) -> (f64, usize) {
    let mut runs: Vec<(Duration, usize)> = (0..REPEATS).map(|_| timed(dir, args)).collect();
    runs.sort();
    let (t, jobs) = runs[REPEATS / 2];
    (t.as_secs_f64(), jobs)
}

fn main() {
    let up = Command::new("sinfo")
        .args(["--noheader", "--format=%T"])
        .output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    if !up {
        println!("no Slurm cluster answers `sinfo` (`.ci/slurm up` starts one): nothing measured");
        return;
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let smoke_instances = {
        let out = Command::new(BIN)
            .args(["plan", "--profile", "smoke", "--format", "json"])
            .current_dir(repo)
            .output()
            .expect("run mefi plan");
        let rows: serde_json::Value = serde_json::from_slice(&out.stdout).expect("plan JSON");
        rows.as_array().map_or(0, Vec::len)
    };
    let (local, _) = median(repo, &["run", "--profile", "smoke", "-q"]);
    let (slurm, jobs) = median(
        repo,
        &[
            "run",
            "--profile",
            "smoke",
            "--executor",
            "slurm",
            "--poll-s",
            "0.5",
        ],
    );
    println!(
        "smoke study ({smoke_instances} instances): local {local:.1} s, Slurm {slurm:.1} s in {jobs} jobs: +{:.1} s, {:.2} s per instance",
        slurm - local,
        (slurm - local) / smoke_instances as f64
    );
    for pack in [true, false] {
        let dir = tempfile::tempdir().expect("tmp");
        std::fs::write(dir.path().join("pipeline.yaml"), fan_pipeline(pack)).expect("write");
        let (local, _) = median(dir.path(), &["run", "-q"]);
        let (slurm, jobs) = median(
            dir.path(),
            &["run", "--executor", "slurm", "--poll-s", "0.2"],
        );
        println!(
            "{FAN} trivial instances, {}: local {local:.2} s, Slurm {slurm:.2} s in {jobs} job(s): {:.3} s per instance",
            if pack { "packed" } else { "a job each" },
            (slurm - local) / FAN as f64
        );
    }
}
