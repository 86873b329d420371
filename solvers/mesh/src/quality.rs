//! How good a mesh is: tetrahedron volumes and mean-ratio quality, and the enclosed volume, area
//! and closedness of triangle surfaces. Lengths in mm, areas in mm², volumes in mm³.

use rayon::prelude::*;

use crate::vec3::{cross, dot, norm, norm2, sub};
use crate::{Point, TetMesh, TriMesh};

/// Signed volume (mm³) of the tetrahedron `p`: `(p1 − p0) · ((p2 − p0) × (p3 − p0)) / 6`,
/// positive when the tet is positively oriented.
pub fn tet_signed_volume(p: [Point; 4]) -> f64 {
    let (a, b, c) = (sub(p[1], p[0]), sub(p[2], p[0]), sub(p[3], p[0]));
    dot(a, cross(b, c)) / 6.0
}

/// Mean-ratio quality of a tetrahedron (Liu & Joe 1994, "Relationship between tetrahedron shape
/// measures", BIT 34): `η = 12 (3|V|)^(2/3) / Σ_{6 edges} l²`, dimensionless. It is 1 for the
/// regular tetrahedron, tends to 0 as the tet degenerates, and carries the sign of the volume, so
/// an inverted tet has `η < 0`. A tet whose vertices coincide has `η = 0`.
pub fn tet_mean_ratio(p: [Point; 4]) -> f64 {
    let v = tet_signed_volume(p);
    let l2 = edge_lengths2(p).iter().sum::<f64>();
    if l2 == 0.0 {
        return 0.0;
    }
    v.signum() * 12.0 * (3.0 * v.abs()).powf(2.0 / 3.0) / l2
}

/// Squared lengths (mm²) of the 6 edges of a tet.
fn edge_lengths2(p: [Point; 4]) -> [f64; 6] {
    const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    EDGES.map(|(i, j)| norm2(sub(p[j], p[i])))
}

/// Summary of a tet mesh's quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualityStats {
    /// Smallest mean ratio (negative if any tet is inverted).
    pub min: f64,
    /// Mean of the mean ratios.
    pub mean: f64,
    /// Longest edge, mm.
    pub max_edge_mm: f64,
    /// Shortest edge, mm.
    pub min_edge_mm: f64,
    /// Tets with negative signed volume.
    pub inverted: usize,
    /// Sum of the signed tet volumes, mm³.
    pub volume_mm3: f64,
    /// Number of tets.
    pub count: usize,
}

/// Quality statistics of all tets of `mesh` ([`tet_mean_ratio`], edge lengths, inverted count,
/// total signed volume). Per-tet values are computed in parallel into a vector, then reduced
/// sequentially in tet order, so the result is bit-identical at any thread count. An empty mesh
/// gives all zeros. Panics if a tet refers to a node that does not exist.
pub fn tet_quality(mesh: &TetMesh) -> QualityStats {
    let per_tet: Vec<(f64, f64, f64, f64)> = mesh
        .tets
        .par_iter()
        .map(|t| {
            let p = t.map(|i| mesh.nodes[i as usize]);
            let l2 = edge_lengths2(p);
            let lo = l2.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = l2.iter().copied().fold(0.0, f64::max);
            (
                tet_mean_ratio(p),
                tet_signed_volume(p),
                lo.sqrt(),
                hi.sqrt(),
            )
        })
        .collect();
    if per_tet.is_empty() {
        return QualityStats {
            min: 0.0,
            mean: 0.0,
            max_edge_mm: 0.0,
            min_edge_mm: 0.0,
            inverted: 0,
            volume_mm3: 0.0,
            count: 0,
        };
    }
    let mut s = QualityStats {
        min: f64::INFINITY,
        mean: 0.0,
        max_edge_mm: 0.0,
        min_edge_mm: f64::INFINITY,
        inverted: 0,
        volume_mm3: 0.0,
        count: per_tet.len(),
    };
    for &(eta, vol, lo, hi) in &per_tet {
        s.min = s.min.min(eta);
        s.mean += eta;
        s.min_edge_mm = s.min_edge_mm.min(lo);
        s.max_edge_mm = s.max_edge_mm.max(hi);
        s.inverted += usize::from(vol < 0.0);
        s.volume_mm3 += vol;
    }
    s.mean /= s.count as f64;
    s
}

/// The triangles of `mesh` whose tag is in `tags` (all of them for `None`; a triangle without a
/// tag entry is left out by a filter), as corner points.
fn selected<'a>(mesh: &'a TriMesh, tags: Option<&'a [u16]>) -> impl Iterator<Item = [Point; 3]> {
    mesh.tris.iter().enumerate().filter_map(move |(i, t)| {
        let keep = match tags {
            None => true,
            Some(tags) => mesh.tri_tags.get(i).is_some_and(|g| tags.contains(g)),
        };
        keep.then(|| t.map(|v| mesh.nodes[v as usize]))
    })
}

