//! The linear tetrahedron (P1).

use super::Element;

/// The 4-node linear tetrahedron on the reference cell `{ξ ≥ 0, ξ₁+ξ₂+ξ₃ ≤ 1}` (volume 1/6):
/// `φ₀ = 1 − ξ₁ − ξ₂ − ξ₃`, `φ₁ = ξ₁`, `φ₂ = ξ₂`, `φ₃ = ξ₃`. Its gradients are constant, so
/// P1 stiffness integrals are exact with one point.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tet4;

impl Element<4> for Tet4 {
    fn shape(xi: [f64; 3]) -> [f64; 4] {
        [1.0 - xi[0] - xi[1] - xi[2], xi[0], xi[1], xi[2]]
    }

    fn grad_ref(_xi: [f64; 3]) -> [[f64; 3]; 4] {
        [
            [-1.0, -1.0, -1.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ]
    }
}

impl Tet4 {
    /// Physical P1 gradients `∇φ_a` (1/mm) and the volume (mm³) of the tetrahedron `p`; the
    /// volume is signed (negative for an inverted tet) and the gradients are meaningless when
    /// it is zero — the caller checks.
    pub fn gradients(p: &[[f64; 3]; 4]) -> ([[f64; 3]; 4], f64) {
        // J columns are the edge vectors x_a − x_0: J_ik = ∂x_i/∂ξ_k.
        let mut j = [[0.0; 3]; 3];
        for k in 0..3 {
            for i in 0..3 {
                j[i][k] = p[k + 1][i] - p[0][i];
            }
        }
        let det = j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
            - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
            + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
        let volume = det / 6.0;
        // inv = adj(J)/det; ∇φ_a = J⁻ᵀ ∇_ξ φ_a, i.e. (∇φ_a)_i = Σ_k inv[k][i] ∂_k φ_a.
        let inv = [
            [
                (j[1][1] * j[2][2] - j[1][2] * j[2][1]) / det,
                (j[0][2] * j[2][1] - j[0][1] * j[2][2]) / det,
                (j[0][1] * j[1][2] - j[0][2] * j[1][1]) / det,
            ],
            [
                (j[1][2] * j[2][0] - j[1][0] * j[2][2]) / det,
                (j[0][0] * j[2][2] - j[0][2] * j[2][0]) / det,
                (j[0][2] * j[1][0] - j[0][0] * j[1][2]) / det,
            ],
            [
                (j[1][0] * j[2][1] - j[1][1] * j[2][0]) / det,
                (j[0][1] * j[2][0] - j[0][0] * j[2][1]) / det,
                (j[0][0] * j[1][1] - j[0][1] * j[1][0]) / det,
            ],
        ];
        let gref = Self::grad_ref([0.25; 3]);
        let mut g = [[0.0; 3]; 4];
        for a in 0..4 {
            for i in 0..3 {
                g[a][i] = (0..3).map(|k| inv[k][i] * gref[a][k]).sum();
            }
        }
        (g, volume)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Shape functions form a partition of unity and interpolate the vertices exactly; the
    /// physical gradients of `x_i` reproduce the unit vectors (exact in floating point up to
    /// ~1e-15 for O(1) coordinates).
    #[test]
    fn partition_of_unity_and_linear_reproduction() {
        let xi = [0.2, 0.3, 0.1];
        let s = Tet4::shape(xi);
        assert!((s.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let p = [
            [0.1, 0.0, 0.2],
            [1.3, 0.1, 0.0],
            [0.2, 0.9, 0.1],
            [0.0, 0.3, 1.1],
        ];
        let (g, v) = Tet4::gradients(&p);
        assert!(v > 0.0);
        for i in 0..3 {
            for k in 0..3 {
                let d: f64 = p.iter().zip(&g).map(|(p, g)| p[i] * g[k]).sum();
                let want = if i == k { 1.0 } else { 0.0 };
                assert!((d - want).abs() < 1e-14, "∂x_{i}/∂x_{k} = {d}");
            }
        }
        // Σ_a ∇φ_a = 0 (partition of unity).
        for k in 0..3 {
            assert!(g.iter().map(|r| r[k]).sum::<f64>().abs() < 1e-14);
        }
    }
}
