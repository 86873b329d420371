//! An anisotropic eikonal solution on a tetrahedral mesh, the independent reference for the
//! LV activation sequence.
//!
//! A planar front with normal n in the monodomain moves at `v(n) = ν·√(nᵀDn)`, ν = √(k/2)(1−2α)
//! (the Nagumo speed per √D). The arrival time T then solves the eikonal equation
//! `ν·√(∇Tᵀ D ∇T) = 1` (Keener 1991; Colli Franzone et al. 1990), whose rays take the time
//! `√(eᵀD⁻¹e)/ν` to cross a segment e. Here T is computed by Dijkstra's algorithm on the graph of
//! each node's 2-ring (see [`anisotropic_eikonal`]). Graph paths are still somewhat longer than
//! straight rays, and the eikonal ignores the slowing of curved fronts and the launch from the
//! stimulus, so it is a reference for the sequence and the total time at a stated tolerance, not
//! an exact solution.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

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
///
/// The graph joins every node to its neighbours and its neighbours' neighbours (the 2-ring):
/// with edges alone a shortest path must zigzag along the mesh's few directions and overestimates
/// the ray time by up to ~10 %; the 2-ring offers many more directions. A segment i→j costs
/// `√(eᵀ D̄⁻¹ e)/ν` with D̄ the mean of the two nodes' tensors (each the volume-weighted mean over
/// its elements).
pub fn anisotropic_eikonal(
    mesh: &TetMesh,
    tensors: &[Matrix3<f64>],
    sources: &[u32],
    nu: f64,
    t0_ms: f64,
) -> Vec<f64> {
    let n = mesh.nodes.len();
    let mut node_tensor = vec![Matrix3::zeros(); n];
    let mut weight = vec![0.0; n];
    let mut ring1: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (t, d) in mesh.tets.iter().zip(tensors) {
        let p = t.map(|v| mesh.nodes[v as usize]);
        let volume = mefi_mesh::tet_signed_volume(p).abs();
        for (a, &i) in t.iter().enumerate() {
            node_tensor[i as usize] += d * volume;
            weight[i as usize] += volume;
            for (b, &j) in t.iter().enumerate() {
                if a != b {
                    ring1[i as usize].push(j);
                }
            }
        }
    }
    for (d, w) in node_tensor.iter_mut().zip(&weight) {
        *d /= w.max(f64::MIN_POSITIVE);
    }
    for r in &mut ring1 {
        r.sort_unstable();
        r.dedup();
    }
    let cost = |i: usize, j: usize| {
        let e = Vector3::from(mesh.nodes[j]) - Vector3::from(mesh.nodes[i]);
        let d = (node_tensor[i] + node_tensor[j]) * 0.5;
        let dinv = d.try_inverse().unwrap_or_else(Matrix3::identity);
        e.dot(&(dinv * e)).sqrt() / nu
    };
    let mut arrival = vec![f64::INFINITY; n];
    let mut heap = BinaryHeap::new();
    for &s in sources {
        arrival[s as usize] = t0_ms;
        heap.push(Arrival(t0_ms, s));
    }
    let mut ring2: Vec<u32> = Vec::new();
    while let Some(Arrival(t, i)) = heap.pop() {
        if t > arrival[i as usize] {
            continue;
        }
        ring2.clear();
        for &j in &ring1[i as usize] {
            ring2.push(j);
            ring2.extend_from_slice(&ring1[j as usize]);
        }
        ring2.sort_unstable();
        ring2.dedup();
        for &j in &ring2 {
            if j == i {
                continue;
            }
            let tj = t + cost(i as usize, j as usize);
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

    /// Along a structured box's axes the path from a corner is exact, and the anisotropic metric
    /// scales it by 1/√d; a diagonal is within a few per cent of the straight ray.
    #[test]
    fn axis_arrivals_scale_with_the_diffusivity() {
        let mesh = mefi_fem::structured::box_mesh([10, 10, 1], [10.0, 10.0, 1.0]);
        let d = Matrix3::from_diagonal(&Vector3::new(0.6, 0.2, 0.1));
        let t = anisotropic_eikonal(&mesh, &vec![d; mesh.tets.len()], &[0], 1.0, 0.0);
        let x_end = 10; // node (10, 0, 0)
        let y_end = 10 * 11; // node (0, 10, 0)
        assert!((t[x_end] - 10.0 / 0.6f64.sqrt()).abs() < 1e-9);
        assert!((t[y_end] - 10.0 / 0.2f64.sqrt()).abs() < 1e-9);
        let corner = 10 + 11 * 10; // node (10, 10, 0)
        let ray = (100.0 / 0.6 + 100.0 / 0.2f64).sqrt();
        assert!(
            t[corner] >= ray - 1e-9 && t[corner] < 1.03 * ray,
            "{} vs {ray}",
            t[corner]
        );
    }
}