/// Volume (mm³) enclosed by the selected triangles, by the divergence theorem:
/// `V = Σ p0 · (p1 × p2) / 6` over triangles oriented with outward normals. Exact (up to
/// rounding) for a closed polyhedral surface, independent of the origin; negative if the
/// triangles face inward. Meaningful only if the selection is closed (see [`boundary_check`]).
pub fn closed_surface_volume(mesh: &TriMesh, tags: Option<&[u16]>) -> f64 {
    selected(mesh, tags)
        .map(|p| dot(p[0], cross(p[1], p[2])))
        .sum::<f64>()
        / 6.0
}

/// Area (mm²) of the selected triangles: `Σ |(p1 − p0) × (p2 − p0)| / 2`.
pub fn surface_area(mesh: &TriMesh, tags: Option<&[u16]>) -> f64 {
    selected(mesh, tags)
        .map(|p| norm(cross(sub(p[1], p[0]), sub(p[2], p[0]))))
        .sum::<f64>()
        / 2.0
}

/// `(edges used by exactly one triangle, edges used by more than two)`: `(0, 0)` means the
/// surface is closed and edge-manifold. Edges are unordered node pairs; orientation is not
/// checked.
pub fn boundary_check(mesh: &TriMesh) -> (usize, usize) {
    let mut edges: Vec<(u32, u32)> = mesh
        .tris
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    let (mut open, mut non_manifold) = (0, 0);
    for run in edges.chunk_by(|a, b| a == b) {
        match run.len() {
            1 => open += 1,
            2 => {}
            _ => non_manifold += 1,
        }
    }
    (open, non_manifold)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{cube_grid, cube_surface, unit_cube};

    fn regular() -> [Point; 4] {
        let s = 1.0 / 2f64.sqrt();
        [
            [1.0, 0.0, -s],
            [-1.0, 0.0, -s],
            [0.0, 1.0, s],
            [0.0, -1.0, s],
        ]
    }

    #[test]
    fn regular_tet_has_mean_ratio_one() {
        let mut p = regular();
        if tet_signed_volume(p) < 0.0 {
            p.swap(0, 1);
        }
        assert!((tet_mean_ratio(p) - 1.0).abs() < 1e-12);
        // Invariant under scaling and translation.
        let q = p.map(|v| v.map(|c| 3.7 * c + 100.0));
        assert!((tet_mean_ratio(q) - 1.0).abs() < 1e-12);
        p.swap(0, 1);
        assert!(
            (tet_mean_ratio(p) + 1.0).abs() < 1e-12,
            "inverted is negative"
        );
    }

    #[test]
    fn flattened_tet_has_small_mean_ratio() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.3, 0.3, 1e-6],
        ];
        let eta = tet_mean_ratio(p);
        assert!(eta > 0.0 && eta < 1e-3, "{eta}");
        assert_eq!(tet_mean_ratio([[1.0; 3]; 4]), 0.0);
    }

    #[test]
    fn unit_cube_split_volumes_are_exact() {
        let mesh = unit_cube();
        for t in &mesh.tets {
            let v = tet_signed_volume(t.map(|i| mesh.nodes[i as usize]));
            assert!((v - 1.0 / 6.0).abs() < 1e-15, "{v}");
        }
        let q = tet_quality(&mesh);
        assert_eq!((q.count, q.inverted), (6, 0));
        assert!((q.volume_mm3 - 1.0).abs() < 1e-15);
        assert!((q.min_edge_mm - 1.0).abs() < 1e-15);
        assert!((q.max_edge_mm - 3f64.sqrt()).abs() < 1e-15);
        // Each Kuhn tet has edges 1, 1, 1, √2, √2, √3: η = 12 (1/2)^(2/3) / 10.
        let eta = 1.2 * 0.5f64.powf(2.0 / 3.0);
        assert!(
            (q.min - eta).abs() < 1e-15 && (q.mean - eta).abs() < 1e-15,
            "{q:?}"
        );
    }

    #[test]
    fn quality_is_identical_at_any_thread_count() {
        let mesh = cube_grid(12, 0.5, 0.3);
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| tet_quality(&mesh))
        };
        let one = run(1);
        assert_eq!(one.count, 6 * 12 * 12 * 12);
        let two = run(2);
        assert_eq!(format!("{one:?}"), format!("{two:?}"));
        assert_eq!(one.mean.to_bits(), two.mean.to_bits());
        assert_eq!(one.volume_mm3.to_bits(), two.volume_mm3.to_bits());
        assert!((one.volume_mm3 - 216.0).abs() < 1e-9);
    }

    #[test]
    fn cube_surface_volume_area_and_closedness() {
        let s = cube_surface();
        assert!((closed_surface_volume(&s, None) - 1.0).abs() < 1e-15);
        assert!((surface_area(&s, None) - 6.0).abs() < 1e-14);
        assert!((surface_area(&s, Some(&[1, 2])) - 2.0).abs() < 1e-14);
        assert_eq!(boundary_check(&s), (0, 0));
        let mut open = s.clone();
        open.tris.pop();
        assert_eq!(boundary_check(&open), (3, 0));
        let mut doubled = s.clone();
        doubled.tris.push(s.tris[0]);
        assert_eq!(boundary_check(&doubled), (0, 3));
        // Shifting the surface does not change its enclosed volume.
        let mut moved = s;
        moved.nodes.iter_mut().for_each(|p| p[0] += 50.0);
        assert!((closed_surface_volume(&moved, None) - 1.0).abs() < 1e-12);
    }
}
