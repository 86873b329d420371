//! The CG solve of the monodomain's diffusion step, warm-started from uⁿ.
//!
//! `(M + θΔtK) uⁿ⁺¹ = (M − (1−θ)Δt K) uⁿ` has, from x₀ = uⁿ, the initial residual
//! `r₀ = b − A x₀ = −Δt K uⁿ`: one product with ΔtK replaces the two (B uⁿ and A x₀) a generic
//! solver makes. The rest is Jacobi-preconditioned CG (Hestenes–Stiefel), stopping on the
//! recursive residual `‖r‖₂ ≤ tol·‖b‖₂` with `b = M_L uⁿ + (1−θ) r₀` (exact for the lumped mass; a
//! norm-equivalent scale for the consistent one). The matrix is mass-dominated, so a few
//! iterations suffice and the recursive residual stays accurate.
//!
//! Per iteration two passes over the vectors besides the product: `q = A p` fused with `p·q`,
//! and the update of x, r, z fused with `r·z` and `r·r`; buffers are allocated once. Products
//! gather columns of the symmetric matrix (`(Aᵀp)_j = (Ap)_j`) and every reduction sums fixed
//! chunks in chunk order, so the iterates are byte-identical at any thread count.

use faer::sparse::{SparseColMat, SparseColMatRef};
use rayon::prelude::*;

/// Rows per parallel task and per partial sum (fixed: results must not depend on the pool).
const CHUNK: usize = 2048;

pub(crate) struct WarmCg {
    a: SparseColMat<usize, f64>,
    kdt: SparseColMat<usize, f64>,
    inv_diag: Vec<f64>,
    mass: Vec<f64>,
    theta: f64,
    pub tol: f64,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
}

/// Why the solve stopped without converging: `(iterations, relative residual)`.
pub(crate) struct NotConverged(pub usize, pub f64);

impl WarmCg {
    /// `a = M + θΔtK`, `kdt = ΔtK` (same pattern), `mass` the lumped mass.
    pub fn new(
        a: SparseColMat<usize, f64>,
        kdt: SparseColMat<usize, f64>,
        mass: Vec<f64>,
        theta: f64,
        tol: f64,
    ) -> WarmCg {
        let n = a.ncols();
        let ar = a.as_ref();
        let inv_diag = (0..n)
            .map(|j| {
                let rows = ar.symbolic().row_idx_of_col_raw(j);
                let d = rows
                    .iter()
                    .position(|&i| i == j)
                    .map_or(0.0, |k| ar.val_of_col(j)[k]);
                if d > 0.0 { 1.0 / d } else { 1.0 }
            })
            .collect();
        WarmCg {
            a,
            kdt,
            inv_diag,
            mass,
            theta,
            tol,
            r: vec![0.0; n],
            z: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
        }
    }

