//! VTK XML `UnstructuredGrid` (`.vtu`) and ParaView collection (`.pvd`) writers, for looking at
//! meshes and results in ParaView. Coordinates are written as they are stored, in mm.
//!
//! The format follows the VTK file-format specification ("VTK XML Formats", VTK User's Guide,
//! Kitware): every `DataArray` is written inline with `format="binary"`, i.e. the base64 encoding
//! of `[u64 byte count][raw little-endian values]` (`header_type="UInt64"`, no compressor).
//! Points are `Float64`, `connectivity` and `offsets` are `Int64`, cell `types` are `UInt8`
//! (10 = `VTK_TETRA`, 5 = `VTK_TRIANGLE`), fields are `Float64`, tags `Int32`.
//!
//! The writer is written by hand rather than with `vtkio`'s writer: it is a few dozen lines, keeps
//! this crate's runtime dependencies small, and gives byte-for-byte deterministic output (no
//! timestamps, no range attributes whose formatting might change between versions). `vtkio` is
//! used only in the tests, as an independent reader that checks what is written here.

use std::fmt::Write as _;
use std::path::Path;

use crate::vtk_xml::{push_data_array, xml_escape};
use crate::{Field, MeshError, Point, TetMesh, TriMesh};

/// VTK cell type of a linear tetrahedron.
const VTK_TETRA: u8 = 10;
/// VTK cell type of a linear triangle.
const VTK_TRIANGLE: u8 = 5;

/// Writes a tetrahedral mesh as a `.vtu`: cells are the tets (VTK type 10), `node_fields` become
/// `PointData` and `cell_fields` become `CellData` (`Float64`, `NumberOfComponents` from the
/// field). Errors if a field has the wrong number of values or the file cannot be written.
pub fn write_tet_vtu(path: &Path, mesh: &TetMesh) -> Result<(), MeshError> {
    let piece = Piece {
        nodes: &mesh.nodes,
        cells: mesh.tets.iter().map(|t| t.as_slice()).collect(),
        cell_type: VTK_TETRA,
        tags: None,
        node_fields: &mesh.node_fields,
        cell_fields: &mesh.cell_fields,
    };
    write_piece(path, &piece)
}

/// Writes a triangle mesh as a `.vtu`: cells are the triangles (VTK type 5), `tri_tags` become
/// the `CellData` array `tag` (`Int32`) followed by `cell_fields`; `node_fields` are `PointData`.
pub fn write_tri_vtu(path: &Path, mesh: &TriMesh) -> Result<(), MeshError> {
    let piece = Piece {
        nodes: &mesh.nodes,
        cells: mesh.tris.iter().map(|t| t.as_slice()).collect(),
        cell_type: VTK_TRIANGLE,
        tags: Some(&mesh.tri_tags),
        node_fields: &mesh.node_fields,
        cell_fields: &mesh.cell_fields,
    };
    write_piece(path, &piece)
}

/// Writes the tagged boundary faces of a tetrahedral mesh as a triangle `.vtu` over all of the
/// mesh's nodes: `face_tags` become the `CellData` array `tag` (`Int32`) and `node_fields` are
/// `PointData` (tet `cell_fields` do not apply to faces and are left out).
pub fn write_faces_vtu(path: &Path, mesh: &TetMesh) -> Result<(), MeshError> {
    let piece = Piece {
        nodes: &mesh.nodes,
        cells: mesh.faces.iter().map(|f| f.as_slice()).collect(),
        cell_type: VTK_TRIANGLE,
        tags: Some(&mesh.face_tags),
        node_fields: &mesh.node_fields,
        cell_fields: &[],
    };
    write_piece(path, &piece)
}

/// Writes a ParaView collection (`.pvd`) listing `(time, file)` pairs, `file` relative to the
/// `.pvd`'s folder, in the order given. Times are written in Rust's shortest round-trip decimal
/// form; they must be finite.
pub fn write_pvd(path: &Path, entries: &[(f64, &str)]) -> Result<(), MeshError> {
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    s.push_str("  <Collection>\n");
    for (time, file) in entries {
        if !time.is_finite() {
            return Err(MeshError::format(
                path,
                format!("time {time} of {file:?} is not finite"),
            ));
        }
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{time}\" group=\"\" part=\"0\" file=\"{}\"/>",
            xml_escape(file)
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    std::fs::write(path, s).map_err(|e| MeshError::io(path, e))
}

/// One `Piece` of an unstructured grid with cells of a single type.
struct Piece<'a> {
    nodes: &'a [Point],
    cells: Vec<&'a [u32]>,
    cell_type: u8,
    tags: Option<&'a [u16]>,
    node_fields: &'a [Field],
    cell_fields: &'a [Field],
}

