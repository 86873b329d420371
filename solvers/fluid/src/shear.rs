//! Wall shear stress from the non-equilibrium stress: on the walls of the lattice at their
//! boundary nodes (walls given as a level set, or voxelized from a triangle surface), and on
//! both sides of an immersed surface.
//!
//! The viscous traction on a surface of unit normal n is σ·n with σ = 2ρν S
//! ([`crate::NodeStrain`]: S from Π^neq, Krüger, Varnik & Raabe 2009, PRE 79:046704); its
//! tangential part, τ_w = σ·n − (n·σ·n) n, is the wall shear stress (HemeLB's definition;
//! Matyka, Koza & Mirosław 2013, Comput. Fluids 73:115). ν is the molecular viscosity: the wall
//! stress of an LES is the resolved viscous one. A boundary node lies up to one cell from the
//! wall, the stress varies across that distance, and Π^neq at a node whose populations came from
//! the interpolated bounce-back is not the flow's (Stahl, Chopard & Latt 2010, Comput. Fluids
//! 39:1625). So the wall value is extrapolated linearly along the normal from two points 2 and 3
//! cells into the fluid (trilinear interpolation of the node strains): in a pipe, 0.37 % / 0.22 %
//! RMS at R = 6.3 / 12.6 cells, where the boundary nodes' values are 12.5 % / 6.0 % off.
//!
//! Units: lattice (ρ (dx/dt)² per unit); × [`crate::LatticeUnits::pressure_scale_pa`] · 3
//! (= ρ_phys (dx/dt)²) for Pa.

use rayon::prelude::*;

use crate::solver::{Lattice, Population};
use crate::voxelize::SurfaceDistance;

/// The wall shear stress at one wall point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallShear {
    /// The boundary node it was computed from.
    pub node: [usize; 3],
    /// The nearest wall point (lattice coordinates) and the unit normal there, into the wall.
    pub wall_point: [f64; 3],
    pub normal: [f64; 3],
    /// τ_w (lattice units), tangential to the wall: the shear the fluid exerts on the wall,
    /// −[σ n − (n·σ n) n] with n into the wall (along the flow next to it).
    pub shear_stress: [f64; 3],
}

/// S n − (n·S n) n for the strain rate S (xx, yy, zz, xy, xz, yz) and unit normal n.
pub fn tangential_strain(s: &[f64; 6], n: [f64; 3]) -> [f64; 3] {
    let sn = [
        s[0] * n[0] + s[3] * n[1] + s[4] * n[2],
        s[3] * n[0] + s[1] * n[1] + s[5] * n[2],
        s[4] * n[0] + s[5] * n[1] + s[2] * n[2],
    ];
    let nsn = sn[0] * n[0] + sn[1] * n[1] + sn[2] * n[2];
    [sn[0] - nsn * n[0], sn[1] - nsn * n[1], sn[2] - nsn * n[2]]
}

/// The distances from the wall (cells) of the two points the wall value is extrapolated from.
const INNER: [f64; 2] = [2.0, 3.0];

/// The molecular kinematic viscosity ν = c_s²(τ₀ − ½) of a lattice.
fn viscosity<P: Population>(lattice: &Lattice<P>) -> f64 {
    (lattice.collision.tau - 0.5) / 3.0
}

