//! Digests, each kind its own type, and the canonical JSON that keys are computed over.
//!
//! | type          | what it digests                                                  |
//! |---------------|------------------------------------------------------------------|
//! | [`FileDigest`]| one file's bytes                                                 |
//! | [`TreeDigest`]| an artifact: sorted (relative path, size, file digest) of its files, without `manifest.json` and `log.txt` |
//! | [`StageKey`]  | an instance's cache key: the canonical [`KeyMaterial`]           |

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

macro_rules! digest_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub [u8; 32]);

        impl $name {
            pub fn to_hex(&self) -> String {
                blake3::Hash::from_bytes(self.0).to_hex().to_string()
            }
            pub fn from_hex(s: &str) -> Option<Self> {
                blake3::Hash::from_hex(s).ok().map(|h| $name(*h.as_bytes()))
            }
            /// The first 12 hex digits, for messages.
            pub fn short(&self) -> String {
                self.to_hex()[..12].to_string()
            }
        }
        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(&self.to_hex())
            }
        }
        impl fmt::Debug for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "{}({})", stringify!($name), self.short())
            }
        }
        impl Serialize for $name {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(&self.to_hex())
            }
        }
        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = String::deserialize(d)?;
                $name::from_hex(&s).ok_or_else(|| serde::de::Error::custom(format!("not a 64-digit hex digest: {s}")))
            }
        }
    };
}

digest_type!(
    /// blake3 of one file's bytes.
    FileDigest
);
digest_type!(
    /// blake3 of an artifact's file list (see the module doc).
    TreeDigest
);
digest_type!(
    /// An instance's cache key.
    StageKey
);

/// Version of the key scheme; bump only when [`KeyMaterial`]'s meaning changes.
pub const KEY_SCHEME: u32 = 1;

/// Everything that enters a cache key, serialized as canonical JSON and hashed.
///
/// | field            | why                                                              |
/// |------------------|------------------------------------------------------------------|
/// | `kind`           | two kinds never share artifacts                                  |
/// | `implementation` | a change of the stage's (or its solvers') sources reruns it      |
/// | `case`, `level`  | the coordinates a stage may read                                 |
/// | `params`         | canonical parameters (typed round trip, sorted, normalized)      |
/// | `inputs`         | slot → the content digests of its artifacts, in order (early cutoff) |
///
/// Left out: the stage's name in `pipeline.yaml`, absolute paths, times, thread counts.
#[derive(Debug, Serialize)]
pub struct KeyMaterial<'a> {
    pub scheme: u32,
    pub kind: &'a str,
    pub implementation: &'a str,
    pub case: Option<&'a str>,
    pub level: Option<u32>,
    pub params: &'a serde_json::Value,
    pub inputs: BTreeMap<&'a str, Vec<TreeDigest>>,
}

impl KeyMaterial<'_> {
    pub fn key(&self) -> StageKey {
        let value = serde_json::to_value(self).expect("key material serializes");
        StageKey(*blake3::hash(canonical_json(&value).as_bytes()).as_bytes())
    }
}

/// JSON with sorted keys and no whitespace (serde_json's map is a BTreeMap here).
pub fn canonical_json(v: &serde_json::Value) -> String {
    let mut v = v.clone();
    normalize_numbers(&mut v);
    serde_json::to_string(&v).expect("JSON values serialize")
}

/// Writes integral floats as integers (`1.0` → `1`, `-0.0` → `0`), so that `1` and `1.0` in
/// `pipeline.yaml` give the same key.
pub fn normalize_numbers(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) => {
            if let Some(f) = n.as_f64()
                && n.is_f64()
                && f.fract() == 0.0
                && f.abs() < 9.0e15
            {
                *v = serde_json::Value::from(f as i64);
            }
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(normalize_numbers),
        serde_json::Value::Object(map) => map.values_mut().for_each(normalize_numbers),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn one_and_one_point_zero_and_key_order_are_the_same() {
        let a = json!({"b": 1, "a": {"y": [1.0, 2.5], "x": -0.0}});
        let b = json!({"a": {"x": 0, "y": [1, 2.5]}, "b": 1.0});
        assert_eq!(canonical_json(&a), canonical_json(&b));
        assert_ne!(canonical_json(&a), canonical_json(&json!({"b": 1.5})));
    }

    #[test]
    fn hex_round_trip() {
        let d = TreeDigest(*blake3::hash(b"x").as_bytes());
        assert_eq!(TreeDigest::from_hex(&d.to_hex()), Some(d));
        assert_eq!(TreeDigest::from_hex("zz"), None);
    }
}
