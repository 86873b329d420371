//! Reference elements and quadrature.
//!
//! An element is described on its reference cell by its shape functions `φ_a(ξ)` and their
//! reference gradients `∇_ξ φ_a(ξ)`; the physical gradient follows from the Jacobian
//! `J = ∂x/∂ξ` as `∇φ_a = J⁻ᵀ ∇_ξ φ_a`. The node count is a const generic so that
//! shape values are stack arrays (`[f64; N]`): `Tet4: Element<4>`, and a `Tet10: Element<10>` or
//! `Hex8: Element<8>` slots in beside it without changing the trait.

mod quadrature;
mod tet10;
mod tet4;

pub use quadrature::{QuadratureRule, TetQuadrature};
pub use tet4::Tet4;
pub use tet10::{TET10_EDGES, Tet10};

/// A Lagrange element with `N` nodes on a reference cell.
pub trait Element<const N: usize> {
    /// Number of nodes (= `N`).
    const NODES: usize = N;
    /// Shape-function values `φ_a(ξ)`, `a = 0..N`, at the reference point `ξ` (dimensionless).
    fn shape(xi: [f64; 3]) -> [f64; N];
    /// Reference gradients `∂φ_a/∂ξ_k (ξ)`, one row per node.
    fn grad_ref(xi: [f64; 3]) -> [[f64; 3]; N];
}
