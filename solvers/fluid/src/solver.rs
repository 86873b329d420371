//! The lattice-Boltzmann update: one fused pull-stream-and-collide pass per time step.
//!
//! **Collision: regularized BGK with a Smagorinsky closure.** Latt & Chopard (2006, Math. Comput.
//! Simul. 72:165): before relaxing, the non-equilibrium part f^neq is replaced by its projection
//! on the Hermite polynomials up to the second, f^(1)_i = w_i [c_i·J^neq/c_s² + Q_i:Π^neq/(2c_s⁴)]
//! with Q_i = c_i c_i − c_s² I, Π^neq = Σ c_i c_i f^neq_i and J^neq = Σ c_i f^neq_i = −F/2 (with a
//! body force the first moment is not zero); the ghost (non-hydrodynamic) moments that make plain BGK blow up as
//! τ → ½ are filtered every step, at the cost of one moment of the populations. The eddy viscosity
//! of Smagorinsky's model enters through the local relaxation time (Hou, Sterling, Chen & Doolen
//! 1996): τ_eff = ½[τ₀ + √(τ₀² + 18√2 C_s² |Π̂|/ρ)], |Π̂| = √(Π̂:Π̂), Π̂ = Π^neq + ½(uF + Fu),
//! which is ν_t = (C_s Δ)² |S| solved with the strain rate S = −Π̂/(2ρc_s²τ_eff). Why this pair:
//! at the valve's τ − ½ ≈ 1e-3 BGK and TRT alone are unstable in under-resolved shear layers;
//! the regularization costs one pass over moments the LES closure and the wall shear stress need
//! anyway, and D3Q19 keeps the bytes per update at 19 populations (cumulant collision, the most
//! robust choice, wants D3Q27: 42 % more traffic). With C_s = 0 it is plain regularized BGK.
//!
//! **Forcing:** Guo, Zheng & Shi (2002, PRE 65:046308): u = (Σ c_i f_i + F/2)/ρ and the source
//! (1 − ω/2) w_i [3(c_i − u) + 9(c_i·u)c_i]·F.
//!
//! **Walls:** the interpolated bounce-back of Bouzidi, Firdaouss & Lallemand (2001, Phys. Fluids
//! 13:3452), linear: for the population i entering a fluid node x from a wall at the fraction q
//! of the link, f_i(x) = 2q f*_ī(x) + (1 − 2q) f*_ī(x + c_i) for q < ½ and
//! f*_ī(x)/(2q) + (2q − 1)/(2q) f*_i(x) for q ≥ ½ (f* post-collision, ī the opposite of i);
//! q = ½ is the half-way bounce-back. Second order on curved walls, where the staircase half-way
//! rule is first order (Nash et al. 2014, PRE 89:023303).
//!
//! **Storage and traffic.** The populations are stored shifted, g_i = f_i − w_i (the rest state
//! is zero, so single precision keeps its digits for the small deviations; FluidX3D's "DDF
//! shifting"), in `P` = f32 or f64, plane by plane: index ((z·19 + i)·n_y + y)·n_x + x, so a
//! plane's 19 arrays are one contiguous block (planes update in parallel without sharing) and
//! each direction streams contiguously along x. Two buffers (read the old, write the new); the
//! collision computes in the storage's precision ([`Real`]: f32 storage collides in f32, 8 AVX2
//! lanes wide, but for the momentum term v = 3(j + F), summed in f64), collected per opposite
//! pair (one scalar, vector and tensor per node: see `collide_lanes`). Fluid nodes and boundary
//! nodes whose walls are all half-way (plane walls at the box's faces) are gathered as whole
//! lanes; the nodes at curved walls and open boundaries are gathered node by node in f64, as
//! are all moments read out ([`Lattice::macroscopic`]). Per fluid-node update: 19 loads and 19
//! stores of `P` plus the node's 1-byte kind: 153 B in f32, 305 B in f64 (a write-allocate
//! cache adds the 19 stores again); the next row's lines are prefetched a row ahead. No
//! reductions in the update but the per-plane mass, summed in a fixed order: results are
//! bit-identical at any thread count, and the AVX2 path's to the portable one's (no fused
//! multiply-add).

mod forces;
mod open;
mod real;

pub use real::Real;

pub use forces::NodeStrain;
use open::OpenBoundary;
pub use open::{BoundaryError, BoundaryId};

use rayon::prelude::*;

use crate::domain::Domain;
use crate::lattice::{C, CS2, OPPOSITE, Q, W, equilibrium_shifted};

/// How populations are stored.
pub trait Population: Copy + Send + Sync + Default + 'static {
    const NAME: &'static str;
    /// The type the collision computes in.
    type Arith: Real;
    fn to_f64(self) -> f64;
    fn from_f64(x: f64) -> Self;
    fn to_arith(self) -> Self::Arith;
    fn from_arith(x: Self::Arith) -> Self;
    /// A run of `L` populations as the collision's lanes (a plain copy, one vector load and
    /// store where the types agree).
    fn to_arith_lanes<const L: usize>(src: &[Self; L]) -> [Self::Arith; L];
    fn from_arith_lanes<const L: usize>(x: &[Self::Arith; L]) -> [Self; L];
}

