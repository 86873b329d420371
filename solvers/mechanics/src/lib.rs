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
//! State (issue 7 in progress) and next steps:
//! - done: laws + tangents, Tet10, quadratic meshes, element, assembly, Newton with Bonet–Wood
//!   line search, follower pressure (`pressure`), patch test, Land problem 1 on a coarse mesh
//!   (4.049 mm against 4.155, within the test's 5 %).
//! - measured: the displacement-only P2 element with a volumetric penalty locks mildly (the beam
//!   stiffens with κ: 4.049 → 4.034 mm from κ = 10³ to 10⁴ kPa) — so the formulation to finish
//!   is the mixed P2/P1 (Taylor–Hood) one, `W̄(C̄) + p(J − 1) − p²/2κ` with a continuous P1
//!   pressure on the vertices (`QuadraticMesh::vertex_count`), inf-sup stable; Newton needs ~18
//!   iterations a load step now (the linearized rotations' volume change under the penalty),
//!   which the mixed form and a predictor from the previous increment should cut.
//! - next: the mixed element, a reused sparsity pattern and symbolic LU, Land problems 2 and 3
//!   on the truncated ellipsoid (analytic ±90° fibres), the cavity volume and its Lagrange
//!   multiplier, the Windkessel coupling (`mefi-circulation`), the stage.

pub mod element;
pub mod material;
pub mod pressure;
pub mod quadratic;
pub mod solid;

pub use element::{ElementResult, tet10_element};
pub use material::{
    ActiveStressWeights, Frame, Guccione, Hyperelastic, NeoHookeanHgo, Response, Tangent,
};
pub use quadratic::QuadraticMesh;
pub use solid::{Assembled, NewtonOptions, NewtonReport, Solid, SolveError};
