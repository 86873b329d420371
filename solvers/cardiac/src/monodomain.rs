//! The anisotropic monodomain equation on a P1 tetrahedral mesh, with Aliev–Panfilov reaction,
//! the stretch-activated current and Göktepe–Kuhl active stress.
//!
//! ```text
//! ∂φ/∂t = ∇·(D ∇φ) + I_ion(φ, r)/C_m + I_s + I_stim      in Ω,      (D∇φ)·n = 0 on ∂Ω,
//! D = d_f f⊗f + d_s s⊗s + d_n n⊗n      (mm²/ms; the paper's 0.6 / 0.2 / 0.1)
//! ```
//!
//! written for the dimensionless `u = (φ − φ_r)/β_φ` (see [`crate::kinetics`]), so that D, in
//! mm²/ms, acts on u unchanged and only the reaction carries β_t. Zero flux on every boundary is
//! the natural condition of the weak form.
//!
//! **Time integration: Strang splitting.** One step of Δt is a reaction half step (each node's
//! `(u, r)` ODE by RK4 substeps, the stimulus averaged over the half step so its charge is exact,
//! the stretch-activated current held at its start value), a diffusion step by the θ-scheme
//!
//! ```text
//! (M + θΔt K) uⁿ⁺¹ = (M − (1−θ)Δt K) uⁿ
//! ```
//!
//! (θ = ½: Crank–Nicolson, second order with the splitting; θ = 1: backward Euler), and a second
//! reaction half step. `M` is the lumped (default) or consistent mass and `K` the anisotropic P1
//! stiffness from `mefi-fem`; `M + θΔtK` is solved by warm-started Jacobi CG (the default,
//! faster here) or factored once by sparse Cholesky (symbolic analysis and numeric factor reused
//! for the whole run). With `monotone_diffusion` (the default) K is first made an M-matrix by
//! discrete upwinding, so φ stays within [φ_r, φ_peak] on meshes obtuse in the metric of D.
//! After the step T_a advances by its exact exponential update with φⁿ⁺¹.
//!
//! **Outputs.** Per node: the first activation time (up-crossing of `activation_threshold_mv`,
//! interpolated linearly within the step), the repolarization time (down-crossing of
//! `φ_peak − f·(φ_peak − φ_r)` after the node's peak, f = 0.9 for APD90), the action-potential
//! duration, and the running extremes of φ; the current φ, r and T_a at any step.
//!
//! **Determinism.** Reaction and T_a updates are independent per node; the matrix–vector
//! products, Cholesky (sequential) and CG (fixed-chunk reductions) are thread-count invariant,
//! so runs are byte-identical at any thread count.

use mefi_fem::{Assembler, CholeskySolver, SparseColMat, mul_symmetric};
use mefi_mesh::TetMesh;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::diffusion_cg::{NotConverged, WarmCg};
use crate::error::first_issue;
use crate::{ActiveStress, AlievPanfilov, CardiacError, Stimulus, StretchActivated};

/// The monodomain diffusivities (conductivity over χC_m), mm²/ms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Conductivities {
    pub fiber_mm2_per_ms: f64,
    pub sheet_mm2_per_ms: f64,
    pub normal_mm2_per_ms: f64,
}

impl Default for Conductivities {
    /// The paper's values (Sect. 2.1.3).
    fn default() -> Self {
        Conductivities {
            fiber_mm2_per_ms: 0.6,
            sheet_mm2_per_ms: 0.2,
            normal_mm2_per_ms: 0.1,
        }
    }
}

