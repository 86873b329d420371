//! How a mesh is stored between stages: one `.npy` array per table plus a `{prefix}_mesh.json`
//! describing the rest, so that other tools (NumPy, ParaView via scripts) can read it directly.
//!
//! A tetrahedral mesh under `prefix` is
//! - `{prefix}_nodes.npy`: `<f8`, shape `(N, 3)`, mm;
//! - `{prefix}_tets.npy`: `<u4`, `(M, 4)`; `{prefix}_faces.npy`: `<u4`, `(F, 3)`;
//!   `{prefix}_face_tags.npy`: `<u2`, `(F,)`;
//! - `{prefix}_node_field_{name}.npy` / `{prefix}_cell_field_{name}.npy`: `<f8`, shape
//!   `(count, components)`, or `(count,)` for a one-component field;
//! - `{prefix}_mesh.json`: format version 1, counts, tag names, node sets and the field names
//!   with their components, in field order (keys sorted).
//!
//! A triangle mesh uses `_nodes`, `_tris` (`(T, 3)`) and `_tri_tags` (`(T,)`) instead. Loading
//! checks every shape against `mesh.json` and every node index against the node count.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::npy_array::{
    check_field_name, check_indices, check_len, check_node_sets, read, read_rows, write, write_rows,
};
use crate::{Field, MeshError, TetMesh, TriMesh};

/// The `format_version` written to and accepted from `mesh.json`.
const FORMAT_VERSION: u32 = 1;

/// `{prefix}_mesh.json`. Fields are declared in alphabetical order so the keys come out sorted.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Meta {
    cell_fields: Vec<FieldMeta>,
    counts: BTreeMap<String, usize>,
    format_version: u32,
    kind: String,
    node_fields: Vec<FieldMeta>,
    node_sets: BTreeMap<String, Vec<u32>>,
    tags: BTreeMap<u16, String>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FieldMeta {
    components: usize,
    name: String,
}

/// The parts tet and triangle meshes share.
struct Common<'a> {
    nodes: &'a [crate::Point],
    tags: &'a BTreeMap<u16, String>,
    node_sets: &'a BTreeMap<String, Vec<u32>>,
    node_fields: &'a [Field],
    cell_fields: &'a [Field],
}

/// Saves a tetrahedral mesh as `.npy` arrays plus `{prefix}_mesh.json` in `dir` (which must
/// exist). Refuses (naming the file concerned) a mesh whose tables disagree in length, whose
/// indices exceed the node count, or whose field names are not `[A-Za-z0-9_.-]+`.
pub fn save_tet_mesh(dir: &Path, prefix: &str, mesh: &TetMesh) -> Result<(), MeshError> {
    let file = |s: &str| dir.join(format!("{prefix}_{s}.npy"));
    let n = mesh.nodes.len();
    check_indices(&file("tets"), &mesh.tets, n)?;
    check_indices(&file("faces"), &mesh.faces, n)?;
    check_len(&file("face_tags"), mesh.face_tags.len(), mesh.faces.len())?;
    let common = Common {
        nodes: &mesh.nodes,
        tags: &mesh.tags,
        node_sets: &mesh.node_sets,
        node_fields: &mesh.node_fields,
        cell_fields: &mesh.cell_fields,
    };
    let counts = [("faces", mesh.faces.len()), ("tets", mesh.tets.len())];
    let meta = save_common(dir, prefix, "tet", &common, mesh.tets.len(), &counts)?;
    write_rows(&file("tets"), &mesh.tets)?;
    write_rows(&file("faces"), &mesh.faces)?;
    write(
        &file("face_tags"),
        &[mesh.face_tags.len() as u64],
        mesh.face_tags.iter().copied(),
    )?;
    write_meta(dir, prefix, &meta)
}

/// Loads a tetrahedral mesh saved by [`save_tet_mesh`]; the result equals what was saved.
pub fn load_tet_mesh(dir: &Path, prefix: &str) -> Result<TetMesh, MeshError> {
    let file = |s: &str| dir.join(format!("{prefix}_{s}.npy"));
    let (meta, meta_path) = read_meta(dir, prefix, "tet")?;
    let nodes = read_rows::<f64, 3>(&file("nodes"))?;
    check_len(
        &file("nodes"),
        nodes.len(),
        count(&meta, &meta_path, "nodes")?,
    )?;
    let tets = read_rows::<u32, 4>(&file("tets"))?;
    check_len(&file("tets"), tets.len(), count(&meta, &meta_path, "tets")?)?;
    check_indices(&file("tets"), &tets, nodes.len())?;
    let faces = read_rows::<u32, 3>(&file("faces"))?;
    check_len(
        &file("faces"),
        faces.len(),
        count(&meta, &meta_path, "faces")?,
    )?;
    check_indices(&file("faces"), &faces, nodes.len())?;
    let (face_tags, _) = read::<u16>(&file("face_tags"), None)?;
    check_len(&file("face_tags"), face_tags.len(), faces.len())?;
    let (node_sets, node_fields, cell_fields) =
        load_common(dir, prefix, &meta, &meta_path, nodes.len(), tets.len())?;
    Ok(TetMesh {
        nodes,
        tets,
        faces,
        face_tags,
        tags: meta.tags,
        node_sets,
        node_fields,
        cell_fields,
    })
}

