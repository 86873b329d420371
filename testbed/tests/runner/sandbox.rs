//! A temporary folder with a pipeline, and helpers to run `mefi-testbed` in it.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const BIN: &str = env!("CARGO_BIN_EXE_mefi-testbed");

/// A chain with per-case and per-level instances, an early-cutoff stage and a fan-in:
/// src×3 → mesh×6 (cases × levels), src → lines (count) → after, mesh + after → report.
pub const CHAIN: &str = "\
study: testbed
levels: [1, 2]
cases:
  c1: {}
  c2: {}
  c3:
    src: {text: three}
stages:
  src:
    kind: text
    over: [cases]
    params: {text: hello, copies: 2, scale: 1, options: {n: 10, upper: false}}
  mesh:
    kind: text
    over: [cases, levels]
    inputs: {up: src}
    params: {text: mesh}
  lines:
    kind: count
    over: [cases]
    inputs: {up: src}
  after:
    kind: text
    over: [cases]
    inputs: {n: lines}
    params: {text: after}
  report:
    kind: text
    inputs:
      all: {stage: mesh, across: [cases, levels]}
      counts: {stage: after, across: [cases]}
    params: {text: report}
profiles:
  smoke:
    levels: [1]
    stages: {src: {params: {copies: 1}}}
";

pub const CHAIN_INSTANCES: usize = 16;

pub struct Sandbox {
    pub dir: tempfile::TempDir,
}

pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    fn from(out: Output) -> Run {
        Run {
            code: out.status.code().unwrap_or(-1),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }

    #[track_caller]
    pub fn ok(self) -> Run {
        assert_eq!(
            self.code, 0,
            "stdout:\n{}\nstderr:\n{}",
            self.stdout, self.stderr
        );
        self
    }
}

impl Sandbox {
    pub fn new(pipeline: &str) -> Sandbox {
        let s = Sandbox {
            dir: tempfile::tempdir().expect("temp dir"),
        };
        s.write("pipeline.yaml", pipeline);
        s
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    pub fn write(&self, name: &str, text: &str) {
        std::fs::write(self.path().join(name), text).expect("write");
    }

    pub fn read(&self, name: &str) -> String {
        std::fs::read_to_string(self.path().join(name)).unwrap_or_default()
    }

    pub fn exec_log(&self) -> PathBuf {
        self.path().join("executions.log")
    }

    /// A `mefi-testbed` command in the sandbox, counting executions in `executions.log`.
    pub fn command(&self, args: &[&str]) -> Command {
        let mut cmd = Command::new(BIN);
        cmd.args(args)
            .current_dir(self.path())
            .env("MEFI_TESTBED_EXEC_LOG", self.exec_log())
            .env_remove("MEFI_CACHE")
            .env_remove("MEFI_TESTBED_FAIL")
            .env_remove("MEFI_TESTBED_IMPL_SALT");
        cmd
    }

    pub fn mefi(&self, args: &[&str]) -> Run {
        Run::from(self.command(args).output().expect("run mefi-testbed"))
    }

    pub fn mefi_env(&self, args: &[&str], env: &[(&str, &str)]) -> Run {
        let mut cmd = self.command(args);
        cmd.envs(env.iter().copied());
        Run::from(cmd.output().expect("run mefi-testbed"))
    }

    /// The instances executed since the last call (sorted), and clears the record.
    pub fn executed(&self) -> Vec<String> {
        let text = std::fs::read_to_string(self.exec_log()).unwrap_or_default();
        let _ = std::fs::remove_file(self.exec_log());
        let mut names: Vec<String> = text.lines().map(str::to_string).collect();
        names.sort();
        names
    }

    /// `mefi plan --format json` rows.
    pub fn plan(&self, extra: &[&str]) -> Vec<serde_json::Value> {
        let mut args = vec!["plan", "--format", "json"];
        args.extend_from_slice(extra);
        let out = self.mefi(&args).ok();
        serde_json::from_str(&out.stdout).expect("plan JSON")
    }

    /// Instances the plan would run.
    pub fn to_run(&self, extra: &[&str]) -> BTreeSet<String> {
        self.plan(extra)
            .iter()
            .filter(|r| r["status"] == "run")
            .map(|r| r["instance"].as_str().unwrap_or_default().to_string())
            .collect()
    }

    /// `mefi show NAME --format json`.
    pub fn show(&self, name: &str, extra: &[&str]) -> serde_json::Value {
        let mut args = vec!["show", name, "--format", "json"];
        args.extend_from_slice(extra);
        let out = self.mefi(&args).ok();
        serde_json::from_str(&out.stdout).expect("show JSON")
    }

    /// The artifact folder of a fresh instance (from `mefi show`).
    pub fn artifact_dir(&self, name: &str) -> PathBuf {
        let shown = self.show(name, &[]);
        let dir = PathBuf::from(shown["path"].as_str().expect("a fresh instance has a path"));
        if dir.is_absolute() {
            dir
        } else {
            self.path().join(dir)
        }
    }

    /// Files under a cache subfolder, recursively.
    pub fn files_under(&self, sub: &str) -> Vec<PathBuf> {
        fn walk(p: &Path, out: &mut Vec<PathBuf>) {
            if let Ok(rd) = std::fs::read_dir(p) {
                for e in rd.flatten() {
                    if e.path().is_dir() {
                        walk(&e.path(), out);
                    } else {
                        out.push(e.path());
                    }
                }
            }
        }
        let mut out = Vec::new();
        walk(&self.path().join("cache").join(sub), &mut out);
        out
    }
}

pub fn set(names: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    v.sort();
    v
}