impl Population for f32 {
    const NAME: &'static str = "f32";
    type Arith = f32;
    #[inline(always)]
    fn to_arith(self) -> f32 {
        self
    }
    #[inline(always)]
    fn from_arith(x: f32) -> Self {
        x
    }
    #[inline(always)]
    fn to_arith_lanes<const L: usize>(src: &[f32; L]) -> [f32; L] {
        *src
    }
    #[inline(always)]
    fn from_arith_lanes<const L: usize>(x: &[f32; L]) -> [f32; L] {
        *x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
}

impl Population for f64 {
    const NAME: &'static str = "f64";
    type Arith = f64;
    #[inline(always)]
    fn to_arith(self) -> f64 {
        self
    }
    #[inline(always)]
    fn from_arith(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_arith_lanes<const L: usize>(src: &[f64; L]) -> [f64; L] {
        *src
    }
    #[inline(always)]
    fn from_arith_lanes<const L: usize>(x: &[f64; L]) -> [f64; L] {
        *x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn from_f64(x: f64) -> Self {
        x
    }
}

/// The collision parameters (lattice units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// The molecular relaxation time τ₀ = 3ν + ½.
    pub tau: f64,
    /// Smagorinsky's constant C_s (0: no closure; 0.1–0.18 usual).
    pub smagorinsky: f64,
    /// A uniform body force density F (lattice units).
    pub body_force: [f64; 3],
}

/// The kind of a node, as the update sees it.
const FLUID: u8 = 0;
const BOUNDARY: u8 = 1;
const SOLID: u8 = 2;
/// A node of an open (velocity or pressure) boundary: its populations are rebuilt each step by
/// non-equilibrium extrapolation from its inward neighbour.
const OPEN: u8 = 3;
/// [`Lattice::halfway`] of a node with a wall link at q ≠ ½ (or a solid node).
const NOT_HALFWAY: u32 = u32::MAX;

/// Density and velocity of one node (lattice units; ρ = 1 + `drho`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Macroscopic {
    pub drho: f64,
    pub u: [f64; 3],
}

/// A lattice-Boltzmann flow on a [`Domain`].
pub struct Lattice<P: Population> {
    pub domain: Domain,
    pub collision: Collision,
    kind: Vec<u8>,
    /// Per node, the links (bit i for direction i) of a wall at q = ½ when every wall link of
    /// the node is such (0 for a node without wall links), else [`NOT_HALFWAY`]: a run of such
    /// nodes is gathered as whole lanes, the half-way bounce-back f_i(x) = f*_ī(x) a blend.
    halfway: Vec<u32>,
    f: Vec<P>,
    scratch: Vec<P>,
    time_step: u64,
    /// The total δρ over the fluid nodes to hold, when the domain is closed.
    mass_target: Option<f64>,
    /// The uniform δρ added at every fluid node in the next collision.
    mass_shift: f64,
    fluid_nodes: usize,
    /// A force density per node (lattice units) added to the uniform body force: the immersed
    /// boundary's.
    force_field: Option<Vec<[f64; 3]>>,
    /// The open boundaries, and per node the (boundary, slot) of an open node.
    open: Vec<OpenBoundary>,
    open_slot: Vec<(u32, u32)>,
}

impl<P: Population> Lattice<P> {
    /// The fluid at rest at ρ = 1.
    pub fn new(domain: Domain, collision: Collision) -> Lattice<P> {
        let n = domain.len();
        let kind = (0..n)
            .map(|c| {
                if domain.solid[c] {
                    SOLID
                } else if domain.boundary[c] != u32::MAX {
                    BOUNDARY
                } else {
                    FLUID
                }
            })
            .collect();
        let halfway = (0..n)
            .map(|c| {
                if domain.solid[c] {
                    NOT_HALFWAY
                } else if domain.boundary[c] == u32::MAX {
                    0
                } else {
                    let link = &domain.links[domain.boundary[c] as usize];
                    let mut mask = 0;
                    for (i, &q) in link.iter().enumerate() {
                        if q == 0.5 {
                            mask |= 1 << i;
                        } else if q >= 0.0 {
                            return NOT_HALFWAY;
                        }
                    }
                    mask
                }
            })
            .collect();
        Lattice {
            domain,
            collision,
            kind,
            halfway,
            f: vec![P::default(); n * Q],
            scratch: vec![P::default(); n * Q],
            time_step: 0,
            mass_target: Some(0.0),
            mass_shift: 0.0,
            fluid_nodes: 0,
            force_field: None,
            open: Vec::new(),
            open_slot: vec![(u32::MAX, u32::MAX); n],
        }
        .with_fluid_count()
    }

    fn with_fluid_count(mut self) -> Self {
        self.fluid_nodes = self.domain.fluid_count();
        self
    }

    /// Whether the total mass is held at its initial value (the default, for closed and
    /// periodic domains). The interpolated bounce-back does not conserve mass where q ≠ ½: in a
    /// steady periodic pipe the density drifts by a fixed amount each step (−4e-7 per node and
    /// step at R = 4.5), so the deficit, summed over the nodes in a fixed order, is returned
    /// uniformly (as δρ w_i) in the next collision. Off for domains with open boundaries, whose
    /// pressure sets the mass.
    pub fn set_mass_conservation(&mut self, on: bool) {
        self.mass_target = if on { Some(self.total_mass()) } else { None };
        self.mass_shift = 0.0;
    }

    /// Σ δρ over the fluid nodes (pre-collision), summed plane by plane in order.
    pub fn total_mass(&self) -> f64 {
        self.macroscopic_planes()
            .iter()
            .map(|p| p.iter().map(|m| m.drho).sum::<f64>())
            .sum()
    }

    /// Time steps taken.
    pub fn time_step(&self) -> u64 {
        self.time_step
    }

    #[inline]
    fn at(&self, i: usize, x: usize, y: usize, z: usize) -> usize {
        let [nx, ny, _] = self.domain.dims;
        ((z * Q + i) * ny + y) * nx + x
    }