/// Saves a triangle mesh as `{prefix}_nodes.npy`, `{prefix}_tris.npy`, `{prefix}_tri_tags.npy`,
/// field arrays and `{prefix}_mesh.json`; refuses inconsistent meshes like [`save_tet_mesh`].
pub fn save_tri_mesh(dir: &Path, prefix: &str, mesh: &TriMesh) -> Result<(), MeshError> {
    let file = |s: &str| dir.join(format!("{prefix}_{s}.npy"));
    check_indices(&file("tris"), &mesh.tris, mesh.nodes.len())?;
    check_len(&file("tri_tags"), mesh.tri_tags.len(), mesh.tris.len())?;
    let common = Common {
        nodes: &mesh.nodes,
        tags: &mesh.tags,
        node_sets: &mesh.node_sets,
        node_fields: &mesh.node_fields,
        cell_fields: &mesh.cell_fields,
    };
    let counts = [("tris", mesh.tris.len())];
    let meta = save_common(dir, prefix, "tri", &common, mesh.tris.len(), &counts)?;
    write_rows(&file("tris"), &mesh.tris)?;
    write(
        &file("tri_tags"),
        &[mesh.tri_tags.len() as u64],
        mesh.tri_tags.iter().copied(),
    )?;
    write_meta(dir, prefix, &meta)
}

/// Loads a triangle mesh saved by [`save_tri_mesh`]; the result equals what was saved.
pub fn load_tri_mesh(dir: &Path, prefix: &str) -> Result<TriMesh, MeshError> {
    let file = |s: &str| dir.join(format!("{prefix}_{s}.npy"));
    let (meta, meta_path) = read_meta(dir, prefix, "tri")?;
    let nodes = read_rows::<f64, 3>(&file("nodes"))?;
    check_len(
        &file("nodes"),
        nodes.len(),
        count(&meta, &meta_path, "nodes")?,
    )?;
    let tris = read_rows::<u32, 3>(&file("tris"))?;
    check_len(&file("tris"), tris.len(), count(&meta, &meta_path, "tris")?)?;
    check_indices(&file("tris"), &tris, nodes.len())?;
    let (tri_tags, _) = read::<u16>(&file("tri_tags"), None)?;
    check_len(&file("tri_tags"), tri_tags.len(), tris.len())?;
    let (node_sets, node_fields, cell_fields) =
        load_common(dir, prefix, &meta, &meta_path, nodes.len(), tris.len())?;
    Ok(TriMesh {
        nodes,
        tris,
        tri_tags,
        tags: meta.tags,
        node_sets,
        node_fields,
        cell_fields,
    })
}

/// Checks and writes the nodes and fields; returns the metadata to write last.
fn save_common(
    dir: &Path,
    prefix: &str,
    kind: &str,
    c: &Common,
    cells: usize,
    counts: &[(&str, usize)],
) -> Result<Meta, MeshError> {
    let meta_path = dir.join(format!("{prefix}_mesh.json"));
    check_node_sets(&meta_path, c.node_sets, c.nodes.len())?;
    let fields = [
        ("node", c.node_fields, c.nodes.len()),
        ("cell", c.cell_fields, cells),
    ];
    for (kind, list, n) in fields {
        for (i, f) in list.iter().enumerate() {
            let path = field_path(dir, prefix, kind, &f.name);
            check_field_name(&path, &f.name)?;
            if list[..i].iter().any(|g| g.name == f.name) {
                return Err(MeshError::format(&path, "duplicate field name"));
            }
            if f.components == 0 || f.values.len() != n * f.components {
                let message = format!(
                    "{} values, expected {n} × {} components",
                    f.values.len(),
                    f.components
                );
                return Err(MeshError::format(&path, message));
            }
        }
    }
    write_rows(&dir.join(format!("{prefix}_nodes.npy")), c.nodes)?;
    for (kind, list, n) in fields {
        for f in list {
            let path = field_path(dir, prefix, kind, &f.name);
            let shape: Vec<u64> = match f.components {
                1 => vec![n as u64],
                k => vec![n as u64, k as u64],
            };
            write(&path, &shape, f.values.iter().copied())?;
        }
    }
    let field_meta = |list: &[Field]| -> Vec<FieldMeta> {
        list.iter()
            .map(|f| FieldMeta {
                components: f.components,
                name: f.name.clone(),
            })
            .collect()
    };
    let mut count_map: BTreeMap<String, usize> =
        counts.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    count_map.insert("nodes".into(), c.nodes.len());
    Ok(Meta {
        cell_fields: field_meta(c.cell_fields),
        counts: count_map,
        format_version: FORMAT_VERSION,
        kind: kind.to_string(),
        node_fields: field_meta(c.node_fields),
        node_sets: c.node_sets.clone(),
        tags: c.tags.clone(),
    })
}

