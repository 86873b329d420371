//! An anisotropic eikonal solution on a tetrahedral mesh, the independent reference for the
//! LV activation sequence.
//!
//! A planar front with normal n in the monodomain moves at `v(n) = ν·√(nᵀDn)`, ν = √(k/2)(1−2α)
//! (the Nagumo speed per √D). The arrival time T then solves the eikonal equation
//! `ν·√(∇Tᵀ D ∇T) = 1` (Keener 1991; Colli Franzone et al. 1990), whose rays take the time
//! `√(eᵀD⁻¹e)/ν` to cross a segment e. Here T is computed by Dijkstra's algorithm on the mesh's
//! edge graph, each edge weighted by the smallest crossing time over the elements that contain it.
//! Edge paths are longer than straight rays (by a few per cent on unstructured tetrahedra), and
//! the eikonal ignores the slowing of curved fronts, so it is a reference for the sequence and
//! the total time at a stated tolerance, not an exact solution.

use std::cmp::Ordering;
use std::collections::{BTreeMap, BinaryHeap};

use mefi_mesh::TetMesh;
use nalgebra::{Matrix3, Vector3};

#[derive(PartialEq)]
struct Arrival(f64, u32);

impl Eq for Arrival {}

impl PartialOrd for Arrival {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Arrival {
    /// Reversed, for a min-heap; ties broken by node index so the result is deterministic.
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// Arrival times (ms) from `sources` (all at `t0_ms`) with speed factor `nu` (mm/ms per
/// √(mm²/ms)) and one diffusivity tensor per element; NaN where a node is unreachable.
pub fn anisotropic_eikonal(
    mesh: &TetMesh,
    tensors: &[Matrix3<f64>],
    sources: &[u32],
    nu: f64,
    t0_ms: f64,
) -> Vec<f64> {
    let mut edges: BTreeMap<(u32, u32), f64> = BTreeMap::new();
    for (t, d) in mesh.tets.iter().zip(tensors) {
        let dinv = d.try_inverse().unwrap_or_else(Matrix3::identity);
        for a in 0..4 {
            for b in a + 1..4 {
                let (i, j) = (t[a].min(t[b]), t[a].max(t[b]));
                let e =
                    Vector3::from(mesh.nodes[j as usize]) - Vector3::from(mesh.nodes[i as usize]);
                let time = (e.dot(&(dinv * e))).sqrt() / nu;
                edges
                    .entry((i, j))
                    .and_modify(|w| *w = w.min(time))
                    .or_insert(time);
            }
        }
    }
    let n = mesh.nodes.len();
    let mut adjacency: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    for (&(i, j), &w) in &edges {
        adjacency[i as usize].push((j, w));
        adjacency[j as usize].push((i, w));
    }
    let mut arrival = vec![f64::INFINITY; n];
    let mut heap = BinaryHeap::new();
    for &s in sources {
        arrival[s as usize] = t0_ms;
        heap.push(Arrival(t0_ms, s));
    }
    while let Some(Arrival(t, i)) = heap.pop() {
        if t > arrival[i as usize] {
            continue;
        }
        for &(j, w) in &adjacency[i as usize] {
            let tj = t + w;
            if tj < arrival[j as usize] {
                arrival[j as usize] = tj;
                heap.push(Arrival(tj, j));
            }
        }
    }
    arrival
        .into_iter()
        .map(|t| if t.is_finite() { t } else { f64::NAN })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Along a structured box's edges the path from a corner is exact along the axes, and the
    /// anisotropic metric scales it by 1/√d.
    #[test]
    fn axis_arrivals_scale_with_the_diffusivity() {
        let mesh = mefi_fem::structured::box_mesh([10, 10, 1], [10.0, 10.0, 1.0]);
        let d = Matrix3::from_diagonal(&Vector3::new(0.6, 0.2, 0.1));
        let t = anisotropic_eikonal(&mesh, &vec![d; mesh.tets.len()], &[0], 1.0, 0.0);
        let x_end = 10; // node (10, 0, 0)
        let y_end = 10 * 11; // node (0, 10, 0)
        assert!((t[x_end] - 10.0 / 0.6f64.sqrt()).abs() < 1e-9);
        assert!((t[y_end] - 10.0 / 0.2f64.sqrt()).abs() < 1e-9);
    }
}
