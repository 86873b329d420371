//! Tests of the predicates in `predicates.rs`.

use super::*;

const T: [Point; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

fn both(a: [Point; 3], b: [Point; 3]) -> bool {
    let r = triangles_intersect(a, b);
    assert_eq!(r, triangles_intersect(b, a), "symmetric");
    assert_eq!(
        r,
        triangles_intersect([a[1], a[2], a[0]], [b[2], b[1], b[0]])
    );
    r
}

#[test]
fn ray_hits_misses_and_parameter() {
    let down = [0.0, 0.0, -1.0];
    let t = ray_triangle([0.25, 0.25, 2.0], down, T).unwrap();
    assert!((t - 2.0).abs() < 1e-15);
    // Non-normalised direction: t is in units of |dir|.
    let t = ray_triangle([0.25, 0.25, 2.0], [0.0, 0.0, -4.0], T).unwrap();
    assert!((t - 0.5).abs() < 1e-15);
    // Back face is hit too.
    assert!(ray_triangle([0.25, 0.25, -2.0], [0.0, 0.0, 1.0], T).is_some());
    assert_eq!(
        ray_triangle([0.25, 0.25, 2.0], [0.0, 0.0, 1.0], T),
        None,
        "behind"
    );
    assert_eq!(ray_triangle([0.8, 0.8, 2.0], down, T), None, "outside");
    assert_eq!(
        ray_triangle([0.2, 0.2, 0.5], [1.0, 0.0, 0.0], T),
        None,
        "parallel"
    );
    assert_eq!(
        ray_triangle([0.2, 0.2, 0.5], [0.0; 3], T),
        None,
        "no direction"
    );
}

#[test]
fn crossing_triangles_intersect() {
    let b = [[0.2, 0.2, -1.0], [0.3, 0.2, 1.0], [0.25, 0.5, 1.0]];
    assert!(both(T, b));
    // A vertical triangle whose tip touches the hypotenuse at (0.5, 0.5, 0).
    let c = [[0.5, 0.5, -1.0], [0.5, 0.5, 1.0], [2.0, 2.0, 0.0]];
    assert!(both(T, c));
}

#[test]
fn separated_triangles_do_not_intersect() {
    let above = T.map(|p| [p[0], p[1], p[2] + 0.1]);
    assert!(!both(T, above));
    // Crosses T's plane but outside T.
    let beside = [[2.0, 2.0, -1.0], [2.5, 2.0, 1.0], [2.0, 2.5, 1.0]];
    assert!(!both(T, beside));
    // Crosses T's plane along a line that misses T, close to its hypotenuse.
    let near = [[0.51, 0.51, -1.0], [0.51, 0.51, 1.0], [2.0, 2.0, 0.0]];
    assert!(!both(T, near));
}

#[test]
fn coplanar_triangles() {
    let overlapping = T.map(|p| [p[0] + 0.3, p[1] + 0.3, 0.0]);
    assert!(both(T, overlapping));
    let contained = [[0.1, 0.1, 0.0], [0.2, 0.1, 0.0], [0.1, 0.2, 0.0]];
    assert!(both(T, contained));
    let separated = T.map(|p| [p[0] + 1.1, p[1], 0.0]);
    assert!(!both(T, separated));
    let across_hypotenuse = [[0.6, 0.6, 0.0], [1.0, 0.6, 0.0], [0.6, 1.0, 0.0]];
    assert!(!both(T, across_hypotenuse));
}

#[test]
fn touching_triangles_count_as_intersecting() {
    let shared_vertex = [[0.0, 0.0, 0.0], [-1.0, 0.0, 1.0], [0.0, -1.0, 1.0]];
    assert!(both(T, shared_vertex));
    let shared_edge = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, -1.0, 1.0]];
    assert!(both(T, shared_edge));
    let degenerate = [[0.1, 0.1, -1.0], [0.1, 0.1, 1.0], [0.1, 0.1, 0.0]];
    assert!(!both(T, degenerate), "zero-area triangles never intersect");
}

fn brute_force(a: &TriMesh, b: &TriMesh) -> Option<(usize, usize)> {
    let c = |m: &TriMesh, i: usize| m.tris[i].map(|v| m.nodes[v as usize]);
    (0..a.tris.len()).find_map(|i| {
        (0..b.tris.len())
            .find(|&j| triangles_intersect(c(a, i), c(b, j)))
            .map(|j| (i, j))
    })
}