impl Conductivities {
    pub fn validate(&self) -> Result<(), CardiacError> {
        for (key, v) in [
            ("fiber_mm2_per_ms", self.fiber_mm2_per_ms),
            ("sheet_mm2_per_ms", self.sheet_mm2_per_ms),
            ("normal_mm2_per_ms", self.normal_mm2_per_ms),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(CardiacError::Parameter {
                    key: format!("conductivity.{key}"),
                    value: v,
                    allowed: "a positive diffusivity (mm²/ms)",
                });
            }
        }
        Ok(())
    }

    /// `D = d_f f̂f̂ᵀ + d_s ŝŝᵀ + d_n n̂n̂ᵀ` (directions normalized).
    pub fn tensor(&self, f: [f64; 3], s: [f64; 3], n: [f64; 3]) -> Matrix3<f64> {
        let outer = |v: [f64; 3]| {
            let v = Vector3::from(v).normalize();
            v * v.transpose()
        };
        outer(f) * self.fiber_mm2_per_ms
            + outer(s) * self.sheet_mm2_per_ms
            + outer(n) * self.normal_mm2_per_ms
    }

    /// The orientation average of D, `(d_f + d_s + d_n)/3 · I`: the tensor of an isotropic
    /// microstructure with the same trace.
    pub fn isotropic(&self) -> Matrix3<f64> {
        Matrix3::identity()
            * ((self.fiber_mm2_per_ms + self.sheet_mm2_per_ms + self.normal_mm2_per_ms) / 3.0)
    }

    /// One tensor per element from the fibre stage's cell fields `fiber`, `sheet`,
    /// `sheet_normal` and (optional) `isotropic` (elements flagged 1 get [`Self::isotropic`]).
    pub fn element_tensors(&self, mesh: &TetMesh) -> Result<Vec<Matrix3<f64>>, CardiacError> {
        let vector = |name: &str| {
            mesh.cell_fields
                .iter()
                .find(|f| f.name == name && f.components == 3 && f.values.len() == 3 * mesh.tets.len())
                .map(|f| &f.values)
                .ok_or_else(|| {
                    CardiacError::Mesh(format!(
                        "no 3-component cell field `{name}` with one value per element (the fibers stage writes it)"
                    ))
                })
        };
        let (f, s, n) = (vector("fiber")?, vector("sheet")?, vector("sheet_normal")?);
        let iso = mesh
            .cell_fields
            .iter()
            .find(|f| f.name == "isotropic" && f.components == 1);
        let at = |v: &Vec<f64>, e: usize| [v[3 * e], v[3 * e + 1], v[3 * e + 2]];
        Ok((0..mesh.tets.len())
            .map(|e| {
                if iso.is_some_and(|i| i.values[e] > 0.5) {
                    self.isotropic()
                } else {
                    self.tensor(at(f, e), at(s, e), at(n, e))
                }
            })
            .collect())
    }
}

/// Which mass matrix the diffusion step uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MassMatrix {
    Lumped,
    Consistent,
}

/// How `(M + θΔtK) x = b` is solved. CG is the default: the matrix is mass-dominated, so warm-started
/// Jacobi CG needs a few iterations per step, and on case 1's level-3 LV a 600 ms beat takes
/// 55 s against 110 s with the Cholesky factor (4.3M nonzeros, memory-bound triangular solves;
/// `cargo bench -p mefi-verification --bench ep`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DiffusionSolver {
    /// Sparse Cholesky, factored once for the run.
    Cholesky,
    /// Jacobi-preconditioned CG warm-started from uⁿ.
    Cg,
}

/// Discretization and output options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MonodomainOptions {
    pub dt_ms: f64,
    /// θ of the diffusion step, in [½, 1].
    pub theta: f64,
    pub mass: MassMatrix,
    pub solver: DiffusionSolver,
    /// Relative residual of the CG solve.
    pub cg_tolerance: f64,
    /// The longest RK4 substep of the reaction (ms).
    pub reaction_substep_ms: f64,
    /// Activation time = first up-crossing of this potential (mV); 0 mV as in Niederer et al.
    pub activation_threshold_mv: f64,
    /// Repolarization at `φ_peak − f·(φ_peak − φ_r)`: 0.9 gives APD90.
    pub repolarization_fraction: f64,
    /// Make the stiffness an M-matrix by discrete upwinding (see [`monotone_stiffness`]), so
    /// that the potential cannot under- or overshoot on meshes that are obtuse in the metric of
    /// D. Off, the plain Galerkin stiffness.
    pub monotone_diffusion: bool,
}

impl Default for MonodomainOptions {
    fn default() -> Self {
        MonodomainOptions {
            dt_ms: 0.05,
            theta: 0.5,
            mass: MassMatrix::Lumped,
            solver: DiffusionSolver::Cg,
            cg_tolerance: 1e-10,
            reaction_substep_ms: 0.025,
            activation_threshold_mv: 0.0,
            repolarization_fraction: 0.9,
            monotone_diffusion: true,
        }
    }
}

