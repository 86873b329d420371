use mefi_fluid::verification::schafer_turek::DRAG_EVERY;
use mefi_fluid::verification::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let case = a[1].as_str();
    if case == "full3d" || case == "full2d" || case == "test3d" || case == "test2d" {
        use mefi_validation::Case;
        let size = if case.starts_with("full") { mefi_validation::Size::Full } else { mefi_validation::Size::Test };
        let t = std::time::Instant::now();
        let rows = if case.ends_with("3d") { SchaferTurek3d1z.run(size) } else { SchaferTurek2d2.run(size) }.unwrap();
        print!("{}", mefi_validation::render_table(&rows));
        for r in &rows { println!("{}: {}", r.quantity, r.note); }
        println!("total {:.1} s", t.elapsed().as_secs_f64());
        return;
    }
    let n: usize = a[2].parse().unwrap();
    let u: f64 = a[3].parse().unwrap();
    let f32s = a.get(4).map(|s| s == "f32").unwrap_or(true);
    let max: usize = a.get(5).map(|s| s.parse().unwrap()).unwrap_or(20000);
    let tol: f64 = a.get(6).map(|s| s.parse().unwrap()).unwrap_or(1e-5);
    if case == "3d" {
        let r = if f32s {
            steady_cylinder_3d::<f32>(n, u, tol, max)
        } else {
            steady_cylinder_3d::<f64>(n, u, tol, max)
        };
        match r {
            Ok(r) => {
                for (k, d) in r.drag_history.iter().enumerate() {
                    eprintln!("{} {d:.7}", (k + 1) * DRAG_EVERY);
                }
                println!(
                    "n={} u={} tau={:.4} nodes={} steps={} cD={:.5} cL={:.6} dp={:.5} spread={:.2e} drho_out={:.2e} t={:.1}s",
                    r.cells_per_diameter,
                    r.u_max_lattice,
                    r.tau,
                    r.fluid_nodes,
                    r.steps,
                    r.drag,
                    r.lift,
                    r.pressure_difference_pa,
                    r.drag_spread,
                    r.outlet_drho,
                    r.seconds
                );
            }
            Err(e) => println!("ERR {e}"),
        }
    } else {
        let r = if f32s {
            shedding_cylinder_2d::<f32>(n, u, 4, tol, max)
        } else {
            shedding_cylinder_2d::<f64>(n, u, 4, tol, max)
        };
        println!("{r:?}");
    }
}