type Loaded = (BTreeMap<String, Vec<u32>>, Vec<Field>, Vec<Field>);

/// Checks the node sets and reads the fields listed in `meta`.
fn load_common(
    dir: &Path,
    prefix: &str,
    meta: &Meta,
    meta_path: &Path,
    nodes: usize,
    cells: usize,
) -> Result<Loaded, MeshError> {
    check_node_sets(meta_path, &meta.node_sets, nodes)?;
    let load = |kind: &str, list: &[FieldMeta], n: usize| -> Result<Vec<Field>, MeshError> {
        let mut out = Vec::with_capacity(list.len());
        for fm in list {
            let path = field_path(dir, prefix, kind, &fm.name);
            check_field_name(&path, &fm.name)?;
            if fm.components == 0 {
                return Err(MeshError::format(meta_path, "field with 0 components"));
            }
            let columns = (fm.components > 1).then_some(fm.components);
            let (values, rows) = read::<f64>(&path, columns)?;
            check_len(&path, rows, n)?;
            out.push(Field {
                name: fm.name.clone(),
                components: fm.components,
                values,
            });
        }
        Ok(out)
    };
    Ok((
        meta.node_sets.clone(),
        load("node", &meta.node_fields, nodes)?,
        load("cell", &meta.cell_fields, cells)?,
    ))
}

fn field_path(dir: &Path, prefix: &str, kind: &str, name: &str) -> PathBuf {
    dir.join(format!("{prefix}_{kind}_field_{name}.npy"))
}

fn count(meta: &Meta, meta_path: &Path, key: &str) -> Result<usize, MeshError> {
    meta.counts
        .get(key)
        .copied()
        .ok_or_else(|| MeshError::format(meta_path, format!("counts has no {key:?}")))
}

fn write_meta(dir: &Path, prefix: &str, meta: &Meta) -> Result<(), MeshError> {
    let path = dir.join(format!("{prefix}_mesh.json"));
    let mut text =
        serde_json::to_string_pretty(meta).map_err(|e| MeshError::format(&path, e.to_string()))?;
    text.push('\n');
    std::fs::write(&path, text).map_err(|e| MeshError::io(&path, e))
}

fn read_meta(dir: &Path, prefix: &str, kind: &str) -> Result<(Meta, PathBuf), MeshError> {
    let path = dir.join(format!("{prefix}_mesh.json"));
    let text = std::fs::read_to_string(&path).map_err(|e| MeshError::io(&path, e))?;
    let meta: Meta =
        serde_json::from_str(&text).map_err(|e| MeshError::format(&path, e.to_string()))?;
    if meta.format_version != FORMAT_VERSION {
        let message = format!(
            "format_version {}, expected {FORMAT_VERSION}",
            meta.format_version
        );
        return Err(MeshError::format(&path, message));
    }
    if meta.kind != kind {
        let message = format!("a {:?} mesh, expected {kind:?}", meta.kind);
        return Err(MeshError::format(&path, message));
    }
    Ok((meta, path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::unit_cube;

    #[test]
    fn json_keys_are_sorted_and_versioned() {
        let dir = tempfile::tempdir().unwrap();
        save_tet_mesh(dir.path(), "m", &unit_cube()).unwrap();
        let text = std::fs::read_to_string(dir.path().join("m_mesh.json")).unwrap();
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(value["format_version"], 1);
        assert_eq!(value["counts"]["tets"], 6);
        let keys: Vec<usize> = [
            "cell_fields",
            "counts",
            "format_version",
            "kind",
            "node_fields",
        ]
        .iter()
        .map(|k| text.find(&format!("\"{k}\"")).unwrap())
        .collect();
        assert!(keys.windows(2).all(|w| w[0] < w[1]), "{text}");
    }

    #[test]
    fn bad_field_names_and_lengths_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let mut mesh = unit_cube();
        mesh.node_fields.push(Field::scalar("../x", vec![0.0; 8]));
        let err = save_tet_mesh(dir.path(), "m", &mesh)
            .unwrap_err()
            .to_string();
        assert!(err.contains("field name"), "{err}");
        mesh.node_fields.pop();
        mesh.cell_fields.push(Field::scalar("short", vec![0.0; 5]));
        let err = save_tet_mesh(dir.path(), "m", &mesh)
            .unwrap_err()
            .to_string();
        assert!(err.contains("m_cell_field_short.npy"), "{err}");
    }

    #[test]
    fn wrong_kind_and_count_mismatch_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        save_tet_mesh(dir.path(), "m", &unit_cube()).unwrap();
        let err = load_tri_mesh(dir.path(), "m").unwrap_err().to_string();
        assert!(
            err.contains("m_mesh.json") && err.contains("\"tet\""),
            "{err}"
        );
        write_rows(&dir.path().join("m_tets.npy"), &[[0u32, 1, 2, 3]]).unwrap();
        let err = load_tet_mesh(dir.path(), "m").unwrap_err().to_string();
        assert!(
            err.contains("m_tets.npy") && err.contains("expected 6"),
            "{err}"
        );
    }
}
