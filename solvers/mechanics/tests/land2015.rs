//! Land et al. (2015, Proc R Soc A 471:20150641) problem 1, the beam — a first check of the
//! assembled solver with a follower pressure (the full benchmark set, with the mixed formulation
//! and `mefi validate` rows, is the rest of issue 7).
//!
//! 10 × 1 × 1 mm, x = 0 clamped, Guccione C = 2 kPa, b_f = 8, b_t = 2, b_fs = 4 with fibres
//! along x, 0.004 kPa on the bottom face z = 0; the quantity is the deformed z of the point
//! (10, 0.5, 1). Reference: 4.1549 mm (finsberg/pulse's benchmark demo; the 11 codes of Land et
//! al. lie within about 0.5 % of each other at high resolution, ≈ 4.15–4.17 mm).
//!
//! The mixed P2/P1 element with exact incompressibility (1/κ = 0) on 20 × 2 × 2 hexes (480 tets,
//! 3,264 dofs): measured 4.1416 mm (−0.32 %); on 10 × 1 × 1 4.0756, on 30 × 3 × 3 4.1550 (0.002 %).
//! Tolerance 1 %: the coarse mesh's discretization error, three times what was measured. The
//! displacement-only element with a penalty locks on the same mesh (4.049 mm at κ = 10³ kPa,
//! 4.034 at 10⁴), which is why the mixed one is the formulation.

use mefi_fem::TetQuadrature;
use mefi_mechanics::{Formulation, Frame, Guccione, NewtonOptions, QuadraticMesh, Solid};
use nalgebra::Matrix3;

#[test]
fn land_problem_1_beam_deflection_on_a_coarse_mesh() {
    let lin = mefi_fem::structured::box_mesh([20, 2, 2], [10.0, 1.0, 1.0]);
    let mesh = QuadraticMesh::from_linear(&lin);
    let bottom = lin.tag("z_min").expect("z_min tag");
    let mut solid = Solid {
        mesh: &mesh,
        material: Guccione::land_transversely_isotropic(0.0),
        frames: vec![Frame::identity(); mesh.tets.len()],
        active_kpa: vec![Matrix3::zeros(); mesh.tets.len()],
        rule: TetQuadrature::degree2(),
        pressures: Vec::new(),
        formulation: Formulation::Mixed {
            inv_bulk_per_kpa: 0.0,
        },
    };
    let n = mesh.nodes.len();
    let mut u = vec![0.0; solid.dofs()];
    let fixed: Vec<bool> = (0..solid.dofs())
        .map(|d| d < 3 * n && mesh.nodes[d / 3][0].abs() < 1e-12)
        .collect();
    let options = NewtonOptions {
        rel_tol: 1e-9,
        abs_tol: 1e-10,
        max_iterations: 40,
    };
    for step in 1..=4 {
        solid.pressures = vec![(bottom, 0.004 * step as f64 / 4.0)];
        let report = solid
            .solve(&mut u, &fixed, &options)
            .unwrap_or_else(|e| panic!("load step {step}: {e}"));
        assert!(
            report.iterations <= 8,
            "step {step}: {:?}",
            report.residuals
        );
        let r = &report.residuals;
        // The last steps are quadratic: the final residual is below the square of the one
        // before, relative to the first (log ratio ≥ 1.6).
        let k = r.len() - 2;
        assert!(
            (r[k + 1] / r[0]).ln() / (r[k] / r[0]).ln() > 1.6 || r[k + 1] < 1e-10,
            "step {step}: {r:?}"
        );
    }
    let p = (0..n)
        .find(|&i| {
            let q = mesh.nodes[i];
            (q[0] - 10.0).abs() < 1e-12 && (q[1] - 0.5).abs() < 1e-12 && (q[2] - 1.0).abs() < 1e-12
        })
        .expect("node at (10, 0.5, 1)");
    let z = 1.0 + u[3 * p + 2];
    let reference = 4.1549;
    assert!(
        (z - reference).abs() < 0.01 * reference,
        "z(10, 0.5, 1) = {z:.4} mm against {reference} mm"
    );
}
