//! The DFG cylinder benchmarks at test size: every row within its stated tolerance.
//! `schafer-turek-3d-1z` at D/dx = 5 (steady, Re = 20; measured c_D +14.4 %, Δp +25 %): c_D
//! within 20 % of 6.18533, Δp within 30 % of 0.171007 Pa, f32 storage within 1e-5 of f64;
//! `schafer-turek-2d-2` at D/dx = 10 (shedding, Re = 100; measured St 0.2961, c_D,max +10.8 %,
//! c_L,max −5.4 %): the Strouhal number within 0.295–0.305, c_D,max within 15 % of 3.23 and
//! c_L,max within 8 % of 1.00. About 25 s on 2 cores.

use mefi_fluid::verification::{SchaferTurek2d2, SchaferTurek3d1z};
use mefi_validation::{Case, Size};

fn check(case: &dyn Case) {
    let rows = case.run(Size::Test).unwrap();
    for row in &rows {
        eprintln!("{} = {} ({})", row.quantity, row.value, row.note);
    }
    for row in &rows {
        assert!(row.passed, "{row:?}");
    }
}

#[test]
fn steady_flow_past_the_cylinder_in_a_square_channel() {
    check(&SchaferTurek3d1z);
}

#[test]
fn vortex_shedding_behind_the_cylinder_in_a_plane_channel() {
    check(&SchaferTurek2d2);
}
