//! The immersed boundary: surfaces whose motion is prescribed (the endocardium from
//! electromechanics) or comes from a structure solver each step (leaflets, later), made felt by
//! the fluid through a force field on the nodes around them.
//!
//! **Kernel.** Peskin's 4-point kernel (Peskin 2002, Acta Numerica 11:479), in lattice units
//! (h = dx = 1): δ(r) = φ(r_x) φ(r_y) φ(r_z) with
//!
//! ```text
//! φ(r) = (3 − 2|r| + √(1 + 4|r| − 4r²))/8    for |r| ≤ 1,
//!        (5 − 2|r| − √(−7 + 12|r| − 4r²))/8  for 1 ≤ |r| ≤ 2,  0 beyond;
//! ```
//!
//! for any x, Σ_j φ(x − j) = 1, Σ_j (x − j) φ(x − j) = 0 and Σ_j φ(x − j)² = 3/8. A marker's
//! support is the 4 × 4 × 4 nodes within 2 of it along each axis.
//!
//! **Markers.** A [`Surface`] is a set of Lagrangian markers at the vertices of a triangulated
//! surface, each carrying the area ΔA = Σ (adjacent triangles' areas)/3 (dx²; the lumped mass of
//! linear triangles). Vertices rather than centroids: a structure solver's unknowns (a shell's
//! nodes, the electromechanics mesh's endocardial nodes) are vertex positions and velocities, so
//! they come in, and the traction goes back, without averaging; and a closed triangulation has
//! half as many vertices as triangles. The marker spacing is the mesh's edge length: keep it at
//! or below about 0.7 dx, or fluid leaks between the markers. Positions and velocities are in
//! lattice units (dx, dx/dt); [`LatticeFrame`] maps a [`TriMesh`] in mm onto the lattice.
//!
//! **Multi-direct forcing** (Wang, Fan & Luo 2008, Int. J. Multiphase Flow 34:283, with Guo
//! forcing's half-step velocity; [`ImmersedBoundary::force`]), per time step:
//! 1. u*(x) = (Σ c_i f_i + F_body/2)/ρ at the nodes of the markers' support, from the
//!    pre-collision populations of the step to come ([`Lattice::node_macroscopic_unforced`]);
//! 2. for k = 0, 1, …: U_k(X) = Σ_x u_k(x) δ(x − X); ΔF(X) = 2ρ(X)(U_b(X) − U_k(X)) (dt = 1; the
//!    2 because the collision sees u = u* + F/(2ρ)); Δf(x) = Σ_X ΔF(X) δ(x − X) ΔA_X h with the
//!    marker thickness h = 1 dx (ΔF is a force per volume); u_{k+1} = u_k + Δf/(2ρ(x)); until
//!    max_X |U_b − U_k| ≤ tolerance · reference speed, or the iteration limit;
//! 3. the lattice's force field is set to the summed Δf, which the next [`Lattice::step`]
//!    applies by Guo's source.
//!
//! On a plane of markers the slip falls by 1 − Σφ² = 5/8 per iteration (a pass corrects the
//! share 3/8 the kernel's overlap with itself passes on; measured 0.627 on a sphere). On a
//! surface whose markers are denser than the nodes it then stalls at a floor (0.3–0.5 % of the
//! speed for a sphere at 0.66–0.88 dx spacing): marker patterns shorter than the kernel spread to
//! almost nothing and cannot be corrected, so a few to ten iterations are enough.
//!
//! **Step sequence** (prescribed motion or two-way coupling):
//!
//! ```text
//! loop {
//!     ib.set_positions(id, &x_n)?;      // X at time n (lattice units), from the structure
//!     ib.set_velocities(id, &v_n)?;     // U_b at time n (dx/dt)
//!     let report = ib.force(&mut lattice)?;   // interpolate → force → spread → field
//!     lattice.step();                   // collide with the field, stream
//!     let t = ib.surface(id)?.traction();     // the fluid's load on the structure, time n
//! }
//! ```
//!
//! The marker positions and velocities are those at the time of the populations the step
//! collides (time n), and the traction is the load at that time. The IB owns the lattice's force
//! field: [`ImmersedBoundary::force`] replaces it (zero away from the markers), so a caller with
//! another per-node force adds it to [`Lattice::force_field`] after `force` and sets the sum.
//! Several surfaces share one [`ImmersedBoundary`], and their corrections are iterated together
//! where their supports overlap. Between `force` and `step`, [`Lattice::node_macroscopic`] reads
//! the velocity the collision will use, u* + F/(2ρ).
//!
//! **Near walls** (a leaflet's attachment to the aortic root): where a marker's support
//! touches solid nodes, the kernel is restricted to the fluid nodes and renormalized to unit
//! sum, δ̃(x − X) = δ(x − X)/Σ_fluid δ, for both the interpolation and the spreading (which stay
//! each other's adjoint). Its zeroth moment is kept: a uniform velocity is interpolated exactly
//! and the spread force is the markers' force, none lost into the wall; its first moment is not,
//! so the force's centre moves by up to about a cell away from the wall — within the diffuse
//! interface's first order. [`ForcingReport::wall_markers`] counts such markers.
//!
//! What is refused ([`IbError`]): a marker whose support leaves the box through a non-periodic
//! face, or has less than ¼ of its kernel on fluid nodes (half a cell beyond a plane wall; a
//! marker inside a body). Nodes of open boundaries are not checked: keep markers 2 nodes away
//! from them.

use mefi_mesh::TriMesh;
use rayon::prelude::*;
use thiserror::Error;

use crate::domain::Domain;
use crate::solver::{Lattice, Population};
use crate::units::LatticeUnits;

/// Peskin's 4-point kernel φ(r) (lattice units), 0 for |r| ≥ 2.
#[inline]
pub fn peskin_kernel(r: f64) -> f64 {
    let r = r.abs();
    if r <= 1.0 {
        (3.0 - 2.0 * r + (1.0 + 4.0 * r - 4.0 * r * r).sqrt()) / 8.0
    } else if r < 2.0 {
        (5.0 - 2.0 * r - (-7.0 + 12.0 * r - 4.0 * r * r).max(0.0).sqrt()) / 8.0
    } else {
        0.0
    }
}

