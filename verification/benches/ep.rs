//! The monodomain on case 1's LV (level 3 by default; `MEFI_BENCH_LEVEL=N` for another) with its
//! fibres and the default stimulus: one 600 ms beat at dt = 0.05 ms, with the Cholesky and the CG
//! diffusion solve. Prints node-steps per second and the beat's wall time.
//! `cargo bench -p mefi-verification --bench ep`.

use std::time::Instant;

use mefi_cardiac::{
    CellModel, Conductivities, DiffusionSolver, Monodomain, MonodomainOptions, StimulusRegion,
};

fn main() {
    let level: u32 = std::env::var("MEFI_BENCH_LEVEL")
        .ok()
        .and_then(|l| l.parse().ok())
        .unwrap_or(3);
    let mesh = mefi_verification::lv::fibred_case1(level).expect("case 1 LV with fibres");
    let tensors = Conductivities::default()
        .element_tensors(&mesh)
        .expect("tensors");
    println!(
        "case1 level {level}: {} nodes, {} tets, {} threads",
        mesh.nodes.len(),
        mesh.tets.len(),
        rayon::current_num_threads()
    );
    let solvers = match std::env::var("MEFI_BENCH_SOLVER").as_deref() {
        Ok("cg") => vec![DiffusionSolver::Cg],
        Ok("cholesky") => vec![DiffusionSolver::Cholesky],
        _ => vec![DiffusionSolver::Cg, DiffusionSolver::Cholesky],
    };
    for solver in solvers {
        let stimuli = StimulusRegion::lv_default()
            .iter()
            .map(|s| s.resolve(&mesh).expect("stimulus"))
            .collect();
        let options = MonodomainOptions {
            solver,
            ..Default::default()
        };
        let t = Instant::now();
        let mut m = Monodomain::new(&mesh, &tensors, CellModel::default(), options, stimuli)
            .expect("monodomain");
        let setup = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let beat_ms: f64 = std::env::var("MEFI_BENCH_BEAT_MS")
            .ok()
            .and_then(|b| b.parse().ok())
            .unwrap_or(600.0);
        m.advance_to(beat_ms).expect("beat");
        let beat = t.elapsed().as_secs_f64();
        let node_steps = m.n_nodes() as f64 * m.steps() as f64;
        let p = m.phase_times();
        println!(
            "  {solver:?}: setup (assembly + factorization) {setup:.2} s, factor nnz {}, {beat_ms} ms beat ({} steps) {beat:.1} s, {:.2} M node-steps/s",
            m.factor_nnz(),
            m.steps(),
            node_steps / beat / 1e6
        );
        println!(
            "    reaction {:.1} s, diffusion {:.1} s, update {:.1} s, CG iterations per step {:.1}",
            p.reaction_s,
            p.diffusion_s,
            p.update_s,
            p.cg_iterations as f64 / m.steps() as f64
        );
    }
}