impl MonodomainOptions {
    pub fn validate(&self) -> Result<(), CardiacError> {
        let bad = |key: &str, value: f64, allowed| {
            Err(CardiacError::Parameter {
                key: key.into(),
                value,
                allowed,
            })
        };
        if !(self.dt_ms > 0.0 && self.dt_ms <= 1.0) {
            return bad("dt_ms", self.dt_ms, "0 < dt_ms ≤ 1 ms");
        }
        if !(0.5..=1.0).contains(&self.theta) {
            return bad("theta", self.theta, "0.5 ≤ theta ≤ 1");
        }
        if !(self.cg_tolerance > 0.0 && self.cg_tolerance < 1e-3) {
            return bad("cg_tolerance", self.cg_tolerance, "0 < cg_tolerance < 1e-3");
        }
        if !(self.reaction_substep_ms > 0.0 && self.reaction_substep_ms.is_finite()) {
            return bad(
                "reaction_substep_ms",
                self.reaction_substep_ms,
                "a positive number of ms",
            );
        }
        if !self.activation_threshold_mv.is_finite() {
            return bad(
                "activation_threshold_mv",
                self.activation_threshold_mv,
                "a finite potential",
            );
        }
        if !(self.repolarization_fraction > 0.0 && self.repolarization_fraction < 1.0) {
            return bad(
                "repolarization_fraction",
                self.repolarization_fraction,
                "0 < f < 1",
            );
        }
        Ok(())
    }
}

/// The cell-level models of a run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CellModel {
    pub kinetics: AlievPanfilov,
    pub stretch_activated: StretchActivated,
    pub active_stress: ActiveStress,
}

impl CellModel {
    pub fn validate(&self) -> Result<(), CardiacError> {
        first_issue("kinetics", self.kinetics.validate())?;
        first_issue("stretch_activated", self.stretch_activated.validate())?;
        first_issue("active_stress", self.active_stress.validate())
    }
}

/// Where a run's time went (seconds, accumulated over the steps) and the CG work.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    /// Both reaction half steps (RK4 per node, stimulus, stretch current).
    pub reaction_s: f64,
    /// The θ-scheme diffusion (explicit product and the solve).
    pub diffusion_s: f64,
    /// Active stress, activation/repolarization detection, extremes, divergence check.
    pub update_s: f64,
    /// CG iterations over all steps (0 with Cholesky).
    pub cg_iterations: u64,
}

/// The factor of `M + θΔtK`, the explicit part `M − (1−θ)Δt K` and the right-hand side.
struct CholeskyStep {
    factor: CholeskySolver,
    explicit: SparseColMat<usize, f64>,
    rhs: Vec<f64>,
}

enum Linear {
    Cholesky(Box<CholeskyStep>),
    Cg(Box<WarmCg>),
}

/// A monodomain simulation in progress.
pub struct Monodomain {
    cell: CellModel,
    options: MonodomainOptions,
    stimuli: Vec<Stimulus>,
    linear: Linear,
    lumped_mass: Vec<f64>,
    u: Vec<f64>,
    r: Vec<f64>,
    active_stress_kpa: Vec<f64>,
    time_scale_ms: Vec<f64>,
    stretch: Vec<f64>,
    activation_ms: Vec<f64>,
    repolarization_ms: Vec<f64>,
    peak_mv: Vec<f64>,
    phi_min_mv: f64,
    phi_max_mv: f64,
    stim_current: Vec<f64>,
    phi_before: Vec<f64>,
    step: u64,
    substeps: usize,
    upwinded: usize,
    times: PhaseTimes,
}

/// Nodes per rayon task in the per-node loops (fixed, so the work split does not depend on the
/// pool; results would not anyway, as nodes are independent).
const NODE_CHUNK: usize = 1024;