/// Nodes per axis in a marker's support.
const SUPPORT: usize = 4;
/// Nodes in a marker's support.
const STENCIL: usize = SUPPORT * SUPPORT * SUPPORT;

/// The first node of the support along one axis, floor(X) − 1, and the kernel's weights
/// φ(X − j) at its 4 nodes.
#[inline]
fn axis_weights(x: f64) -> (i64, [f64; SUPPORT]) {
    let first = x.floor() as i64 - 1;
    let mut w = [0.0; SUPPORT];
    for (k, w) in w.iter_mut().enumerate() {
        *w = peskin_kernel(x - (first + k as i64) as f64);
    }
    (first, w)
}

/// Where the lattice lies in a mesh's millimetres: node (i, j, k) is at origin + (i, j, k)·dx.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeFrame {
    /// The position of node (0, 0, 0) (mm).
    pub origin_mm: [f64; 3],
    /// The node spacing (mm).
    pub dx_mm: f64,
}

impl LatticeFrame {
    /// A point in mm in lattice coordinates (dx).
    pub fn to_lattice(&self, p_mm: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|a| (p_mm[a] - self.origin_mm[a]) / self.dx_mm)
    }

    /// A point in lattice coordinates in mm.
    pub fn to_mm(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|a| self.origin_mm[a] + p[a] * self.dx_mm)
    }
}

/// Pa per lattice unit of stress, ρ (dx/dt)² (the traction's unit; 3× the pressure scale of
/// [`LatticeUnits::pressure_scale_pa`], which includes c_s² = 1/3).
pub fn stress_scale_pa(units: &LatticeUnits) -> f64 {
    units.density_kg_per_m3 * units.velocity_scale_m_per_s().powi(2)
}

/// A set-up or a marker state the immersed boundary refuses.
#[derive(Debug, Error, PartialEq)]
pub enum IbError {
    #[error("a surface needs at least one marker")]
    Empty,
    #[error("triangle {triangle} refers to vertex {vertex}, but the surface has {count} vertices")]
    Vertex {
        triangle: usize,
        vertex: u32,
        count: usize,
    },
    #[error("marker {marker} has no area (no triangle uses it, or its area is not positive)")]
    NoArea { marker: usize },
    #[error("marker {marker}: {what} {value:?} is not finite")]
    NotFinite {
        marker: usize,
        what: &'static str,
        value: [f64; 3],
    },
    #[error("{what}: {got} values for {expected} markers")]
    Length {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("the lattice frame's dx = {dx_mm} mm is not a positive length")]
    Spacing { dx_mm: f64 },
    #[error(
        "surface {surface}, marker {marker} at {position:?}: its kernel support reaches node \
         {node:?}, outside the {dims:?} lattice along a non-periodic axis"
    )]
    Outside {
        surface: usize,
        marker: usize,
        position: [f64; 3],
        node: [i64; 3],
        dims: [usize; 3],
    },
    #[error(
        "surface {surface}, marker {marker} at {position:?}: only {fluid_share:.3} of its kernel \
         lies on fluid nodes (at least 0.25 needed: a marker at most half a cell beyond a wall); \
         its nearest solid node is {node:?}"
    )]
    Solid {
        surface: usize,
        marker: usize,
        position: [f64; 3],
        node: [usize; 3],
        fluid_share: f64,
    },
    #[error("no surface {id}")]
    UnknownSurface { id: usize },
}

/// Lagrangian markers: positions and prescribed velocities (lattice units), area weights (dx²),
/// and the force density the last forcing applied to the fluid through each.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    positions: Vec<[f64; 3]>,
    velocities: Vec<[f64; 3]>,
    areas: Vec<f64>,
    /// The triangles over the markers, when the areas come from them (recomputed on each move).
    triangles: Option<Vec<[u32; 3]>>,
    /// F(X): the force per volume on the fluid at each marker (ρ dx/dt², spread over ΔA·1 dx).
    force_density: Vec<[f64; 3]>,
}

fn check_finite(values: &[[f64; 3]], what: &'static str) -> Result<(), IbError> {
    match values.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
        Some(marker) => Err(IbError::NotFinite {
            marker,
            what,
            value: values[marker],
        }),
        None => Ok(()),
    }
}

/// Checks an array given per marker of a surface of `markers` markers: one value each
/// ([`IbError::Length`] naming `what`), all finite ([`IbError::NotFinite`] naming `each`).
fn check_per_marker(
    values: &[[f64; 3]],
    markers: usize,
    what: &'static str,
    each: &'static str,
) -> Result<(), IbError> {
    if values.len() != markers {
        return Err(IbError::Length {
            what,
            expected: markers,
            got: values.len(),
        });
    }
    check_finite(values, each)
}

/// The area of each vertex: Σ (adjacent triangles' areas)/3.
fn vertex_areas(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut areas = vec![0.0; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        let (u, v) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let third = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() / 6.0;
        for &v in t {
            areas[v as usize] += third;
        }
    }
    areas
}

fn check_areas(areas: &[f64]) -> Result<(), IbError> {
    match areas.iter().position(|a| !(*a > 0.0 && a.is_finite())) {
        Some(marker) => Err(IbError::NoArea { marker }),
        None => Ok(()),
    }
}

