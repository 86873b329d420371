//! Geometric predicates on triangles: ray casting (Möller & Trumbore 1997, "Fast, minimum
//! storage ray/triangle intersection", J. Graphics Tools 2(1)), the closest point of a triangle
//! (Ericson 2005, "Real-Time Collision Detection", §5.1.5), triangle–triangle intersection
//! (after Möller 1997, "A fast triangle-triangle intersection test", J. Graphics Tools 2(2):
//! plane-side rejection, then overlap of the two triangles' intervals on the planes' common line,
//! with a 2-D edge/containment test for coplanar pairs), and a broad-phase search for
//! intersecting triangles between two surfaces. Coordinates in mm.

use rayon::prelude::*;

use crate::vec3::{cross, dot, norm, scale, sub};
use crate::{Point, TriMesh};

/// Relative tolerance: plane distances below `EPS × (largest edge of the two triangles)` count
/// as zero (the vertex lies on the other triangle's plane).
const EPS: f64 = 1e-12;

/// Where the ray `origin + t · dir` (t ≥ 0) hits the triangle `tri` (Möller–Trumbore), as the ray
/// parameter `t`: the hit point is `origin + t · dir`, so `t` is a distance in mm only when `dir`
/// is a unit vector (otherwise it is in units of `|dir|`). Both faces of the triangle are hit;
/// its edges and corners count as inside. `None` if the ray misses, points away (`t < 0`), runs
/// parallel to the triangle's plane (|det| ≤ 1e-14 |e1||e2||dir|), or `tri`/`dir` is degenerate.
pub fn ray_triangle(origin: Point, dir: Point, tri: [Point; 3]) -> Option<f64> {
    let e1 = sub(tri[1], tri[0]);
    let e2 = sub(tri[2], tri[0]);
    let p = cross(dir, e2);
    let det = dot(e1, p);
    let size = norm(e1) * norm(e2) * norm(dir);
    if size == 0.0 || det.abs() <= 1e-14 * size {
        return None;
    }
    let inv = 1.0 / det;
    let s = sub(origin, tri[0]);
    let u = dot(s, p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(dir, q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = dot(e2, q) * inv;
    (t >= 0.0).then_some(t)
}

/// The point of the closed triangle `tri` nearest to `p` (Ericson 2005, §5.1.5): `p` is placed
/// among the Voronoi regions of the vertices, edges and face by the signs of its barycentric
/// parts, and projected on the one it falls in. A degenerate triangle (collinear or coincident
/// vertices) gives a point of its edges or vertices, not necessarily the nearest one.
pub fn closest_point_on_triangle(p: Point, tri: [Point; 3]) -> Point {
    let [a, b, c] = tri;
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let along = |o: Point, e: Point, t: f64| [o[0] + t * e[0], o[1] + t * e[1], o[2] + t * e[2]];
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return along(a, ab, d1 / (d1 - d3));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return along(a, ac, d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return along(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let sum = va + vb + vc;
    if sum == 0.0 {
        // Degenerate: no face region; the nearest of the vertices.
        return *[a, b, c]
            .iter()
            .min_by(|x, y| norm(sub(p, **x)).total_cmp(&norm(sub(p, **y))))
            .unwrap_or(&a);
    }
    let (v, w) = (vb / sum, vc / sum);
    [0, 1, 2].map(|k| a[k] + ab[k] * v + ac[k] * w)
}

/// Whether the closed triangles `a` and `b` share a point.
///
/// Touching counts as intersecting: triangles sharing a vertex or an edge, or with a vertex on
/// the other triangle (within `1e-12 ×` the longest edge of the pair, measured from the other
/// triangle's plane), are reported as intersecting, so a caller checking one surface against
/// itself must skip pairs of neighbouring triangles. Coplanar triangles intersect when their
/// edges cross or one contains a vertex of the other. Degenerate (zero-area) triangles never
/// intersect anything.
pub fn triangles_intersect(a: [Point; 3], b: [Point; 3]) -> bool {
    let na = cross(sub(a[1], a[0]), sub(a[2], a[0]));
    let nb = cross(sub(b[1], b[0]), sub(b[2], b[0]));
    let (la, lb) = (norm(na), norm(nb));
    if la < f64::MIN_POSITIVE || lb < f64::MIN_POSITIVE {
        return false;
    }
    let (na, nb) = (scale(na, 1.0 / la), scale(nb, 1.0 / lb));
    let edge = |t: &[Point; 3], i: usize| norm(sub(t[(i + 1) % 3], t[i]));
    let size = (0..3)
        .map(|i| edge(&a, i).max(edge(&b, i)))
        .fold(0.0, f64::max);
    let eps = EPS * size;
    let snap = |d: f64| if d.abs() <= eps { 0.0 } else { d };

    // Signed distances (mm) of each triangle's vertices from the other's plane.
    let da = a.map(|p| snap(dot(nb, sub(p, b[0]))));
    if one_side(da) {
        return false;
    }
    let db = b.map(|p| snap(dot(na, sub(p, a[0]))));
    if one_side(db) {
        return false;
    }
    if da.iter().all(|&d| d == 0.0) || db.iter().all(|&d| d == 0.0) {
        return coplanar_intersect(a, b, na);
    }
    // Both triangles cross the line L = plane(a) ∩ plane(b); project onto the coordinate axis
    // along which L's direction is largest and compare the two intervals.
    let dir = cross(na, nb);
    let axis = dominant_axis(dir);
    let (a0, a1) = interval_on_line(a, da, axis);
    let (b0, b1) = interval_on_line(b, db, axis);
    a0 <= b1 && b0 <= a1
}

/// All distances strictly of one sign: the triangle lies off the other's plane.
fn one_side(d: [f64; 3]) -> bool {
    d.iter().all(|&x| x > 0.0) || d.iter().all(|&x| x < 0.0)
}

fn dominant_axis(v: Point) -> usize {
    let m = v.map(f64::abs);
    if m[0] >= m[1] && m[0] >= m[2] {
        0
    } else if m[1] >= m[2] {
        1
    } else {
        2
    }
}

/// The extent along `axis` of the part of triangle `t` on the other plane: its vertices with
/// distance 0 and the points where its edges change side (`p_i + (p_j − p_i) d_i / (d_i − d_j)`).
fn interval_on_line(t: [Point; 3], d: [f64; 3], axis: usize) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |x: f64| {
        lo = lo.min(x);
        hi = hi.max(x);
    };
    for i in 0..3 {
        let j = (i + 1) % 3;
        if d[i] == 0.0 {
            take(t[i][axis]);
        }
        if d[i] * d[j] < 0.0 {
            take(t[i][axis] + (t[j][axis] - t[i][axis]) * d[i] / (d[i] - d[j]));
        }
    }
    (lo, hi)
}

/// Coplanar triangles, projected onto the plane of the two axes other than `n`'s largest.
fn coplanar_intersect(a: [Point; 3], b: [Point; 3], n: Point) -> bool {
    let k = dominant_axis(n);
    let (x, y) = ((k + 1) % 3, (k + 2) % 3);
    let a = a.map(|p| [p[x], p[y]]);
    let b = b.map(|p| [p[x], p[y]]);
    for i in 0..3 {
        for j in 0..3 {
            if segments_meet(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]) {
                return true;
            }
        }
    }
    inside(a[0], b) || inside(b[0], a)
}

/// Twice the signed area of the 2-D triangle `(p, q, r)`.
fn orient(p: [f64; 2], q: [f64; 2], r: [f64; 2]) -> f64 {
    (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
}

/// Whether the closed 2-D segments `p1p2` and `q1q2` share a point.
fn segments_meet(p1: [f64; 2], p2: [f64; 2], q1: [f64; 2], q2: [f64; 2]) -> bool {
    let (o1, o2) = (orient(p1, p2, q1), orient(p1, p2, q2));
    let (o3, o4) = (orient(q1, q2, p1), orient(q1, q2, p2));
    if o1 == 0.0 && o2 == 0.0 {
        // Collinear: overlap of the projections on both axes.
        return (0..2)
            .all(|c| p1[c].min(p2[c]) <= q1[c].max(q2[c]) && q1[c].min(q2[c]) <= p1[c].max(p2[c]));
    }
    o1 * o2 <= 0.0 && o3 * o4 <= 0.0
}

/// Whether 2-D point `p` lies in the closed triangle `t`.
fn inside(p: [f64; 2], t: [[f64; 2]; 3]) -> bool {
    let o = [
        orient(t[0], t[1], p),
        orient(t[1], t[2], p),
        orient(t[2], t[0], p),
    ];
    o.iter().all(|&v| v >= 0.0) || o.iter().all(|&v| v <= 0.0)
}

/// An axis-aligned bounding box, mm.
#[derive(Debug, Clone, Copy)]
struct Aabb {
    lo: Point,
    hi: Point,
}

impl Aabb {
    /// The box of a triangle, padded by `EPS ×` its largest extent so that touching triangles'
    /// boxes overlap despite rounding.
    fn of(t: &[Point; 3]) -> Aabb {
        let mut lo = t[0];
        let mut hi = t[0];
        for p in &t[1..] {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let pad = EPS * (0..3).map(|c| hi[c] - lo[c]).fold(0.0, f64::max);
        Aabb {
            lo: lo.map(|v| v - pad),
            hi: hi.map(|v| v + pad),
        }
    }

    fn overlaps(&self, o: &Aabb) -> bool {
        (0..3).all(|c| self.lo[c] <= o.hi[c] && o.lo[c] <= self.hi[c])
    }
}

/// A uniform grid of cubic cells over boxes, each cell listing the boxes that overlap it
/// (compressed rows: the boxes of cell `c` are `items[start[c]..start[c + 1]]`).
struct Grid {
    bounds: Aabb,
    h: f64,
    dims: [usize; 3],
    start: Vec<usize>,
    items: Vec<u32>,
}

impl Grid {
    /// Cells about the mean box size, coarsened until there are at most `8 n + 1` of them.
    fn new(boxes: &[Aabb]) -> Grid {
        let mut bounds = boxes[0];
        for b in boxes {
            for c in 0..3 {
                bounds.lo[c] = bounds.lo[c].min(b.lo[c]);
                bounds.hi[c] = bounds.hi[c].max(b.hi[c]);
            }
        }
        let extent = |b: &Aabb| (0..3).map(|c| b.hi[c] - b.lo[c]).fold(0.0, f64::max);
        let mean = boxes.iter().map(extent).sum::<f64>() / boxes.len() as f64;
        let mut h = if mean > 0.0 {
            mean
        } else {
            extent(&bounds).max(1.0)
        };
        let dims_for = |h: f64| [0, 1, 2].map(|c| ((bounds.hi[c] - bounds.lo[c]) / h) as usize + 1);
        while dims_for(h).iter().product::<usize>() > 8 * boxes.len() + 1 {
            h *= 1.5;
        }
        let dims = dims_for(h);
        let mut grid = Grid {
            bounds,
            h,
            dims,
            start: vec![0; dims.iter().product::<usize>() + 1],
            items: Vec::new(),
        };
        let ranges: Vec<_> = boxes.iter().map(|b| grid.range(b)).collect();
        for r in ranges.iter().flatten() {
            each_cell(dims, *r, |c| grid.start[c + 1] += 1);
        }
        for c in 1..grid.start.len() {
            grid.start[c] += grid.start[c - 1];
        }
        grid.items = vec![0; grid.start[grid.start.len() - 1]];
        let mut fill = grid.start.clone();
        for (i, r) in ranges.iter().enumerate() {
            if let Some(r) = r {
                each_cell(dims, *r, |c| {
                    grid.items[fill[c]] = i as u32;
                    fill[c] += 1;
                });
            }
        }
        grid
    }

    /// The cell index ranges (inclusive) a box overlaps; `None` if it misses the grid.
    fn range(&self, b: &Aabb) -> Option<([usize; 3], [usize; 3])> {
        if !self.bounds.overlaps(b) {
            return None;
        }
        let cell = |c: usize, x: f64| {
            let i = ((x - self.bounds.lo[c]) / self.h).floor().max(0.0) as usize;
            i.min(self.dims[c] - 1)
        };
        Some((
            [0, 1, 2].map(|c| cell(c, b.lo[c])),
            [0, 1, 2].map(|c| cell(c, b.hi[c])),
        ))
    }

    /// The boxes sharing a cell with `b`, ascending and without repeats.
    fn candidates(&self, b: &Aabb) -> Vec<u32> {
        let mut out = Vec::new();
        if let Some(r) = self.range(b) {
            each_cell(self.dims, r, |c| {
                out.extend_from_slice(&self.items[self.start[c]..self.start[c + 1]]);
            });
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// Calls `f` with the linear index of every cell in the inclusive range `(lo, hi)`.
fn each_cell(dims: [usize; 3], (lo, hi): ([usize; 3], [usize; 3]), mut f: impl FnMut(usize)) {
    for k in lo[2]..=hi[2] {
        for j in lo[1]..=hi[1] {
            for i in lo[0]..=hi[0] {
                f(i + dims[0] * (j + dims[1] * k));
            }
        }
    }
}

/// The first pair `(i, j)` (smallest `i`, then smallest `j`) of a triangle `i` of `a` and a
/// triangle `j` of `b` that intersect in the sense of [`triangles_intersect`] (touching counts),
/// or `None`. Broad phase: `b`'s triangle boxes are binned in a uniform grid of about their mean
/// size; each triangle of `a` is tested only against the triangles of `b` whose boxes overlap
/// its own. The triangles of `a` are scanned in parallel, and the result is the same at any
/// thread count. Panics if a triangle refers to a node that does not exist.
pub fn surfaces_intersect(a: &TriMesh, b: &TriMesh) -> Option<(usize, usize)> {
    if a.tris.is_empty() || b.tris.is_empty() {
        return None;
    }
    let corners = |m: &TriMesh, i: usize| m.tris[i].map(|v| m.nodes[v as usize]);
    let boxes: Vec<Aabb> = (0..b.tris.len())
        .map(|j| Aabb::of(&corners(b, j)))
        .collect();
    let grid = Grid::new(&boxes);
    (0..a.tris.len()).into_par_iter().find_map_first(|i| {
        let ta = corners(a, i);
        let ba = Aabb::of(&ta);
        grid.candidates(&ba)
            .into_iter()
            .map(|j| j as usize)
            .find(|&j| boxes[j].overlaps(&ba) && triangles_intersect(ta, corners(b, j)))
            .map(|j| (i, j))
    })
}

#[cfg(test)]
#[path = "predicates_tests.rs"]
mod tests;
