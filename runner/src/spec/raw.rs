//! The `pipeline.yaml` schema as serde types (`deny_unknown_fields` throughout).

use indexmap::IndexMap;
use serde::Deserialize;
use serde::de::{self, MapAccess, Visitor};
use std::fmt;

/// The whole document.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPipeline {
    /// Name of the study (printed in plans and reports).
    pub study: String,
    #[serde(default)]
    pub description: Option<String>,
    /// Mesh refinement levels that stages varying `over: [levels]` run at.
    #[serde(default)]
    pub levels: Vec<u32>,
    /// Cases and their per-case parameter overrides: `case3: {geometry: {lvot_radius_mm: 12}}`.
    #[serde(default)]
    pub cases: IndexMap<String, Option<IndexMap<String, serde_yaml::Value>>>,
    pub stages: IndexMap<String, RawStage>,
    /// Named overlays of this document (`smoke`), merged in with `--profile NAME`.
    #[serde(default)]
    pub profiles: IndexMap<String, RawProfile>,
}

/// A profile: the parts of the document it may override, merged key by key.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawProfile {
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub levels: Option<serde_yaml::Value>,
    #[serde(default)]
    pub cases: Option<serde_yaml::Value>,
    #[serde(default)]
    pub stages: Option<serde_yaml::Value>,
}

/// The dimensions a stage can vary over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dim {
    Cases,
    Levels,
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Dim::Cases => "cases",
            Dim::Levels => "levels",
        })
    }
}

/// One stage declaration.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStage {
    /// The stage kind (a registered implementation: `geometry`, `command`, ...).
    pub kind: String,
    #[serde(default)]
    pub description: Option<String>,
    /// Dimensions to make one instance per value of: `[cases]`, `[cases, levels]`; none = one instance.
    #[serde(default)]
    pub over: Vec<Dim>,
    /// Default parameters, overridden per case under `cases.CASE.STAGE`.
    #[serde(default)]
    pub params: Option<serde_yaml::Value>,
    /// Input slots: slot name → upstream stage (and how its instances are picked).
    #[serde(default)]
    pub inputs: IndexMap<String, RawInput>,
    /// What each instance asks a cluster for (the Slurm executor); overrides the stage kind's
    /// own hint key by key. Never part of the cache key.
    #[serde(default)]
    pub resources: Option<RawResources>,
}

/// `resources:` of a stage: any of the keys, the rest from the stage kind.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawResources {
    /// Cores (`--cpus-per-task`); the instance's thread count inside the job.
    #[serde(default)]
    pub cpus: Option<u32>,
    /// Memory in MiB (`--mem`).
    #[serde(default)]
    pub memory_mb: Option<u64>,
    /// Wall-time limit in minutes (`--time`).
    #[serde(default)]
    pub time_limit_min: Option<u32>,
    /// Share one job with other small instances (`true`) or get a job of its own.
    #[serde(default)]
    pub pack: Option<bool>,
    /// The Slurm partition for this stage's jobs (else `--partition`, else the cluster's default).
    #[serde(default)]
    pub partition: Option<String>,
}

/// An input slot: `mesh: geometry` (the instance with the same case and level), or the long form.
#[derive(Debug)]
pub struct RawInput {
    pub stage: String,
    /// Fan in over these dimensions of the upstream stage (all its cases, all its levels).
    pub across: Vec<Dim>,
    /// Take this case of the upstream stage, whatever this instance's case.
    pub case: Option<String>,
    /// Take this level of the upstream stage, whatever this instance's level.
    pub level: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInputLong {
    stage: String,
    #[serde(default)]
    across: Vec<Dim>,
    #[serde(default)]
    case: Option<String>,
    #[serde(default)]
    level: Option<u32>,
}

impl<'de> Deserialize<'de> for RawInput {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawInput;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a stage name, or a mapping with `stage` and optionally `across`, `case`, `level`")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawInput, E> {
                Ok(RawInput {
                    stage: v.to_string(),
                    across: Vec::new(),
                    case: None,
                    level: None,
                })
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RawInput, A::Error> {
                let long = RawInputLong::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(RawInput {
                    stage: long.stage,
                    across: long.across,
                    case: long.case,
                    level: long.level,
                })
            }
        }
        d.deserialize_any(V)
    }
}
