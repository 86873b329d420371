//! Mesh files checked from outside: VTU read back by `vtkio` (an independent reader), PVD
//! structure, and `.npy` round trips and refusals.

use std::collections::BTreeMap;
use std::path::Path;

use mefi_mesh::{
    Field, MeshError, TetMesh, TriMesh, load_tet_mesh, load_tri_mesh, save_tet_mesh, save_tri_mesh,
    tet_signed_volume, write_faces_vtu, write_pvd, write_tet_vtu, write_tri_vtu,
};
use vtkio::model::{Attribute, CellType, DataSet, Piece, UnstructuredGridPiece, VertexNumbers};

/// The unit cube (mm) split into 6 tets around its diagonal, with its 12 boundary faces
/// tagged by side, a scalar and a vector node field, a cell field and node sets.
fn unit_cube() -> TetMesh {
    let nodes: Vec<[f64; 3]> = (0..8)
        .map(|v| [(v & 1) as f64, ((v >> 1) & 1) as f64, ((v >> 2) & 1) as f64])
        .collect();
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let tets: Vec<[u32; 4]> = perms
        .iter()
        .map(|perm| {
            let (mut v, mut tet) = (0u32, [0u32; 4]);
            for (s, axis) in perm.iter().enumerate() {
                v |= 1 << axis;
                tet[s + 1] = v;
            }
            if tet_signed_volume(tet.map(|i| nodes[i as usize])) < 0.0 {
                tet.swap(2, 3);
            }
            tet
        })
        .collect();
    // Each side: two triangles, outward.
    let sides: [[u32; 4]; 6] = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let faces: Vec<[u32; 3]> = sides
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    let face_tags = (1..=6).flat_map(|t| [t, t]).collect();
    TetMesh {
        node_fields: vec![
            Field::scalar(
                "pressure",
                nodes.iter().map(|p| p[0] + 2.0 * p[1] - 0.1).collect(),
            ),
            Field::vector(
                "displacement",
                nodes.iter().map(|p| [p[2], -p[0], 1e-3 * p[1]]).collect(),
            ),
        ],
        cell_fields: vec![Field::scalar(
            "fibre_angle",
            (0..6).map(|i| 10.0 * i as f64 - 0.25).collect(),
        )],
        nodes,
        tets,
        faces,
        face_tags,
        tags: (1..=6).map(|t| (t, format!("side_{t}"))).collect(),
        node_sets: BTreeMap::from([
            ("apex".to_string(), vec![7]),
            ("base".into(), vec![0, 1, 2, 3]),
        ]),
    }
}

fn surface(mesh: &TetMesh) -> TriMesh {
    TriMesh {
        nodes: mesh.nodes.clone(),
        tris: mesh.faces.clone(),
        tri_tags: mesh.face_tags.clone(),
        tags: mesh.tags.clone(),
        node_sets: mesh.node_sets.clone(),
        node_fields: mesh.node_fields.clone(),
        cell_fields: vec![Field::vector("normal", vec![[0.0, 0.5, -1.0]; 12])],
    }
}

fn read_piece(path: &Path) -> UnstructuredGridPiece {
    let vtk = vtkio::Vtk::import(path).expect("vtkio reads the file");
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("not an unstructured grid")
    };
    assert_eq!(pieces.len(), 1);
    let Piece::Inline(piece) = pieces.into_iter().next().unwrap() else {
        panic!("piece not inline")
    };
    *piece
}