impl Monodomain {
    /// Assembles and factors the diffusion operator on `mesh` with one diffusivity tensor per
    /// element (`tensors`, e.g. [`Conductivities::element_tensors`]), and sets the rest state
    /// (u = r = T_a = 0; initial-potential stimuli applied).
    pub fn new(
        mesh: &TetMesh,
        tensors: &[Matrix3<f64>],
        cell: CellModel,
        options: MonodomainOptions,
        stimuli: Vec<Stimulus>,
    ) -> Result<Monodomain, CardiacError> {
        cell.validate()?;
        options.validate()?;
        let n = mesh.nodes.len();
        for s in &stimuli {
            if s.weights.len() != s.nodes.len() {
                return Err(CardiacError::Mesh(format!(
                    "stimulus `{}` has {} weights for {} nodes",
                    s.name,
                    s.weights.len(),
                    s.nodes.len()
                )));
            }
            if let Some(&bad) = s.nodes.iter().find(|&&v| v as usize >= n) {
                return Err(CardiacError::Mesh(format!(
                    "stimulus `{}` names node {bad}, but the mesh has {n} nodes",
                    s.name
                )));
            }
        }
        let assembler = Assembler::new(mesh)?;
        let mut k = assembler.stiffness(tensors)?;
        let upwinded = if options.monotone_diffusion {
            monotone_stiffness(&mut k)
        } else {
            0
        };
        let m = assembler.mass(options.mass == MassMatrix::Lumped);
        let dt = options.dt_ms;
        let combine = |wk: f64| {
            let mut a = m.clone();
            for (a, k) in a.val_mut().iter_mut().zip(k.val()) {
                *a += wk * k;
            }
            a
        };
        let implicit = combine(options.theta * dt);
        let lumped_mass = assembler.lumped_mass();
        let linear = match options.solver {
            DiffusionSolver::Cholesky => Linear::Cholesky(Box::new(CholeskyStep {
                factor: CholeskySolver::new(&implicit)?,
                explicit: combine(-(1.0 - options.theta) * dt),
                rhs: vec![0.0; n],
            })),
            DiffusionSolver::Cg => {
                let mut kdt = k.clone();
                kdt.val_mut().iter_mut().for_each(|v| *v *= dt);
                Linear::Cg(Box::new(WarmCg::new(
                    implicit,
                    kdt,
                    lumped_mass.clone(),
                    options.theta,
                    options.cg_tolerance,
                )))
            }
        };
        let beta0 = cell.kinetics.time_scale_ms;
        let mut u = vec![0.0; n];
        for s in &stimuli {
            if let Some(phi) = s.initial_potential_mv {
                for (&v, &w) in s.nodes.iter().zip(&s.weights) {
                    u[v as usize] = w * cell.kinetics.dimensionless(phi);
                }
            }
        }
        let substeps = ((0.5 * dt / options.reaction_substep_ms).ceil() as usize).max(1);
        let phi0: Vec<f64> = u.iter().map(|&u| cell.kinetics.potential_mv(u)).collect();
        let (phi_min_mv, phi_max_mv) = phi0
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &p| {
                (a.min(p), b.max(p))
            });
        Ok(Monodomain {
            lumped_mass,
            linear,
            u,
            r: vec![0.0; n],
            active_stress_kpa: vec![0.0; n],
            time_scale_ms: vec![beta0; n],
            stretch: vec![1.0; n],
            activation_ms: vec![f64::NAN; n],
            repolarization_ms: vec![f64::NAN; n],
            peak_mv: vec![f64::NAN; n],
            phi_min_mv,
            phi_max_mv,
            stim_current: vec![0.0; n],
            phi_before: phi0,
            step: 0,
            substeps,
            upwinded,
            times: PhaseTimes::default(),
            cell,
            options,
            stimuli,
        })
    }

    pub fn n_nodes(&self) -> usize {
        self.u.len()
    }

    /// The time reached (ms).
    pub fn time_ms(&self) -> f64 {
        self.step as f64 * self.options.dt_ms
    }

    pub fn steps(&self) -> u64 {
        self.step
    }

    pub fn options(&self) -> &MonodomainOptions {
        &self.options
    }

    pub fn cell(&self) -> &CellModel {
        &self.cell
    }

    /// Where the time went so far.
    pub fn phase_times(&self) -> PhaseTimes {
        self.times
    }

    /// The number of off-diagonal stiffness pairs that discrete upwinding changed (0 when
    /// `monotone_diffusion` is off or the mesh is non-obtuse in the metric of D).
    pub fn upwinded_pairs(&self) -> usize {
        self.upwinded
    }

    /// Nonzeros of the Cholesky factor (0 with CG).
    pub fn factor_nnz(&self) -> usize {
        match &self.linear {
            Linear::Cholesky(step) => step.factor.factor_nnz(),
            Linear::Cg(_) => 0,
        }
    }

    /// Sets the fibre stretch λ per node (from the mechanics; 1 = unloaded).
    pub fn set_fiber_stretch(&mut self, lambda: &[f64]) -> Result<(), CardiacError> {
        if lambda.len() != self.u.len() {
            return Err(CardiacError::Mesh(format!(
                "fibre stretch has {} values for {} nodes",
                lambda.len(),
                self.u.len()
            )));
        }
        if let Some(i) = lambda.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(CardiacError::Mesh(format!(
                "fibre stretch at node {i} is {}, expected a positive number",
                lambda[i]
            )));
        }
        self.stretch.copy_from_slice(lambda);
        Ok(())
    }

    /// Replaces the dimensionless potential before the first step (e.g. an exact travelling
    /// wave for a verification).
    pub fn set_initial_u(&mut self, u: &[f64]) -> Result<(), CardiacError> {
        if self.step != 0 || u.len() != self.u.len() || u.iter().any(|v| !v.is_finite()) {
            return Err(CardiacError::Mesh(format!(
                "initial potential: {} finite values are needed before the first step (got {} at step {})",
                self.u.len(),
                u.len(),
                self.step
            )));
        }
        self.u.copy_from_slice(u);
        let k = &self.cell.kinetics;
        let (lo, hi) = u
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &u| {
                (a.min(k.potential_mv(u)), b.max(k.potential_mv(u)))
            });
        self.phi_min_mv = lo;
        self.phi_max_mv = hi;
        Ok(())
    }

    /// The dimensionless potential u per node.
    pub fn u(&self) -> &[f64] {
        &self.u
    }

    /// The recovery variable r per node.
    pub fn recovery(&self) -> &[f64] {
        &self.r
    }

    /// φ per node (mV).
    pub fn potential_mv(&self) -> Vec<f64> {
        self.u
            .iter()
            .map(|&u| self.cell.kinetics.potential_mv(u))
            .collect()
    }

    /// The volume average of φ (mV), by the lumped mass.
    pub fn mean_potential_mv(&self) -> f64 {
        let k = &self.cell.kinetics;
        weighted_mean(&self.lumped_mass, self.u.iter().map(|&u| k.potential_mv(u)))
    }

    /// T_a per node (kPa).
    pub fn active_stress_kpa(&self) -> &[f64] {
        &self.active_stress_kpa
    }

    /// The volume average of T_a (kPa).
    pub fn mean_active_stress_kpa(&self) -> f64 {
        weighted_mean(&self.lumped_mass, self.active_stress_kpa.iter().copied())
    }

    /// The first activation time per node (ms; NaN where not activated yet).
    pub fn activation_times_ms(&self) -> &[f64] {
        &self.activation_ms
    }

    /// The repolarization time per node (ms; NaN where not repolarized yet).
    pub fn repolarization_times_ms(&self) -> &[f64] {
        &self.repolarization_ms
    }

    /// The action-potential duration per node (repolarization − activation, ms; NaN where
    /// either is missing).
    pub fn apd_ms(&self) -> Vec<f64> {
        self.repolarization_ms
            .iter()
            .zip(&self.activation_ms)
            .map(|(r, a)| r - a)
            .collect()
    }

    /// The lowest and highest φ (mV) any node has had so far (sampled at step ends).
    pub fn potential_range_mv(&self) -> (f64, f64) {
        (self.phi_min_mv, self.phi_max_mv)
    }

    /// Clears the activation, repolarization and peak records (for the next beat).
    pub fn begin_beat(&mut self) {
        self.activation_ms.fill(f64::NAN);
        self.repolarization_ms.fill(f64::NAN);
        self.peak_mv.fill(f64::NAN);
    }

    /// Advances until `time_ms() ≥ t_end_ms` (to the nearest step).
    pub fn advance_to(&mut self, t_end_ms: f64) -> Result<(), CardiacError> {
        let target = (t_end_ms / self.options.dt_ms - 1e-9).ceil().max(0.0) as u64;
        while self.step < target {
            self.advance()?;
        }
        Ok(())
    }

    /// One Strang step of Δt.
    pub fn advance(&mut self) -> Result<(), CardiacError> {
        let dt = self.options.dt_ms;
        let t0 = self.time_ms();
        let k = &self.cell.kinetics;
        self.phi_before
            .par_chunks_mut(NODE_CHUNK)
            .zip(self.u.par_chunks(NODE_CHUNK))
            .for_each(|(p, u)| {
                p.iter_mut()
                    .zip(u)
                    .for_each(|(p, &u)| *p = k.potential_mv(u))
            });
        let clock = std::time::Instant::now();
        self.react(t0, 0.5 * dt);
        let reacted = clock.elapsed().as_secs_f64();
        self.diffuse()?;
        let diffused = clock.elapsed().as_secs_f64();
        self.react(t0 + 0.5 * dt, 0.5 * dt);
        let reacted_again = clock.elapsed().as_secs_f64();
        self.step += 1;
        let result = self.after_step(t0);
        let done = clock.elapsed().as_secs_f64();
        self.times.reaction_s += reacted + (reacted_again - diffused);
        self.times.diffusion_s += diffused - reacted;
        self.times.update_s += done - reacted_again;
        result
    }

    /// The reaction over `[t, t + h]` at every node.
    fn react(&mut self, t: f64, h: f64) {
        let vscale = self.cell.kinetics.potential_scale_mv;
        let mut stimulated = false;
        for s in &self.stimuli {
            let on = s.overlap_ms(t, t + h);
            if on > 0.0 {
                if !stimulated {
                    self.stim_current.fill(0.0);
                    stimulated = true;
                }
                let i = s.amplitude_mv_per_ms * on / h / vscale;
                for (&v, &w) in s.nodes.iter().zip(&s.weights) {
                    self.stim_current[v as usize] += i * w;
                }
            }
        }
        let cell = &self.cell;
        let stim = &self.stim_current;
        let substeps = self.substeps;
        self.u
            .par_chunks_mut(NODE_CHUNK)
            .zip(self.r.par_chunks_mut(NODE_CHUNK))
            .enumerate()
            .for_each(|(c, (us, rs))| {
                let base = c * NODE_CHUNK;
                for (j, (u, r)) in us.iter_mut().zip(rs).enumerate() {
                    let i = base + j;
                    let phi = cell.kinetics.potential_mv(*u);
                    let sac = cell.stretch_activated.current_mv_per_ms(
                        phi,
                        self.stretch[i],
                        t,
                        self.activation_ms[i],
                    );
                    let ext = sac / vscale + if stimulated { stim[i] } else { 0.0 };
                    cell.kinetics
                        .advance(u, r, self.time_scale_ms[i], ext, h, substeps);
                }
            });
    }

    /// The θ-scheme diffusion step.
    fn diffuse(&mut self) -> Result<(), CardiacError> {
        match &mut self.linear {
            Linear::Cholesky(step) => {
                let CholeskyStep {
                    factor,
                    explicit,
                    rhs,
                } = step.as_mut();
                mul_symmetric(explicit, &self.u, rhs);
                factor.solve_in_place(rhs)?;
                std::mem::swap(&mut self.u, rhs);
            }
            Linear::Cg(cg) => {
                let iterations =
                    cg.solve(&mut self.u, 1000)
                        .map_err(
                            |NotConverged(iterations, residual)| CardiacError::Diverged {
                                step: self.step + 1,
                                t_ms: self.time_ms() + self.options.dt_ms,
                                residual,
                                detail: format!(
                                    "diffusion CG did not reach {:e} in {iterations} iterations",
                                    self.options.cg_tolerance
                                ),
                            },
                        )?;
                self.times.cg_iterations += iterations as u64;
            }
        }
        Ok(())
    }

    /// Active stress, activation/repolarization detection, extremes, and the divergence check.
    fn after_step(&mut self, t0: f64) -> Result<(), CardiacError> {
        let dt = self.options.dt_ms;
        let cell = &self.cell;
        let threshold = self.options.activation_threshold_mv;
        let fraction = self.options.repolarization_fraction;
        let rest = cell.kinetics.rest_potential_mv;
        let n = self.u.len();
        let chunks = n.div_ceil(NODE_CHUNK);
        // Per chunk: (min φ, max φ, first non-finite or runaway node).
        let stats: Vec<(f64, f64, Option<usize>)> = self
            .active_stress_kpa
            .par_chunks_mut(NODE_CHUNK)
            .zip(self.activation_ms.par_chunks_mut(NODE_CHUNK))
            .zip(self.repolarization_ms.par_chunks_mut(NODE_CHUNK))
            .zip(self.peak_mv.par_chunks_mut(NODE_CHUNK))
            .zip(self.time_scale_ms.par_chunks_mut(NODE_CHUNK))
            .enumerate()
            .map(|(c, ((((ta, act), rep), peak), beta))| {
                let base = c * NODE_CHUNK;
                let mut lo = f64::INFINITY;
                let mut hi = f64::NEG_INFINITY;
                let mut bad = None;
                for j in 0..ta.len() {
                    let i = base + j;
                    let u = self.u[i];
                    if !(u.is_finite() && u.abs() < 10.0 && self.r[i].is_finite()) {
                        bad.get_or_insert(i);
                        continue;
                    }
                    let phi = cell.kinetics.potential_mv(u);
                    let before = self.phi_before[i];
                    lo = lo.min(phi);
                    hi = hi.max(phi);
                    ta[j] = cell.active_stress.advance(ta[j], phi, dt);
                    if act[j].is_nan() {
                        if before < threshold && phi >= threshold {
                            act[j] = t0 + dt * (threshold - before) / (phi - before);
                            beta[j] = cell.kinetics.time_scale_after(act[j]);
                            peak[j] = phi;
                        }
                    } else if rep[j].is_nan() {
                        peak[j] = peak[j].max(phi);
                        let level = peak[j] - fraction * (peak[j] - rest);
                        if before > level && phi <= level {
                            rep[j] = t0 + dt * (before - level) / (before - phi);
                        }
                    }
                }
                (lo, hi, bad)
            })
            .collect();
        debug_assert_eq!(stats.len(), chunks);
        for (lo, hi, bad) in stats {
            if let Some(i) = bad {
                return Err(CardiacError::Diverged {
                    step: self.step,
                    t_ms: self.time_ms(),
                    residual: self.u[i].abs(),
                    detail: format!(
                        "potential at node {i} is u = {} (r = {}): not finite or |u| ≥ 10",
                        self.u[i], self.r[i]
                    ),
                });
            }
            self.phi_min_mv = self.phi_min_mv.min(lo);
            self.phi_max_mv = self.phi_max_mv.max(hi);
        }
        Ok(())
    }
}