/// ρ and the strain rate at a point, by trilinear interpolation of the eight surrounding nodes
/// (wrapped across periodic faces); `None` when one of them is solid or outside the box.
pub fn strain_at<P: Population>(lattice: &Lattice<P>, p: [f64; 3]) -> Option<(f64, [f64; 6])> {
    let d = &lattice.domain;
    let base = [p[0].floor(), p[1].floor(), p[2].floor()];
    let t = [p[0] - base[0], p[1] - base[1], p[2] - base[2]];
    let mut rho = 0.0;
    let mut s = [0.0; 6];
    for corner in 0..8 {
        let o = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
        let mut w = 1.0;
        for a in 0..3 {
            w *= if o[a] == 1 { t[a] } else { 1.0 - t[a] };
        }
        let cell = d.wrap([0, 1, 2].map(|a| base[a] as i64 + o[a] as i64))?;
        if d.is_solid(cell) {
            return None;
        }
        let q = [
            cell % d.dims[0],
            (cell / d.dims[0]) % d.dims[1],
            cell / (d.dims[0] * d.dims[1]),
        ];
        if w == 0.0 {
            continue;
        }
        let n = lattice.node_strain(q[0], q[1], q[2]);
        rho += w * (1.0 + n.drho);
        for k in 0..6 {
            s[k] += w * n.strain_rate[k];
        }
    }
    Some((rho, s))
}

/// The wall shear stress at every fluid node with a wall link, for walls that are the zero
/// level of `phi` (a signed distance in lattice units, negative in the fluid, as given to
/// [`crate::Domain::from_level_set`]): the normal n = ∇φ/|∇φ| (into the wall) by central
/// differences, the wall point x_w = x_b − φ(x_b) n, and τ_w there extrapolated linearly from
/// x_w − 2n and x_w − 3n (the boundary node's own value where one of those points' cells
/// touches a solid, in gaps narrower than about four cells).
/// Links that leave the box through a non-periodic face are not walls of `phi` and are skipped.
/// In node order; computed per node in parallel, so the same at any thread count.
pub fn wall_shear_stress<P: Population>(
    lattice: &Lattice<P>,
    phi: impl Fn([f64; 3]) -> f64 + Sync,
) -> Vec<WallShear> {
    wall_shear_stress_at(lattice, |p| {
        let h = 1e-4;
        let mut n = [0.0; 3];
        for a in 0..3 {
            let (mut plus, mut minus) = (p, p);
            plus[a] += h;
            minus[a] -= h;
            n[a] = (phi(plus) - phi(minus)) / (2.0 * h);
        }
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if len.is_nan() || len <= 0.0 {
            return None;
        }
        let n = n.map(|v| v / len);
        let distance = -phi(p);
        (0.0..=2.0)
            .contains(&distance)
            .then(|| ([0, 1, 2].map(|a| p[a] + distance * n[a]), n))
    })
}

/// [`wall_shear_stress`] for walls voxelized from a triangle surface
/// ([`crate::Domain::from_surface`]), `surface` the same mesh on the same grid: the wall point
/// x_w is the surface's point nearest to the boundary node x_b, and n = (x_w − x_b)/|x_w − x_b|
/// (into the wall: the node is on the fluid side, whichever side of the surface that is).
/// Nodes on the surface itself (|x_w − x_b| < 1e-9 cells) and links that leave the box through
/// a non-periodic face with no surface within reach are skipped.
pub fn mesh_wall_shear_stress<P: Population>(
    lattice: &Lattice<P>,
    surface: &SurfaceDistance,
) -> Vec<WallShear> {
    wall_shear_stress_at(lattice, |p| {
        let wall = surface.nearest(p)?;
        let d = [0, 1, 2].map(|a| wall[a] - p[a]);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        (len >= 1e-9).then(|| (wall, d.map(|v| v / len)))
    })
}

