//! The Laplace solve of the fibre stage (Bayer et al. 2012 rule-based fibres need several).
//!
//! Strong form: `−Δu = 0` in `Ω`, `u = g` on the Dirichlet nodes, `∂u/∂n = 0` elsewhere.
//! Weak form: find `u ∈ g + V₀` with `∫_Ω ∇u·∇v dx = 0` for all `v ∈ V₀` (the zero-flux
//! condition is natural: no boundary term). Discretely `K u = 0` with `D = I`, reduced by
//! symmetric elimination of the Dirichlet nodes. `u` has the units of `g`.

use std::time::Instant;

use mefi_mesh::TetMesh;

use super::cg::{dot, spmv};
use super::{CholeskySolver, Preconditioner, pcg};
use crate::{Assembler, Dirichlet, FemError, reduce};

/// How [`solve_laplace`] solves the reduced system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Sparse Cholesky, `Par::Seq`.
    Cholesky,
    /// Jacobi-preconditioned CG to relative residual `tol` in at most `max_iter` iterations.
    Cg { tol: f64, max_iter: usize },
}

/// A Laplace solution with the time spent in each phase (seconds, wall clock).
#[derive(Debug, Clone, PartialEq)]
pub struct LaplaceSolution {
    /// The nodal solution, Dirichlet values included.
    pub u: Vec<f64>,
    /// Element geometry, pattern, stiffness and Dirichlet reduction.
    pub assemble_s: f64,
    /// Cholesky symbolic + numeric factorization (0 for CG).
    pub factor_s: f64,
    /// Triangular solves or CG iterations, and expansion to the full vector.
    pub solve_s: f64,
    /// CG iterations (`None` for Cholesky).
    pub iterations: Option<usize>,
    /// `‖b_f − K_ff u_f‖₂ / ‖b_f‖₂` of the reduced system (0 when `b_f = 0`).
    pub relative_residual: f64,
}

/// Solves the Laplace problem of the module doc on `mesh` (isotropic, `D = I`).
pub fn solve_laplace(
    mesh: &TetMesh,
    dirichlet: &Dirichlet,
    method: Method,
) -> Result<LaplaceSolution, FemError> {
    if dirichlet.nodes.is_empty() {
        return Err(FemError::NoDirichlet);
    }
    let t0 = Instant::now();
    let asm = Assembler::new(mesh)?;
    let k = asm.stiffness(&1.0)?;
    let rhs = vec![0.0; asm.n_nodes()];
    let sys = reduce(&k, &rhs, dirichlet)?;
    let assemble_s = t0.elapsed().as_secs_f64();
    let (x, factor_s, solve_s, iterations) = match method {
        Method::Cholesky => {
            let t1 = Instant::now();
            let chol = CholeskySolver::new(&sys.matrix)?;
            let factor_s = t1.elapsed().as_secs_f64();
            let t2 = Instant::now();
            let x = chol.solve(&sys.rhs)?;
            (x, factor_s, t2.elapsed().as_secs_f64(), None)
        }
        Method::Cg { tol, max_iter } => {
            let t2 = Instant::now();
            let r = pcg(
                &sys.matrix,
                &sys.rhs,
                None,
                tol,
                max_iter,
                Preconditioner::Jacobi,
            )?;
            (r.x, 0.0, t2.elapsed().as_secs_f64(), Some(r.iterations))
        }
    };
    let t3 = Instant::now();
    let u = sys.expand(&x)?;
    let solve_s = solve_s + t3.elapsed().as_secs_f64();
    let mut kx = vec![0.0; x.len()];
    spmv(&sys.matrix, &x, &mut kx);
    let res: Vec<f64> = sys.rhs.iter().zip(&kx).map(|(b, y)| b - y).collect();
    let b_norm = dot(&sys.rhs, &sys.rhs).sqrt();
    let relative_residual = if b_norm > 0.0 {
        dot(&res, &res).sqrt() / b_norm
    } else {
        0.0
    };
    Ok(LaplaceSolution {
        u,
        assemble_s,
        factor_s,
        solve_s,
        iterations,
        relative_residual,
    })
}