/// Discrete upwinding of a symmetric stiffness (Kuzmin, Shashkov & Svyatskiy 2009, "A constrained
/// finite element method satisfying the discrete maximum principle for anisotropic diffusion
/// problems", J Comput Phys 228:3448, the low-order operator of their Sect. 3): every positive
/// off-diagonal `K_ij > 0` — an edge obtuse in the metric of D — is removed and added to the two
/// diagonals, `K ← K − K_ij (e_i − e_j)(e_i − e_j)ᵀ`... with the sign that keeps row sums zero:
/// `K_ii += K_ij, K_jj += K_ij, K_ij = K_ji = 0`. The result is a symmetric M-matrix with the
/// same null space (constants), so with the lumped mass and θ = 1 the scheme satisfies the
/// discrete maximum principle (for θ = ½ also when `Δt·K_ii ≤ 2m_i`). On meshes without such
/// edges (the structured Kuhn meshes with axis-aligned D) nothing changes. Returns the number of
/// pairs changed.
pub fn monotone_stiffness(k: &mut SparseColMat<usize, f64>) -> usize {
    let n = k.ncols();
    let col_ptr = k.symbolic().col_ptr().to_vec();
    let row_idx = k.symbolic().row_idx().to_vec();
    let diag: Vec<usize> = (0..n)
        .map(|j| {
            (col_ptr[j]..col_ptr[j + 1])
                .find(|&p| row_idx[p] == j)
                .expect("the assembler's pattern has every diagonal")
        })
        .collect();
    let values = k.val_mut();
    let mut changed = 0;
    for j in 0..n {
        for p in col_ptr[j]..col_ptr[j + 1] {
            let i = row_idx[p];
            if i != j && values[p] > 0.0 {
                // Column j, row i: the (i, j) entry; its mirror (j, i) is visited in column i.
                let v = values[p];
                values[p] = 0.0;
                values[diag[j]] += v;
                if i > j {
                    changed += 1;
                }
            }
        }
    }
    changed
}

