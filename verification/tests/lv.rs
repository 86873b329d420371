//! The whole-LV activation check at test size (case 1, level 2): every row must pass.

use mefi_validation::{Case, Size, render_table};

#[test]
fn lv_activation() {
    let rows = mefi_verification::lv::LvActivation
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
