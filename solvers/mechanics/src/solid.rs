//! Assembly of the total-Lagrangian P2 solid and its Newton–Raphson solve.
//!
//! Unknowns: the displacement of every node of a [`QuadraticMesh`], dof `3·node + i`.
//! Residual `R(u) = f_int(u) − F_ext(u)` with the follower pressures of
//! [`crate::pressure::face_pressure`], stiffness `K = ∂R/∂u` from [`tet10_element`] and the
//! pressure's derivative; Dirichlet dofs are eliminated (their rows and columns replaced by the
//! identity, their residual by zero).
//!
//! Newton–Raphson with line search: `K Δu = −R`, then `u ← u + ηΔu` with η from Bonet & Wood's
//! line search on `Δu·R` (see [`Solid::solve`]), halved while a step would invert an element. Converged when `‖R‖₂ ≤ max(abs, rel·‖R₀‖₂)` (the paper's
//! relative 1e-5 and absolute 1e-6 by default, targets.yaml `em_newton`). The element loop runs on
//! rayon, each element's result collected in element order, and the matrix is built from the
//! triplets in that order: byte-identical at any thread count. The linear solve is faer's sparse
//! LU (sequential); the sparsity structure and the LU's symbolic analysis are computed once per
//! solve and reused by every iteration.

use faer::sparse::{Argsort, Pair, SparseColMat, SymbolicSparseColMat, Triplet};
use mefi_fem::{LuSolver, QuadratureRule};
use nalgebra::Matrix3;
use rayon::prelude::*;

use crate::element::{ElementResult, tet10_element};
use crate::material::{Frame, Hyperelastic};
use crate::quadratic::QuadraticMesh;

/// Why a solve failed.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    #[error("element {element} is inverted (det F = {det_f:e}) at Newton iteration {iteration}")]
    Inverted {
        element: usize,
        det_f: f64,
        iteration: usize,
    },
    #[error(
        "Newton did not converge in {iterations} iterations: residual {residual:e} (target {target:e})"
    )]
    NoConvergence {
        iterations: usize,
        residual: f64,
        target: f64,
    },
    #[error("linear solve: {0}")]
    Linear(String),
}

/// The element formulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Formulation {
    /// Displacement only ([`tet10_element`]); near-incompressibility by the law's own penalty.
    Displacement,
    /// Taylor–Hood P2/P1 ([`crate::mixed::tet10_mixed`]) with 1/κ (0: incompressible); one
    /// pressure dof per vertex after the displacement dofs, `3·nodes + vertex`.
    Mixed { inv_bulk_per_kpa: f64 },
}

/// A solid: mesh, law, per-element frame and active stress, quadrature.
pub struct Solid<'m, M: Hyperelastic> {
    pub mesh: &'m QuadraticMesh,
    pub material: M,
    pub frames: Vec<Frame>,
    /// S_a per element (kPa, global components).
    pub active_kpa: Vec<Matrix3<f64>>,
    pub rule: QuadratureRule,
    /// Follower pressures (kPa) on the boundary faces with these tags.
    pub pressures: Vec<(u16, f64)>,
    pub formulation: Formulation,
}

/// The stiffness's structure, kept across Newton iterations.
struct Pattern {
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    entries: usize,
}

/// The assembled state at one displacement.
pub struct Assembled {
    pub energy: f64,
    pub residual: Vec<f64>,
    pub stiffness: SparseColMat<usize, f64>,
    /// (element, det F) of the most compressed quadrature point.
    pub worst_jacobian: (usize, f64),
}

/// Newton options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    pub rel_tol: f64,
    pub abs_tol: f64,
    pub max_iterations: usize,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        NewtonOptions {
            rel_tol: 1e-5,
            abs_tol: 1e-6,
            max_iterations: 25,
        }
    }
}

/// What a solve did.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonReport {
    pub iterations: usize,
    /// ‖R‖₂ before each iteration and at the end.
    pub residuals: Vec<f64>,
}

