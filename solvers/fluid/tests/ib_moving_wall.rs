//! `ib-moving-wall` at test size: every row within its stated tolerance — IB-driven Couette
//! flow (n_y = 16, 32, 64) and Stokes' second problem (δ = 4, 8 dx) converging at first order
//! or better to their exact profiles, the traction against the analytic shear, and the leakage
//! through a translating closed sphere (R = 6 dx) at most 1 % of its swept volume per cycle;
//! a plate closing a channel between solid walls (n_y = 16, 32): leakage at most 1e-4 of the
//! open flow, momentum balanced to 1e-6.

use mefi_fluid::verification::IbMovingWall;
use mefi_validation::{Case, Size};

#[test]
fn immersed_boundary_drives_and_contains_the_flow() {
    let rows = IbMovingWall.run(Size::Test).unwrap();
    for row in &rows {
        eprintln!("{} = {} ({})", row.quantity, row.value, row.note);
        assert!(row.passed, "{row:?}");
    }
}
