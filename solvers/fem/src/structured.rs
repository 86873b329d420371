//! Structured tetrahedral meshes for tests, benchmarks and verification: a box and a thick
//! cylinder (annular shell), each built from hexahedra split into six Kuhn (Freudenthal)
//! tetrahedra. The split is translation-invariant in index space, so it is conforming between
//! neighbouring hexes (and across the periodic seam of the cylinder). Tets are positively
//! oriented, boundary faces point outwards and are tagged, and each tag's nodes form a node set.

use std::collections::BTreeMap;

use mefi_mesh::{TetMesh, tet_signed_volume};

/// The six Kuhn tets of the unit cube, as cube-corner bit masks (bit 0 = +x, 1 = +y, 2 = +z):
/// the monotone lattice paths from corner 0 to corner 7.
const KUHN: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 1, 5, 7],
    [0, 2, 3, 7],
    [0, 2, 6, 7],
    [0, 4, 5, 7],
    [0, 4, 6, 7],
];

/// Box tags: `1 x_min, 2 x_max, 3 y_min, 4 y_max, 5 z_min, 6 z_max`.
pub const BOX_TAGS: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];

/// Cylinder tags: `1 inner, 2 outer, 3 bottom, 4 top`.
pub const CYLINDER_TAGS: [&str; 4] = ["inner", "outer", "bottom", "top"];

/// The box `[0,L_x]×[0,L_y]×[0,L_z]` (mm) with `n[k]` hexes along axis `k`, `6 n_x n_y n_z`
/// tets and `Π (n_k+1)` nodes, tagged by [`BOX_TAGS`].
pub fn box_mesh(n: [usize; 3], lengths: [f64; 3]) -> TetMesh {
    let n = n.map(|k| k.max(1));
    let nodes = grid_nodes(n, |i, j, k| {
        [
            lengths[0] * i as f64 / n[0] as f64,
            lengths[1] * j as f64 / n[1] as f64,
            lengths[2] * k as f64 / n[2] as f64,
        ]
    });
    let id = |i: usize, j: usize, k: usize| (i + (n[0] + 1) * (j + (n[1] + 1) * k)) as u32;
    let tets = kuhn_tets(n, &nodes, id);
    let eps = 1e-9 * lengths.iter().cloned().fold(0.0, f64::max);
    let classify = |c: [f64; 3]| -> u16 {
        for axis in 0..3 {
            if c[axis] < eps {
                return 1 + 2 * axis as u16;
            }
            if c[axis] > lengths[axis] - eps {
                return 2 + 2 * axis as u16;
            }
        }
        0
    };
    finish(nodes, tets, &BOX_TAGS, classify)
}

/// The thick cylinder `r_i ≤ r ≤ r_o`, `0 ≤ z ≤ height` (mm), from `n_r × n_θ × n_z`
/// structured `(r, θ, z)` hexes (periodic in θ, `n_θ ≥ 3`), tagged by [`CYLINDER_TAGS`]. Nodes
/// lie exactly on the circles `r = r_i` and `r = r_o`; the meshed domain is their polygonal
/// approximation.
pub fn cylinder_shell(
    r_inner: f64,
    r_outer: f64,
    height: f64,
    n_r: usize,
    n_theta: usize,
    n_z: usize,
) -> TetMesh {
    let (n_r, n_t, n_z) = (n_r.max(1), n_theta.max(3), n_z.max(1));
    // Node (i, j, k) for i ∈ 0..=n_r, j ∈ 0..n_θ (periodic), k ∈ 0..=n_z.
    let mut nodes = Vec::with_capacity((n_r + 1) * n_t * (n_z + 1));
    for k in 0..=n_z {
        for j in 0..n_t {
            for i in 0..=n_r {
                let r = r_inner + (r_outer - r_inner) * i as f64 / n_r as f64;
                let t = std::f64::consts::TAU * j as f64 / n_t as f64;
                nodes.push([r * t.cos(), r * t.sin(), height * k as f64 / n_z as f64]);
            }
        }
    }
    let id = |i: usize, j: usize, k: usize| (i + (n_r + 1) * (j % n_t + n_t * k)) as u32;
    let tets = kuhn_tets([n_r, n_t, n_z], &nodes, id);
    let tol = 1e-9 * r_outer.max(height);
    let classify = |c: [f64; 3]| -> u16 {
        if c[2] < tol {
            return 3;
        }
        if c[2] > height - tol {
            return 4;
        }
        // Face centroids of the polygonal surfaces sit just inside the circles: r_i cos(π/n_θ)
        // on average, so split at the mid-radius.
        let r = (c[0] * c[0] + c[1] * c[1]).sqrt();
        if r < 0.5 * (r_inner + r_outer) { 1 } else { 2 }
    };
    finish(nodes, tets, &CYLINDER_TAGS, classify)
}

