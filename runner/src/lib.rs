//! `mefi`'s runner: `pipeline.yaml` → a DAG of stage instances → content-keyed cached artifacts.
//!
//! - [`spec`] parses, merges (profiles, `--set`) and validates the pipeline and expands it;
//! - [`digest`] holds the digest types and the canonical key material;
//! - [`cache`] stores artifacts atomically and records what each instance resolved to;
//! - [`plan`] says what is fresh and why the rest will run;
//! - [`exec`] schedules and runs instances behind the [`exec::Executor`] trait;
//! - [`cli`] is the command line.

pub mod cache;
pub mod cli;
pub mod command;
pub mod digest;
pub mod exec;
pub mod plan;
pub mod progress;
pub mod registry;
pub mod report;
pub mod spec;

pub use registry::Registry;
