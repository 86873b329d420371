//! Helpers shared by the crate's unit tests.

use mefi_mesh::TriMesh;

use crate::voxelize::Grid;

/// Runs `f` on a rayon pool of `n` threads: for the tests that a result does not depend on the
/// thread count.
pub(crate) fn with_threads<R: Send>(n: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .expect("a rayon thread pool")
        .install(f)
}

/// The placement of the test lattices in mm (a generic origin and spacing, so that the mm ↔
/// lattice mapping is exercised).
pub(crate) fn grid(dims: [usize; 3]) -> Grid {
    Grid {
        origin_mm: [-1.7, 0.4, 2.1],
        dx_mm: 0.3,
        dims,
    }
}

/// `nodes` (lattice units of `grid`) in mm.
pub(crate) fn to_mm(grid: &Grid, nodes: Vec<[f64; 3]>) -> Vec<[f64; 3]> {
    nodes
        .into_iter()
        .map(|p| [0, 1, 2].map(|a| grid.origin_mm[a] + grid.dx_mm * p[a]))
        .collect()
}

pub(crate) fn surface(nodes: Vec<[f64; 3]>, tris: Vec<[u32; 3]>) -> TriMesh {
    TriMesh {
        tri_tags: vec![1; tris.len()],
        nodes,
        tris,
        ..Default::default()
    }
}

/// A closed cylinder of `radius` about `centre` (the two coordinates across `axis`, lattice
/// units), from `ends[0]` to `ends[1]` along `axis`: `around` sides (the first node at angle
/// `phase`), `along` rings of quads, caps fanned from their centres.
pub(crate) fn cylinder(
    axis: usize,
    centre: [f64; 2],
    radius: f64,
    ends: [f64; 2],
    around: usize,
    along: usize,
    phase: f64,
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let place = |u: f64, v: f64, w: f64| {
        let mut p = [0.0; 3];
        p[axis] = w;
        p[(axis + 1) % 3] = u;
        p[(axis + 2) % 3] = v;
        p
    };
    let mut nodes = Vec::new();
    for k in 0..=along {
        let w = ends[0] + (ends[1] - ends[0]) * k as f64 / along as f64;
        for j in 0..around {
            let a = phase + 2.0 * std::f64::consts::PI * j as f64 / around as f64;
            nodes.push(place(
                centre[0] + radius * a.cos(),
                centre[1] + radius * a.sin(),
                w,
            ));
        }
    }
    let ring = |k: usize, j: usize| (k * around + j % around) as u32;
    let mut tris = Vec::new();
    for k in 0..along {
        for j in 0..around {
            let (a, b, c, d) = (
                ring(k, j),
                ring(k, j + 1),
                ring(k + 1, j + 1),
                ring(k + 1, j),
            );
            tris.extend([[a, b, c], [a, c, d]]);
        }
    }
    let bottom = nodes.len() as u32;
    nodes.push(place(centre[0], centre[1], ends[0]));
    let top = nodes.len() as u32;
    nodes.push(place(centre[0], centre[1], ends[1]));
    for j in 0..around {
        tris.push([bottom, ring(0, j + 1), ring(0, j)]);
        tris.push([top, ring(along, j), ring(along, j + 1)]);
    }
    (nodes, tris)
}