#[test]
fn surfaces_intersect_finds_first_pair_or_none() {
    let a = TriMesh::icosphere(1.0, [0.0; 3], 8);
    let far = TriMesh::icosphere(0.8, [2.5, 0.0, 0.0], 4);
    assert_eq!(surfaces_intersect(&a, &far), None);
    let inside = TriMesh::icosphere(0.5, [0.0; 3], 4);
    assert_eq!(
        surfaces_intersect(&a, &inside),
        None,
        "nested, not touching"
    );
    for d in [[1.5, 0.0, 0.0], [0.3, -1.2, 0.9], [0.0, 0.0, -1.7]] {
        let b = TriMesh::icosphere(0.8, d, 4);
        let found = surfaces_intersect(&a, &b);
        assert!(found.is_some());
        assert_eq!(found, brute_force(&a, &b), "centre {d:?}");
    }
}

#[test]
fn surfaces_intersect_finds_a_planted_triangle() {
    let a = TriMesh::icosphere(1.0, [0.0; 3], 8);
    // A small triangle straddling the sphere near (0, 0, 1).
    let planted = TriMesh {
        nodes: vec![[0.0, 0.0, 0.95], [0.01, 0.0, 1.05], [0.0, 0.01, 1.05]],
        tris: vec![[0, 1, 2]],
        tri_tags: vec![1],
        ..Default::default()
    };
    let mut b = TriMesh::icosphere(0.3, [5.0, 5.0, 5.0], 2);
    let n = b.nodes.len() as u32;
    b.nodes.extend(planted.nodes.iter());
    b.tris.push([n, n + 1, n + 2]);
    let (i, j) = surfaces_intersect(&a, &b).unwrap();
    assert_eq!(j, b.tris.len() - 1);
    assert_eq!(Some((i, j)), brute_force(&a, &b));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    assert_eq!(pool.install(|| surfaces_intersect(&a, &b)), Some((i, j)));
}

/// The closest point of a triangle against a brute-force minimum over a fine barycentric
/// sampling (spacing 1/400 of the edges, so within ~1/400 of an edge length), for points
/// in every Voronoi region (the face, three edges, three vertices) and off the plane on both
/// sides; exact for the face region (the projection) and at the vertices.
#[test]
fn closest_point_on_triangle_is_the_nearest() {
    let tri = [[0.2, -0.1, 0.3], [1.4, 0.2, 0.1], [0.5, 1.1, -0.2]];
    let sampled = |p: Point| {
        let n = 400;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=n - i {
                let (v, w) = (i as f64 / n as f64, j as f64 / n as f64);
                let q = [0, 1, 2]
                    .map(|k| tri[0][k] + v * (tri[1][k] - tri[0][k]) + w * (tri[2][k] - tri[0][k]));
                best = best.min(norm(sub(p, q)));
            }
        }
        best
    };
    let mut seed = 7u64;
    let mut uniform = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..200 {
        let p = [0, 1, 2].map(|_| 4.0 * uniform() - 1.5);
        let c = closest_point_on_triangle(p, tri);
        let d = norm(sub(p, c));
        let brute = sampled(p);
        assert!(d <= brute + 1e-12, "{p:?}: {d} beyond the sampled {brute}");
        assert!(brute - d < 5e-3, "{p:?}: {d} against the sampled {brute}");
    }
    // The face region: the orthogonal projection; a vertex region: the vertex.
    let n = cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]));
    let n = scale(n, 1.0 / norm(n));
    let centroid = [0, 1, 2].map(|k| (tri[0][k] + tri[1][k] + tri[2][k]) / 3.0);
    let above = [0, 1, 2].map(|k| centroid[k] + 0.7 * n[k]);
    let c = closest_point_on_triangle(above, tri);
    assert!(norm(sub(c, centroid)) < 1e-14, "{c:?}");
    let beyond = [0, 1, 2].map(|k| tri[1][k] + 2.0 * (tri[1][k] - centroid[k]));
    assert_eq!(closest_point_on_triangle(beyond, tri), tri[1]);
}
