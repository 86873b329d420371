//! Laplace benchmark: `cargo bench -p mefi-fem`.
//!
//! On structured boxes of ~20k, ~60k and ~150k nodes (hexes split into 6 tets), times
//! assembly (element geometry + pattern + stiffness), the Cholesky symbolic+numeric
//! factorization, the Cholesky solve, and PCG(Jacobi) to 1e-10, each sequentially and with two
//! threads, and prints which is faster. The problem: `u = 1` on `x = 0`, `u = 0` on `x = L`,
//! zero flux elsewhere, `D = I`. Boxes are 2:1:1 (a wall-like slab rather than a cube) so the
//! direct solver's fill stays representative of the thin LV wall meshes it will meet.

use std::time::Instant;

use mefi_fem::structured::box_mesh;
use mefi_fem::{Assembler, CholeskySolver, Dirichlet, Par, Preconditioner, pcg, reduce};

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("rayon pool")
}

/// Best of `reps` wall-clock runs of `f`, in seconds, and the last result.
fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..reps {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("reps ≥ 1"))
}

fn row(size: &str, phase: &str, seq: f64, par: f64, note: &str) {
    let faster = if seq <= par { "seq" } else { "2 threads" };
    println!(
        "| {size:>7} | {phase:<30} | {seq:>9.3} | {par:>9.3} | {:>5.2}× | {faster:<9} | {note}",
        seq / par
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (p1, p2) = (pool(1), pool(2));
    println!(
        "mefi-fem Laplace benchmark ({} logical CPUs)",
        std::thread::available_parallelism()?
    );
    println!(
        "| {:>7} | {:<30} | {:>9} | {:>9} | {:>6} | {:<9} | note",
        "nodes", "phase", "seq [s]", "2 thr [s]", "speed", "faster"
    );
    println!(
        "|{:-<9}|{:-<32}|{:-<11}|{:-<11}|{:-<8}|{:-<11}|------",
        "", "", "", "", "", ""
    );
    for n in [[42, 21, 21], [60, 30, 30], [82, 41, 41]] {
        let mesh = box_mesh(n, [2.0, 1.0, 1.0]);
        let size = format!("{}k", (mesh.nodes.len() + 500) / 1000);
        let assemble = || {
            let asm = Assembler::new(&mesh)?;
            let k = asm.stiffness(&1.0)?;
            Ok::<_, mefi_fem::FemError>((asm, k))
        };
        let (ta1, r1) = time(3, || p1.install(assemble));
        let (ta2, r2) = time(3, || p2.install(assemble));
        let ((asm, k), (_, k2)) = (r1?, r2?);
        let same = k
            .val()
            .iter()
            .zip(k2.val())
            .all(|(a, b)| a.to_bits() == b.to_bits());
        row(
            &size,
            "assembly (geometry+pattern+K)",
            ta1,
            ta2,
            &format!("{} tets, bitwise equal: {same}", asm.n_elements()),
        );

        let bc = Dirichlet::new()
            .set(&mesh.node_sets["x_min"], 1.0)
            .set(&mesh.node_sets["x_max"], 0.0);
        let sys = reduce(&k, &vec![0.0; asm.n_nodes()], &bc)?;

        // One factorization alive at a time (nnz(L) reaches ~10⁸ at 150k nodes).
        let cholesky = |par: Par| -> Result<_, mefi_fem::FemError> {
            let (tf, c) = time(1, || CholeskySolver::with_par(&sys.matrix, par));
            let mut c = c?;
            let (tr, r) = time(1, || c.refactor(&sys.matrix));
            r?;
            let (ts, x) = time(3, || c.solve(&sys.rhs));
            Ok((tf, tr, ts, x?, c.factor_nnz()))
        };
        let (tf1, tr1, ts1, x1, nnz_l) = cholesky(Par::Seq)?;
        let (tf2, tr2, ts2, x2, _) = cholesky(Par::rayon(2))?;
        row(
            &size,
            "Cholesky symbolic+numeric",
            tf1,
            tf2,
            &format!("nnz(L) = {nnz_l}"),
        );
        row(
            &size,
            "  numeric only (refactor)",
            tr1,
            tr2,
            "same pattern, symbolic reused",
        );
        let same = x1.iter().zip(&x2).all(|(a, b)| a.to_bits() == b.to_bits());
        row(
            &size,
            "Cholesky solve",
            ts1,
            ts2,
            &format!("Seq vs rayon(2) bitwise equal: {same}"),
        );

        let cg = || {
            pcg(
                &sys.matrix,
                &sys.rhs,
                None,
                1e-10,
                10_000,
                Preconditioner::Jacobi,
            )
        };
        let (tc1, g1) = time(1, || p1.install(cg));
        let (tc2, g2) = time(1, || p2.install(cg));
        let (g1, g2) = (g1?, g2?);
        let same =
            g1.x.iter()
                .zip(&g2.x)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        let dx =
            g1.x.iter()
                .zip(&x1)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        row(
            &size,
            "PCG(Jacobi) to 1e-10",
            tc1,
            tc2,
            &format!(
                "{} it, bitwise equal: {same}, max|x_cg − x_chol| = {dx:.1e}",
                g1.iterations
            ),
        );
        let direct = tf1.min(tf2) + ts1.min(ts2);
        let iterative = tc1.min(tc2);
        println!(
            "| {size:>7} | best: {} ({direct:.3} s Cholesky factor+solve vs {iterative:.3} s PCG)",
            if direct <= iterative {
                "Cholesky"
            } else {
                "PCG"
            }
        );
    }
    Ok(())
}