/// Moves every node not on the boundary by a deterministic pseudo-random offset of at most
/// `amplitude` (mm) per coordinate (a unit-free xorshift stream from `seed`). Keep `amplitude`
/// below ~0.15 of the smallest edge so no tet inverts.
pub fn jitter_interior(mesh: &mut TetMesh, amplitude: f64, seed: u64) {
    let mut on_boundary = vec![false; mesh.nodes.len()];
    for f in &mesh.faces {
        for &v in f {
            on_boundary[v as usize] = true;
        }
    }
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for (p, &b) in mesh.nodes.iter_mut().zip(&on_boundary) {
        let d = [next(), next(), next()];
        if !b {
            for i in 0..3 {
                p[i] += amplitude * d[i];
            }
        }
    }
}

fn grid_nodes(n: [usize; 3], at: impl Fn(usize, usize, usize) -> [f64; 3]) -> Vec<[f64; 3]> {
    let mut nodes = Vec::with_capacity((n[0] + 1) * (n[1] + 1) * (n[2] + 1));
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                nodes.push(at(i, j, k));
            }
        }
    }
    nodes
}

/// Six Kuhn tets per hex `(i, j, k)`, each flipped if needed to positive orientation.
fn kuhn_tets(
    n: [usize; 3],
    nodes: &[[f64; 3]],
    id: impl Fn(usize, usize, usize) -> u32,
) -> Vec<[u32; 4]> {
    let mut tets = Vec::with_capacity(6 * n[0] * n[1] * n[2]);
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let corner = |m: usize| id(i + (m & 1), j + ((m >> 1) & 1), k + ((m >> 2) & 1));
                for t in KUHN {
                    let mut tet = t.map(corner);
                    if tet_signed_volume(tet.map(|v| nodes[v as usize])) < 0.0 {
                        tet.swap(2, 3);
                    }
                    tets.push(tet);
                }
            }
        }
    }
    tets
}

/// Boundary faces (those of exactly one tet), oriented outwards, in tet order; tags by
/// `classify(face centroid)`; node sets per tag.
fn finish(
    nodes: Vec<[f64; 3]>,
    tets: Vec<[u32; 4]>,
    names: &[&str],
    classify: impl Fn([f64; 3]) -> u16,
) -> TetMesh {
    let mut faces = Vec::new();
    let mut face_tags = Vec::new();
    let mut node_sets: BTreeMap<String, Vec<u32>> = BTreeMap::new();
    for face in mefi_mesh::boundary_faces(&tets) {
        let c = face.map(|v| nodes[v as usize]);
        let centroid = [0, 1, 2].map(|i| (c[0][i] + c[1][i] + c[2][i]) / 3.0);
        let tag = classify(centroid);
        faces.push(face);
        face_tags.push(tag);
        if let Some(name) = (tag as usize).checked_sub(1).and_then(|i| names.get(i)) {
            node_sets.entry(name.to_string()).or_default().extend(face);
        }
    }
    for set in node_sets.values_mut() {
        set.sort_unstable();
        set.dedup();
    }
    let tags = names
        .iter()
        .enumerate()
        .map(|(i, n)| (i as u16 + 1, n.to_string()))
        .collect();
    TetMesh {
        nodes,
        tets,
        faces,
        face_tags,
        tags,
        node_sets,
        ..TetMesh::default()
    }
}