/// Checks points, cells, types and that every expected array is present with these values.
fn check_piece<const K: usize>(
    piece: &UnstructuredGridPiece,
    nodes: &[[f64; 3]],
    cells: &[[u32; K]],
    cell_type: CellType,
    point_arrays: &[(&str, usize, Vec<f64>)],
    cell_arrays: &[(&str, usize, Vec<f64>)],
) {
    assert!(
        matches!(piece.points, vtkio::IOBuffer::F64(_)),
        "Float64 points"
    );
    let points: Vec<f64> = piece.points.cast_into().unwrap();
    assert_eq!(points, nodes.iter().flatten().copied().collect::<Vec<_>>());
    let VertexNumbers::XML {
        connectivity,
        offsets,
    } = &piece.cells.cell_verts
    else {
        panic!("XML cells")
    };
    let expected: Vec<u64> = cells.iter().flatten().map(|&i| i as u64).collect();
    assert_eq!(connectivity, &expected);
    let ends: Vec<u64> = (1..=cells.len() as u64).map(|c| c * K as u64).collect();
    assert_eq!(offsets, &ends);
    assert_eq!(piece.cells.types, vec![cell_type; cells.len()]);
    let check = |attrs: &[Attribute], expected: &[(&str, usize, Vec<f64>)]| {
        assert_eq!(attrs.len(), expected.len());
        for (attr, (name, comps, values)) in attrs.iter().zip(expected) {
            let Attribute::DataArray(a) = attr else {
                panic!("data array")
            };
            assert_eq!((a.name.as_str(), a.num_comp()), (*name, *comps));
            assert_eq!(&a.data.cast_into::<f64>().unwrap(), values, "{name}");
        }
    };
    check(&piece.data.point, point_arrays);
    check(&piece.data.cell, cell_arrays);
}

fn fields(list: &[Field]) -> Vec<(&str, usize, Vec<f64>)> {
    list.iter()
        .map(|f| (f.name.as_str(), f.components, f.values.clone()))
        .collect()
}

#[test]
fn tet_vtu_reads_back_with_vtkio() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = unit_cube();
    let path = dir.path().join("cube.vtu");
    write_tet_vtu(&path, &mesh).unwrap();
    let piece = read_piece(&path);
    assert_eq!((piece.num_points(), piece.cells.num_cells()), (8, 6));
    let cells = fields(&mesh.cell_fields);
    check_piece(
        &piece,
        &mesh.nodes,
        &mesh.tets,
        CellType::Tetra,
        &fields(&mesh.node_fields),
        &cells,
    );
    let text = std::fs::read_to_string(&path).unwrap();
    for array in [
        "type=\"Int64\" Name=\"connectivity\" format=\"binary\"",
        "type=\"Int64\" Name=\"offsets\" format=\"binary\"",
        "type=\"UInt8\" Name=\"types\" format=\"binary\"",
        "byte_order=\"LittleEndian\" header_type=\"UInt64\"",
    ] {
        assert!(text.contains(array), "{array}");
    }
    // Same mesh, same bytes.
    let again = dir.path().join("again.vtu");
    write_tet_vtu(&again, &mesh).unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        std::fs::read(&again).unwrap()
    );
}

#[test]
fn tri_and_face_vtu_read_back_with_vtkio() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = unit_cube();
    let tri = surface(&mesh);
    let tags: Vec<f64> = tri.tri_tags.iter().map(|&t| t as f64).collect();

    let path = dir.path().join("surface.vtu");
    write_tri_vtu(&path, &tri).unwrap();
    let piece = read_piece(&path);
    let mut cells = vec![("tag", 1, tags.clone())];
    cells.extend(fields(&tri.cell_fields));
    check_piece(
        &piece,
        &tri.nodes,
        &tri.tris,
        CellType::Triangle,
        &fields(&tri.node_fields),
        &cells,
    );
    let Attribute::DataArray(tag) = &piece.data.cell[0] else {
        panic!()
    };
    assert!(
        matches!(tag.data, vtkio::IOBuffer::I32(_)),
        "tags are Int32"
    );

    let path = dir.path().join("faces.vtu");
    write_faces_vtu(&path, &mesh).unwrap();
    let piece = read_piece(&path);
    let cells = vec![("tag", 1, tags)];
    check_piece(
        &piece,
        &mesh.nodes,
        &mesh.faces,
        CellType::Triangle,
        &fields(&mesh.node_fields),
        &cells,
    );
}