impl Surface {
    /// Markers at the vertices `positions` (lattice units) of `triangles`, at rest, each with a
    /// third of its triangles' areas; every vertex must belong to a triangle of positive area.
    pub fn from_triangles(
        positions: Vec<[f64; 3]>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<Surface, IbError> {
        if positions.is_empty() {
            return Err(IbError::Empty);
        }
        check_finite(&positions, "position")?;
        for (k, t) in triangles.iter().enumerate() {
            if let Some(&v) = t.iter().find(|&&v| v as usize >= positions.len()) {
                return Err(IbError::Vertex {
                    triangle: k,
                    vertex: v,
                    count: positions.len(),
                });
            }
        }
        let areas = vertex_areas(&positions, &triangles);
        check_areas(&areas)?;
        let n = positions.len();
        Ok(Surface {
            positions,
            velocities: vec![[0.0; 3]; n],
            areas,
            triangles: Some(triangles),
            force_density: vec![[0.0; 3]; n],
        })
    }

    /// Markers at the nodes of a triangle mesh in mm, mapped onto the lattice by `frame`.
    pub fn from_tri_mesh(mesh: &TriMesh, frame: &LatticeFrame) -> Result<Surface, IbError> {
        if !(frame.dx_mm > 0.0 && frame.dx_mm.is_finite()) {
            return Err(IbError::Spacing { dx_mm: frame.dx_mm });
        }
        let positions = mesh.nodes.iter().map(|&p| frame.to_lattice(p)).collect();
        Surface::from_triangles(positions, mesh.tris.clone())
    }

    /// Markers at `positions` (lattice units), at rest, with the given areas (dx²): for surfaces
    /// without a triangulation, e.g. a plane across a periodic box.
    pub fn from_markers(positions: Vec<[f64; 3]>, areas: Vec<f64>) -> Result<Surface, IbError> {
        if positions.is_empty() {
            return Err(IbError::Empty);
        }
        if areas.len() != positions.len() {
            return Err(IbError::Length {
                what: "areas",
                expected: positions.len(),
                got: areas.len(),
            });
        }
        check_finite(&positions, "position")?;
        check_areas(&areas)?;
        let n = positions.len();
        Ok(Surface {
            positions,
            velocities: vec![[0.0; 3]; n],
            areas,
            triangles: None,
            force_density: vec![[0.0; 3]; n],
        })
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Marker positions (lattice units).
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    /// Prescribed marker velocities U_b (dx/dt).
    pub fn velocities(&self) -> &[[f64; 3]] {
        &self.velocities
    }

    /// Marker areas ΔA (dx²).
    pub fn areas(&self) -> &[f64] {
        &self.areas
    }

    /// The triangles, for a surface built from them.
    pub fn triangles(&self) -> Option<&[[u32; 3]]> {
        self.triangles.as_deref()
    }

    /// F(X), the force per volume the last forcing applied to the fluid at each marker
    /// (ρ dx/dt²; the force on the fluid through marker X is F(X) ΔA_X · 1 dx).
    pub fn force_density(&self) -> &[[f64; 3]] {
        &self.force_density
    }

    /// The traction on the surface, −F(X)·h with h = 1 dx: the net force per area the fluid on
    /// both sides exerts on the surface at each marker (lattice stress units ρ dx²/dt²; ×
    /// [`stress_scale_pa`] for Pa). For a closed surface with fluid inside it includes the
    /// force that accelerates the enclosed fluid.
    pub fn traction(&self) -> Vec<[f64; 3]> {
        self.force_density
            .iter()
            .map(|f| [-f[0], -f[1], -f[2]])
            .collect()
    }

    /// [`Self::traction`] in Pa, for a stress scale ρ (dx/dt)² in Pa ([`stress_scale_pa`]).
    pub fn traction_pa(&self, stress_scale_pa: f64) -> Vec<[f64; 3]> {
        self.force_density
            .iter()
            .map(|f| f.map(|c| -c * stress_scale_pa))
            .collect()
    }

    /// The surface as a triangle mesh in mm (ParaView: [`mefi_mesh::write_tri_vtu`]) with the
    /// node fields `velocity_m_per_s` and `traction_pa`, for a lattice in `units` placed by
    /// `frame`. `None` for a surface built from bare markers (no triangles).
    pub fn to_tri_mesh(&self, frame: &LatticeFrame, units: &LatticeUnits) -> Option<TriMesh> {
        let tris = self.triangles()?.to_vec();
        let speed = units.velocity_scale_m_per_s();
        Some(TriMesh {
            nodes: self.positions.iter().map(|p| frame.to_mm(*p)).collect(),
            tri_tags: vec![0; tris.len()],
            tris,
            node_fields: vec![
                mefi_mesh::Field::vector(
                    "velocity_m_per_s",
                    self.velocities
                        .iter()
                        .map(|v| v.map(|c| c * speed))
                        .collect(),
                ),
                mefi_mesh::Field::vector("traction_pa", self.traction_pa(stress_scale_pa(units))),
            ],
            ..TriMesh::default()
        })
    }

    /// The total force of the fluid on the surface, −Σ F(X) ΔA_X (lattice units ρ dx⁴/dt²).
    pub fn total_force(&self) -> [f64; 3] {
        let mut total = [0.0; 3];
        for (f, a) in self.force_density.iter().zip(&self.areas) {
            for c in 0..3 {
                total[c] -= f[c] * a;
            }
        }
        total
    }
}

/// When the forcing iterations stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Forcing {
    /// The most corrections per step (1: plain direct forcing).
    pub max_iterations: usize,
    /// Stop once max_X |U_b − U(X)| ≤ `tolerance` · `reference_speed`.
    pub tolerance: f64,
    /// A velocity scale of the flow (dx/dt): the peak marker speed, or the flow's.
    pub reference_speed: f64,
}

/// What one forcing did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForcingReport {
    /// Corrections made.
    pub iterations: usize,
    /// max_X |U_b − U(X)| before the first correction (dx/dt).
    pub initial_slip: f64,
    /// max_X |U_b − U(X)| after the last correction (dx/dt).
    pub slip_residual: f64,
    pub markers: usize,
    /// Of those, markers within 2 dx of a solid node, their kernel renormalized on the fluid
    /// nodes.
    pub wall_markers: usize,
    /// Nodes in the union of the markers' supports.
    pub support_nodes: usize,
}

/// A surface of an [`ImmersedBoundary`], as returned when it is added.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SurfaceId(usize);

/// The immersed surfaces of one lattice and the forcing that makes the fluid follow them.
#[derive(Debug, Clone)]
pub struct ImmersedBoundary {
    pub forcing: Forcing,
    surfaces: Vec<Surface>,
    /// Per lattice node: its index in the current support, or u32::MAX (all MAX between calls).
    slot: Vec<u32>,
}

impl ImmersedBoundary {
    pub fn new(forcing: Forcing) -> ImmersedBoundary {
        ImmersedBoundary {
            forcing,
            surfaces: Vec::new(),
            slot: Vec::new(),
        }
    }