fn write_piece(path: &Path, piece: &Piece) -> Result<(), MeshError> {
    let n_points = piece.nodes.len();
    let n_cells = piece.cells.len();
    check_fields(path, "node", piece.node_fields, n_points)?;
    check_fields(path, "cell", piece.cell_fields, n_cells)?;
    if let Some(tags) = piece.tags
        && tags.len() != n_cells
    {
        return Err(MeshError::format(
            path,
            format!("{} tags for {n_cells} cells", tags.len()),
        ));
    }

    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n",
    );
    s.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{n_points}\" NumberOfCells=\"{n_cells}\">"
    );

    if !piece.node_fields.is_empty() {
        s.push_str("      <PointData>\n");
        for f in piece.node_fields {
            push_f64_array(&mut s, Some(&f.name), f.components, &f.values);
        }
        s.push_str("      </PointData>\n");
    }
    if piece.tags.is_some() || !piece.cell_fields.is_empty() {
        s.push_str("      <CellData>\n");
        if let Some(tags) = piece.tags {
            let bytes: Vec<u8> = tags
                .iter()
                .flat_map(|&t| i32::from(t).to_le_bytes())
                .collect();
            push_data_array(&mut s, "Int32", Some("tag"), 1, &bytes);
        }
        for f in piece.cell_fields {
            push_f64_array(&mut s, Some(&f.name), f.components, &f.values);
        }
        s.push_str("      </CellData>\n");
    }

    s.push_str("      <Points>\n");
    let coords: Vec<f64> = piece.nodes.iter().flatten().copied().collect();
    push_f64_array(&mut s, None, 3, &coords);
    s.push_str("      </Points>\n");

    s.push_str("      <Cells>\n");
    let connectivity: Vec<u8> = piece
        .cells
        .iter()
        .flat_map(|c| c.iter())
        .flat_map(|&i| i64::from(i).to_le_bytes())
        .collect();
    push_data_array(&mut s, "Int64", Some("connectivity"), 1, &connectivity);
    let mut end = 0i64;
    let offsets: Vec<u8> = piece
        .cells
        .iter()
        .flat_map(|c| {
            end += c.len() as i64;
            end.to_le_bytes()
        })
        .collect();
    push_data_array(&mut s, "Int64", Some("offsets"), 1, &offsets);
    let types = vec![piece.cell_type; n_cells];
    push_data_array(&mut s, "UInt8", Some("types"), 1, &types);
    s.push_str("      </Cells>\n");

    s.push_str("    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    std::fs::write(path, s).map_err(|e| MeshError::io(path, e))
}

/// Checks that every field has `components ≥ 1` and `count × components` values.
fn check_fields(path: &Path, kind: &str, fields: &[Field], count: usize) -> Result<(), MeshError> {
    for f in fields {
        if f.components == 0 || f.values.len() != count * f.components {
            return Err(MeshError::format(
                path,
                format!(
                    "{kind} field {:?} has {} values, expected {count} × {}",
                    f.name,
                    f.values.len(),
                    f.components
                ),
            ));
        }
    }
    Ok(())
}

fn push_f64_array(s: &mut String, name: Option<&str>, components: usize, values: &[f64]) {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    push_data_array(s, "Float64", name, components, &bytes);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_field_length_is_refused_with_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.vtu");
        let mesh = TriMesh {
            nodes: vec![[0.0; 3]; 3],
            tris: vec![[0, 1, 2]],
            tri_tags: vec![1],
            node_fields: vec![Field::scalar("p", vec![1.0])],
            ..Default::default()
        };
        let err = write_tri_vtu(&path, &mesh).unwrap_err();
        assert!(err.to_string().contains("bad.vtu"), "{err}");
        assert!(!path.exists());
    }

    #[test]
    fn output_is_deterministic() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = TriMesh {
            nodes: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            tris: vec![[0, 1, 2]],
            tri_tags: vec![7],
            ..Default::default()
        };
        let (a, b) = (dir.path().join("a.vtu"), dir.path().join("b.vtu"));
        write_tri_vtu(&a, &mesh).unwrap();
        write_tri_vtu(&b, &mesh).unwrap();
        assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
    }
}
