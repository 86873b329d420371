//! Both Laplace solves of the fibre rule on case 1's LV at levels 1–4 (level 4: ≈ 48k nodes, 254k
//! tets), with the Cholesky factorization and with CG, to say which is faster at each level; the
//! issue's target is under 10 s at level 4 on 2 cores. `cargo bench -p mefi-fibers`.

use mefi_fem::Method;
use mefi_fibers::{FibreOptions, myocardial_fibres};
use mefi_geometry::{GeometryParams, GeometryStage};
use mefi_stage::{Context, Inputs, Stage};
use std::sync::atomic::AtomicBool;

fn main() {
    let g: GeometryParams = serde_json::from_value(serde_json::json!({
        "lv": {"clinical": {"edv_ml": 117.3, "long_axis_mm": 74.2, "lvid_mm": 54.4, "wt_avg_mm": 6.2, "wt_min_mm": 3.3, "wt_max_mm": 8.4}},
        "write_vtu": false
    }))
    .expect("geometry params");
    for level in 1..=4 {
        let dir = tempfile::tempdir().expect("tmp");
        let (inputs, cancel, mut log) = (Inputs::default(), AtomicBool::new(false), Vec::new());
        let mut ctx = Context::new(
            "geometry/case1",
            Some("case1"),
            Some(level),
            &inputs,
            2,
            dir.path(),
            dir.path(),
            &mut log,
            &cancel,
        );
        GeometryStage.run(&g, &mut ctx).expect("geometry");
        let mesh = mefi_mesh::load_tet_mesh(dir.path(), "myocardium").expect("mesh");
        println!(
            "case1 level {level}: {} nodes, {} tets",
            mesh.nodes.len(),
            mesh.tets.len()
        );
        for (name, method) in [
            ("cholesky", Method::Cholesky),
            (
                "cg 1e-10",
                Method::Cg {
                    tol: 1e-10,
                    max_iter: 20_000,
                },
            ),
        ] {
            let o = FibreOptions {
                helix_endo_deg: 60.0,
                helix_epi_deg: -60.0,
                transverse_deg: 0.0,
                apex_isotropic_diameter_mm: 10.0,
                method,
            };
            let t = std::time::Instant::now();
            let f = myocardial_fibres(&mesh, &o).expect("fibres");
            let total = t.elapsed().as_secs_f64();
            for (which, s) in [
                ("transmural", &f.transmural_solve),
                ("apicobasal", &f.apicobasal_solve),
            ] {
                println!(
                    "  {name:<9} {which:<10} assemble {:.3} s  factor {:.3} s  solve {:.3} s  iterations {:?}",
                    s.assemble_s, s.factor_s, s.solve_s, s.iterations
                );
            }
            println!("  {name:<9} both solves + frames: {total:.2} s");
        }
    }
}
