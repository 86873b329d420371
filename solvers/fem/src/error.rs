//! The errors of `mefi-fem`: every failure names what failed (the element, the node, the
//! iteration) so a caller can report it without a debugger.

use thiserror::Error;

/// Everything that can go wrong in meshing-to-solution: bad elements, bad user data,
/// solver failures.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FemError {
    /// A tetrahedron whose volume is zero (to round-off) relative to its edge lengths.
    #[error(
        "element {element} is degenerate: volume {volume:e} mm³ against edge scale {scale:e} mm³"
    )]
    DegenerateElement {
        element: usize,
        volume: f64,
        scale: f64,
    },
    /// A tetrahedron with negative signed volume (nodes not positively oriented).
    #[error("element {element} is inverted: signed volume {volume:e} mm³")]
    InvertedElement { element: usize, volume: f64 },
    /// A connectivity entry (tet or face) that names a node the mesh does not have.
    #[error("{what} {index} refers to node {node}, but the mesh has {nodes} nodes")]
    NodeOutOfRange {
        what: &'static str,
        index: usize,
        node: u32,
        nodes: usize,
    },
    /// An input array of the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// A NaN or infinity in an input or a result.
    #[error("{what} has a non-finite value at index {index}")]
    NonFinite { what: &'static str, index: usize },
    /// The same node constrained to two different values.
    #[error("Dirichlet node {node} is given two different values: {first} and {second}")]
    DirichletConflict { node: u32, first: f64, second: f64 },
    /// Cholesky met a non-positive pivot: the matrix is not symmetric positive definite
    /// (a pure-Neumann problem without a Dirichlet condition, a negative conductivity, …).
    #[error("matrix is not symmetric positive definite: non-positive pivot at dof {dof}")]
    NotPositiveDefinite { dof: usize },
    /// Conjugate gradients met `pᵀAp ≤ 0` or a non-positive Jacobi diagonal entry.
    #[error("CG breakdown at iteration {iteration}: {reason}")]
    CgBreakdown {
        iteration: usize,
        reason: &'static str,
    },
    /// LU found the matrix structurally or numerically singular.
    #[error("matrix is singular (detected at {at})")]
    Singular { at: String },
    /// An iterative solver ran out of iterations.
    #[error(
        "no convergence after {iterations} iterations: relative residual {relative_residual:e} > tolerance {tol:e}"
    )]
    NoConvergence {
        iterations: usize,
        relative_residual: f64,
        tol: f64,
    },
    /// `refactor` was given a matrix whose sparsity pattern differs from the analysed one.
    #[error("sparsity pattern differs from the one analysed ({detail})")]
    PatternMismatch { detail: String },
    /// `solve` after a failed `refactor`: there is no valid factorization to solve with.
    #[error("no valid factorization: the last (re)factorization failed")]
    NotFactored,
    /// A Laplace solve with no Dirichlet condition (the solution is only defined up to a
    /// constant).
    #[error("no Dirichlet condition: the pure-Neumann Laplace problem is singular")]
    NoDirichlet,
    /// A matrix that must be square is not.
    #[error("matrix is {nrows}×{ncols}, expected a square matrix")]
    NotSquare { nrows: usize, ncols: usize },
    /// The mesh is too large for the 32-bit scatter table.
    #[error("sparsity pattern has {nnz} entries, more than the 32-bit scatter table allows")]
    TooLarge { nnz: usize },
    /// A failure inside faer that is not one of the above (out of memory, …).
    #[error("faer: {0}")]
    Faer(String),
}