    pub fn add_surface(&mut self, surface: Surface) -> SurfaceId {
        self.surfaces.push(surface);
        SurfaceId(self.surfaces.len() - 1)
    }

    pub fn surface(&self, id: SurfaceId) -> Result<&Surface, IbError> {
        self.surfaces
            .get(id.0)
            .ok_or(IbError::UnknownSurface { id: id.0 })
    }

    fn surface_mut(&mut self, id: SurfaceId) -> Result<&mut Surface, IbError> {
        self.surfaces
            .get_mut(id.0)
            .ok_or(IbError::UnknownSurface { id: id.0 })
    }

    /// Moves a surface's markers to `positions` (lattice units); a triangulated surface's areas
    /// are recomputed from its triangles.
    pub fn set_positions(&mut self, id: SurfaceId, positions: &[[f64; 3]]) -> Result<(), IbError> {
        let s = self.surface_mut(id)?;
        check_per_marker(positions, s.len(), "positions", "position")?;
        if let Some(t) = &s.triangles {
            let areas = vertex_areas(positions, t);
            check_areas(&areas)?;
            s.areas = areas;
        }
        s.positions.copy_from_slice(positions);
        Ok(())
    }

    /// Sets a surface's prescribed marker velocities U_b (dx/dt).
    pub fn set_velocities(
        &mut self,
        id: SurfaceId,
        velocities: &[[f64; 3]],
    ) -> Result<(), IbError> {
        let s = self.surface_mut(id)?;
        check_per_marker(velocities, s.len(), "velocities", "velocity")?;
        s.velocities.copy_from_slice(velocities);
        Ok(())
    }

    /// Multi-direct forcing for the step `lattice` is about to take (the module doc's steps 1–3):
    /// sets the lattice's force field and each surface's [`Surface::force_density`]. Every sum
    /// runs in a fixed order (per marker over its support, per node over its markers in marker
    /// order), so the result is the same bytes at any thread count.
    pub fn force<P: Population>(
        &mut self,
        lattice: &mut Lattice<P>,
    ) -> Result<ForcingReport, IbError> {
        let points: Vec<Point> = self
            .surfaces
            .iter()
            .enumerate()
            .flat_map(|(s, surface)| {
                surface
                    .positions
                    .iter()
                    .enumerate()
                    .map(move |(m, &position)| Point {
                        position,
                        surface: s,
                        marker: m,
                    })
            })
            .collect();
        let support = self.support(&lattice.domain, &points)?;
        let (index, delta) = (&support.index, &support.delta);
        let markers = points.len();
        let nodes = support.nodes.len();
        // Step 1: u* and ρ at the support's nodes.
        let unforced = support.gather(lattice, |l, x, y, z| l.node_macroscopic_unforced(x, y, z));
        let rho_node: Vec<f64> = unforced.iter().map(|m| 1.0 + m.drho).collect();
        let mut u: Vec<[f64; 3]> = unforced.iter().map(|m| m.u).collect();
        let rho_marker: Vec<f64> = map_indexed(markers, |m| {
            let mut r = 0.0;
            for k in 0..STENCIL {
                r += delta[m][k] * rho_node[index[m][k] as usize];
            }
            r
        });
        let velocity: Vec<[f64; 3]> = points
            .iter()
            .map(|p| self.surfaces[p.surface].velocities[p.marker])
            .collect();
        let area: Vec<f64> = points
            .iter()
            .map(|p| self.surfaces[p.surface].areas[p.marker])
            .collect();
        // Per support node, the (marker, stencil entry) pairs that reach it, in marker order.
        let mut start = vec![0u32; nodes + 1];
        for ix in index {
            for &n in ix {
                start[n as usize + 1] += 1;
            }
        }
        for n in 0..nodes {
            start[n + 1] += start[n];
        }
        let mut fill = start.clone();
        let mut reach = vec![0u32; markers * STENCIL];
        for (m, ix) in index.iter().enumerate() {
            for (k, &n) in ix.iter().enumerate() {
                reach[fill[n as usize] as usize] = (m * STENCIL + k) as u32;
                fill[n as usize] += 1;
            }
        }
        // Step 2: the corrections.
        let mut marker_force = vec![[0.0; 3]; markers];
        let mut node_force = vec![[0.0; 3]; nodes];
        let limit = self.forcing.tolerance * self.forcing.reference_speed;
        let mut report = ForcingReport {
            markers,
            wall_markers: support.wall_markers,
            support_nodes: nodes,
            ..ForcingReport::default()
        };
        loop {
            let slip: Vec<[f64; 3]> = map_indexed(markers, |m| {
                let v = support.interpolate(&u, m);
                let b = velocity[m];
                [b[0] - v[0], b[1] - v[1], b[2] - v[2]]
            });
            let residual = slip
                .iter()
                .map(|s| (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt())
                .fold(0.0, f64::max);
            if report.iterations == 0 {
                report.initial_slip = residual;
            }
            report.slip_residual = residual;
            if residual <= limit || report.iterations >= self.forcing.max_iterations {
                break;
            }
            let correction: Vec<[f64; 3]> = slip
                .iter()
                .zip(&rho_marker)
                .map(|(s, r)| s.map(|c| 2.0 * r * c))
                .collect();
            for (f, d) in marker_force.iter_mut().zip(&correction) {
                for a in 0..3 {
                    f[a] += d[a];
                }
            }
            let spread: Vec<[f64; 3]> = map_indexed(nodes, |n| {
                let mut f = [0.0; 3];
                for &e in &reach[start[n] as usize..start[n + 1] as usize] {
                    let (m, k) = (e as usize / STENCIL, e as usize % STENCIL);
                    let w = delta[m][k] * area[m];
                    for a in 0..3 {
                        f[a] += correction[m][a] * w;
                    }
                }
                f
            });
            for n in 0..nodes {
                for a in 0..3 {
                    node_force[n][a] += spread[n][a];
                    u[n][a] += spread[n][a] / (2.0 * rho_node[n]);
                }
            }
            report.iterations += 1;
        }
        // Step 3: the field, in the last call's buffer (cleared: a caller may have added its
        // own forces to it) rather than a new allocation each step.
        let len = lattice.domain.len();
        let mut field = match lattice.take_force_field() {
            Some(mut f) if f.len() == len => {
                f.fill([0.0; 3]);
                f
            }
            _ => vec![[0.0; 3]; len],
        };
        for (&c, f) in support.nodes.iter().zip(&node_force) {
            field[c] = *f;
        }
        lattice.set_force_field(Some(field));
        for (p, f) in points.iter().zip(&marker_force) {
            self.surfaces[p.surface].force_density[p.marker] = *f;
        }
        Ok(report)
    }

    /// The fluid velocity the next collision uses, u = (Σ c_i f_i + F/2)/ρ with the force field
    /// as set, interpolated with the kernel at `points` (lattice units): U(X) = Σ_x u(x) δ(x − X).
    /// Read after [`Self::force`], it is the velocity the markers were forced to (to the slip
    /// residual); elsewhere, the IB's continuous velocity field (what the markers of a two-way
    /// coupled surface move with, dX/dt = U(X)). A point's errors name it as marker k of
    /// surface 0.
    pub fn interpolate_velocity<P: Population>(
        &mut self,
        lattice: &Lattice<P>,
        points: &[[f64; 3]],
    ) -> Result<Vec<[f64; 3]>, IbError> {
        let points: Vec<Point> = points
            .iter()
            .enumerate()
            .map(|(marker, &position)| Point {
                position,
                surface: 0,
                marker,
            })
            .collect();
        let support = self.support(&lattice.domain, &points)?;
        let u: Vec<[f64; 3]> = support
            .gather(lattice, |l, x, y, z| l.node_macroscopic(x, y, z))
            .iter()
            .map(|m| m.u)
            .collect();
        Ok(map_indexed(points.len(), |m| support.interpolate(&u, m)))
    }

    /// The supports of `points`, their nodes numbered in order of first use.
    fn support(&mut self, domain: &Domain, points: &[Point]) -> Result<Support, IbError> {
        if self.slot.len() != domain.len() {
            self.slot = vec![u32::MAX; domain.len()];
        }
        let stencils = map_indexed(points.len(), |k| stencil(domain, &points[k]));
        let mut support = Support {
            nodes: Vec::new(),
            index: Vec::with_capacity(points.len()),
            delta: Vec::with_capacity(points.len()),
            dims: domain.dims,
            wall_markers: 0,
        };
        let mut failure = None;
        for st in stencils {
            match st {
                Ok((cells, d, near_wall)) => {
                    support.wall_markers += near_wall as usize;
                    let mut ix = [0u32; STENCIL];
                    for (k, &c) in cells.iter().enumerate() {
                        if self.slot[c] == u32::MAX {
                            self.slot[c] = support.nodes.len() as u32;
                            support.nodes.push(c);
                        }
                        ix[k] = self.slot[c];
                    }
                    support.index.push(ix);
                    support.delta.push(d);
                }
                Err(e) => {
                    failure = Some(e);
                    break;
                }
            }
        }
        for &c in &support.nodes {
            self.slot[c] = u32::MAX;
        }
        match failure {
            Some(e) => Err(e),
            None => Ok(support),
        }
    }
}

/// A point with a kernel support: a marker, or a probe.
struct Point {
    position: [f64; 3],
    surface: usize,
    marker: usize,
}

/// The union of the supports of a set of points.
struct Support {
    /// The support's nodes (cells).
    nodes: Vec<usize>,
    /// Per point, its 64 nodes' indices in `nodes` and δ(x − X) at each.
    index: Vec<[u32; STENCIL]>,
    delta: Vec<[f64; STENCIL]>,
    dims: [usize; 3],
    /// Points whose kernel touched a solid node (renormalized on the fluid nodes).
    wall_markers: usize,
}

impl Support {
    /// `probe` at every node of the support.
    fn gather<P: Population, T: Send>(
        &self,
        lattice: &Lattice<P>,
        probe: impl Fn(&Lattice<P>, usize, usize, usize) -> T + Sync + Send,
    ) -> Vec<T> {
        let [nx, ny, _] = self.dims;
        map_indexed(self.nodes.len(), |n| {
            let c = self.nodes[n];
            probe(lattice, c % nx, (c / nx) % ny, c / (nx * ny))
        })
    }

