//! Preconditioned conjugate gradients for symmetric positive definite systems.
//!
//! **Determinism.** The iteration runs on the caller's rayon pool but its floating-point
//! operations do not depend on the number of threads:
//! - `y = A x` is computed column by column as `y_j = Σ_k A_{r_k j} x_{r_k}` (the CSC column of
//!   `j` gathered in stored order). This is `(Aᵀx)_j`, equal to `(Ax)_j` because `A` is
//!   symmetric — which CG requires anyway. Each `y_j` is one thread's sequential sum.
//! - Dot products are split into fixed chunks of [`DOT_CHUNK`] entries; each chunk is summed
//!   sequentially, and the chunk sums are added sequentially in chunk order.
//! - Vector updates are element-wise.
//!
//! so a 1-thread and an n-thread pool give byte-identical iterates.

use faer::sparse::SparseColMat;
use rayon::prelude::*;

use super::{check_finite, check_len};
use crate::FemError;

/// Fixed reduction chunk (entries) for dot products.
pub const DOT_CHUNK: usize = 4096;
/// Fixed chunk (rows) of the parallel matrix–vector product and vector updates.
const ROW_CHUNK: usize = 2048;

/// The preconditioner `M⁻¹` applied to the residual.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preconditioner {
    /// `M = I` (plain CG).
    None,
    /// `M = diag(A)`; requires a positive diagonal.
    Jacobi,
}

/// The result of [`pcg`].
#[derive(Debug, Clone, PartialEq)]
pub struct CgResult {
    pub x: Vec<f64>,
    pub iterations: usize,
    /// The true relative residual `‖b − A x‖₂ / ‖b‖₂` at `x` (recomputed, not the recursive
    /// estimate).
    pub relative_residual: f64,
}

/// Solves `A x = b` for symmetric positive definite `A` by preconditioned CG from `x0` (zero
/// when `None`), stopping when `‖b − Ax‖₂ ≤ tol_rel ‖b‖₂` (checked on the true residual, with a
/// residual replacement if the recursive one has drifted).
///
/// Errors: [`FemError::NoConvergence`] after `max_iter` iterations (with the residual reached),
/// [`FemError::CgBreakdown`] when `pᵀAp ≤ 0` or the Jacobi diagonal is not positive (the matrix
/// is not SPD), [`FemError::NonFinite`] for NaN input.
pub fn pcg(
    a: &SparseColMat<usize, f64>,
    b: &[f64],
    x0: Option<&[f64]>,
    tol_rel: f64,
    max_iter: usize,
    preconditioner: Preconditioner,
) -> Result<CgResult, FemError> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(FemError::NotSquare {
            nrows: n,
            ncols: a.ncols(),
        });
    }
    check_len("right-hand side", b, n)?;
    check_finite("right-hand side", b)?;
    check_finite("matrix values", a.val())?;
    let mut x = match x0 {
        Some(x0) => {
            check_len("initial guess", x0, n)?;
            check_finite("initial guess", x0)?;
            x0.to_vec()
        }
        None => vec![0.0; n],
    };
    let inv_diag = match preconditioner {
        Preconditioner::None => vec![1.0; n],
        Preconditioner::Jacobi => jacobi(a)?,
    };
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        return Ok(CgResult {
            x: vec![0.0; n],
            iterations: 0,
            relative_residual: 0.0,
        });
    }
    let mut r = residual(a, b, &x);
    let mut rel = dot(&r, &r).sqrt() / b_norm;
    if rel <= tol_rel {
        return Ok(CgResult {
            x,
            iterations: 0,
            relative_residual: rel,
        });
    }
    let mut z = precondition(&inv_diag, &r);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut q = vec![0.0; n];
    for it in 1..=max_iter {
        spmv(a, &p, &mut q);
        let pq = dot(&p, &q);
        if pq.is_nan() || pq <= 0.0 {
            return Err(FemError::CgBreakdown {
                iteration: it,
                reason: "pᵀAp ≤ 0: matrix is not positive definite",
            });
        }
        let alpha = rz / pq;
        axpy(alpha, &p, &mut x);
        axpy(-alpha, &q, &mut r);
        if dot(&r, &r).sqrt() / b_norm <= tol_rel {
            r = residual(a, b, &x);
            rel = dot(&r, &r).sqrt() / b_norm;
            if rel <= tol_rel {
                return Ok(CgResult {
                    x,
                    iterations: it,
                    relative_residual: rel,
                });
            }
            // Residual replacement: restart the direction from the true residual.
            z = precondition(&inv_diag, &r);
            p.copy_from_slice(&z);
            rz = dot(&r, &z);
            continue;
        }
        z = precondition(&inv_diag, &r);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        p.par_chunks_mut(ROW_CHUNK)
            .zip(z.par_chunks(ROW_CHUNK))
            .for_each(|(p, z)| p.iter_mut().zip(z).for_each(|(p, z)| *p = z + beta * *p));
    }
    let r = residual(a, b, &x);
    Err(FemError::NoConvergence {
        iterations: max_iter,
        relative_residual: dot(&r, &r).sqrt() / b_norm,
        tol: tol_rel,
    })
}

