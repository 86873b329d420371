//! The geodesic sphere: a closed triangle surface close to a sphere, for tests, verification
//! cases and immersed bodies.

use std::collections::BTreeMap;

use crate::{Point, TriMesh};

/// The regular icosahedron's 12 vertices, (0, ±1, ±g) and its cyclic permutations with g the
/// golden ratio (1 + √5)/2 (circumradius √(1 + g²)).
fn icosahedron_vertices() -> [Point; 12] {
    let g = (1.0 + 5f64.sqrt()) / 2.0;
    [
        [-1.0, g, 0.0],
        [1.0, g, 0.0],
        [-1.0, -g, 0.0],
        [1.0, -g, 0.0],
        [0.0, -1.0, g],
        [0.0, 1.0, g],
        [0.0, -1.0, -g],
        [0.0, 1.0, -g],
        [g, 0.0, -1.0],
        [g, 0.0, 1.0],
        [-g, 0.0, -1.0],
        [-g, 0.0, 1.0],
    ]
}

/// The icosahedron's 20 faces, counter-clockwise seen from outside.
const ICOSAHEDRON_FACES: [[usize; 3]; 20] = [
    [0, 11, 5],
    [0, 5, 1],
    [0, 1, 7],
    [0, 7, 10],
    [0, 10, 11],
    [1, 5, 9],
    [5, 11, 4],
    [11, 10, 2],
    [10, 7, 6],
    [7, 1, 8],
    [3, 9, 4],
    [3, 4, 2],
    [3, 2, 6],
    [3, 6, 8],
    [3, 8, 9],
    [4, 9, 5],
    [2, 4, 11],
    [6, 2, 10],
    [8, 6, 7],
    [9, 8, 1],
];

