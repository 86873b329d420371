//! `mefi-mechanics`: finite-strain solid mechanics of the myocardium (issue 7, in progress).
//!
//! Built so far: the **material laws** ([`material`]) as functions of the right Cauchy–Green
//! tensor C in the local fibre frame (f, s, n), each returning the strain energy W (kPa), the
//! second Piola–Kirchhoff stress S = 2∂W/∂C and the consistent material tangent
//! ℂ = 4∂²W/∂C∂C (so δS = ℂ : δE), verified against finite differences; and the Göktepe–Kuhl /
//! Bakir active stress S_a = T_a(η₁ f⊗f + η₂ s⊗s + η₃ n⊗n); and the **quadratic mesh**
//! ([`QuadraticMesh`]): 10-node tetrahedra from the geometry stage's linear ones; and the
//! **total-Lagrangian element** ([`tet10_element`]): energy, internal force and consistent
//! stiffness, checked against finite differences; the **assembly and Newton solve** ([`Solid`]):
//! Dirichlet elimination, backtracking line search, faer LU — passing the patch test with
//! quadratic convergence.
//!
//! Next (see the crate's issue note): the total-Lagrangian element (the locking-free
//! formulation), Newton–Raphson with line search on faer, the Land et al. 2015 benchmarks, and
//! the cavity-volume constraint.

pub mod element;
pub mod material;
pub mod quadratic;
pub mod solid;

pub use element::{ElementResult, tet10_element};
pub use material::{
    ActiveStressWeights, Frame, Guccione, Hyperelastic, NeoHookeanHgo, Response, Tangent,
};
pub use quadratic::QuadraticMesh;
pub use solid::{Assembled, NewtonOptions, NewtonReport, Solid, SolveError};