/// `1 / A_jj`, or a breakdown error at a non-positive or missing diagonal entry.
fn jacobi(a: &SparseColMat<usize, f64>) -> Result<Vec<f64>, FemError> {
    let a = a.as_ref();
    (0..a.ncols())
        .map(|j| {
            let rows = a.symbolic().row_idx_of_col_raw(j);
            let d = rows
                .iter()
                .position(|&i| i == j)
                .map_or(0.0, |k| a.val_of_col(j)[k]);
            if d > 0.0 {
                Ok(1.0 / d)
            } else {
                Err(FemError::CgBreakdown {
                    iteration: 0,
                    reason: "Jacobi preconditioner: non-positive diagonal entry",
                })
            }
        })
        .collect()
}

/// `y = A x` for a symmetric `A`, by column gathers (`y_j = Σ_k A_{r_k j} x_{r_k}`, which is
/// `(Aᵀx)_j = (Ax)_j`): parallel over fixed row chunks, each entry one sequential sum, so the
/// result is byte-identical at any thread count.
pub fn mul_symmetric(a: &SparseColMat<usize, f64>, x: &[f64], y: &mut [f64]) {
    spmv(a, x, y)
}

/// `y = A x` by column gathers (`= Ax` for symmetric `A`; see the module doc).
pub(crate) fn spmv(a: &SparseColMat<usize, f64>, x: &[f64], y: &mut [f64]) {
    let a = a.as_ref();
    y.par_chunks_mut(ROW_CHUNK).enumerate().for_each(|(c, ys)| {
        for (k, yj) in ys.iter_mut().enumerate() {
            let j = c * ROW_CHUNK + k;
            let rows = a.symbolic().row_idx_of_col_raw(j);
            let vals = a.val_of_col(j);
            let mut s = 0.0;
            for (&i, &v) in rows.iter().zip(vals) {
                s += v * x[i];
            }
            *yj = s;
        }
    });
}

fn residual(a: &SparseColMat<usize, f64>, b: &[f64], x: &[f64]) -> Vec<f64> {
    let mut r = vec![0.0; b.len()];
    spmv(a, x, &mut r);
    r.par_chunks_mut(ROW_CHUNK)
        .zip(b.par_chunks(ROW_CHUNK))
        .for_each(|(r, b)| r.iter_mut().zip(b).for_each(|(r, b)| *r = b - *r));
    r
}

fn precondition(inv_diag: &[f64], r: &[f64]) -> Vec<f64> {
    inv_diag.iter().zip(r).map(|(d, r)| d * r).collect()
}

fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    y.par_chunks_mut(ROW_CHUNK)
        .zip(x.par_chunks(ROW_CHUNK))
        .for_each(|(y, x)| y.iter_mut().zip(x).for_each(|(y, x)| *y += alpha * x));
}

/// `Σ x_i y_i` with the fixed-chunk reduction of the module doc.
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    let partial: Vec<f64> = x
        .par_chunks(DOT_CHUNK)
        .zip(y.par_chunks(DOT_CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>())
        .collect();
    partial.iter().sum()
}