/// The wall shear stress at every fluid node with a wall link for which `wall` gives the wall
/// point x_w and the unit normal n into the wall: τ_w at x_w extrapolated linearly from
/// x_w − 2n and x_w − 3n, or the node's own where one of those points' cells touches a solid.
fn wall_shear_stress_at<P: Population>(
    lattice: &Lattice<P>,
    wall: impl Fn([f64; 3]) -> Option<([f64; 3], [f64; 3])> + Sync,
) -> Vec<WallShear> {
    let d = &lattice.domain;
    let nu = viscosity(lattice);
    let [nx, ny, _] = d.dims;
    (0..d.len())
        .into_par_iter()
        .filter_map(|cell| {
            if d.boundary[cell] == u32::MAX {
                return None;
            }
            let (x, y, z) = (cell % nx, (cell / nx) % ny, cell / (nx * ny));
            let p = [x as f64, y as f64, z as f64];
            let (wall, n) = wall(p)?;
            let node = lattice.node_strain(x, y, z);
            let rho = 1.0 + node.drho;
            let (a1, a2) = (INNER[0], INNER[1]);
            let near = strain_at(lattice, [0, 1, 2].map(|a| wall[a] - a1 * n[a]));
            let far = strain_at(lattice, [0, 1, 2].map(|a| wall[a] - a2 * n[a]));
            let strain = match (near, far) {
                (Some((_, s1)), Some((_, s2))) => {
                    let (t1, t2) = (tangential_strain(&s1, n), tangential_strain(&s2, n));
                    [0, 1, 2].map(|k| t1[k] + a1 / (a2 - a1) * (t1[k] - t2[k]))
                }
                _ => tangential_strain(&node.strain_rate, n),
            };
            Some(WallShear {
                node: [x, y, z],
                wall_point: wall,
                normal: n,
                shear_stress: strain.map(|s| -2.0 * rho * nu * s),
            })
        })
        .collect()
}

