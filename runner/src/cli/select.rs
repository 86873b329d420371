//! Instance selectors: `fibers/case3`, `fibers`, `case3`, `'*/case3'`, `'geometry/*@L1'`.

use super::Failure;
use crate::spec::Pipeline;

fn glob(pattern: &[u8], text: &[u8]) -> bool {
    match (pattern.first(), text.first()) {
        (None, None) => true,
        (Some(b'*'), _) => {
            glob(&pattern[1..], text) || (!text.is_empty() && glob(pattern, &text[1..]))
        }
        (Some(b'?'), Some(_)) => glob(&pattern[1..], &text[1..]),
        (Some(p), Some(t)) if p == t => glob(&pattern[1..], &text[1..]),
        _ => false,
    }
}

/// Marks the instances each selector names; an empty list selects all.
pub fn select(pipeline: &Pipeline, selectors: &[String]) -> Result<Vec<bool>, Failure> {
    let n = pipeline.instances.len();
    if selectors.is_empty() {
        return Ok(vec![true; n]);
    }
    let mut selected = vec![false; n];
    for sel in selectors {
        let mut any = false;
        for (id, inst) in pipeline.instances.iter().enumerate() {
            let stage = &pipeline.stages[inst.stage].name;
            let hit = if sel.contains(['*', '?']) {
                // A pattern without a level matches every level: `*/case3` takes `mesh/case3@L2`.
                let unlevelled = inst.name.split('@').next().unwrap_or(&inst.name);
                glob(sel.as_bytes(), inst.name.as_bytes())
                    || (!sel.contains('@') && glob(sel.as_bytes(), unlevelled.as_bytes()))
            } else {
                inst.name == *sel
                    || stage == sel
                    || inst.case.as_deref() == Some(sel.as_str())
                    || inst
                        .name
                        .strip_prefix(sel.as_str())
                        .is_some_and(|rest| rest.starts_with('@'))
            };
            if hit {
                selected[id] = true;
                any = true;
            }
        }
        if !any {
            let names = pipeline
                .stages
                .iter()
                .map(|s| s.name.as_str())
                .chain(pipeline.cases.iter().map(String::as_str));
            return Err(Failure::invalid(format!(
                "no instance matches `{sel}`\n    allowed: an instance name (e.g. `{}`), a stage, a case, or a glob; stages and cases: {}",
                pipeline
                    .instances
                    .first()
                    .map(|i| i.name.as_str())
                    .unwrap_or("stage/case"),
                crate::spec::did_you_mean(sel, names),
            )));
        }
    }
    Ok(selected)
}

/// The selection plus everything it reads from, transitively.
pub fn with_upstream(pipeline: &Pipeline, selected: &[bool]) -> Vec<bool> {
    let mut out = selected.to_vec();
    for id in (0..pipeline.instances.len()).rev() {
        if out[id] {
            for &u in pipeline.instances[id].inputs.values().flatten() {
                out[u] = true;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::glob;

    #[test]
    fn globs() {
        assert!(glob(b"*/case3", b"fibers/case3"));
        assert!(glob(b"geometry/*@L1", b"geometry/case1@L1"));
        assert!(!glob(b"geometry/*@L1", b"geometry/case1@L2"));
        assert!(glob(b"f?bers", b"fibers"));
    }
}