impl<M: Hyperelastic> Solid<'_, M> {
    /// Displacement dofs, then (mixed) one pressure dof per vertex.
    pub fn dofs(&self) -> usize {
        3 * self.mesh.nodes.len()
            + match self.formulation {
                Formulation::Displacement => 0,
                Formulation::Mixed { .. } => self.mesh.vertex_count,
            }
    }

    /// The element's (energy, residual, tangent, min det F) and its global dof numbers.
    fn element(&self, e: usize, u: &[f64]) -> (f64, Vec<f64>, Vec<f64>, f64, Vec<usize>) {
        let t = &self.mesh.tets[e];
        let x = t.map(|n| self.mesh.nodes[n as usize]);
        let ue = t.map(|n| {
            let n = n as usize;
            [u[3 * n], u[3 * n + 1], u[3 * n + 2]]
        });
        let mut dofs: Vec<usize> = (0..30).map(|q| 3 * t[q / 3] as usize + q % 3).collect();
        match self.formulation {
            Formulation::Displacement => {
                let r: ElementResult = tet10_element(
                    &self.material,
                    &self.frames[e],
                    &self.active_kpa[e],
                    &x,
                    &ue,
                    &self.rule,
                );
                let res = r.force.iter().flatten().copied().collect();
                (
                    r.energy,
                    res,
                    r.stiffness.as_slice().to_vec(),
                    r.min_jacobian,
                    dofs,
                )
            }
            Formulation::Mixed { inv_bulk_per_kpa } => {
                let base = 3 * self.mesh.nodes.len();
                let pe = [0, 1, 2, 3].map(|v| u[base + t[v] as usize]);
                dofs.extend((0..4).map(|v| base + t[v] as usize));
                let r = crate::mixed::tet10_mixed(
                    &self.material,
                    &self.frames[e],
                    &self.active_kpa[e],
                    inv_bulk_per_kpa,
                    &x,
                    &ue,
                    &pe,
                    &self.rule,
                );
                (
                    r.energy,
                    r.residual.as_slice().to_vec(),
                    r.tangent.as_slice().to_vec(),
                    r.min_jacobian,
                    dofs,
                )
            }
        }
    }

    /// Energy, residual and stiffness at `u`, with the dofs in `fixed` eliminated.
    pub fn assemble(&self, u: &[f64], fixed: &[bool]) -> Result<Assembled, SolveError> {
        self.assemble_with(u, fixed, &mut None)
    }

    /// [`Solid::assemble`], reusing the sparsity structure in `pattern` (built on the first call
    /// with this `fixed` set): the triplets come in the same order every time, so their sorted
    /// positions (`Argsort`) are computed once.
    fn assemble_with(
        &self,
        u: &[f64],
        fixed: &[bool],
        pattern: &mut Option<Pattern>,
    ) -> Result<Assembled, SolveError> {
        let results: Vec<_> = (0..self.mesh.tets.len())
            .into_par_iter()
            .map(|e| self.element(e, u))
            .collect();
        let n = self.dofs();
        let mut residual = vec![0.0; n];
        let mut energy = 0.0;
        let mut worst = (0, f64::INFINITY);
        let mut triplets = Vec::with_capacity(results.len() * 1156 + n);
        for (e, (en, res, tangent, min_j, dofs)) in results.iter().enumerate() {
            energy += en;
            if *min_j < worst.1 {
                worst = (e, *min_j);
            }
            let m = dofs.len();
            for (p, &gp) in dofs.iter().enumerate() {
                residual[gp] += res[p];
                if fixed[gp] {
                    continue;
                }
                for (q, &gq) in dofs.iter().enumerate() {
                    if !fixed[gq] {
                        // Column-major storage: (row p, column q) at p + m·q.
                        triplets.push(Triplet::new(gp, gq, tangent[p + m * q]));
                    }
                }
            }
        }
        for (face, tag) in self.mesh.faces.iter().zip(&self.mesh.face_tags) {
            let Some(&(_, p)) = self.pressures.iter().find(|(t, _)| t == tag) else {
                continue;
            };
            let x = face.map(|n| {
                let n = n as usize;
                let x0 = self.mesh.nodes[n];
                [x0[0] + u[3 * n], x0[1] + u[3 * n + 1], x0[2] + u[3 * n + 2]]
            });
            let (force, k) = crate::pressure::face_pressure(p, &x);
            let dof = |q: usize| 3 * face[q / 3] as usize + q % 3;
            for q in 0..18 {
                let gq = dof(q);
                // R = f_int − F_ext, K = K_int − ∂F_ext/∂u.
                residual[gq] -= force[q / 3][q % 3];
                if fixed[gq] {
                    continue;
                }
                for r in 0..18 {
                    let gr = dof(r);
                    if !fixed[gr] {
                        triplets.push(Triplet::new(gq, gr, -k[(q, r)]));
                    }
                }
            }
        }
        for (i, f) in fixed.iter().enumerate() {
            if *f {
                residual[i] = 0.0;
                triplets.push(Triplet::new(i, i, 1.0));
            }
        }
        let linear = |e: &dyn std::fmt::Debug| SolveError::Linear(format!("{e:?}"));
        if pattern.as_ref().is_none_or(|p| p.entries != triplets.len()) {
            let pairs: Vec<Pair<usize, usize>> =
                triplets.iter().map(|t| Pair::new(t.row, t.col)).collect();
            let (symbolic, argsort) =
                SymbolicSparseColMat::try_new_from_indices(n, n, &pairs).map_err(|e| linear(&e))?;
            *pattern = Some(Pattern {
                symbolic,
                argsort,
                entries: triplets.len(),
            });
        }
        let p = pattern.as_ref().ok_or_else(|| linear(&"no pattern"))?;
        let values: Vec<f64> = triplets.iter().map(|t| t.val).collect();
        let stiffness = SparseColMat::new_from_argsort(p.symbolic.clone(), &p.argsort, &values)
            .map_err(|e| linear(&e))?;
        Ok(Assembled {
            energy,
            residual,
            stiffness,
            worst_jacobian: worst,
        })
    }

    /// Solves `R(u) = 0` from `u` (whose fixed dofs hold their prescribed values).
    pub fn solve(
        &self,
        u: &mut [f64],
        fixed: &[bool],
        options: &NewtonOptions,
    ) -> Result<NewtonReport, SolveError> {
        let norm = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut pattern = None;
        let mut lu: Option<LuSolver> = None;
        let mut state = self.assemble_with(u, fixed, &mut pattern)?;
        let r0 = norm(&state.residual);
        let target = options.abs_tol.max(options.rel_tol * r0);
        let mut residuals = vec![r0];
        for it in 0..options.max_iterations {
            let r = *residuals.last().unwrap_or(&r0);
            if r <= target {
                return Ok(NewtonReport {
                    iterations: it,
                    residuals,
                });
            }
            if state.worst_jacobian.1 <= 0.0 {
                return Err(SolveError::Inverted {
                    element: state.worst_jacobian.0,
                    det_f: state.worst_jacobian.1,
                    iteration: it,
                });
            }
            // The symbolic LU (ordering, elimination structure) is computed once per solve.
            let lin = |e: mefi_fem::FemError| SolveError::Linear(e.to_string());
            match lu.as_mut() {
                Some(f) => f.refactor(&state.stiffness).map_err(lin)?,
                None => lu = Some(LuSolver::new(&state.stiffness).map_err(lin)?),
            }
            let rhs: Vec<f64> = state.residual.iter().map(|x| -x).collect();
            let du = lu
                .as_ref()
                .ok_or_else(|| SolveError::Linear("no factorization".into()))?
                .solve(&rhs)
                .map_err(lin)?;
            let start = u.to_vec();
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            let mut try_step = |eta: f64, u: &mut [f64]| -> Result<Option<Assembled>, SolveError> {
                for ((ui, si), di) in u.iter_mut().zip(&start).zip(&du) {
                    *ui = si + eta * di;
                }
                let trial = self.assemble_with(u, fixed, &mut pattern)?;
                let ok =
                    trial.worst_jacobian.1 > 0.0 && trial.residual.iter().all(|x| x.is_finite());
                Ok(ok.then_some(trial))
            };
            // Bonet & Wood's line search (Sect. 7.6.3): with s(η) = Δu·R(u + ηΔu), s(0) = R₀,
            // s'(0) = −R₀, model s(η) ≈ R₀(1 − η) + R₁η² and take its root (or its minimum),
            // η ∈ [0.1, 1]; the full step when |R₁| ≤ ½|R₀|. Steps that invert an element are
            // halved.
            let r0_dir = dot(&du, &state.residual);
            let mut eta = 1.0;
            let mut accepted = None;
            for _ in 0..12 {
                match try_step(eta, u)? {
                    Some(trial) => {
                        let r1_dir = dot(&du, &trial.residual);
                        if eta < 1.0 || r1_dir.abs() <= 0.5 * r0_dir.abs() || r0_dir == 0.0 {
                            accepted = Some(trial);
                            break;
                        }
                        let a = r0_dir / r1_dir;
                        let root = if a < 0.0 {
                            a / 2.0 + (a * a / 4.0 - a).sqrt()
                        } else if a > 4.0 {
                            a / 2.0 - (a * a / 4.0 - a).sqrt()
                        } else {
                            a / 2.0
                        };
                        let next = root.clamp(0.1, 1.0);
                        if next >= 1.0 {
                            accepted = Some(trial);
                            break;
                        }
                        eta = next;
                    }
                    None => eta *= 0.5,
                }
            }
            let Some(trial) = accepted else {
                u.copy_from_slice(&start);
                return Err(SolveError::NoConvergence {
                    iterations: it + 1,
                    residual: r,
                    target,
                });
            };
            let rt = norm(&trial.residual);
            state = trial;
            residuals.push(rt);
        }
        let r = *residuals.last().unwrap_or(&r0);
        if r <= target {
            return Ok(NewtonReport {
                iterations: options.max_iterations,
                residuals,
            });
        }
        Err(SolveError::NoConvergence {
            iterations: options.max_iterations,
            residual: r,
            target,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Guccione;
    use mefi_fem::TetQuadrature;

    /// The patch test: on a cube of 10-node tetrahedra (a jittered interior, so the elements are
    /// irregular), the boundary displaced by a homogeneous deformation `u = (F − I)X`; the exact
    /// solution is that deformation everywhere (constant F, constant S, zero divergence), which
    /// P2 contains, so Newton must find it to round-off. Newton converges quadratically: each
    /// residual is at most about the square of the previous one (relative to the first).
    #[test]
    fn patch_test_and_quadratic_newton_convergence() {
        let mut lin = mefi_fem::structured::box_mesh([2, 2, 2], [1.0, 1.0, 1.0]);
        mefi_fem::structured::jitter_interior(&mut lin, 0.1, 3);
        let mesh = QuadraticMesh::from_linear(&lin);
        let frame = Frame {
            f: nalgebra::Vector3::new(1.0, 1.0, 0.0).normalize(),
            s: nalgebra::Vector3::new(-1.0, 1.0, 0.0).normalize(),
            n: nalgebra::Vector3::z(),
        };
        let solid = Solid {
            mesh: &mesh,
            material: Guccione::land_transversely_isotropic(50.0),
            frames: vec![frame; mesh.tets.len()],
            active_kpa: vec![Matrix3::zeros(); mesh.tets.len()],
            rule: TetQuadrature::degree2(),
            pressures: Vec::new(),
            formulation: Formulation::Displacement,
        };
        let f = Matrix3::new(1.08, 0.04, 0.0, -0.02, 0.97, 0.03, 0.01, 0.0, 1.05);
        let exact = |x: [f64; 3]| {
            let d = (f - Matrix3::identity()) * nalgebra::Vector3::from(x);
            [d[0], d[1], d[2]]
        };
        let n = mesh.nodes.len();
        let mut u = vec![0.0; 3 * n];
        let mut fixed = vec![false; 3 * n];
        for (i, p) in mesh.nodes.iter().enumerate() {
            let on_boundary = p.iter().any(|c| c.abs() < 1e-12 || (c - 1.0).abs() < 1e-12);
            if on_boundary {
                let d = exact(*p);
                for k in 0..3 {
                    u[3 * i + k] = d[k];
                    fixed[3 * i + k] = true;
                }
            }
        }
        assert!(fixed.iter().any(|f| !f), "there are interior nodes");
        let options = NewtonOptions {
            rel_tol: 1e-12,
            abs_tol: 1e-13,
            max_iterations: 12,
        };
        let report = solid.solve(&mut u, &fixed, &options).expect("converges");
        for (i, p) in mesh.nodes.iter().enumerate() {
            let d = exact(*p);
            for k in 0..3 {
                assert!(
                    (u[3 * i + k] - d[k]).abs() < 1e-10,
                    "node {i}: {} vs {}",
                    u[3 * i + k],
                    d[k]
                );
            }
        }
        let r = &report.residuals;
        println!("Newton residuals: {r:?}");
        assert!(report.iterations >= 2, "{r:?}");
        // Quadratic: log(r_{k+1}/r₀) ≈ 2·log(r_k/r₀) once in the basin (allow 1.6).
        let k = r.len() - 2;
        let (a, b) = ((r[k] / r[0]).ln(), (r[k + 1] / r[0]).ln());
        assert!(b / a > 1.6 || r[k + 1] < 1e-12 * r[0], "residuals {r:?}");
    }
}