/// The viscous shear stress on both sides of an immersed surface: at each point X with unit
/// normal n, τ = 2ρν[S n − (n·S n) n] from the strain interpolated at X + `offset` n (the side n
/// points to) and X − `offset` n. The offset must clear the forcing kernel's smearing band
/// (2 cells for the 4-point kernel; 2.5 is a good choice) — the stress there is the flow's, not
/// the regularized jump's. `None` for a side whose interpolation cell touches a solid.
pub fn surface_shear_stress<P: Population>(
    lattice: &Lattice<P>,
    points: &[[f64; 3]],
    normals: &[[f64; 3]],
    offset: f64,
) -> Vec<[Option<[f64; 3]>; 2]> {
    let nu = viscosity(lattice);
    points
        .iter()
        .zip(normals)
        .map(|(x, n)| {
            [1.0, -1.0].map(|side| {
                let p = [0, 1, 2].map(|a| x[a] + side * offset * n[a]);
                strain_at(lattice, p)
                    .map(|(rho, s)| tangential_strain(&s, *n).map(|t| 2.0 * rho * nu * t))
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{cylinder, grid, surface, to_mm, with_threads};
    use crate::voxelize::Fluid;
    use crate::{Collision, Domain, Macroscopic};

    /// The RMS relative error of the wall shear stress of steady Poiseuille flow in a pipe of
    /// `radius` off the lattice (axis along z, periodic), against the exact τ_w = G R/2 along
    /// the axis everywhere on the wall; the wall a level set, or (`mesh`) voxelized from a
    /// cylinder of 256 sides. Every wall point's stress must lie along the axis, and be the
    /// same on one thread and two.
    fn pipe_shear_error(radius: f64, mesh: bool) -> f64 {
        let n = (2.0 * radius).ceil() as usize + 3;
        let c = [0.5 * (n - 1) as f64 + 0.13, 0.5 * (n - 1) as f64 - 0.07];
        let phi =
            move |p: [f64; 3]| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt() - radius;
        let dims = [n, n, 2];
        let periodic = [false, false, true];
        let g = grid(dims);
        let (nodes, tris) = cylinder(2, c, radius, [-2.0, 4.0], 256, 6, 0.05);
        let triangulated = surface(to_mm(&g, nodes), tris);
        let domain = if mesh {
            Domain::from_surface(&triangulated, &g, periodic, Fluid::Inside)
                .unwrap()
                .0
        } else {
            Domain::from_level_set(dims, periodic, phi)
        };
        let tau = 0.8;
        let nu = (tau - 0.5) / 3.0;
        let force = 4.0 * nu * 0.02 / (radius * radius);
        let mut l = Lattice::<f64>::new(
            domain,
            Collision {
                tau,
                smagorinsky: 0.0,
                body_force: [0.0, 0.0, force],
            },
        );
        l.initialize(|_, _, _| Macroscopic::default());
        for _ in 0..(20.0 * radius * radius / nu) as usize {
            l.step();
        }
        let exact = force * radius / 2.0;
        let distance = SurfaceDistance::new(&triangulated, &g).unwrap();
        let shear_on = |threads| {
            with_threads(threads, || {
                if mesh {
                    mesh_wall_shear_stress(&l, &distance)
                } else {
                    wall_shear_stress(&l, phi)
                }
            })
        };
        let shear = shear_on(2);
        assert!(!shear.is_empty());
        assert_eq!(shear, shear_on(1));
        let mut e2 = 0.0;
        for w in &shear {
            assert!(w.shear_stress[0].abs() < 0.05 * exact, "{w:?}");
            e2 += (w.shear_stress[2] / exact - 1.0).powi(2);
        }
        (e2 / shear.len() as f64).sqrt()
    }

    /// The level-set pipe: the RMS error, measured 0.37 % / 0.22 % at R = 6.3 / 12.6 (the
    /// boundary nodes' own values are 12.5 % / 6.0 % off: first order, and Π^neq at a
    /// bounce-back node is not the flow's), is held to twice that, and it falls.
    #[test]
    fn pipe_wall_shear_stress_is_g_r_over_2() {
        let (coarse, fine) = (pipe_shear_error(6.3, false), pipe_shear_error(12.6, false));
        assert!(
            coarse < 7.5e-3 && fine < 4.5e-3 && fine < coarse,
            "{coarse} {fine}"
        );
    }

    /// The same pipe voxelized from a triangulated cylinder, the wall points the mesh's nearest
    /// points: within the level-set pipe's bounds, falling under refinement (measured 0.373 % /
    /// 0.222 % at R = 6.3 / 12.6, the level set's 0.373 % / 0.221 %; 256 sides: the polygon's
    /// sagitta is 7.5e-5 R).
    #[test]
    fn mesh_pipe_wall_shear_stress_is_g_r_over_2() {
        let (coarse, fine) = (pipe_shear_error(6.3, true), pipe_shear_error(12.6, true));
        assert!(
            coarse < 7.5e-3 && fine < 4.5e-3 && fine < coarse,
            "{coarse} {fine}"
        );
    }

    /// The nearest point of the triangulated cylinder to points within reach is within the
    /// sagitta of the exact circle's; beyond reach there is none.
    #[test]
    fn the_nearest_surface_point_lies_on_the_cylinder() {
        let (radius, c) = (6.3, [8.13, 7.93]);
        let g = grid([17, 17, 2]);
        let (nodes, tris) = cylinder(2, c, radius, [-2.0, 4.0], 256, 6, 0.05);
        let distance = SurfaceDistance::new(&surface(to_mm(&g, nodes), tris), &g).unwrap();
        let sagitta = radius * (1.0 - (std::f64::consts::PI / 256.0).cos());
        for k in 0..40 {
            let angle = 0.37 * k as f64;
            let r = radius - 1.9 + 3.8 * (k as f64 / 39.0);
            let p = [
                c[0] + r * angle.cos(),
                c[1] + r * angle.sin(),
                0.4 + 0.03 * k as f64,
            ];
            let q = distance.nearest(p).expect("a wall point within reach");
            let rq = ((q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2)).sqrt();
            assert!((rq - radius).abs() <= sagitta + 1e-12, "{p:?} → {q:?}");
            let d = (0..3).map(|a| (q[a] - p[a]).powi(2)).sum::<f64>().sqrt();
            assert!(
                (d - (r - radius).abs()).abs() <= sagitta + 1e-9,
                "{p:?}: {d}"
            );
        }
        assert_eq!(distance.nearest([c[0], c[1], 1.0]), None);
    }
}
