//! The quadratic tetrahedron (P2), for the mechanics (quadratic displacement resists the
//! volumetric locking of linear tetrahedra; see `mefi-mechanics`).

use super::Element;

/// The vertex pairs of the six edge nodes, in VTK's `VTK_QUADRATIC_TETRA` order: node 4 on
/// edge (0,1), 5 on (1,2), 6 on (0,2), 7 on (0,3), 8 on (1,3), 9 on (2,3).
pub const TET10_EDGES: [[usize; 2]; 6] = [[0, 1], [1, 2], [0, 2], [0, 3], [1, 3], [2, 3]];

/// The 10-node quadratic tetrahedron on the reference cell, in barycentric coordinates
/// λ₀ = 1 − ξ₁ − ξ₂ − ξ₃, λ_k = ξ_k: vertex functions `φ_i = λ_i(2λ_i − 1)`, edge functions
/// `φ_ij = 4λ_iλ_j` (edge nodes at the midpoints, [`TET10_EDGES`] order).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tet10;

fn barycentric(xi: [f64; 3]) -> [f64; 4] {
    [1.0 - xi[0] - xi[1] - xi[2], xi[0], xi[1], xi[2]]
}

const GRAD_LAMBDA: [[f64; 3]; 4] = [
    [-1.0, -1.0, -1.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];

impl Element<10> for Tet10 {
    fn shape(xi: [f64; 3]) -> [f64; 10] {
        let l = barycentric(xi);
        let mut phi = [0.0; 10];
        for i in 0..4 {
            phi[i] = l[i] * (2.0 * l[i] - 1.0);
        }
        for (e, [i, j]) in TET10_EDGES.iter().enumerate() {
            phi[4 + e] = 4.0 * l[*i] * l[*j];
        }
        phi
    }

    fn grad_ref(xi: [f64; 3]) -> [[f64; 3]; 10] {
        let l = barycentric(xi);
        let mut g = [[0.0; 3]; 10];
        for i in 0..4 {
            for k in 0..3 {
                g[i][k] = (4.0 * l[i] - 1.0) * GRAD_LAMBDA[i][k];
            }
        }
        for (e, [i, j]) in TET10_EDGES.iter().enumerate() {
            for k in 0..3 {
                g[4 + e][k] = 4.0 * (l[*j] * GRAD_LAMBDA[*i][k] + l[*i] * GRAD_LAMBDA[*j][k]);
            }
        }
        g
    }
}

impl Tet10 {
    /// The reference coordinates of the ten nodes.
    pub fn nodes_ref() -> [[f64; 3]; 10] {
        let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut n = [[0.0; 3]; 10];
        n[..4].copy_from_slice(&v);
        for (e, [i, j]) in TET10_EDGES.iter().enumerate() {
            for k in 0..3 {
                n[4 + e][k] = 0.5 * (v[*i][k] + v[*j][k]);
            }
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Kronecker property at the nodes, partition of unity, and exact reproduction of any
    /// quadratic polynomial (the interpolant of q equals q at an interior point).
    #[test]
    fn interpolation_properties() {
        let nodes = Tet10::nodes_ref();
        for (a, p) in nodes.iter().enumerate() {
            let phi = Tet10::shape(*p);
            for (b, v) in phi.iter().enumerate() {
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-14, "φ_{b}(x_{a}) = {v}");
            }
        }
        let q = |x: [f64; 3]| {
            1.0 + 2.0 * x[0] - x[1] + 0.5 * x[2] + 3.0 * x[0] * x[1] - x[2] * x[2]
                + 0.7 * x[0] * x[2]
        };
        let xi = [0.21, 0.17, 0.33];
        let phi = Tet10::shape(xi);
        assert!((phi.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        let interp: f64 = phi.iter().zip(&nodes).map(|(f, p)| f * q(*p)).sum();
        assert!((interp - q(xi)).abs() < 1e-13);
    }

    /// Reference gradients against central differences of the shape functions.
    #[test]
    fn gradients_match_finite_differences() {
        let xi = [0.13, 0.29, 0.22];
        let g = Tet10::grad_ref(xi);
        let h = 1e-6;
        for k in 0..3 {
            let (mut p, mut m) = (xi, xi);
            p[k] += h;
            m[k] -= h;
            let (sp, sm) = (Tet10::shape(p), Tet10::shape(m));
            for a in 0..10 {
                let fd = (sp[a] - sm[a]) / (2.0 * h);
                assert!(
                    (fd - g[a][k]).abs() < 1e-8,
                    "∂φ_{a}/∂ξ_{k}: {} vs {fd}",
                    g[a][k]
                );
            }
        }
    }
}