    /// Overwrites `x` (= uⁿ on entry) with uⁿ⁺¹; returns the iterations.
    pub fn solve(&mut self, x: &mut [f64], max_iter: usize) -> Result<usize, NotConverged> {
        gather(&self.kdt, x, &mut self.r, -1.0);
        let theta = self.theta;
        let (b2, rr0) = sums2(&self.r, |j, r| {
            let b = self.mass[j] * x[j] + (1.0 - theta) * r;
            (b * b, r * r)
        });
        let b_norm = b2.sqrt();
        if b_norm == 0.0 || rr0.sqrt() <= self.tol * b_norm {
            return Ok(0);
        }
        let inv = &self.inv_diag;
        self.z
            .par_chunks_mut(CHUNK)
            .zip(self.r.par_chunks(CHUNK))
            .zip(inv.par_chunks(CHUNK))
            .for_each(|((z, r), d)| {
                z.iter_mut()
                    .zip(r)
                    .zip(d)
                    .for_each(|((z, r), d)| *z = d * r)
            });
        self.p.copy_from_slice(&self.z);
        let mut rz = dot(&self.r, &self.z);
        for it in 1..=max_iter {
            let pq = gather_dot(&self.a, &self.p, &mut self.q);
            // Also catches NaN.
            if pq.is_nan() || pq <= 0.0 {
                return Err(NotConverged(it, f64::NAN));
            }
            let alpha = rz / pq;
            let partial: Vec<(f64, f64)> = x
                .par_chunks_mut(CHUNK)
                .zip(self.r.par_chunks_mut(CHUNK))
                .zip(self.z.par_chunks_mut(CHUNK))
                .zip(self.p.par_chunks(CHUNK))
                .zip(self.q.par_chunks(CHUNK))
                .zip(inv.par_chunks(CHUNK))
                .map(|(((((x, r), z), p), q), d)| {
                    let (mut rz, mut rr) = (0.0, 0.0);
                    for k in 0..x.len() {
                        x[k] += alpha * p[k];
                        r[k] -= alpha * q[k];
                        z[k] = d[k] * r[k];
                        rz += r[k] * z[k];
                        rr += r[k] * r[k];
                    }
                    (rz, rr)
                })
                .collect();
            let (rz_new, rr) = partial
                .iter()
                .fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d));
            if rr.sqrt() <= self.tol * b_norm {
                return Ok(it);
            }
            if it == max_iter {
                return Err(NotConverged(it, rr.sqrt() / b_norm));
            }
            let beta = rz_new / rz;
            rz = rz_new;
            self.p
                .par_chunks_mut(CHUNK)
                .zip(self.z.par_chunks(CHUNK))
                .for_each(|(p, z)| p.iter_mut().zip(z).for_each(|(p, z)| *p = z + beta * *p));
        }
        Err(NotConverged(max_iter, f64::NAN))
    }
}

/// `(Aᵀx)_j = (Ax)_j` for symmetric A: column j gathered in stored order.
#[inline]
fn column_dot(a: SparseColMatRef<'_, usize, f64>, j: usize, x: &[f64]) -> f64 {
    let rows = a.symbolic().row_idx_of_col_raw(j);
    rows.iter()
        .zip(a.val_of_col(j))
        .fold(0.0, |s, (&i, &v)| s + v * x[i])
}

/// `y = scale · A x` for symmetric A (column gathers).
fn gather(a: &SparseColMat<usize, f64>, x: &[f64], y: &mut [f64], scale: f64) {
    let a = a.as_ref();
    y.par_chunks_mut(CHUNK).enumerate().for_each(|(c, ys)| {
        for (k, yj) in ys.iter_mut().enumerate() {
            *yj = scale * column_dot(a, c * CHUNK + k, x);
        }
    });
}

/// `q = A p` and `p·q` in one pass.
fn gather_dot(a: &SparseColMat<usize, f64>, p: &[f64], q: &mut [f64]) -> f64 {
    let a = a.as_ref();
    let partial: Vec<f64> = q
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, qs)| {
            let mut pq = 0.0;
            for (k, qj) in qs.iter_mut().enumerate() {
                let j = c * CHUNK + k;
                *qj = column_dot(a, j, p);
                pq += p[j] * *qj;
            }
            pq
        })
        .collect();
    partial.iter().sum()
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    let partial: Vec<f64> = x
        .par_chunks(CHUNK)
        .zip(y.par_chunks(CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>())
        .collect();
    partial.iter().sum()
}

/// Two sums over `v` with a per-entry map `f(index, value) → (a, b)`.
fn sums2(v: &[f64], f: impl Fn(usize, f64) -> (f64, f64) + Sync) -> (f64, f64) {
    let partial: Vec<(f64, f64)> = v
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, vs)| {
            vs.iter().enumerate().fold((0.0, 0.0), |(a, b), (k, &x)| {
                let (da, db) = f(c * CHUNK + k, x);
                (a + da, b + db)
            })
        })
        .collect();
    partial
        .iter()
        .fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d))
}
