//! Right-hand sides and post-processing: load and Neumann vectors, element and nodal
//! gradients.

use super::Assembler;
use super::pattern::node_elements;
use crate::FemError;

impl Assembler {
    /// The load vector `b_i = ∫_Ω f φ_i dx` of a nodal source `f` interpolated in P1, i.e.
    /// `b = M f` with the consistent mass: per element `b_a += V_e (f_a + Σ_b f_b)/20`.
    /// Units: `[f]·mm³`. Summed sequentially in element order (deterministic).
    pub fn load_vector(&self, f: &[f64]) -> Result<Vec<f64>, FemError> {
        self.check_nodal("nodal source", f)?;
        let mut b = vec![0.0; self.n_nodes()];
        for (t, &v) in self.tets.iter().zip(&self.volumes) {
            let s: f64 = t.iter().map(|&n| f[n as usize]).sum();
            for &n in t {
                b[n as usize] += v * (f[n as usize] + s) / 20.0;
            }
        }
        Ok(b)
    }

    /// The Neumann vector `b_i = ∫_Γ g φ_i ds` of a uniform flux `g` on the triangles `faces`:
    /// `g A_f / 3` to each node of face `f` (area `A_f` in mm², so `b` is in `[g]·mm²`).
    pub fn neumann(&self, faces: &[[u32; 3]], flux: f64) -> Result<Vec<f64>, FemError> {
        self.neumann_impl(faces, |_| flux)
    }

    /// As [`Assembler::neumann`] with one flux per face (`flux.len() == faces.len()`).
    pub fn neumann_per_face(&self, faces: &[[u32; 3]], flux: &[f64]) -> Result<Vec<f64>, FemError> {
        if flux.len() != faces.len() {
            return Err(FemError::LengthMismatch {
                what: "Neumann flux (one value per face)",
                expected: faces.len(),
                got: flux.len(),
            });
        }
        self.neumann_impl(faces, |f| flux[f])
    }

    fn neumann_impl(
        &self,
        faces: &[[u32; 3]],
        g: impl Fn(usize) -> f64,
    ) -> Result<Vec<f64>, FemError> {
        let n = self.n_nodes();
        let mut b = vec![0.0; n];
        for (i, face) in faces.iter().enumerate() {
            if let Some(&node) = face.iter().find(|&&v| v as usize >= n) {
                return Err(FemError::NodeOutOfRange {
                    what: "face",
                    index: i,
                    node,
                    nodes: n,
                });
            }
            let gi = g(i);
            if !gi.is_finite() {
                return Err(FemError::NonFinite {
                    what: "Neumann flux",
                    index: i,
                });
            }
            let [p, q, r] = face.map(|v| self.nodes[v as usize]);
            let u = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
            let w = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
            let c = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            let area = 0.5 * (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            for &v in face {
                b[v as usize] += gi * area / 3.0;
            }
        }
        Ok(b)
    }

    /// `∇u` on each element (constant for P1): `Σ_a u_a ∇φ_a`, in `[u]/mm`.
    pub fn element_gradient(&self, u: &[f64]) -> Result<Vec<[f64; 3]>, FemError> {
        self.check_nodal("nodal field", u)?;
        Ok(self
            .tets
            .iter()
            .zip(&self.grads)
            .map(|(t, g)| {
                let mut d = [0.0; 3];
                for (a, &n) in t.iter().enumerate() {
                    for i in 0..3 {
                        d[i] += u[n as usize] * g[a][i];
                    }
                }
                d
            })
            .collect())
    }

    /// The nodal gradient: at node `i`, the volume-weighted mean `Σ_{e∋i} V_e ∇u_e / Σ_{e∋i} V_e`
    /// of the element gradients around it (zero at a node no element touches).
    pub fn nodal_gradient(&self, u: &[f64]) -> Result<Vec<[f64; 3]>, FemError> {
        let ge = self.element_gradient(u)?;
        let (start, elems) = node_elements(self.n_nodes(), &self.tets);
        Ok((0..self.n_nodes())
            .map(|i| {
                let (mut s, mut w) = ([0.0; 3], 0.0);
                for &e in &elems[start[i]..start[i + 1]] {
                    let v = self.volumes[e as usize];
                    for k in 0..3 {
                        s[k] += v * ge[e as usize][k];
                    }
                    w += v;
                }
                if w > 0.0 { s.map(|x| x / w) } else { [0.0; 3] }
            })
            .collect())
    }

    fn check_nodal(&self, what: &'static str, f: &[f64]) -> Result<(), FemError> {
        if f.len() != self.n_nodes() {
            return Err(FemError::LengthMismatch {
                what,
                expected: self.n_nodes(),
                got: f.len(),
            });
        }
        if let Some(i) = f.iter().position(|x| !x.is_finite()) {
            return Err(FemError::NonFinite { what, index: i });
        }
        Ok(())
    }
}