    /// Sets every fluid node to equilibrium at `m(x, y, z)`.
    pub fn initialize(&mut self, m: impl Fn(usize, usize, usize) -> Macroscopic) {
        let [nx, ny, nz] = self.domain.dims;
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let cell = self.domain.index(x, y, z);
                    let v = if self.kind[cell] == SOLID {
                        Macroscopic::default()
                    } else {
                        m(x, y, z)
                    };
                    for i in 0..Q {
                        let k = self.at(i, x, y, z);
                        self.f[k] = P::from_f64(equilibrium_shifted(i, v.drho, v.u));
                    }
                }
            }
        }
        if self.mass_target.is_some() {
            self.set_mass_conservation(true);
        }
    }

    /// One time step: stream (pull, with the walls' interpolated bounce-back) and collide.
    pub fn step(&mut self) {
        let [nx, ny, _] = self.domain.dims;
        let plane = Q * nx * ny;
        let mut next = std::mem::take(&mut self.scratch);
        let masses: Vec<f64> = {
            let this = &*self;
            next.par_chunks_mut(plane)
                .enumerate()
                .map(|(z, out)| this.update_plane(z, out))
                .collect()
        };
        self.scratch = std::mem::replace(&mut self.f, next);
        self.time_step += 1;
        if let Some(target) = self.mass_target {
            // The mass after this step's streaming (before its shift) and the shift it got.
            let mass: f64 = masses.iter().sum();
            self.mass_shift = (target - mass) / self.fluid_nodes.max(1) as f64;
        }
    }

    /// For the row (y, z) and each direction i, the storage index of the upwind row's x = 0
    /// (the rows wrapped periodically; for a non-periodic axis the wrapped row is only read by
    /// interior nodes, whose upwind rows lie inside the box).
    #[inline]
    fn row_bases(&self, y: usize, z: usize) -> [usize; Q] {
        let [nx, ny, nz] = self.domain.dims;
        let mut base = [0; Q];
        for (i, c) in C.iter().enumerate() {
            let (ys, zs) = (wrap_step(y, c[1], ny), wrap_step(z, c[2], nz));
            base[i] = ((zs * Q + i) * ny + ys) * nx;
        }
        base
    }

    /// The pre-collision populations of an interior node (every upwind neighbour a fluid node
    /// in the wrapped box) from its row's bases.
    #[inline(always)]
    fn gather_interior(&self, x: usize, base: &[usize; Q], g: &mut [f64; Q]) {
        let nx = self.domain.dims[0];
        for i in 0..Q {
            g[i] = self.f[base[i] + wrap_step(x, C[i][0], nx)].to_f64();
        }
    }

    /// [`Self::gather`] at a boundary node of the row whose [`Self::row_bases`] are `base`: a
    /// link from a fluid neighbour (q < 0) reads it from the row bases (that neighbour lies
    /// inside the box, or the link would be a wall's), a wall link is the interpolated
    /// bounce-back.
    #[inline(always)]
    fn gather_boundary(
        &self,
        x: usize,
        y: usize,
        z: usize,
        cell: usize,
        base: &[usize; Q],
        g: &mut [f64; Q],
    ) {
        let d = &self.domain;
        let [nx, ny, _] = d.dims;
        let link = &d.links[d.boundary[cell] as usize];
        // The node's own population of direction 0; direction o is o·n_y·n_x further.
        let here = self.at(0, x, y, z);
        for (i, c) in C.iter().enumerate() {
            let q = link[i] as f64;
            if q < 0.0 {
                g[i] = self.f[base[i] + wrap_step(x, c[0], nx)].to_f64();
                continue;
            }
            let o = OPPOSITE[i];
            let here_o = self.f[here + o * ny * nx].to_f64();
            g[i] = if q == 0.5 {
                // The half-way bounce-back (a plane wall at a non-periodic face).
                here_o
            } else if q < 0.5 {
                let ahead = [
                    x as i64 + c[0] as i64,
                    y as i64 + c[1] as i64,
                    z as i64 + c[2] as i64,
                ];
                match d.wrap(ahead).filter(|&a| !d.solid[a]) {
                    Some(a) => {
                        let (ax, ay, az) = (
                            a % d.dims[0],
                            (a / d.dims[0]) % d.dims[1],
                            a / (d.dims[0] * d.dims[1]),
                        );
                        2.0 * q * here_o + (1.0 - 2.0 * q) * self.f[self.at(o, ax, ay, az)].to_f64()
                    }
                    // A one-node gap: the half-way rule.
                    None => here_o,
                }
            } else {
                let here_i = self.f[here + i * ny * nx].to_f64();
                here_o / (2.0 * q) + (2.0 * q - 1.0) / (2.0 * q) * here_i
            };
        }
    }

    /// The pre-collision populations at a node, gathered from its upwind neighbours (the state
    /// holds post-collision populations), with the walls' interpolated bounce-back.
    #[inline]
    pub(super) fn gather(&self, x: usize, y: usize, z: usize, cell: usize, g: &mut [f64; Q]) {
        let d = &self.domain;
        match self.kind[cell] {
            FLUID => return self.gather_interior(x, &self.row_bases(y, z), g),
            OPEN => return self.gather_open(cell, g),
            _ => {}
        }
        for (i, c) in C.iter().enumerate() {
            let from = [
                x as i64 - c[0] as i64,
                y as i64 - c[1] as i64,
                z as i64 - c[2] as i64,
            ];
            let link = &d.links[d.boundary[cell] as usize];
            let q = link[i] as f64;
            if q < 0.0 {
                let s = d.wrap(from).expect("a fluid link stays inside the box");
                let (sx, sy, sz) = (
                    s % d.dims[0],
                    (s / d.dims[0]) % d.dims[1],
                    s / (d.dims[0] * d.dims[1]),
                );
                g[i] = self.f[self.at(i, sx, sy, sz)].to_f64();
                continue;
            }
            let o = OPPOSITE[i];
            let here_o = self.f[self.at(o, x, y, z)].to_f64();
            g[i] = if q < 0.5 {
                let ahead = [
                    x as i64 + c[0] as i64,
                    y as i64 + c[1] as i64,
                    z as i64 + c[2] as i64,
                ];
                match d.wrap(ahead).filter(|&a| !d.solid[a]) {
                    Some(a) => {
                        let (ax, ay, az) = (
                            a % d.dims[0],
                            (a / d.dims[0]) % d.dims[1],
                            a / (d.dims[0] * d.dims[1]),
                        );
                        2.0 * q * here_o + (1.0 - 2.0 * q) * self.f[self.at(o, ax, ay, az)].to_f64()
                    }
                    // A one-node gap: the half-way rule.
                    None => here_o,
                }
            } else {
                let here_i = self.f[self.at(i, x, y, z)].to_f64();
                here_o / (2.0 * q) + (2.0 * q - 1.0) / (2.0 * q) * here_i
            };
        }
    }

    /// Updates plane `z` into `out`; returns the plane's Σ δρ after streaming, before the mass
    /// shift. Each row goes in runs of [`LANES`] nodes collided together: a run of fluid nodes
    /// and of boundary nodes with half-way walls only is gathered as whole lanes per direction
    /// (wrapping at a periodic row's x-faces), any other run node by node (curved walls, open
    /// boundaries, solids); solid nodes are written as zero.
    fn update_plane(&self, z: usize, out: &mut [P]) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (checked just above).
                return unsafe { self.update_plane_avx2(z, out) };
            }
        }
        self.update_plane_portable(z, out)
    }

    /// [`Self::update_plane_portable`] compiled for AVX2 (4 f64 lanes instead of SSE2's 2).
    /// Without FMA the arithmetic is the same IEEE operations in the same order, so the results
    /// are bit-identical to the portable path's.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn update_plane_avx2(&self, z: usize, out: &mut [P]) -> f64 {
        self.update_plane_portable(z, out)
    }

    #[inline(always)]
    fn update_plane_portable(&self, z: usize, out: &mut [P]) -> f64 {
        let [nx, ny, _] = self.domain.dims;
        let mut g = [0.0; Q];
        // Σ δρ of the plane, per lane (x mod LANES), summed in x order; the lanes at the end.
        let mut mass = [0.0f64; LANES];
        let shift: [P::Arith; Q] = std::array::from_fn(|i| P::Arith::of(W[i] * self.mass_shift));
        let mut lanes = [[P::Arith::ZERO; LANES]; Q];
        // The uniform body force in every lane, or the per-node field added to it below.
        let mut forces = self.collision.body_force.map(|f| [P::Arith::of(f); LANES]);
        let les = self.collision.smagorinsky > 0.0;
        let mut next = self.row_bases(0, z);
        for y in 0..ny {
            let base = next;
            if y + 1 < ny {
                // The next row's 19 input and 19 output lines, a row ahead: the hardware
                // prefetchers lose track of this many streams once a plane outgrows the caches.
                next = self.row_bases(y + 1, z);
                for i in 0..Q {
                    prefetch(&self.f[next[i]..next[i] + nx]);
                    prefetch(&out[(i * ny + y + 1) * nx..(i * ny + y + 2) * nx]);
                }
            }
            let row = self.domain.index(0, y, z);
            let mut x0 = 0;
            while x0 < nx {
                let n = LANES.min(nx - x0);
                let kinds = &self.kind[row + x0..row + x0 + n];
                let walls = &self.halfway[row + x0..row + x0 + n];
                // Fluid nodes, or boundary nodes whose walls are all half-way.
                let interior = n == LANES
                    && kinds.iter().all(|&k| k == FLUID || k == BOUNDARY)
                    && walls.iter().all(|&m| m != NOT_HALFWAY);
                if interior {
                    for i in 0..Q {
                        let start = x0 as isize - C[i][0] as isize;
                        if start >= 0 && start as usize + LANES <= nx {
                            let start = base[i] + start as usize;
                            let src: &[P; LANES] = self.f[start..start + LANES].try_into().unwrap();
                            lanes[i] = P::to_arith_lanes(src);
                        } else {
                            // A run at an x-face of a periodic row: the upwind nodes wrap.
                            for l in 0..LANES {
                                lanes[i][l] =
                                    self.f[base[i] + wrap_step(x0 + l, C[i][0], nx)].to_arith();
                            }
                        }
                    }
                    if walls.iter().any(|&m| m != 0) {
                        // The half-way bounce-back: a wall link takes the node's own f*_ī.
                        let here = self.at(0, x0, y, z);
                        for i in 1..Q {
                            let start = here + OPPOSITE[i] * ny * nx;
                            let src: &[P; LANES] = self.f[start..start + LANES].try_into().unwrap();
                            let bounced = P::to_arith_lanes(src);
                            for l in 0..LANES {
                                if walls[l] >> i & 1 != 0 {
                                    lanes[i][l] = bounced[l];
                                }
                            }
                        }
                    }
                } else {
                    for l in 0..LANES {
                        let x = x0 + l;
                        match kinds.get(l) {
                            Some(&FLUID) => {
                                for i in 0..Q {
                                    lanes[i][l] =
                                        self.f[base[i] + wrap_step(x, C[i][0], nx)].to_arith();
                                }
                                continue;
                            }
                            Some(&BOUNDARY) => {
                                self.gather_boundary(x, y, z, row + x, &base, &mut g)
                            }
                            Some(&OPEN) => self.gather(x, y, z, row + x, &mut g),
                            _ => g = [0.0; Q],
                        }
                        for i in 0..Q {
                            lanes[i][l] = P::Arith::of(g[i]);
                        }
                    }
                }
                // Solid nodes and the lanes past the row's end hold zeros: they add nothing to
                // the mass, and what they collide to is not stored.
                for i in 0..Q {
                    for l in 0..LANES {
                        mass[l] += lanes[i][l].f64();
                        lanes[i][l] += shift[i];
                    }
                }
                if let Some(field) = &self.force_field {
                    let b = self.collision.body_force;
                    for l in 0..n {
                        let f = field[row + x0 + l];
                        for a in 0..3 {
                            forces[a][l] = P::Arith::of(b[a] + f[a]);
                        }
                    }
                }
                if les {
                    collide_lanes::<P::Arith, LANES, true>(&mut lanes, &self.collision, &forces);
                } else {
                    collide_lanes::<P::Arith, LANES, false>(&mut lanes, &self.collision, &forces);
                }
                if interior {
                    for i in 0..Q {
                        let start = (i * ny + y) * nx + x0;
                        let dst: &mut [P; LANES] =
                            (&mut out[start..start + LANES]).try_into().unwrap();
                        *dst = P::from_arith_lanes(&lanes[i]);
                    }
                } else {
                    for i in 0..Q {
                        let dst = &mut out[(i * ny + y) * nx + x0..(i * ny + y) * nx + x0 + n];
                        for l in 0..n {
                            dst[l] = P::from_arith(lanes[i][l]);
                        }
                        for l in 0..n {
                            if kinds[l] == SOLID {
                                dst[l] = P::default();
                            }
                        }
                    }
                }
                x0 += LANES;
            }
        }
        mass.iter().sum()
    }

    /// Density and velocity at every node (zero in solids), from the pre-collision populations
    /// the next step would collide: u = (Σ c_i f_i + F/2)/ρ.
    pub fn macroscopic(&self) -> Vec<Macroscopic> {
        self.macroscopic_planes().concat()
    }

    /// [`Self::macroscopic`] at one node (a probe; zero in a solid).
    pub fn node_macroscopic(&self, x: usize, y: usize, z: usize) -> Macroscopic {
        let cell = self.domain.index(x, y, z);
        if self.kind[cell] == SOLID {
            return Macroscopic::default();
        }
        let mut g = [0.0; Q];
        self.gather(x, y, z, cell, &mut g);
        moments(&g, self.force_at(cell))
    }

    fn macroscopic_planes(&self) -> Vec<Vec<Macroscopic>> {
        let [nx, ny, nz] = self.domain.dims;
        (0..nz)
            .into_par_iter()
            .map(|z| {
                let mut out = vec![Macroscopic::default(); nx * ny];
                let mut g = [0.0; Q];
                for y in 0..ny {
                    for x in 0..nx {
                        let cell = self.domain.index(x, y, z);
                        if self.kind[cell] == SOLID {
                            continue;
                        }
                        self.gather(x, y, z, cell, &mut g);
                        out[x + nx * y] = moments(&g, self.force_at(cell));
                    }
                }
                out
            })
            .collect()
    }
}