/// A minimal well-formedness check: balanced, properly nested tags.
fn balanced_tags(xml: &str) -> Vec<String> {
    let mut stack: Vec<String> = Vec::new();
    let mut names = Vec::new();
    for chunk in xml.split('<').skip(1) {
        let tag = chunk.split('>').next().unwrap();
        if tag.starts_with('?') {
            continue;
        }
        let name: String = tag
            .trim_start_matches('/')
            .chars()
            .take_while(|c| c.is_alphanumeric())
            .collect();
        if tag.starts_with('/') {
            assert_eq!(stack.pop().as_deref(), Some(name.as_str()), "nesting");
        } else if !tag.ends_with('/') {
            stack.push(name.clone());
        }
        names.push(name);
    }
    assert!(stack.is_empty(), "unclosed {stack:?}");
    names
}

#[test]
fn pvd_lists_the_datasets_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("series.pvd");
    write_pvd(
        &path,
        &[(0.0, "t0.vtu"), (0.125, "out/t1.vtu"), (1e-3, "a&b.vtu")],
    )
    .unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\""));
    let a = text
        .find("timestep=\"0\" group=\"\" part=\"0\" file=\"t0.vtu\"")
        .unwrap();
    let b = text
        .find("timestep=\"0.125\" group=\"\" part=\"0\" file=\"out/t1.vtu\"")
        .unwrap();
    let c = text
        .find("timestep=\"0.001\" group=\"\" part=\"0\" file=\"a&amp;b.vtu\"")
        .unwrap();
    assert!(a < b && b < c);
    let names = balanced_tags(&text);
    assert_eq!(names.iter().filter(|n| *n == "DataSet").count(), 3);
    assert!(write_pvd(&path, &[(f64::NAN, "x.vtu")]).is_err());
    // The .vtu files are well-formed by the same check.
    write_tet_vtu(&dir.path().join("t0.vtu"), &unit_cube()).unwrap();
    balanced_tags(&std::fs::read_to_string(dir.path().join("t0.vtu")).unwrap());
}

#[test]
fn npy_round_trips_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let mut mesh = unit_cube();
    // Values that text formats would round.
    mesh.nodes[3][0] = 1.0 + f64::EPSILON;
    mesh.node_fields[0].values[2] = std::f64::consts::PI * 1e-300;
    save_tet_mesh(dir.path(), "lv", &mesh).unwrap();
    assert_eq!(load_tet_mesh(dir.path(), "lv").unwrap(), mesh);
    for name in [
        "lv_nodes",
        "lv_tets",
        "lv_faces",
        "lv_face_tags",
        "lv_node_field_pressure",
        "lv_node_field_displacement",
        "lv_cell_field_fibre_angle",
    ] {
        assert!(dir.path().join(format!("{name}.npy")).is_file(), "{name}");
    }
    let tri = surface(&mesh);
    save_tri_mesh(dir.path(), "cavity", &tri).unwrap();
    assert_eq!(load_tri_mesh(dir.path(), "cavity").unwrap(), tri);
    let empty = TetMesh::default();
    save_tet_mesh(dir.path(), "empty", &empty).unwrap();
    assert_eq!(load_tet_mesh(dir.path(), "empty").unwrap(), empty);
}

#[test]
fn corrupt_index_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    save_tet_mesh(dir.path(), "lv", &unit_cube()).unwrap();
    let tets = dir.path().join("lv_tets.npy");
    let mut bytes = std::fs::read(&tets).unwrap();
    let n = bytes.len();
    bytes[n - 4..].copy_from_slice(&99u32.to_le_bytes());
    std::fs::write(&tets, bytes).unwrap();
    let err = load_tet_mesh(dir.path(), "lv").unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, MeshError::Format { .. }), "{text}");
    assert!(
        text.contains("lv_tets.npy") && text.contains("99") && text.contains("row 5"),
        "{text}"
    );

    // A missing file is an I/O error naming it.
    std::fs::remove_file(dir.path().join("lv_faces.npy")).unwrap();
    save_tri_mesh(dir.path(), "s", &surface(&unit_cube())).unwrap();
    std::fs::remove_file(dir.path().join("s_tri_tags.npy")).unwrap();
    let err = load_tri_mesh(dir.path(), "s").unwrap_err();
    assert!(matches!(err, MeshError::Io { .. }) && err.to_string().contains("s_tri_tags.npy"));
}
