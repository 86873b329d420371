//! Quadrature on the reference tetrahedron `{ξ ≥ 0, ξ₁+ξ₂+ξ₃ ≤ 1}`.
//!
//! A rule approximates `∫_T̂ f(ξ) dξ ≈ Σ_q w_q f(ξ_q)`; the weights sum to the reference volume
//! 1/6, so a physical integral over a tet of volume `V` is `6V Σ_q w_q f(ξ_q)` for an affine map.

/// Points `ξ_q` and weights `w_q` of a rule that integrates polynomials of total degree
/// `≤ degree` exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadratureRule {
    pub points: Vec<[f64; 3]>,
    pub weights: Vec<f64>,
    pub degree: usize,
}

impl QuadratureRule {
    /// `Σ_q w_q f(ξ_q)`.
    pub fn integrate(&self, mut f: impl FnMut([f64; 3]) -> f64) -> f64 {
        self.points
            .iter()
            .zip(&self.weights)
            .map(|(&p, &w)| w * f(p))
            .sum()
    }
}

/// Rules on the reference tetrahedron.
#[derive(Debug, Clone, Copy)]
pub struct TetQuadrature;

impl TetQuadrature {
    /// One point at the centroid, weight 1/6: exact for degree 1 (P1 stiffness, P1 load with
    /// a constant source).
    pub fn centroid() -> QuadratureRule {
        QuadratureRule {
            points: vec![[0.25; 3]],
            weights: vec![1.0 / 6.0],
            degree: 1,
        }
    }

    /// The symmetric 4-point rule, weights 1/24, barycentric points `(a, b, b, b)` and
    /// permutations with `b = (5 − √5)/20`, `a = 1 − 3b`: exact for degree 2 (P1 mass).
    pub fn degree2() -> QuadratureRule {
        let b = (5.0 - 5f64.sqrt()) / 20.0;
        let a = 1.0 - 3.0 * b;
        QuadratureRule {
            // ξ = (λ₁, λ₂, λ₃); λ₀ = 1 − Σ.
            points: vec![[b, b, b], [a, b, b], [b, a, b], [b, b, a]],
            weights: vec![1.0 / 24.0; 4],
            degree: 2,
        }
    }

    /// A collapsed (Duffy) tensor Gauss–Legendre rule with `n ≥ 1` points per direction,
    /// `n³` points: the cube `[0,1]³ ∋ (a,b,c)` maps to `ξ = (a, b(1−a), c(1−a)(1−b))` with
    /// Jacobian `(1−a)²(1−b)`. Exact for degree `2n − 3` (for `n ≥ 2`); used for error norms.
    pub fn collapsed_gauss(n: usize) -> QuadratureRule {
        let n = n.max(1);
        let (x, w) = gauss_legendre_01(n);
        let mut points = Vec::with_capacity(n * n * n);
        let mut weights = Vec::with_capacity(n * n * n);
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let (a, b, c) = (x[i], x[j], x[k]);
                    points.push([a, b * (1.0 - a), c * (1.0 - a) * (1.0 - b)]);
                    weights.push(w[i] * w[j] * w[k] * (1.0 - a) * (1.0 - a) * (1.0 - b));
                }
            }
        }
        QuadratureRule {
            points,
            weights,
            degree: (2 * n).saturating_sub(3).max(1),
        }
    }
}

/// Gauss–Legendre nodes and weights on `[0, 1]` by Newton iteration on `P_n` (converges to
/// machine precision from the Chebyshev-like initial guesses in a few steps).
fn gauss_legendre_01(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut t = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // Three-term recurrence for P_n(t) and its derivative.
            let (mut p0, mut p1) = (1.0, t);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * t * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (t * p1 - p0) / (t * t - 1.0);
            let dt = p1 / dp;
            t -= dt;
            if dt.abs() < 1e-16 {
                break;
            }
        }
        x[i] = 0.5 * (1.0 - t);
        w[i] = 1.0 / ((1.0 - t * t) * dp * dp);
    }
    (x, w)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn factorial(n: u32) -> f64 {
        (1..=n).map(f64::from).product()
    }

    /// `∫_T̂ ξ₁^a ξ₂^b ξ₃^c = a! b! c! / (a+b+c+3)!` (the Dirichlet integral).
    fn exact_monomial(a: u32, b: u32, c: u32) -> f64 {
        factorial(a) * factorial(b) * factorial(c) / factorial(a + b + c + 3)
    }

    /// Every rule integrates all monomials up to its stated degree to round-off (1e-14
    /// relative: a few dozen terms of O(1) summed in double precision).
    #[test]
    fn rules_are_exact_to_their_degree() {
        let rules = [
            TetQuadrature::centroid(),
            TetQuadrature::degree2(),
            TetQuadrature::collapsed_gauss(2),
            TetQuadrature::collapsed_gauss(4),
        ];
        for rule in &rules {
            let sum: f64 = rule.weights.iter().sum();
            assert!((sum - 1.0 / 6.0).abs() < 1e-15, "weights sum {sum}");
            let d = rule.degree as u32;
            for a in 0..=d {
                for b in 0..=d - a {
                    for c in 0..=d - a - b {
                        let q = rule.integrate(|x| {
                            x[0].powi(a as i32) * x[1].powi(b as i32) * x[2].powi(c as i32)
                        });
                        let e = exact_monomial(a, b, c);
                        assert!(
                            ((q - e) / e).abs() < 1e-13,
                            "degree {d}: ξ^({a},{b},{c}) gives {q}, exact {e}"
                        );
                    }
                }
            }
        }
    }

    /// The degree-2 rule is not exact for degree 3 (a sanity check that the test above can
    /// fail).
    #[test]
    fn degree2_is_not_exact_for_cubics() {
        let q = TetQuadrature::degree2().integrate(|x| x[0].powi(3));
        assert!((q - exact_monomial(3, 0, 0)).abs() > 1e-6);
    }
}