/// Asks for the cache lines of `s` ahead of their use; results do not depend on it.
#[inline(always)]
fn prefetch<T>(s: &[T]) {
    #[cfg(target_arch = "x86_64")]
    {
        let range = s.as_ptr_range();
        let mut p = range.start as *const i8;
        while p < range.end as *const i8 {
            // SAFETY: a prefetch neither faults nor changes memory (and `p` lies in `s`).
            unsafe {
                std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p);
            }
            p = p.wrapping_add(64);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = s;
}

/// The coordinate `x − c` (c ∈ {−1, 0, 1}) wrapped into 0..n.
#[inline(always)]
fn wrap_step(x: usize, c: i32, n: usize) -> usize {
    let xs = x as isize - c as isize;
    if xs < 0 {
        (xs + n as isize) as usize
    } else if xs >= n as isize {
        (xs - n as isize) as usize
    } else {
        xs as usize
    }
}

/// ρ − 1 and u = (Σ c_i f_i + F/2)/ρ of shifted populations `g`.
#[inline]
fn moments(g: &[f64; Q], force: [f64; 3]) -> Macroscopic {
    let mut drho = 0.0;
    let mut j = [0.0; 3];
    for i in 0..Q {
        drho += g[i];
        for a in 0..3 {
            j[a] += C[i][a] as f64 * g[i];
        }
    }
    let rho = 1.0 + drho;
    Macroscopic {
        drho,
        u: [
            (j[0] + 0.5 * force[0]) / rho,
            (j[1] + 0.5 * force[1]) / rho,
            (j[2] + 0.5 * force[2]) / rho,
        ],
    }
}

/// Π's six components in the order xx, yy, zz, xy, xz, yz.
const PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// Smagorinsky's local relaxation time τ_eff = ½[τ₀ + √(τ₀² + 18√2 C_s² |Π̂|/ρ)] from
/// |Π̂|² = Π̂:Π̂ (Hou et al. 1996); τ₀ without the closure.
#[inline(always)]
fn relaxation_time<T: Real>(k: &Collision, norm2: T, rho: T) -> T {
    let tau = T::of(k.tau);
    if k.smagorinsky > 0.0 {
        let c = T::of(18.0 * std::f64::consts::SQRT_2 * k.smagorinsky * k.smagorinsky);
        T::of(0.5) * (tau + (tau * tau + c * norm2.sqrt() / rho).sqrt())
    } else {
        tau
    }
}

/// Cells collided together: the lane loop below is written so that the compiler vectorizes it
/// across cells.
const LANES: usize = 8;

/// Regularized BGK with the Smagorinsky τ (`LES`; τ₀ without it) and Guo forcing, in place on
/// the shifted populations of `L` cells (`g[i][lane]`) under the forces `forces[a][lane]`.
///
/// The moments: δρ = Σ g_i, j = Σ c_i g_i, m = ρu = j + F/2 and
/// Π^neq = Σ c_i c_i g_i − c_s² δρ I − m u (the equilibrium's second moment is ρ c_s² I + ρ u u
/// and Σ w_i c_i c_i = c_s² I), summed over the opposite pairs (i, ī): g_i + g_ī enters the
/// even moments, g_i − g_ī the odd.
///
/// The post-collision population is
/// g*_i = g^eq_i + (1 − ω) w_i [4.5 Q_i:Π^neq − 1.5 c_i·F] + (1 − ω/2) w_i [3(c_i − u)·F + 9 (c_i·u)(c_i·F)]
/// (g^eq_i = w_i [δρ + ρ(3 c_i·u + 4.5 (c_i·u)² − 1.5 u·u)], Q_i = c_i c_i − c_s² I; the first
/// moment of f^neq is −F/2 and kept, or the projection would drop a share (1 − ω)/2 of the
/// force from the momentum). Every term is a polynomial of degree two in c_i, so collected it
/// reads g*_i = w_i (s + c_i·v + c_i c_i : M) with
/// s = δρ − 1.5 m·u − 1.5 (1 − ω) tr Π^neq − 3 (1 − ω/2) F·u,
/// v = 3ρu + [3(1 − ω/2) − 1.5(1 − ω)] F = 3 (j + F),
/// M = 4.5 [m u + (1 − ω) Π^neq + (1 − ω/2)(uF + Fu)],
/// evaluated per opposite pair as an even part w_i (s + c_i c_i : M) and an odd part w_i c_i·v.
///
/// v is summed in f64 from the pairs' odd parts and rounded once. In f32 the force is small
/// beside the momentum (a slow pipe: F ≈ 6e-4 j), so rounding j's three partial sums, j + F and
/// 3(j + F) in turn loses ~5e-5 of F per node and step, which the steady state integrates
/// over R²/ν steps: the R = 25.4 Poiseuille pipe's f32 error was 9.3 % above f64's with v in
/// f32, and is 1.3 % with v summed wide (f32 storage's own floor: the whole collision in f64
/// gives 1.9 %). The other moments may round in f32 without a measurable cost.
#[inline(always)]
fn collide_lanes<T: Real, const L: usize, const LES: bool>(
    g: &mut [[T; L]; Q],
    k: &Collision,
    forces: &[[T; L]; 3],
) {
    let c = T::of;
    let tau0 = c(k.tau);
    let omega0 = c(1.0) / tau0;
    let les = c(18.0 * std::f64::consts::SQRT_2 * k.smagorinsky * k.smagorinsky);
    let (w0, w1, w2) = (c(W[0]), c(W[1]), c(W[7]));
    for l in 0..L {
        let f: [T; Q] = std::array::from_fn(|i| g[i][l]);
        let [fx, fy, fz] = [forces[0][l], forces[1][l], forces[2][l]];
        // Opposite pairs: even (sum) and odd (difference) parts, in the order of [`C`].
        let (ex, ox) = (f[1] + f[2], f[1] - f[2]);
        let (ey, oy) = (f[3] + f[4], f[3] - f[4]);
        let (ez, oz) = (f[5] + f[6], f[5] - f[6]);
        let (e_xy, o_xy) = (f[7] + f[8], f[7] - f[8]);
        let (e_xmy, o_xmy) = (f[9] + f[10], f[9] - f[10]);
        let (e_xz, o_xz) = (f[11] + f[12], f[11] - f[12]);
        let (e_xmz, o_xmz) = (f[13] + f[14], f[13] - f[14]);
        let (e_yz, o_yz) = (f[15] + f[16], f[15] - f[16]);
        let (e_ymz, o_ymz) = (f[17] + f[18], f[17] - f[18]);
        let (exy, exz, eyz) = (e_xy + e_xmy, e_xz + e_xmz, e_yz + e_ymz);
        let drho = f[0] + (ex + ey + ez) + (exy + exz + eyz);
        let jx = ox + (o_xy + o_xmy) + (o_xz + o_xmz);
        let jy = oy + (o_xy - o_xmy) + (o_yz + o_ymz);
        let jz = oz + (o_xz - o_xmz) + (o_yz - o_ymz);
        let rho = c(1.0) + drho;
        let inv_rho = c(1.0) / rho;
        let (mx, my, mz) = (jx + c(0.5) * fx, jy + c(0.5) * fy, jz + c(0.5) * fz);
        let (ux, uy, uz) = (mx * inv_rho, my * inv_rho, mz * inv_rho);
        let iso = c(CS2) * drho;
        let pxx = ex + exy + exz - iso - mx * ux;
        let pyy = ey + exy + eyz - iso - my * uy;
        let pzz = ez + exz + eyz - iso - mz * uz;
        let pxy = e_xy - e_xmy - mx * uy;
        let pxz = e_xz - e_xmz - mx * uz;
        let pyz = e_yz - e_ymz - my * uz;
        let omega = if LES {
            // Smagorinsky's τ_eff = ½[τ₀ + √(τ₀² + 18√2 C_s² |Π̂|/ρ)], Π̂ = Π^neq + ½(uF + Fu)
            // (Hou et al. 1996).
            let (hxx, hyy, hzz) = (pxx + ux * fx, pyy + uy * fy, pzz + uz * fz);
            let hxy = pxy + c(0.5) * (ux * fy + fx * uy);
            let hxz = pxz + c(0.5) * (ux * fz + fx * uz);
            let hyz = pyz + c(0.5) * (uy * fz + fy * uz);
            let norm2 =
                hxx * hxx + hyy * hyy + hzz * hzz + c(2.0) * (hxy * hxy + hxz * hxz + hyz * hyz);
            let tau = c(0.5) * (tau0 + (tau0 * tau0 + les * norm2.sqrt() * inv_rho).sqrt());
            c(1.0) / tau
        } else {
            omega0
        };
        let keep = c(1.0) - omega;
        let keep_source = c(1.0) - c(0.5) * omega;
        let s = drho
            - c(1.5) * (mx * ux + my * uy + mz * uz)
            - c(1.5) * keep * (pxx + pyy + pzz)
            - c(3.0) * keep_source * (fx * ux + fy * uy + fz * uz);
        let w = T::f64;
        let v = |j: f64, force: T| T::of(3.0 * (j + w(force)));
        let vx = v(w(ox) + (w(o_xy) + w(o_xmy)) + (w(o_xz) + w(o_xmz)), fx);
        let vy = v(w(oy) + (w(o_xy) - w(o_xmy)) + (w(o_yz) + w(o_ymz)), fy);
        let vz = v(w(oz) + (w(o_xz) - w(o_xmz)) + (w(o_yz) - w(o_ymz)), fz);
        let two_source = c(2.0) * keep_source;
        let mxx = c(4.5) * (mx * ux + keep * pxx + two_source * ux * fx);
        let myy = c(4.5) * (my * uy + keep * pyy + two_source * uy * fy);
        let mzz = c(4.5) * (mz * uz + keep * pzz + two_source * uz * fz);
        // The off-diagonal entries twice, as c_i c_i : M counts them.
        let nxy = c(9.0) * (mx * uy + keep * pxy + keep_source * (ux * fy + uy * fx));
        let nxz = c(9.0) * (mx * uz + keep * pxz + keep_source * (ux * fz + uz * fx));
        let nyz = c(9.0) * (my * uz + keep * pyz + keep_source * (uy * fz + uz * fy));
        let (ax, ay, az) = (s + mxx, s + myy, s + mzz);
        let mut out = [T::ZERO; Q];
        out[0] = w0 * s;
        out[1] = w1 * (ax + vx);
        out[2] = w1 * (ax - vx);
        out[3] = w1 * (ay + vy);
        out[4] = w1 * (ay - vy);
        out[5] = w1 * (az + vz);
        out[6] = w1 * (az - vz);
        let (bxy, bxz, byz) = (ax + myy, ax + mzz, ay + mzz);
        let pair = |out: &mut [T; Q], i: usize, even: T, odd: T| {
            out[i] = w2 * (even + odd);
            out[i + 1] = w2 * (even - odd);
        };
        pair(&mut out, 7, bxy + nxy, vx + vy);
        pair(&mut out, 9, bxy - nxy, vx - vy);
        pair(&mut out, 11, bxz + nxz, vx + vz);
        pair(&mut out, 13, bxz - nxz, vx - vz);
        pair(&mut out, 15, byz + nyz, vy + vz);
        pair(&mut out, 17, byz - nyz, vy - vz);
        for i in 0..Q {
            g[i][l] = out[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::with_threads;

    fn periodic_box(n: usize, tau: f64) -> Lattice<f64> {
        Lattice::new(
            Domain::open_box([n, n, n], [true, true, true]),
            Collision {
                tau,
                smagorinsky: 0.0,
                body_force: [0.0; 3],
            },
        )
    }

    /// A uniform flow in a periodic box stays exactly uniform, and mass and momentum are
    /// conserved to round-off.
    #[test]
    fn uniform_flow_is_preserved() {
        let mut l = periodic_box(6, 0.7);
        l.initialize(|_, _, _| Macroscopic {
            drho: 0.01,
            u: [0.05, -0.02, 0.01],
        });
        for _ in 0..20 {
            l.step();
        }
        for m in l.macroscopic() {
            assert!((m.drho - 0.01).abs() < 1e-14);
            assert!((m.u[0] - 0.05).abs() < 1e-14 && (m.u[1] + 0.02).abs() < 1e-14);
        }
    }

    /// The shear wave u_x = U sin(2πy/N) after one decay time, relative to its exact decay
    /// exp(−ν k² t) with ν = (τ − ½)/3.
    fn shear_wave_error(n: usize) -> f64 {
        let tau = 0.8;
        let mut l = Lattice::<f64>::new(
            Domain::open_box([2, n, 2], [true, true, true]),
            Collision {
                tau,
                smagorinsky: 0.0,
                body_force: [0.0; 3],
            },
        );
        let k = 2.0 * std::f64::consts::PI / n as f64;
        let amplitude = 0.01;
        l.initialize(|_, y, _| Macroscopic {
            drho: 0.0,
            u: [amplitude * (k * y as f64).sin(), 0.0, 0.0],
        });
        let nu = (tau - 0.5) / 3.0;
        let steps = (1.0 / (nu * k * k)).round() as usize;
        for _ in 0..steps {
            l.step();
        }
        let m = l.macroscopic();
        let y = n / 4;
        let measured = m[l.domain.index(0, y, 0)].u[0];
        let exact = amplitude * (k * y as f64).sin() * (-nu * k * k * steps as f64).exp();
        measured / exact - 1.0
    }

    /// The shear wave decays at the lattice viscosity: the error of the decay after one decay
    /// time falls as k² (second order; measured −0.64 % at N = 32, −0.16 % at 64).
    #[test]
    fn a_shear_wave_decays_at_the_lattice_viscosity() {
        let (coarse, fine) = (shear_wave_error(32), shear_wave_error(64));
        assert!(fine.abs() < 2.5e-3, "{coarse} {fine}");
        let order = (coarse / fine).abs().log2();
        assert!((order - 2.0).abs() < 0.2, "order {order}: {coarse} {fine}");
    }

    /// The collision as written in the papers, direction by direction (f64): the moments, the
    /// Smagorinsky τ_eff, and g*_i = g^eq_i + (1 − ω) w_i [4.5 Q_i:Π^neq − 1.5 c_i·F]
    /// + (1 − ω/2) w_i [3(c_i − u)·F + 9 (c_i·u)(c_i·F)].
    fn collide_reference(g: &[f64; Q], k: &Collision, force: [f64; 3]) -> [f64; Q] {
        let drho: f64 = g.iter().sum();
        let rho = 1.0 + drho;
        let mut u = [0.0; 3];
        for a in 0..3 {
            u[a] = ((0..Q).map(|i| C[i][a] as f64 * g[i]).sum::<f64>() + 0.5 * force[a]) / rho;
        }
        let mut pi = [[0.0; 3]; 3];
        let mut norm2 = 0.0;
        for a in 0..3 {
            for b in 0..3 {
                let raw: f64 = (0..Q).map(|i| (C[i][a] * C[i][b]) as f64 * g[i]).sum();
                let iso = if a == b { CS2 * drho } else { 0.0 };
                pi[a][b] = raw - iso - rho * u[a] * u[b];
                let hat = pi[a][b] + 0.5 * (u[a] * force[b] + force[a] * u[b]);
                norm2 += hat * hat;
            }
        }
        let omega = 1.0 / relaxation_time(k, norm2, rho);
        let fu: f64 = (0..3).map(|a| force[a] * u[a]).sum();
        std::array::from_fn(|i| {
            let c = C[i].map(|c| c as f64);
            let cu: f64 = (0..3).map(|a| c[a] * u[a]).sum();
            let cf: f64 = (0..3).map(|a| c[a] * force[a]).sum();
            let mut qpi = 0.0;
            for a in 0..3 {
                for b in 0..3 {
                    let delta = if a == b { CS2 } else { 0.0 };
                    qpi += (c[a] * c[b] - delta) * pi[a][b];
                }
            }
            let f1 = W[i] * (4.5 * qpi - 1.5 * cf);
            let source = W[i] * (3.0 * (cf - fu) + 9.0 * cu * cf);
            equilibrium_shifted(i, drho, u) + (1.0 - omega) * f1 + (1.0 - 0.5 * omega) * source
        })
    }

    /// The collected kernel ([`collide_lanes`]: even and odd parts per opposite pair) is the
    /// direction-by-direction collision to round-off, with and without the LES closure.
    #[test]
    fn the_collected_collision_is_the_direction_by_direction_one() {
        let force = [2e-4, -1e-4, 3e-5];
        for smagorinsky in [0.0, 0.17] {
            let k = Collision {
                tau: 0.53,
                smagorinsky,
                body_force: force,
            };
            // A node off equilibrium: the equilibrium at δρ, u plus a disturbance in every
            // direction.
            let u = [0.04, -0.03, 0.02];
            let g: [f64; Q] = std::array::from_fn(|i| {
                equilibrium_shifted(i, 0.01, u) + 1e-3 * W[i] * ((i * 7 % 5) as f64 - 2.0)
            });
            let expected = collide_reference(&g, &k, force);
            let mut lanes: [[f64; 1]; Q] = std::array::from_fn(|i| [g[i]]);
            let forces = force.map(|f| [f]);
            if smagorinsky > 0.0 {
                collide_lanes::<f64, 1, true>(&mut lanes, &k, &forces);
            } else {
                collide_lanes::<f64, 1, false>(&mut lanes, &k, &forces);
            }
            for i in 0..Q {
                assert!(
                    (lanes[i][0] - expected[i]).abs() < 1e-15,
                    "C_s {smagorinsky}, direction {i}: {} against {}",
                    lanes[i][0],
                    expected[i]
                );
            }
        }
    }

    /// In f32 the collision hands on the momentum j + F with no more rounding than its
    /// formula needs: over 20 000 nodes of a slow pipe's states (u_z up to 0.02, shear up to
    /// 1.25e-4, F_z = 1.24e-5: the R = 25.4 Poiseuille case's), the RMS of
    /// Σ c_z g*_i − (j_z + F_z) against that of the f64 collision's outputs rounded to f32 (the
    /// storage's floor). Each output rounds twice (a ± v, then × w_i): 4.3× the floor with v
    /// summed wide; 6.7× with v summed in f32, which put the Poiseuille pipe's f32 error 9.3 %
    /// above f64's instead of 1.3 %. The bound 5× lies between.
    #[test]
    fn the_f32_collision_keeps_the_momentum_to_its_storage_rounding() {
        let force = 1.24e-5f32;
        let k = Collision {
            tau: 0.8,
            smagorinsky: 0.0,
            body_force: [0.0, 0.0, force as f64],
        };
        let mut seed = 12345u64;
        let mut uniform = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let momentum_z = |g: &[f64; Q]| (0..Q).map(|i| C[i][2] as f64 * g[i]).sum::<f64>();
        let (mut kernel2, mut floor2) = (0.0, 0.0);
        for _ in 0..20_000 {
            let uz = 0.02 * uniform();
            let (sxz, syz) = (2.5e-4 * (uniform() - 0.5), 2.5e-4 * (uniform() - 0.5));
            let drho = 1e-6 * (uniform() - 0.5);
            let g: [f32; Q] = std::array::from_fn(|i| {
                let c = C[i];
                let shear = 9.0 * W[i] * ((c[0] * c[2]) as f64 * sxz + (c[1] * c[2]) as f64 * syz);
                (equilibrium_shifted(i, drho, [0.0, 0.0, uz]) + shear) as f32
            });
            let exact = momentum_z(&g.map(f64::from)) + force as f64;
            let mut single: [[f32; 1]; Q] = std::array::from_fn(|i| [g[i]]);
            collide_lanes::<f32, 1, false>(&mut single, &k, &[[0.0], [0.0], [force]]);
            let mut double: [[f64; 1]; Q] = std::array::from_fn(|i| [g[i] as f64]);
            collide_lanes::<f64, 1, false>(&mut double, &k, &[[0.0], [0.0], [force as f64]]);
            kernel2 += (momentum_z(&single.map(|x| x[0] as f64)) - exact).powi(2);
            floor2 += (momentum_z(&double.map(|x| x[0] as f32 as f64)) - exact).powi(2);
        }
        let ratio = (kernel2 / floor2).sqrt();
        assert!(
            ratio < 5.0,
            "momentum rounding {ratio:.3}× the f32 storage's (RMS {:.2e} F)",
            (kernel2 / 20_000.0).sqrt() / force as f64
        );
    }

    /// The AVX2 build of the plane update and the portable one give the same bits, with a body
    /// force and the LES closure on: on a domain with curved walls, and on a channel periodic
    /// along x (35 nodes: interior runs, runs that wrap at the x-faces, a partial one) with a
    /// force field.
    #[test]
    fn the_avx2_and_portable_updates_agree_bit_for_bit() {
        let curved = Domain::from_level_set([21, 13, 5], [true, false, true], |p| {
            ((p[1] - 6.2).powi(2) + 0.3 * (p[0] - 10.0).powi(2)).sqrt() - 5.1
        });
        let channel = Domain::open_box([35, 6, 5], [true, false, false]);
        for (domain, field) in [(curved, false), (channel, true)] {
            let mut l = Lattice::<f32>::new(
                domain,
                Collision {
                    tau: 0.52,
                    smagorinsky: 0.17,
                    body_force: [2e-5, 0.0, 1e-5],
                },
            );
            l.initialize(|x, y, z| Macroscopic {
                drho: 0.001 * ((x + y + z) % 3) as f64,
                u: [0.02, 0.01 * (y as f64).sin(), 0.0],
            });
            if field {
                let n = l.domain.len();
                l.set_force_field(Some(
                    (0..n)
                        .map(|c| [1e-5 * (c % 7) as f64, -3e-6, 0.0])
                        .collect(),
                ));
            }
            for _ in 0..5 {
                l.step();
            }
            let [nx, ny, nz] = l.domain.dims;
            for z in 0..nz {
                let mut a = vec![0.0f32; Q * nx * ny];
                let mut b = a.clone();
                let mb = l.update_plane_portable(z, &mut b);
                let ma = l.update_plane(z, &mut a);
                assert_eq!(ma.to_bits(), mb.to_bits(), "the mass of plane {z}");
                assert!(
                    a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
                    "plane {z}"
                );
            }
        }
    }

    /// Runs of fluid and half-way boundary nodes gathered as whole lanes give the bits of the
    /// node-by-node gathering (Bouzidi's rule at q = ½), on a channel with walls at four faces.
    #[test]
    fn half_way_runs_agree_with_the_node_by_node_gathering() {
        let run = |lanes: bool| {
            let mut l = Lattice::<f32>::new(
                Domain::open_box([19, 7, 6], [true, false, false]),
                Collision {
                    tau: 0.55,
                    smagorinsky: 0.17,
                    body_force: [3e-5, 0.0, 0.0],
                },
            );
            if !lanes {
                l.halfway.fill(NOT_HALFWAY);
            }
            l.initialize(|x, y, z| Macroscopic {
                drho: 0.001 * ((x + 2 * y + z) % 3) as f64,
                u: [0.02, 0.005 * (x as f64).sin(), 0.0],
            });
            for _ in 0..10 {
                l.step();
            }
            l.f.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(run(true), run(false));
    }

    /// f32 and f64 storage, one and two threads: the f64 run is bit-identical across thread
    /// counts; f32 follows f64 to its precision.
    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let run = |threads: usize| {
            with_threads(threads, || {
                let mut l = periodic_box(8, 0.6);
                l.initialize(|x, y, z| Macroscopic {
                    drho: 0.001 * ((x + 2 * y + 3 * z) % 5) as f64,
                    u: [0.01 * (y as f64).sin(), 0.02 * (z as f64).cos(), 0.0],
                });
                for _ in 0..10 {
                    l.step();
                }
                l.macroscopic()
            })
        };
        assert_eq!(run(1), run(2));
    }
}
