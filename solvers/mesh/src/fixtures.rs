//! Small meshes for the unit tests: the unit cube (1 mm) split into 6 tetrahedra, its boundary
//! surface and jittered structured tet grids (spheres: [`TriMesh::icosphere`]).

use std::collections::BTreeMap;

use crate::quality::tet_signed_volume;
use crate::{Field, Point, TetMesh, TriMesh};

/// The outward faces of a positively oriented tet `[0, 1, 2, 3]`.
const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// A structured grid of `n³` cubes of side `h` mm, each split into 6 tets around its main
/// diagonal (Kuhn/Freudenthal split), with interior nodes moved by up to `jitter × h`.
pub(crate) fn cube_grid(n: usize, h: f64, jitter: f64) -> TetMesh {
    let id = |i: usize, j: usize, k: usize| (i + (n + 1) * (j + (n + 1) * k)) as u32;
    let mut nodes = Vec::new();
    let mut state = 12345u64;
    for k in 0..=n {
        for j in 0..=n {
            for i in 0..=n {
                let interior = [i, j, k].iter().all(|&c| c > 0 && c < n);
                let mut p = [i as f64 * h, j as f64 * h, k as f64 * h];
                if interior {
                    for c in &mut p {
                        *c += jitter * h * (lcg(&mut state) - 0.5);
                    }
                }
                nodes.push(p);
            }
        }
    }
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut tets = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                for perm in perms {
                    let mut c = [i, j, k];
                    let mut tet = [id(i, j, k), 0, 0, 0];
                    for (step, axis) in perm.iter().enumerate() {
                        c[*axis] += 1;
                        tet[step + 1] = id(c[0], c[1], c[2]);
                    }
                    let p = tet.map(|v| nodes[v as usize]);
                    if tet_signed_volume(p) < 0.0 {
                        tet.swap(2, 3);
                    }
                    tets.push(tet);
                }
            }
        }
    }
    let (faces, face_tags) = boundary_faces(&nodes, &tets, n as f64 * h);
    TetMesh {
        nodes,
        tets,
        faces,
        face_tags,
        tags: (1..=6).map(|t| (t, format!("side{t}"))).collect(),
        ..Default::default()
    }
}

/// The unit cube as 6 tets, with a scalar and a vector node field, a cell field and a node set.
pub(crate) fn unit_cube() -> TetMesh {
    let mut mesh = cube_grid(1, 1.0, 0.0);
    let n = mesh.nodes.len();
    mesh.node_fields = vec![
        Field::scalar(
            "x_plus_2y",
            mesh.nodes.iter().map(|p| p[0] + 2.0 * p[1]).collect(),
        ),
        Field::vector("position", mesh.nodes.clone()),
    ];
    mesh.cell_fields = vec![Field::scalar(
        "id",
        (0..6).map(|i| i as f64 + 0.5).collect(),
    )];
    mesh.node_sets = BTreeMap::from([
        ("origin".to_string(), vec![0]),
        ("all".into(), (0..n as u32).collect()),
    ]);
    mesh
}

/// The boundary surface of the unit cube (12 outward triangles, tagged by side).
pub(crate) fn cube_surface() -> TriMesh {
    let mesh = cube_grid(1, 1.0, 0.0);
    TriMesh {
        nodes: mesh.nodes,
        tris: mesh.faces,
        tri_tags: mesh.face_tags,
        tags: mesh.tags,
        ..Default::default()
    }
}

/// Faces used by one tet only, oriented outward, tagged 1..6 for the sides x=0, x=L, y=0, …
fn boundary_faces(nodes: &[Point], tets: &[[u32; 4]], side: f64) -> (Vec<[u32; 3]>, Vec<u16>) {
    let mut count: BTreeMap<[u32; 3], ([u32; 3], usize)> = BTreeMap::new();
    for t in tets {
        for f in TET_FACES {
            let face = f.map(|i| t[i]);
            let mut key = face;
            key.sort_unstable();
            count.entry(key).or_insert((face, 0)).1 += 1;
        }
    }
    let mut faces = Vec::new();
    let mut tags = Vec::new();
    for (face, c) in count.into_values() {
        if c == 1 {
            let p = face.map(|i| nodes[i as usize]);
            let axis = (0..3).find(|&a| p.iter().all(|q| (q[a] - p[0][a]).abs() < 1e-12));
            let axis = axis.expect("boundary face on a cube side");
            let high = (p[0][axis] - side).abs() < 1e-12;
            tags.push(2 * axis as u16 + 1 + u16::from(high));
            faces.push(face);
        }
    }
    (faces, tags)
}

/// A deterministic pseudo-random number in [0, 1) (Knuth's MMIX linear congruential generator).
fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}
