//! Sparse LU `PAQ = LU` (faer: COLAMD column ordering, partial row pivoting) for
//! non-symmetric systems (convection, implicit EP with non-symmetric terms).

use std::sync::Arc;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SparseColMat;
use faer::sparse::linalg::LuError;
use faer::sparse::linalg::lu::{LuRef, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::{Conj, MatMut, Par};

use super::{PatternKey, check_finite, check_len, faer_error};
use crate::FemError;

/// A sparse LU factorization with its symbolic analysis kept for [`LuSolver::refactor`].
#[derive(Debug, Clone)]
pub struct LuSolver {
    symbolic: Option<Arc<SymbolicLu<usize>>>,
    numeric: NumericLu<usize, f64>,
    pattern: PatternKey,
    par: Par,
    factored: bool,
}

impl LuSolver {
    /// Analyses and factors `a` sequentially (`Par::Seq`).
    pub fn new(a: &SparseColMat<usize, f64>) -> Result<LuSolver, FemError> {
        LuSolver::with_par(a, Par::Seq)
    }

    /// Analyses and factors `a` with the given parallelism.
    pub fn with_par(a: &SparseColMat<usize, f64>, par: Par) -> Result<LuSolver, FemError> {
        let pattern = PatternKey::of(a)?;
        let symbolic = if pattern.n == 0 {
            None
        } else {
            Some(Arc::new(
                factorize_symbolic_lu(a.symbolic(), Default::default()).map_err(faer_error)?,
            ))
        };
        let mut solver = LuSolver {
            symbolic,
            numeric: NumericLu::new(),
            pattern,
            par,
            factored: false,
        };
        solver.factor(a)?;
        Ok(solver)
    }

    /// Numeric refactorization of a matrix with the same pattern.
    pub fn refactor(&mut self, a: &SparseColMat<usize, f64>) -> Result<(), FemError> {
        self.pattern.check(a)?;
        self.factor(a)
    }

    fn factor(&mut self, a: &SparseColMat<usize, f64>) -> Result<(), FemError> {
        self.factored = false;
        check_finite("matrix values", a.val())?;
        let Some(symbolic) = &self.symbolic else {
            self.factored = true;
            return Ok(());
        };
        let mut mem = MemBuffer::try_new(
            symbolic.factorize_numeric_lu_scratch::<f64>(self.par, Default::default()),
        )
        .map_err(faer_error)?;
        match symbolic.factorize_numeric_lu::<f64>(
            &mut self.numeric,
            a.as_ref(),
            self.par,
            MemStack::new(&mut mem),
            Default::default(),
        ) {
            Ok(_) => {
                self.factored = true;
                Ok(())
            }
            Err(LuError::SymbolicSingular { index }) => Err(FemError::Singular {
                at: format!("structurally singular at elimination step {index}"),
            }),
            Err(LuError::Generic(e)) => Err(faer_error(e)),
        }
    }

    /// Solves `A x = rhs`. A numerically singular matrix shows up as a non-finite solution and
    /// is reported as [`FemError::Singular`].
    pub fn solve(&self, rhs: &[f64]) -> Result<Vec<f64>, FemError> {
        if !self.factored {
            return Err(FemError::NotFactored);
        }
        check_len("right-hand side", rhs, self.pattern.n)?;
        check_finite("right-hand side", rhs)?;
        let mut x = rhs.to_vec();
        let Some(symbolic) = &self.symbolic else {
            return Ok(x);
        };
        let n = x.len();
        let mut mem = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(1, self.par))
            .map_err(faer_error)?;
        LuRef::new_unchecked(symbolic, &self.numeric).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut x, n, 1),
            self.par,
            MemStack::new(&mut mem),
        );
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(FemError::Singular {
                at: format!("non-finite solution entry {i} (zero pivot)"),
            });
        }
        Ok(x)
    }

    /// The matrix dimension.
    pub fn dim(&self) -> usize {
        self.pattern.n
    }
}
