//! `mefi-fluid`: the fluid engine the LV-outflow and valve stages use — a three-dimensional
//! lattice-Boltzmann solver (D3Q19, regularized BGK with a Smagorinsky closure, Guo forcing,
//! interpolated bounce-back walls on voxelized geometry) with the physical-units layer that
//! derives dt, τ and the lattice Mach number from dx, ν, ρ and the expected peak velocity and
//! pressure jump, and refuses unstable or too compressible settings. It knows nothing of stages.
//!
//! - [`lattice`]: the velocity set and the equilibrium;
//! - [`units`]: physical ↔ lattice units and their limits;
//! - [`domain`]: fluid and solid nodes, the wall fractions of the links;
//! - [`solver`]: the update (its doc states the collision, the walls, the storage and the bytes
//!   moved per node), the open boundaries (velocity inlet, pressure outlet: non-equilibrium
//!   extrapolation), the per-node force field, the wall force by momentum exchange and the
//!   strain rate;
//! - [`verification`]: the cases `mefi validate` runs.
//!
//! Verified: Poiseuille flow in a pipe whose curved wall cuts the lattice (second order),
//! Womersley flow in it at α = 10 and 16 (amplitude and phase), the
//! shear-wave decay at the lattice viscosity, uniform-flow invariance, thread-count independence;
//! the DFG cylinder benchmarks (Schäfer & Turek 1996; [`verification::schafer_turek`]): 2D-2,
//! vortex shedding at Re = 100 (St, c_D,max and c_L,max within 0.7 %, 1.7 % and 0.3 % of the
//! 1996 intervals' midpoints at D/dx = 30), and 3D-1Z, steady flow at Re = 20 past the circular
//! cylinder (c_D converging at second order, +3.8 % at D/dx = 10; Δp −1.2 %).
//!
//! Not yet (issue 9): f32 arithmetic for f32 storage (speed), the Windkessel on the pressure
//! outlet, voxelization of closed surface
//! meshes, the immersed boundary with multi-direct forcing, wall shear stress and VTU output, the
//! moving-IB and Windkessel-outlet verification cases, and 3D-1Z's c_D within the 2 %
//! (about D/dx = 20: 8× the nodes of the D/dx = 10 run, beyond `mefi validate`'s budget).

// Direction and tensor indices address several arrays at once (c_i, w_i, f_i; Π_ab): index loops
// read as the formulas do.
#![allow(clippy::needless_range_loop)]

pub mod domain;
pub mod lattice;
pub mod solver;
pub mod units;
pub mod verification;

pub use domain::Domain;
pub use solver::{
    BoundaryError, BoundaryId, Collision, Lattice, Macroscopic, NodeStrain, Population,
};
pub use units::{LatticeUnits, Limits, PhysicalFlow, UnitsError};