fn weighted_mean(w: &[f64], v: impl Iterator<Item = f64>) -> f64 {
    let (s, ws) = w
        .iter()
        .zip(v)
        .fold((0.0, 0.0), |(s, ws), (w, v)| (s + w * v, ws + w));
    s / ws
}

#[cfg(test)]
mod tests {
    use super::*;
    use mefi_fem::structured::box_mesh;

    fn bar(n: usize, theta: f64, mass: MassMatrix, solver: DiffusionSolver) -> Monodomain {
        let mesh = box_mesh([n, 1, 1], [10.0, 0.5, 0.5]);
        let d = Conductivities::default();
        let tensors =
            vec![d.tensor([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]); mesh.tets.len()];
        let mut s = crate::StimulusRegion::named("left");
        s.box_mm = Some([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]]);
        let stim = s.resolve(&mesh).unwrap();
        let options = MonodomainOptions {
            theta,
            mass,
            solver,
            ..Default::default()
        };
        Monodomain::new(&mesh, &tensors, CellModel::default(), options, vec![stim]).unwrap()
    }

    #[test]
    fn a_stimulated_bar_activates_end_to_end_and_stays_in_range() {
        let mut m = bar(40, 0.5, MassMatrix::Lumped, DiffusionSolver::Cholesky);
        m.advance_to(60.0).unwrap();
        let act = m.activation_times_ms();
        assert!(act.iter().all(|t| t.is_finite()), "every node activates");
        let (lo, hi) = m.potential_range_mv();
        assert!(lo >= -80.5 && hi <= 21.0, "range {lo}..{hi}");
        assert!(m.mean_active_stress_kpa() > 10.0);
    }

    /// Cholesky and CG (and lumped/consistent, θ = ½/1) solve the same scheme: the activation
    /// times agree to the CG tolerance (lumped vs consistent and θ differ by discretization).
    #[test]
    fn solvers_agree_and_variants_are_close() {
        let run = |theta, mass, solver| {
            let mut m = bar(40, theta, mass, solver);
            m.advance_to(30.0).unwrap();
            m.activation_times_ms()[40]
        };
        let chol = run(0.5, MassMatrix::Lumped, DiffusionSolver::Cholesky);
        let cg = run(0.5, MassMatrix::Lumped, DiffusionSolver::Cg);
        assert!((chol - cg).abs() < 1e-6, "{chol} vs {cg}");
        let consistent = run(0.5, MassMatrix::Consistent, DiffusionSolver::Cholesky);
        let euler = run(1.0, MassMatrix::Lumped, DiffusionSolver::Cholesky);
        for other in [consistent, euler] {
            assert!((chol - other).abs() / chol < 0.1, "{chol} vs {other}");
        }
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    let mut m = bar(40, 0.5, MassMatrix::Lumped, DiffusionSolver::Cg);
                    m.advance_to(20.0).unwrap();
                    (m.u().to_vec(), m.activation_times_ms().to_vec())
                })
        };
        let (u1, a1) = run(1);
        let (u3, a3) = run(3);
        assert!(u1.iter().zip(&u3).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(a1.iter().zip(&a3).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn divergence_is_reported_with_the_step() {
        let mesh = box_mesh([4, 1, 1], [1.0, 0.5, 0.5]);
        let tensors = vec![Matrix3::identity() * 0.1; mesh.tets.len()];
        let mut s = crate::StimulusRegion::named("huge");
        s.amplitude_mv_per_ms = 1e6;
        let stim = s.resolve(&mesh).unwrap();
        let mut m = Monodomain::new(
            &mesh,
            &tensors,
            CellModel::default(),
            MonodomainOptions::default(),
            vec![stim],
        )
        .unwrap();
        let e = m.advance_to(5.0).unwrap_err().to_string();
        assert!(e.contains("diverged at step 1"), "{e}");
    }

    /// Discrete upwinding gives an M-matrix with zero row sums, and leaves a Kuhn box with an
    /// axis-aligned tensor (the verification meshes) untouched.
    #[test]
    fn monotone_stiffness_is_an_m_matrix_with_zero_row_sums() {
        let mut mesh = box_mesh([4, 4, 4], [2.0, 2.0, 2.0]);
        let axis =
            Conductivities::default().tensor([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        let a = Assembler::new(&mesh).unwrap();
        let mut k = a.stiffness(&axis).unwrap();
        assert_eq!(monotone_stiffness(&mut k), 0);
        mefi_fem::structured::jitter_interior(&mut mesh, 0.05, 7);
        let rotated =
            Conductivities::default().tensor([1.0, 1.0, 0.0], [-1.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        let a = Assembler::new(&mesh).unwrap();
        let mut k = a.stiffness(&rotated).unwrap();
        assert!(monotone_stiffness(&mut k) > 0);
        let ones = vec![1.0; a.n_nodes()];
        let mut y = vec![0.0; a.n_nodes()];
        mul_symmetric(&k, &ones, &mut y);
        assert!(y.iter().all(|v| v.abs() < 1e-12), "row sums stay zero");
        let (cp, ri) = (k.symbolic().col_ptr(), k.symbolic().row_idx());
        for j in 0..a.n_nodes() {
            let (rows, vals) = (&ri[cp[j]..cp[j + 1]], &k.val()[cp[j]..cp[j + 1]]);
            for (&i, &v) in rows.iter().zip(vals) {
                assert!(i == j || v <= 0.0, "off-diagonal ({i}, {j}) = {v} > 0");
            }
        }
    }

    #[test]
    fn bad_options_name_the_key() {
        let o = MonodomainOptions {
            theta: 0.2,
            ..Default::default()
        };
        assert!(o.validate().unwrap_err().to_string().contains("`theta`"));
    }
}