    /// Σ_x v(x) δ(x − X) at point `m`, for `v` on the support's nodes.
    #[inline]
    fn interpolate(&self, v: &[[f64; 3]], m: usize) -> [f64; 3] {
        let mut out = [0.0; 3];
        for k in 0..STENCIL {
            let f = v[self.index[m][k] as usize];
            for a in 0..3 {
                out[a] += self.delta[m][k] * f[a];
            }
        }
        out
    }
}

/// Items below which a map runs on the calling thread: rayon's hand-off costs more than the
/// work (tens of µs on a loaded machine, and the forcing maps a few times per iteration).
const PARALLEL_MIN: usize = 512;

/// `(0..n).map(f)` collected in order, in parallel when `n` is large; each item is computed
/// alone, so the result does not depend on the split.
fn map_indexed<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync + Send) -> Vec<T> {
    if n < PARALLEL_MIN {
        (0..n).map(f).collect()
    } else {
        (0..n).into_par_iter().with_min_len(256).map(f).collect()
    }
}

/// The support of `point`: its 64 nodes' cells (x fastest within the 4 × 4 × 4 block, wrapped
/// on periodic axes) and δ(x − X) at each, and whether it touches a solid node: then the
/// kernel is restricted to the fluid nodes and renormalized to unit sum (the module doc's
/// "Near walls").
#[allow(clippy::type_complexity)]
fn stencil(
    domain: &Domain,
    point: &Point,
) -> Result<([usize; STENCIL], [f64; STENCIL], bool), IbError> {
    let position = point.position;
    let mut first = [0i64; 3];
    let mut weights = [[0.0; SUPPORT]; 3];
    let mut nodes = [[0usize; SUPPORT]; 3];
    for a in 0..3 {
        (first[a], weights[a]) = axis_weights(position[a]);
        let n = domain.dims[a] as i64;
        for k in 0..SUPPORT {
            let j = first[a] + k as i64;
            nodes[a][k] = if domain.periodic[a] {
                j.rem_euclid(n) as usize
            } else if (0..n).contains(&j) {
                j as usize
            } else if weights[a][k] == 0.0 {
                0
            } else {
                let mut node = position.map(|c| c.round() as i64);
                node[a] = j;
                return Err(IbError::Outside {
                    surface: point.surface,
                    marker: point.marker,
                    position,
                    node,
                    dims: domain.dims,
                });
            };
        }
    }
    let mut cells = [0usize; STENCIL];
    let mut delta = [0.0; STENCIL];
    // The solid share of the kernel, and the solid node of the largest weight.
    let mut solid_weight = 0.0;
    let mut nearest_solid: Option<(f64, [usize; 3])> = None;
    for k in 0..SUPPORT {
        for j in 0..SUPPORT {
            for i in 0..SUPPORT {
                let e = i + SUPPORT * (j + SUPPORT * k);
                let mut d = weights[0][i] * weights[1][j] * weights[2][k];
                let cell = domain.index(nodes[0][i], nodes[1][j], nodes[2][k]);
                if d > 0.0 && domain.is_solid(cell) {
                    solid_weight += d;
                    if nearest_solid.is_none_or(|(w, _)| d > w) {
                        nearest_solid = Some((d, [nodes[0][i], nodes[1][j], nodes[2][k]]));
                    }
                    d = 0.0;
                }
                cells[e] = cell;
                delta[e] = d;
            }
        }
    }
    if let Some((_, node)) = nearest_solid {
        let fluid_share = delta.iter().sum::<f64>();
        if fluid_share < MIN_FLUID_SHARE {
            return Err(IbError::Solid {
                surface: point.surface,
                marker: point.marker,
                position,
                node,
                fluid_share,
            });
        }
        debug_assert!((fluid_share + solid_weight - 1.0).abs() < 1e-12);
        for d in &mut delta {
            *d /= fluid_share;
        }
    }
    Ok((cells, delta, nearest_solid.is_some()))
}

