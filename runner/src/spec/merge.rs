//! Profiles and `--set` overrides, applied to the document before it is checked.

use super::SpecIssue;
use super::docpath::{DocPath, Locator, Origin, Seg};
use serde_yaml::{Mapping, Value};

/// One `--set KEY=VALUE` from the command line.
#[derive(Debug, Clone)]
pub struct Override {
    /// The argument as the user typed it.
    pub arg: String,
    pub path: DocPath,
    pub value: Value,
}

impl Override {
    /// Parses `KEY=VALUE`; the value is read as YAML (`12`, `true`, `[1, 2]`, `text`).
    pub fn parse(arg: &str) -> Result<Override, SpecIssue> {
        let bad = |message: String| SpecIssue {
            location: format!("--set {arg}"),
            path: String::new(),
            message,
            allowed: Some("KEY=VALUE, e.g. cases.case3.geometry.lvot_radius_mm=12".into()),
        };
        let (key, value) = arg
            .split_once('=')
            .ok_or_else(|| bad("missing `=`".into()))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("empty key".into()));
        }
        let value: Value = serde_yaml::from_str(value)
            .map_err(|e| bad(format!("the value is not valid YAML: {e}")))?;
        Ok(Override {
            arg: arg.to_string(),
            path: DocPath::parse(key),
            value,
        })
    }
}

fn key_name(k: &Value) -> String {
    match k {
        Value::String(s) => s.clone(),
        other => serde_yaml::to_string(other)
            .unwrap_or_default()
            .trim()
            .to_string(),
    }
}

/// Deep-merges `overlay` into `target`: mappings merge key by key, anything else replaces.
/// Every replaced subtree is recorded as coming from `src` (the overlay's own path in the file).
pub fn merge(target: &mut Value, overlay: &Value, at: &DocPath, src: &DocPath, loc: &mut Locator) {
    match (target, overlay) {
        (Value::Mapping(t), Value::Mapping(o)) => {
            for (k, v) in o {
                let name = key_name(k);
                match t.get_mut(k) {
                    Some(existing) if existing.is_mapping() && v.is_mapping() => {
                        merge(existing, v, &at.key(&name), &src.key(&name), loc);
                    }
                    _ => {
                        t.insert(k.clone(), v.clone());
                        loc.set_origin(at.key(&name), Origin::Profile(src.key(&name)));
                    }
                }
            }
        }
        (t, o) => {
            *t = o.clone();
            loc.set_origin(at.clone(), Origin::Profile(src.clone()));
        }
    }
}

/// Whether a missing mapping may be created at `path` by `--set`: only inside parameter maps
/// (`stages.S.params...`, `cases.C.S...`); elsewhere a missing key is a typo.
fn may_create(path: &[Seg]) -> bool {
    match path {
        [Seg::Key(a), Seg::Key(_), Seg::Key(p), ..] if a == "stages" && p == "params" => true,
        [Seg::Key(a), Seg::Key(_), _, ..] if a == "cases" => true,
        _ => false,
    }
}

fn children(v: &Value) -> String {
    match v {
        Value::Mapping(m) => {
            let keys: Vec<String> = m.keys().map(key_name).collect();
            if keys.is_empty() {
                "nothing".into()
            } else {
                keys.join(", ")
            }
        }
        Value::Sequence(s) => format!("indices 0..{}", s.len()),
        _ => "a single value (no keys)".into(),
    }
}

/// Applies one `--set` to the document.
pub fn apply_override(doc: &mut Value, ov: &Override, loc: &mut Locator) -> Result<(), SpecIssue> {
    let segs = &ov.path.0;
    let issue = |n: usize, message: String, allowed: String| SpecIssue {
        location: format!("--set {}", ov.arg),
        path: DocPath(segs[..n].to_vec()).to_string(),
        message,
        allowed: Some(allowed),
    };
    let mut node = doc;
    for (i, seg) in segs.iter().enumerate() {
        let last = i + 1 == segs.len();
        let creatable = may_create(&segs[..=i]) || (last && may_create(&segs[..i + 1]));
        if node.is_null() && may_create(&segs[..=i]) {
            *node = Value::Mapping(Mapping::new());
        }
        node = match (seg, &mut *node) {
            (Seg::Key(k), Value::Mapping(m)) => {
                let key = Value::String(k.clone());
                if !m.contains_key(&key) {
                    if !creatable {
                        let there = children(&Value::Mapping(m.clone()));
                        return Err(issue(
                            i + 1,
                            format!("no key `{k}` here"),
                            format!("one of: {there}"),
                        ));
                    }
                    m.insert(key.clone(), Value::Null);
                }
                m.get_mut(&key).expect("inserted above")
            }
            (Seg::Index(n), Value::Sequence(s)) => {
                let len = s.len();
                s.get_mut(*n).ok_or_else(|| {
                    issue(
                        i + 1,
                        format!("index {n} is past the end"),
                        format!("indices 0..{len}"),
                    )
                })?
            }
            (seg, other) => {
                let what = match seg {
                    Seg::Key(k) => format!("key `{k}`"),
                    Seg::Index(n) => format!("index {n}"),
                };
                let there = children(other);
                return Err(issue(
                    i + 1,
                    format!("cannot take {what} of this value"),
                    there,
                ));
            }
        };
    }
    *node = ov.value.clone();
    loc.set_origin(ov.path.clone(), Origin::Set(ov.arg.clone()));
    Ok(())
}
