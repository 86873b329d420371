//! Key paths into the pipeline document (`stages.fibers.params.helix_endo_deg`) and where in the
//! file, a profile or a `--set` argument each value came from.

use serde::de::{self, DeserializeSeed, IgnoredAny, MapAccess, SeqAccess, Visitor};
use std::collections::BTreeMap;
use std::fmt;

/// One step of a key path.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Seg {
    Key(String),
    Index(usize),
}

/// A key path into the document.
#[derive(Debug, Clone, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct DocPath(pub Vec<Seg>);

impl DocPath {
    pub fn root() -> Self {
        DocPath(Vec::new())
    }

    /// Parses `a.b.0.c`; all-digit segments are sequence indices.
    pub fn parse(dotted: &str) -> Self {
        DocPath(
            dotted
                .split('.')
                .filter(|s| !s.is_empty())
                .map(|s| match s.parse::<usize>() {
                    Ok(i) if s.chars().all(|c| c.is_ascii_digit()) => Seg::Index(i),
                    _ => Seg::Key(s.to_string()),
                })
                .collect(),
        )
    }

    pub fn key(&self, k: &str) -> Self {
        let mut p = self.clone();
        p.0.push(Seg::Key(k.to_string()));
        p
    }

    pub fn join(&self, other: &DocPath) -> Self {
        let mut p = self.clone();
        p.0.extend(other.0.iter().cloned());
        p
    }

    pub fn starts_with(&self, prefix: &DocPath) -> bool {
        self.0.starts_with(&prefix.0)
    }

    /// From the path of a `serde_path_to_error` error.
    pub fn from_serde(path: &serde_path_to_error::Path) -> Self {
        use serde_path_to_error::Segment;
        DocPath(
            path.iter()
                .filter_map(|s| match s {
                    Segment::Seq { index } => Some(Seg::Index(*index)),
                    Segment::Map { key } => Some(Seg::Key(key.clone())),
                    Segment::Enum { variant } => Some(Seg::Key(variant.clone())),
                    Segment::Unknown => None,
                })
                .collect(),
        )
    }
}

impl fmt::Display for DocPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(top level)");
        }
        for (i, s) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(".")?;
            }
            match s {
                Seg::Key(k) => f.write_str(k)?,
                Seg::Index(n) => write!(f, "{n}")?,
            }
        }
        Ok(())
    }
}

/// Where a value of the merged document came from, when not from its own place in the file.
#[derive(Debug, Clone)]
pub enum Origin {
    /// Merged from a profile: the same value sits at this path of the file.
    Profile(DocPath),
    /// Set on the command line by this `--set KEY=VALUE` argument.
    Set(String),
}

/// Resolves key paths of the merged document to a place a user can find.
pub struct Locator {
    pub file_label: String,
    text: String,
    origins: BTreeMap<DocPath, Origin>,
}

impl Locator {
    pub fn new(file_label: String, text: String) -> Self {
        Locator {
            file_label,
            text,
            origins: BTreeMap::new(),
        }
    }

    /// Records that the subtree at `path` came from `origin` (later records win).
    pub fn set_origin(&mut self, path: DocPath, origin: Origin) {
        self.origins.retain(|p, _| !p.starts_with(&path));
        self.origins.insert(path, origin);
    }

    /// `pipeline.yaml:12:5`, or `--set a.b=3`, for the value at `path` (or its nearest parent
    /// that can be found).
    pub fn locate(&self, path: &DocPath) -> String {
        for n in (0..=path.0.len()).rev() {
            let prefix = DocPath(path.0[..n].to_vec());
            match self.origins.get(&prefix) {
                Some(Origin::Set(arg)) => return format!("--set {arg}"),
                Some(Origin::Profile(at)) => {
                    let inner = DocPath(path.0[n..].to_vec());
                    return self.locate_in_file(&at.join(&inner));
                }
                None => {}
            }
        }
        self.locate_in_file(path)
    }

    fn locate_in_file(&self, path: &DocPath) -> String {
        for n in (0..=path.0.len()).rev() {
            if let Some((line, col)) = locate_in_text(&self.text, &path.0[..n]) {
                return format!("{}:{line}:{col}", self.file_label);
            }
        }
        self.file_label.clone()
    }
}

const LOCATE_MARK: &str = "\u{0}mefi-locate";

/// Line and column (1-based) of the node at `path`, found by letting serde_yaml fail exactly there:
/// its errors carry the position of the event being visited. serde_yaml has no span API, and a
/// second YAML parser only for positions would be a second source of truth about the syntax.
fn locate_in_text(text: &str, path: &[Seg]) -> Option<(usize, usize)> {
    let de = serde_yaml::Deserializer::from_str(text);
    let value_at = match Locate(path).deserialize(de) {
        Err(e) if e.to_string().contains(LOCATE_MARK) => {
            let l = e.location()?;
            byte_offset(text, l.line(), l.column())
        }
        _ => return None,
    };
    // serde_yaml marks the value; a user looks for the key, which is written before it.
    let at = match path.last() {
        Some(Seg::Key(k)) => key_before(text, value_at, k).unwrap_or(value_at),
        _ => value_at,
    };
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    Some((line, column))
}