/// The least share of a marker's kernel on fluid nodes: ½ for a marker on a plane wall
/// half-way between the last fluid and the first solid node, ¼ half a cell beyond it.
const MIN_FLUID_SHARE: f64 = 0.25;

#[cfg(test)]
mod tests {
    use super::*;

    /// Σ_j φ(x − j) = 1, Σ_j (x − j) φ(x − j) = 0 and Σ_j φ(x − j)² = 3/8 at many x (Peskin's
    /// defining conditions), and the support is |r| < 2.
    #[test]
    fn the_kernel_has_its_moments() {
        for k in 0..=200 {
            let x = -3.0 + 0.0371 * k as f64;
            let (mut sum, mut first, mut square) = (0.0, 0.0, 0.0);
            for j in -8..=8 {
                let r = x - j as f64;
                let p = peskin_kernel(r);
                sum += p;
                first += r * p;
                square += p * p;
            }
            assert!((sum - 1.0).abs() < 1e-14, "x {x}: Σφ = {sum}");
            assert!(first.abs() < 1e-14, "x {x}: Σrφ = {first}");
            assert!((square - 0.375).abs() < 1e-14, "x {x}: Σφ² = {square}");
        }
        assert_eq!(peskin_kernel(2.0), 0.0);
        assert_eq!(peskin_kernel(-2.5), 0.0);
        assert!((peskin_kernel(0.0) - 0.5).abs() < 1e-15);
        assert!((peskin_kernel(1.0) - 0.25).abs() < 1e-15);
    }

    use crate::domain::Domain;
    use crate::solver::{Collision, Macroscopic};
    use crate::testing::with_threads;

    fn lattice(dims: [usize; 3], periodic: [bool; 3]) -> Lattice<f64> {
        let mut l = Lattice::new(
            Domain::open_box(dims, periodic),
            Collision {
                tau: 0.8,
                smagorinsky: 0.0,
                body_force: [0.0; 3],
            },
        );
        l.initialize(|_, _, _| Macroscopic::default());
        l
    }

    fn forcing(max_iterations: usize) -> Forcing {
        Forcing {
            max_iterations,
            tolerance: 0.0,
            reference_speed: 0.02,
        }
    }

    /// A sphere of radius `r` (lattice units) about `centre`, `f`² triangles per icosahedron face.
    fn sphere(r: f64, centre: [f64; 3], f: usize) -> Surface {
        let mesh = TriMesh::icosphere(r, centre, f);
        Surface::from_triangles(mesh.nodes, mesh.tris).unwrap()
    }

    /// The vertex areas of a closed triangulation add up to its area, and move with it.
    #[test]
    fn vertex_areas_add_up_to_the_surface_area() {
        let mesh = TriMesh::icosphere(2.0, [5.0, 5.0, 5.0], 5);
        let frame = LatticeFrame {
            origin_mm: [1.0, 1.0, 1.0],
            dx_mm: 0.5,
        };
        let s = Surface::from_tri_mesh(&mesh, &frame).unwrap();
        let area_mm2 = mefi_mesh::surface_area(&mesh, None);
        let sum: f64 = s.areas().iter().sum();
        assert!(
            (sum * 0.25 / area_mm2 - 1.0).abs() < 1e-12,
            "{sum} dx² vs {area_mm2} mm²"
        );
        assert_eq!(
            frame.to_mm(s.positions()[7]),
            mesh.nodes[7].map(|c| c + 0.0)
        );
        let mut ib = ImmersedBoundary::new(forcing(1));
        let id = ib.add_surface(s);
        let doubled: Vec<[f64; 3]> = ib
            .surface(id)
            .unwrap()
            .positions()
            .iter()
            .map(|p| p.map(|c| 2.0 * c))
            .collect();
        ib.set_positions(id, &doubled).unwrap();
        let sum2: f64 = ib.surface(id).unwrap().areas().iter().sum();
        assert!((sum2 / sum - 4.0).abs() < 1e-12);
    }

