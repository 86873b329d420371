//! `land2015-p1` at test size (Land et al.'s beam on 10×1×1 and 20×2×2 hexes; the case's doc
//! gives the reference and tolerances): every row must pass.

use mefi_validation::{Case, Size, render_table};

#[test]
fn land_problem_1_beam() {
    let rows = mefi_mechanics::verification::LandBeam
        .run(Size::Test)
        .unwrap_or_else(|e| panic!("{e}"));
    println!("{}", render_table(&rows));
    for r in &rows {
        assert!(
            r.passed,
            "{} {}: {} vs {}",
            r.name, r.quantity, r.value, r.reference
        );
    }
}