impl TriMesh {
    /// A geodesic sphere of radius `radius` about `centre` (mm): the regular icosahedron with
    /// each face cut into `frequency`² triangles (class I: the points (n − i − j, i, j)/n of the
    /// face in barycentric coordinates, n = `frequency`), every vertex projected radially onto
    /// the sphere. It has 10 n² + 2 vertices and 20 n² triangles, wound counter-clockwise seen
    /// from outside (normals outward), all tagged 1 (`"sphere"`); V − E + F = 2.
    ///
    /// Frequency 2ᵏ gives the vertices of the icosahedron subdivided k times at its edges'
    /// midpoints (each triangle into 4), projected at the end. The polyhedron is inscribed: its
    /// area and volume fall short of 4πR² and 4πR³/3 by a relative O(n⁻²). A frequency of 0
    /// is taken as 1.
    pub fn icosphere(radius: f64, centre: Point, frequency: usize) -> TriMesh {
        let corners = icosahedron_vertices();
        let n = frequency.max(1);
        // Vertices on the icosahedron's edges are shared by two faces: one node per direction
        // (rounded to 2⁻⁴⁰, far below the spacing of any usable frequency).
        let mut index: BTreeMap<[i64; 3], u32> = BTreeMap::new();
        let mut nodes = Vec::new();
        let mut tris = Vec::new();
        for f in ICOSAHEDRON_FACES {
            let [a, b, c] = f.map(|k| corners[k]);
            let mut vertex = |i: usize, j: usize| -> u32 {
                let (wa, wb, wc) = ((n - i - j) as f64, i as f64, j as f64);
                let p: Point = std::array::from_fn(|k| wa * a[k] + wb * b[k] + wc * c[k]);
                let norm = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                let dir = p.map(|x| x / norm);
                let key = dir.map(|x| (x * (1u64 << 40) as f64).round() as i64);
                *index.entry(key).or_insert_with(|| {
                    nodes.push(std::array::from_fn(|k| centre[k] + radius * dir[k]));
                    (nodes.len() - 1) as u32
                })
            };
            for i in 0..n {
                for j in 0..n - i {
                    let (p, q, r) = (vertex(i, j), vertex(i + 1, j), vertex(i, j + 1));
                    tris.push([p, q, r]);
                    if i + j + 1 < n {
                        let s = vertex(i + 1, j + 1);
                        tris.push([q, s, r]);
                    }
                }
            }
        }
        TriMesh {
            tri_tags: vec![1; tris.len()],
            tags: BTreeMap::from([(1, "sphere".to_string())]),
            nodes,
            tris,
            ..Default::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;
    use std::f64::consts::PI;

    use crate::{TriMesh, boundary_check, closed_surface_volume, surface_area};

    /// Closed, every edge used once in each direction (a consistent orientation), outward
    /// normals, V − E + F = 2, and every vertex on the sphere, at several frequencies.
    #[test]
    fn the_icosphere_is_a_closed_outward_sphere() {
        let (radius, centre) = (2.5, [1.0, -3.0, 0.7]);
        for n in [1, 2, 3, 5, 8] {
            let m = TriMesh::icosphere(radius, centre, n);
            assert_eq!(m.nodes.len(), 10 * n * n + 2, "n {n}");
            assert_eq!(m.tris.len(), 20 * n * n, "n {n}");
            assert_eq!(m.tri_tags.len(), m.tris.len());
            assert_eq!(m.tag("sphere"), Some(1));
            assert_eq!(boundary_check(&m), (0, 0), "n {n}");
            let directed: BTreeSet<(u32, u32)> = m
                .tris
                .iter()
                .flat_map(|t| (0..3).map(move |e| (t[e], t[(e + 1) % 3])))
                .collect();
            assert_eq!(directed.len(), 3 * m.tris.len(), "an edge twice one way");
            assert!(directed.iter().all(|&(a, b)| directed.contains(&(b, a))));
            let edges = directed.len() / 2;
            let euler = m.nodes.len() as i64 - edges as i64 + m.tris.len() as i64;
            assert_eq!(euler, 2, "n {n}");
            for t in &m.tris {
                let [p, q, r] = t.map(|v| m.nodes[v as usize]);
                let (u, v) = (
                    [0, 1, 2].map(|k| q[k] - p[k]),
                    [0, 1, 2].map(|k| r[k] - p[k]),
                );
                let normal = [
                    u[1] * v[2] - u[2] * v[1],
                    u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0],
                ];
                let out: f64 = (0..3)
                    .map(|k| normal[k] * ((p[k] + q[k] + r[k]) / 3.0 - centre[k]))
                    .sum();
                assert!(out > 0.0, "n {n}: triangle {t:?} faces inward");
            }
            for p in &m.nodes {
                let d = [0, 1, 2].map(|k| p[k] - centre[k]);
                let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                assert!((r - radius).abs() < 1e-14 * radius, "{p:?} at {r}");
            }
        }
    }

    /// The area and volume approach 4πR² and 4πR³/3 from below at second order in 1/n
    /// (the error ratio between n and 2n within 4 ± 10 %), within 1e-3 at n = 32.
    #[test]
    fn the_icosphere_area_and_volume_converge_at_second_order() {
        let radius = 1.7;
        let exact = [4.0 * PI * radius * radius, 4.0 / 3.0 * PI * radius.powi(3)];
        let errors: Vec<[f64; 2]> = [2, 4, 8, 16, 32]
            .into_iter()
            .map(|n| {
                let m = TriMesh::icosphere(radius, [0.3, 0.2, -0.1], n);
                let measured = [surface_area(&m, None), closed_surface_volume(&m, None)];
                [0, 1].map(|k| 1.0 - measured[k] / exact[k])
            })
            .collect();
        for w in errors.windows(2) {
            for (coarse, fine) in w[0].iter().zip(&w[1]) {
                assert!(*coarse > 0.0 && *fine > 0.0, "inscribed: {errors:?}");
                let ratio = coarse / fine;
                assert!((3.6..=4.4).contains(&ratio), "ratio {ratio}: {errors:?}");
            }
        }
        assert!(errors[4].iter().all(|&e| e < 1e-3), "{errors:?}");
    }
}