    /// The surface goes back to mm with its fields in SI units, and writes as a `.vtu`.
    #[test]
    fn a_surface_writes_in_mm_and_si_units() {
        let mesh = TriMesh::icosphere(2.0, [5.0, 5.0, 5.0], 3);
        let frame = LatticeFrame {
            origin_mm: [1.0, 1.0, 1.0],
            dx_mm: 0.5,
        };
        let mut ib = ImmersedBoundary::new(forcing(1));
        let id = ib.add_surface(Surface::from_tri_mesh(&mesh, &frame).unwrap());
        let n = mesh.nodes.len();
        ib.set_velocities(id, &vec![[0.01, 0.0, 0.0]; n]).unwrap();
        let units = crate::PhysicalFlow {
            dx_m: 0.5e-3,
            kinematic_viscosity_m2_per_s: 3.3e-6,
            density_kg_per_m3: 1060.0,
            peak_velocity_m_per_s: 1.0,
            max_pressure_jump_pa: 100.0,
        }
        .lattice_units(0.05, &crate::Limits::default())
        .unwrap();
        let out = ib.surface(id).unwrap().to_tri_mesh(&frame, &units).unwrap();
        for (a, b) in out.nodes.iter().zip(&mesh.nodes) {
            assert!((0..3).all(|k| (a[k] - b[k]).abs() < 1e-12));
        }
        assert_eq!(out.tris, mesh.tris);
        let velocity = &out.node_fields[0];
        assert!((velocity.values[0] - 0.01 * units.velocity_scale_m_per_s()).abs() < 1e-12);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sphere.vtu");
        mefi_mesh::write_tri_vtu(&path, &out).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 0);
        assert!(
            Surface::from_markers(vec![[1.0; 3]], vec![1.0])
                .unwrap()
                .to_tri_mesh(&frame, &units)
                .is_none()
        );
    }

    /// What is refused: bad triangles, unused vertices, wrong lengths, non-finite values, a
    /// support leaving the box through a non-periodic face or touching a solid node.
    #[test]
    fn bad_surfaces_and_placements_are_refused() {
        let p = vec![
            [3.0, 3.0, 3.0],
            [4.0, 3.0, 3.0],
            [3.0, 4.0, 3.0],
            [9.0, 9.0, 9.0],
        ];
        assert_eq!(
            Surface::from_triangles(p.clone(), vec![[0, 1, 7]]),
            Err(IbError::Vertex {
                triangle: 0,
                vertex: 7,
                count: 4
            })
        );
        assert_eq!(
            Surface::from_triangles(p.clone(), vec![[0, 1, 2]]),
            Err(IbError::NoArea { marker: 3 })
        );
        assert_eq!(Surface::from_markers(vec![], vec![]), Err(IbError::Empty));
        assert!(matches!(
            Surface::from_markers(vec![[f64::NAN, 0.0, 0.0]], vec![1.0]),
            Err(IbError::NotFinite { marker: 0, .. })
        ));
        let mut ib = ImmersedBoundary::new(forcing(3));
        let id = ib.add_surface(Surface::from_triangles(p[..3].to_vec(), vec![[0, 1, 2]]).unwrap());
        assert_eq!(
            ib.set_velocities(id, &[[0.0; 3]; 2]),
            Err(IbError::Length {
                what: "velocities",
                expected: 3,
                got: 2
            })
        );
        assert_eq!(
            ib.surface(SurfaceId(4)).err(),
            Some(IbError::UnknownSurface { id: 4 })
        );
        // z is not periodic: a marker at z = 1.5 reaches z = −1 with weight φ(2.5) = 0 but
        // z = 0 … 3 only; at z = 0.5 its support reaches z = −1 with weight φ(1.5) > 0.
        let mut l = lattice([8, 8, 8], [true, true, false]);
        ib.set_positions(id, &[[3.0, 3.0, 1.5], [4.0, 3.0, 1.5], [3.0, 4.0, 1.5]])
            .unwrap();
        assert!(ib.force(&mut l).is_ok());
        ib.set_positions(id, &[[3.0, 3.0, 0.5], [4.0, 3.0, 1.5], [3.0, 4.0, 1.5]])
            .unwrap();
        assert!(matches!(
            ib.force(&mut l),
            Err(IbError::Outside {
                surface: 0,
                marker: 0,
                node: [3, 3, -1],
                ..
            })
        ));
        let solid = Domain::from_level_set([8, 8, 8], [true; 3], |q| q[0] - 5.5);
        let mut l = Lattice::<f64>::new(solid, l.collision);
        ib.set_positions(id, &[[3.0, 3.0, 3.0], [4.0, 3.0, 3.0], [3.0, 4.0, 3.0]])
            .unwrap();
        // x = 6, 7 are solid, the wall at 5.5: a marker at x = 4 gives x = 6 weight φ(2) = 0; at
        // 6.0 (half a cell beyond the wall) ¼ of its kernel is on fluid nodes, the least allowed;
        // at 6.3 only φ(1.3) + φ(1.7) = 0.161 (x = 5, and x = 8 wrapped to the fluid x = 0).
        assert_eq!(ib.force(&mut l).unwrap().wall_markers, 0);
        ib.set_positions(id, &[[3.0, 3.0, 3.0], [6.0, 3.0, 3.0], [3.0, 4.0, 3.0]])
            .unwrap();
        assert_eq!(ib.force(&mut l).unwrap().wall_markers, 1);
        ib.set_positions(id, &[[3.0, 3.0, 3.0], [6.3, 3.0, 3.0], [3.0, 4.0, 3.0]])
            .unwrap();
        match ib.force(&mut l) {
            Err(IbError::Solid {
                marker: 1,
                node: [6, 3, 3],
                fluid_share,
                ..
            }) => {
                let expected = peskin_kernel(1.3) + peskin_kernel(1.7);
                assert!((fluid_share - expected).abs() < 1e-12, "{fluid_share}")
            }
            other => panic!("{other:?}"),
        }
    }

    /// Near a wall the kernel is renormalized on the fluid nodes: its weights sum to one (a
    /// uniform field is interpolated exactly) and are zero on solid nodes, and the spread force
    /// is the markers' force, none of it on solid nodes; away from walls the kernel is Peskin's
    /// unchanged.
    #[test]
    fn the_kernel_is_renormalized_at_walls() {
        let domain = Domain::from_level_set([10, 10, 10], [true; 3], |q| 2.5 - q[0]);
        let mut l = Lattice::<f64>::new(
            domain,
            Collision {
                tau: 0.8,
                smagorinsky: 0.0,
                body_force: [0.0; 3],
            },
        );
        l.initialize(|_, _, _| Macroscopic::default());
        let points: Vec<[f64; 3]> = (0..12)
            .map(|k| {
                [
                    2.0 + 0.25 * k as f64,
                    4.1 + 0.1 * k as f64,
                    5.3 - 0.07 * k as f64,
                ]
            })
            .collect();
        for (marker, &position) in points.iter().enumerate() {
            let point = Point {
                position,
                surface: 0,
                marker,
            };
            let (cells, delta, near_wall) = stencil(&l.domain, &point).unwrap();
            let sum: f64 = delta.iter().sum();
            assert!((sum - 1.0).abs() < 1e-15, "{position:?}: Σδ = {sum}");
            assert_eq!(near_wall, position[0] < 4.0, "{position:?}");
            for (c, d) in cells.iter().zip(&delta) {
                assert!(!l.domain.is_solid(*c) || *d == 0.0, "{position:?}");
            }
            if !near_wall {
                let w = position.map(|x| axis_weights(x).1);
                for (e, d) in delta.iter().enumerate() {
                    let (i, j, k) = (
                        e % SUPPORT,
                        (e / SUPPORT) % SUPPORT,
                        e / (SUPPORT * SUPPORT),
                    );
                    assert_eq!(*d, w[0][i] * w[1][j] * w[2][k], "{position:?}");
                }
            }
        }
        let mut ib = ImmersedBoundary::new(forcing(1));
        let areas = vec![0.3; points.len()];
        let id = ib.add_surface(Surface::from_markers(points.clone(), areas).unwrap());
        ib.set_velocities(id, &vec![[0.0; 3]; points.len()])
            .unwrap();
        let report = ib.force(&mut l).unwrap();
        // Markers below x = 4 reach the solid x ≤ 2 with weight.
        assert_eq!(report.wall_markers, 8);
        let total = ib.surface(id).unwrap().total_force();
        let field = l.force_field().unwrap();
        let mut spread = [0.0; 3];
        for (cell, f) in field.iter().enumerate() {
            if l.domain.is_solid(cell) {
                assert_eq!(*f, [0.0; 3], "cell {cell}");
            }
            for a in 0..3 {
                spread[a] += f[a];
            }
        }
        for a in 0..3 {
            assert!((spread[a] + total[a]).abs() < 1e-15, "{spread:?} {total:?}");
        }
    }

    /// The spread force is the markers' force, Σ_x f(x) = Σ_X F(X) ΔA_X (the kernel sums to
    /// one), the reported slip residual is what the interpolation reads after the forcing, and
    /// it falls with the iterations.
    #[test]
    fn spreading_conserves_the_force_and_the_slip_falls() {
        let mut l = lattice([16, 16, 16], [true; 3]);
        let mut ib = ImmersedBoundary::new(forcing(1));
        let id = ib.add_surface(sphere(4.0, [8.2, 7.9, 8.05], 8));
        let n = ib.surface(id).unwrap().len();
        ib.set_velocities(id, &vec![[0.02, -0.01, 0.005]; n])
            .unwrap();
        let mut residuals = Vec::new();
        for k in [1, 4, 16] {
            ib.forcing.max_iterations = k;
            let r = ib.force(&mut l).unwrap();
            assert_eq!(r.iterations, k);
            assert_eq!(r.markers, n);
            residuals.push(r.slip_residual);
            let total = ib.surface(id).unwrap().total_force();
            let mut spread = [0.0; 3];
            for f in l.force_field().unwrap() {
                for a in 0..3 {
                    spread[a] += f[a];
                }
            }
            for a in 0..3 {
                assert!(
                    (spread[a] + total[a]).abs() < 1e-13,
                    "{spread:?} vs {total:?}"
                );
            }
            let s = ib.surface(id).unwrap();
            let (x, v) = (s.positions().to_vec(), s.velocities().to_vec());
            let u = ib.interpolate_velocity(&l, &x).unwrap();
            let read = u
                .iter()
                .zip(&v)
                .map(|(u, v)| {
                    ((u[0] - v[0]).powi(2) + (u[1] - v[1]).powi(2) + (u[2] - v[2]).powi(2)).sqrt()
                })
                .fold(0.0, f64::max);
            assert!(
                (read - r.slip_residual).abs() < 1e-15,
                "{read} vs {}",
                r.slip_residual
            );
        }
        assert!(
            residuals[1] < 0.3 * residuals[0] && residuals[2] < 0.1 * residuals[1],
            "{residuals:?}"
        );
        let traction = ib.surface(id).unwrap().traction_pa(2.0);
        let f = ib.surface(id).unwrap().force_density()[0];
        assert_eq!(traction[0], f.map(|c| -2.0 * c));
    }

    /// A moving sphere dense enough for the parallel maps (2252 markers, over 2048 support
    /// nodes) gives the same bytes on
    /// one and two threads: the flow, the force densities and the reports.
    #[test]
    fn forcing_does_not_depend_on_the_thread_count() {
        let run = |threads: usize| {
            with_threads(threads, || {
                let mut l = lattice([20, 20, 20], [true; 3]);
                let mut ib = ImmersedBoundary::new(forcing(4));
                let id = ib.add_surface(sphere(6.0, [9.6, 10.1, 10.3], 15));
                let rest = ib.surface(id).unwrap().positions().to_vec();
                let mut reports = Vec::new();
                for t in 0..4 {
                    let dx = 0.03 * t as f64;
                    let moved: Vec<[f64; 3]> =
                        rest.iter().map(|p| [p[0] + dx, p[1], p[2]]).collect();
                    ib.set_positions(id, &moved).unwrap();
                    ib.set_velocities(id, &vec![[0.03, 0.0, 0.0]; moved.len()])
                        .unwrap();
                    reports.push(ib.force(&mut l).unwrap());
                    l.step();
                }
                (
                    l.macroscopic(),
                    ib.surface(id).unwrap().force_density().to_vec(),
                    reports,
                )
            })
        };
        let (a, b) = (run(1), run(2));
        assert!(a.2[0].markers >= 2048 && a.2[0].support_nodes >= 2048);
        assert_eq!(a, b);
    }
}
