//! Stiffness and mass matrices.
//!
//! Stiffness (weak form of `−∇·(D∇u)`): `K_ij = ∫_Ω ∇φ_i · D ∇φ_j dx = Σ_e V_e ∇φ_i · D_e ∇φ_j`,
//! exact for P1 with an element-wise constant tensor `D_e`. Units: `D` in whatever the physics
//! uses (mm²/ms for a monodomain conductivity over `χC_m`), `K` in `[D]·mm`.
//!
//! Mass: `M_ij = ∫_Ω φ_i φ_j dx = Σ_e V_e (1 + δ_ij)/20` (mm³), or lumped (row sums,
//! `V_e/4` to each of the four nodes).

use faer::sparse::SparseColMat;
use nalgebra::Matrix3;

use super::Assembler;
use crate::FemError;

/// An element-wise constant (possibly anisotropic) tensor `D_e`.
///
/// Implemented for a slice or `Vec` of tensors (one per element, length checked), a single
/// `Matrix3` (uniform), an `f64` (isotropic `σ I`), and any `Fn(usize) -> Matrix3<f64>`.
pub trait Conductivity: Sync {
    /// `D_e` of element `element`.
    fn tensor(&self, element: usize) -> Matrix3<f64>;
    /// The number of elements the data covers, when it is finite (checked against the mesh).
    fn element_count(&self) -> Option<usize> {
        None
    }
}

impl Conductivity for [Matrix3<f64>] {
    fn tensor(&self, element: usize) -> Matrix3<f64> {
        self[element]
    }
    fn element_count(&self) -> Option<usize> {
        Some(<[Matrix3<f64>]>::len(self))
    }
}

impl Conductivity for Vec<Matrix3<f64>> {
    fn tensor(&self, element: usize) -> Matrix3<f64> {
        self[element]
    }
    fn element_count(&self) -> Option<usize> {
        Some(Vec::len(self))
    }
}

impl Conductivity for Matrix3<f64> {
    fn tensor(&self, _element: usize) -> Matrix3<f64> {
        *self
    }
}

impl Conductivity for f64 {
    fn tensor(&self, _element: usize) -> Matrix3<f64> {
        Matrix3::identity() * *self
    }
}

impl<F: Fn(usize) -> Matrix3<f64> + Sync> Conductivity for F {
    fn tensor(&self, element: usize) -> Matrix3<f64> {
        self(element)
    }
}

impl Assembler {
    /// The stiffness matrix `K_ij = Σ_e V_e ∇φ_i · D_e ∇φ_j` on the shared pattern.
    ///
    /// Errors: a conductivity of the wrong length, or a non-finite tensor (naming the element).
    pub fn stiffness<C: Conductivity + ?Sized>(
        &self,
        conductivity: &C,
    ) -> Result<SparseColMat<usize, f64>, FemError> {
        let mut k = self.zero_matrix();
        self.refill_stiffness(&mut k, conductivity)?;
        Ok(k)
    }

    /// Overwrites the values of `k` (which must have this assembler's pattern) with the
    /// stiffness for `conductivity`; no allocation of structure.
    pub fn refill_stiffness<C: Conductivity + ?Sized>(
        &self,
        k: &mut SparseColMat<usize, f64>,
        conductivity: &C,
    ) -> Result<(), FemError> {
        if let Some(len) = conductivity.element_count()
            && len != self.n_elements()
        {
            return Err(FemError::LengthMismatch {
                what: "conductivity (one tensor per element)",
                expected: self.n_elements(),
                got: len,
            });
        }
        self.check_pattern(k)?;
        let values = k.val_mut();
        values.fill(0.0);
        self.for_each_element(
            |e| element_stiffness(&self.grads[e], self.volumes[e], &conductivity.tensor(e)),
            |e, ke| {
                if ke.iter().any(|v| !v.is_finite()) {
                    return Err(FemError::NonFinite {
                        what: "conductivity tensor of element",
                        index: e,
                    });
                }
                for (&p, &v) in self.scatter[e].iter().zip(ke) {
                    values[p as usize] += v;
                }
                Ok(())
            },
        )?;
        Ok(())
    }

    /// The mass matrix on the shared pattern: consistent `M_ij = Σ_e V_e (1+δ_ij)/20`, or, with
    /// `lumped`, the diagonal of its row sums (off-diagonal entries stored as zeros, so `M` and
    /// `K` can be combined value by value).
    pub fn mass(&self, lumped: bool) -> SparseColMat<usize, f64> {
        let mut m = self.zero_matrix();
        let values = m.val_mut();
        for (e, pos) in self.scatter.iter().enumerate() {
            let v = self.volumes[e];
            for a in 0..4 {
                if lumped {
                    values[pos[5 * a] as usize] += v / 4.0;
                } else {
                    for b in 0..4 {
                        let w = if a == b { v / 10.0 } else { v / 20.0 };
                        values[pos[4 * a + b] as usize] += w;
                    }
                }
            }
        }
        m
    }

    /// The consistent mass matrix, `mass(false)`.
    pub fn mass_matrix(&self) -> SparseColMat<usize, f64> {
        self.mass(false)
    }

    /// The lumped mass `m_i = Σ_{e ∋ i} V_e / 4` (mm³), the row sums of the consistent mass.
    pub fn lumped_mass(&self) -> Vec<f64> {
        let mut m = vec![0.0; self.n_nodes()];
        for (t, &v) in self.tets.iter().zip(&self.volumes) {
            for &n in t {
                m[n as usize] += v / 4.0;
            }
        }
        m
    }

    /// A matrix with this assembler's pattern and all values zero.
    pub fn zero_matrix(&self) -> SparseColMat<usize, f64> {
        SparseColMat::new(
            self.pattern.clone(),
            vec![0.0; self.pattern.row_idx().len()],
        )
    }

    fn check_pattern(&self, k: &SparseColMat<usize, f64>) -> Result<(), FemError> {
        let s = k.symbolic();
        if s.nrows() != self.n_nodes()
            || s.ncols() != self.n_nodes()
            || s.col_ptr() != self.pattern.col_ptr()
            || s.row_idx() != self.pattern.row_idx()
        {
            return Err(FemError::PatternMismatch {
                detail: "matrix was not built by this assembler".into(),
            });
        }
        Ok(())
    }
}

/// `K_e[4a+b] = V ∇φ_a · D ∇φ_b`.
fn element_stiffness(g: &[[f64; 3]; 4], v: f64, d: &Matrix3<f64>) -> [f64; 16] {
    let mut dg = [[0.0; 3]; 4];
    for b in 0..4 {
        for i in 0..3 {
            dg[b][i] = d[(i, 0)] * g[b][0] + d[(i, 1)] * g[b][1] + d[(i, 2)] * g[b][2];
        }
    }
    let mut k = [0.0; 16];
    for a in 0..4 {
        for b in 0..4 {
            k[4 * a + b] = v * (g[a][0] * dg[b][0] + g[a][1] * dg[b][1] + g[a][2] * dg[b][2]);
        }
    }
    k
}