/// Byte offset of a 1-based line and column (in characters).
fn byte_offset(text: &str, line: usize, column: usize) -> usize {
    let line_start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    let rest = &text[line_start.min(text.len())..];
    line_start
        + rest
            .char_indices()
            .nth(column.saturating_sub(1))
            .map_or(rest.len(), |(i, _)| i)
}

/// Byte offset of the last `key:` (plain or quoted) that ends before `value_at`.
fn key_before(text: &str, value_at: usize, key: &str) -> Option<usize> {
    let head = text.get(..value_at)?;
    let mut end = head.len();
    while let Some(p) = head[..end].rfind(key) {
        end = p;
        let (start, after) = match (
            p.checked_sub(1).map(|q| head.as_bytes()[q]),
            head.as_bytes().get(p + key.len()),
        ) {
            (Some(q @ (b'"' | b'\'')), Some(c)) if *c == q => (p - 1, p + key.len() + 1),
            _ => (p, p + key.len()),
        };
        let boundary = start == 0
            || !head.as_bytes()[start - 1].is_ascii_alphanumeric()
                && head.as_bytes()[start - 1] != b'_';
        let colon = head[after..]
            .trim_start_matches([' ', '\t'])
            .starts_with(':');
        if boundary && colon {
            return Some(start);
        }
    }
    None
}

struct Locate<'p>(&'p [Seg]);

impl<'de> DeserializeSeed<'de> for Locate<'_> {
    type Value = ();
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

macro_rules! scalar_visits {
    ($($name:ident: $t:ty),*) => {$(
        fn $name<E: de::Error>(self, _v: $t) -> Result<(), E> { self.leaf() }
    )*};
}

impl Locate<'_> {
    fn leaf<E: de::Error>(&self) -> Result<(), E> {
        if self.0.is_empty() {
            Err(E::custom(LOCATE_MARK))
        } else {
            Ok(())
        }
    }
}

impl<'de> Visitor<'de> for Locate<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("any YAML node")
    }
    scalar_visits!(visit_bool: bool, visit_i64: i64, visit_u64: u64, visit_f64: f64, visit_str: &str, visit_i128: i128, visit_u128: u128);
    fn visit_unit<E: de::Error>(self) -> Result<(), E> {
        self.leaf()
    }
    fn visit_none<E: de::Error>(self) -> Result<(), E> {
        self.leaf()
    }
    fn visit_some<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let Some((first, rest)) = self.0.split_first() else {
            return Err(de::Error::custom(LOCATE_MARK));
        };
        while let Some(key) = map.next_key::<serde_yaml::Value>()? {
            if key_matches(first, &key) {
                map.next_value_seed(Locate(rest))?;
            } else {
                map.next_value::<IgnoredAny>()?;
            }
        }
        Ok(())
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let Some((first, rest)) = self.0.split_first() else {
            return Err(de::Error::custom(LOCATE_MARK));
        };
        let mut i = 0;
        loop {
            let found = if *first == Seg::Index(i) {
                seq.next_element_seed(Locate(rest))?.is_some()
            } else {
                seq.next_element::<IgnoredAny>()?.is_some()
            };
            if !found {
                return Ok(());
            }
            i += 1;
        }
    }
}

fn key_matches(seg: &Seg, key: &serde_yaml::Value) -> bool {
    match (seg, key) {
        (Seg::Key(k), serde_yaml::Value::String(s)) => k == s,
        (Seg::Key(k), serde_yaml::Value::Number(n)) => *k == n.to_string(),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locates_nested_keys_and_sequence_items() {
        let text = "study: x # ≤ not ASCII\nstages:\n  geometry:\n    kind: geometry\n    params:\n      radius_mm: 3\n      list: [1, 2, 3]\n";
        assert_eq!(
            locate_in_text(text, &DocPath::parse("stages.geometry.params.radius_mm").0),
            Some((6, 7))
        );
        assert_eq!(
            locate_in_text(text, &DocPath::parse("stages.geometry.kind").0),
            Some((4, 5))
        );
        assert_eq!(
            locate_in_text(text, &DocPath::parse("stages.geometry.params.list.2").0),
            Some((7, 20))
        );
        assert_eq!(
            locate_in_text(text, &DocPath::parse("stages.nothing").0),
            None
        );
    }

    #[test]
    fn falls_back_to_the_nearest_parent_and_to_origins() {
        let text = "a:\n  b: 1\n";
        let mut loc = Locator::new("p.yaml".into(), text.into());
        assert_eq!(loc.locate(&DocPath::parse("a.b.c")), "p.yaml:2:3");
        loc.set_origin(DocPath::parse("a.b"), Origin::Set("a.b=2".into()));
        assert_eq!(loc.locate(&DocPath::parse("a.b")), "--set a.b=2");
    }
}
