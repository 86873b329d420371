//! Derived fields and VTK output of a lattice: the vorticity by finite differences, and VTK XML
//! `ImageData` (`.vti`) files for ParaView, placed in the meshes' space (mm) so that they overlay
//! the `.vtu` surfaces of `mefi-mesh`.
//!
//! The file follows the VTK file-format specification ("VTK XML Formats", Kitware) in the style
//! of `mefi-mesh`'s `.vtu` writer: one piece, every `DataArray` inline with `format="binary"`,
//! the base64 encoding of `[u64 byte count][raw little-endian values]` (`header_type="UInt64"`,
//! no compressor); fields as `PointData` in `Float32` or `Float64`, masks as `UInt8`. Written by
//! hand so that the bytes are deterministic (no timestamps, no range attributes); `vtkio` reads
//! them back in the tests.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use mefi_mesh::vtk_xml::push_data_array;
use rayon::prelude::*;
use thiserror::Error;

use crate::domain::Domain;
use crate::solver::{Lattice, Population};
use crate::units::LatticeUnits;
use crate::voxelize::Grid;

/// The vorticity ω = ∇ × u of the node velocities `velocity` (x fastest, as
/// [`Lattice::macroscopic`] gives them) at every node of `domain`, zero in solids; in lattice
/// units (per time step): with u_phys = u dx/dt and ∂/∂x_phys = (1/dx) ∂/∂x, ω_phys = ω/dt (1/s).
///
/// Each ∂u/∂x_a at a fluid node uses the fluid nodes along a only (wrapping across a periodic
/// face), at second order where it can: the central difference (u₊₁ − u₋₁)/2 where both
/// neighbours are fluid; the one-sided (3u₀ − 4u₋₁ + u₋₂)/2 where the node ahead is solid or
/// beyond a non-periodic face and the two behind are fluid (mirrored, −(3u₀ − 4u₊₁ + u₊₂)/2,
/// where the node behind is missing); the first-order u₊₁ − u₀ or u₀ − u₋₁ where only one fluid
/// node is on that side; 0 where both neighbours are missing (a one-node gap). All are exact for
/// a linear field, and all but the first-order ones for a quadratic one. Panics if `velocity`
/// has not one value per node.
pub fn vorticity(domain: &Domain, velocity: &[[f64; 3]]) -> Vec<[f64; 3]> {
    assert_eq!(
        velocity.len(),
        domain.len(),
        "one velocity per node of the domain"
    );
    let [nx, ny, nz] = domain.dims;
    let planes: Vec<Vec<[f64; 3]>> = (0..nz)
        .into_par_iter()
        .map(|z| {
            let mut out = vec![[0.0; 3]; nx * ny];
            for y in 0..ny {
                for x in 0..nx {
                    let cell = domain.index(x, y, z);
                    if domain.is_solid(cell) {
                        continue;
                    }
                    let p = [x as i64, y as i64, z as i64];
                    // g[a][b] = ∂u_b/∂x_a.
                    let g = [0, 1, 2].map(|a| derivative(domain, velocity, p, a));
                    out[x + nx * y] = [g[1][2] - g[2][1], g[2][0] - g[0][2], g[0][1] - g[1][0]];
                }
            }
            out
        })
        .collect();
    planes.concat()
}

/// ∂u/∂x_a at the fluid node `p` by the stencils of [`vorticity`].
fn derivative(domain: &Domain, velocity: &[[f64; 3]], p: [i64; 3], a: usize) -> [f64; 3] {
    let at = |k: i64| {
        let mut q = p;
        q[a] += k;
        domain
            .wrap(q)
            .filter(|&c| !domain.is_solid(c))
            .map(|c| velocity[c])
    };
    let u0 = velocity[domain.index(p[0] as usize, p[1] as usize, p[2] as usize)];
    let combine = |terms: &[(f64, [f64; 3])]| {
        [0, 1, 2].map(|b| terms.iter().map(|(w, u)| w * u[b]).sum::<f64>())
    };
    match (at(-1), at(1)) {
        (Some(minus), Some(plus)) => combine(&[(0.5, plus), (-0.5, minus)]),
        (Some(minus), None) => match at(-2) {
            Some(minus2) => combine(&[(1.5, u0), (-2.0, minus), (0.5, minus2)]),
            None => combine(&[(1.0, u0), (-1.0, minus)]),
        },
        (None, Some(plus)) => match at(2) {
            Some(plus2) => combine(&[(-1.5, u0), (2.0, plus), (-0.5, plus2)]),
            None => combine(&[(1.0, plus), (-1.0, u0)]),
        },
        (None, None) => [0.0; 3],
    }
}

/// The values of one point field of a `.vti`, one entry per node, x fastest.
#[derive(Debug, Clone, Copy)]
pub enum FieldData<'a> {
    Scalar(&'a [f64]),
    Vector(&'a [[f64; 3]]),
    /// Written as `UInt8` 0 or 1.
    Mask(&'a [bool]),
}

impl FieldData<'_> {
    fn len(&self) -> usize {
        match self {
            FieldData::Scalar(v) => v.len(),
            FieldData::Vector(v) => v.len(),
            FieldData::Mask(v) => v.len(),
        }
    }
}

/// The floating-point type the scalar and vector fields are written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    Float32,
    Float64,
}

/// Why a `.vti` was not written; every variant names the file.
#[derive(Debug, Error)]
pub enum OutputError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: field {name:?} has {len} values for {nodes} nodes", path.display())]
    FieldLength {
        path: PathBuf,
        name: String,
        len: usize,
        nodes: usize,
    },
    #[error("{}: {message}", path.display())]
    Grid { path: PathBuf, message: String },
}

/// Writes the point fields `fields` (name, values) on the lattice `grid` (origin and spacing in
/// mm) as a VTK XML `ImageData` file, in the order given; scalars and vectors in `precision`,
/// masks as `UInt8`. Fails if the grid has no nodes or a non-finite or non-positive spacing, a
/// field has not one value per node, or the file cannot be written.
pub fn write_vti(
    path: &Path,
    grid: &Grid,
    fields: &[(&str, FieldData)],
    precision: Precision,
) -> Result<(), OutputError> {
    let grid_error = |message: String| OutputError::Grid {
        path: path.to_path_buf(),
        message,
    };
    if grid.dims.contains(&0) {
        return Err(grid_error(format!(
            "the grid has no nodes (dims {:?})",
            grid.dims
        )));
    }
    if !(grid.dx_mm.is_finite() && grid.dx_mm > 0.0) {
        return Err(grid_error(format!(
            "the grid spacing must be positive and finite (got {} mm)",
            grid.dx_mm
        )));
    }
    if !grid.origin_mm.iter().all(|v| v.is_finite()) {
        return Err(grid_error(format!(
            "the grid origin must be finite (got {:?} mm)",
            grid.origin_mm
        )));
    }
    let nodes = grid.dims.iter().product::<usize>();
    for (name, data) in fields {
        if data.len() != nodes {
            return Err(OutputError::FieldLength {
                path: path.to_path_buf(),
                name: name.to_string(),
                len: data.len(),
                nodes,
            });
        }
    }
    let [nx, ny, nz] = grid.dims;
    let extent = format!("0 {} 0 {} 0 {}", nx - 1, ny - 1, nz - 1);
    let [ox, oy, oz] = grid.origin_mm;
    let dx = grid.dx_mm;
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n",
    );
    let _ = writeln!(
        s,
        "  <ImageData WholeExtent=\"{extent}\" Origin=\"{ox} {oy} {oz}\" Spacing=\"{dx} {dx} {dx}\">"
    );
    let _ = writeln!(s, "    <Piece Extent=\"{extent}\">");
    s.push_str("      <PointData>\n");
    for (name, data) in fields {
        match data {
            FieldData::Scalar(v) => push_floats(&mut s, name, 1, v.iter().copied(), precision),
            FieldData::Vector(v) => {
                push_floats(&mut s, name, 3, v.iter().flatten().copied(), precision)
            }
            FieldData::Mask(v) => {
                let bytes: Vec<u8> = v.iter().map(|&b| u8::from(b)).collect();
                push_data_array(&mut s, "UInt8", Some(name), 1, &bytes);
            }
        }
    }
    s.push_str("      </PointData>\n");
    s.push_str("    </Piece>\n  </ImageData>\n</VTKFile>\n");
    std::fs::write(path, s).map_err(|source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes the flow of `lattice`, placed by `grid` (mm), as a `.vti` in SI units:
/// `velocity_m_per_s` = u dx/dt, `pressure_pa` = p − p_ref = ρ c_s² (dx/dt)² δρ
/// ([`LatticeUnits::pressure_scale_pa`]), `vorticity_per_s` = ω/dt ([`vorticity`]), all zero in
/// solids, and the `solid` mask. Fails as [`write_vti`] does, and if the grid's dims are not the
/// lattice's or its spacing is not the units' dx (relative 1e-9).
pub fn write_lattice_vti<P: Population>(
    path: &Path,
    lattice: &Lattice<P>,
    grid: &Grid,
    units: &LatticeUnits,
    precision: Precision,
) -> Result<(), OutputError> {
    let domain = &lattice.domain;
    let grid_error = |message: String| OutputError::Grid {
        path: path.to_path_buf(),
        message,
    };
    if grid.dims != domain.dims {
        return Err(grid_error(format!(
            "the grid's dims {:?} are not the lattice's {:?}",
            grid.dims, domain.dims
        )));
    }
    let same_spacing = (grid.dx_mm * 1e-3 - units.dx_m).abs() <= 1e-9 * units.dx_m;
    if !same_spacing {
        return Err(grid_error(format!(
            "the grid spacing {} mm is not the lattice units' dx = {} m",
            grid.dx_mm, units.dx_m
        )));
    }
    let flow = lattice.macroscopic();
    let speed = units.velocity_scale_m_per_s();
    let velocity_lattice: Vec<[f64; 3]> = flow.iter().map(|m| m.u).collect();
    let velocity: Vec<[f64; 3]> = velocity_lattice
        .iter()
        .map(|u| u.map(|v| v * speed))
        .collect();
    let pressure: Vec<f64> = flow
        .iter()
        .map(|m| m.drho * units.pressure_scale_pa())
        .collect();
    let vorticity: Vec<[f64; 3]> = vorticity(domain, &velocity_lattice)
        .into_iter()
        .map(|w| w.map(|v| v / units.dt_s))
        .collect();
    write_vti(
        path,
        grid,
        &[
            ("velocity_m_per_s", FieldData::Vector(&velocity)),
            ("pressure_pa", FieldData::Scalar(&pressure)),
            ("vorticity_per_s", FieldData::Vector(&vorticity)),
            ("solid", FieldData::Mask(&domain.solid)),
        ],
        precision,
    )
}

fn push_floats(
    s: &mut String,
    name: &str,
    components: usize,
    values: impl Iterator<Item = f64>,
    precision: Precision,
) {
    let (ty, bytes): (&str, Vec<u8>) = match precision {
        Precision::Float32 => (
            "Float32",
            values.flat_map(|v| (v as f32).to_le_bytes()).collect(),
        ),
        Precision::Float64 => ("Float64", values.flat_map(|v| v.to_le_bytes()).collect()),
    };
    push_data_array(s, ty, Some(name), components, &bytes);
}

#[cfg(test)]
mod tests {
    use vtkio::model::{Attribute, DataSet, Extent, ImageDataPiece, Piece};

    use super::*;
    use crate::solver::{Collision, Macroscopic};
    use crate::units::{Limits, PhysicalFlow};

    /// The velocity `u(p)` at every node (x fastest).
    fn field(dims: [usize; 3], u: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    out.push(u([x as f64, y as f64, z as f64]));
                }
            }
        }
        out
    }

    /// The largest |ω − expected(p)| over the fluid nodes.
    fn worst(d: &Domain, w: &[[f64; 3]], expected: impl Fn([f64; 3]) -> [f64; 3]) -> f64 {
        let mut worst = 0.0f64;
        for z in 0..d.dims[2] {
            for y in 0..d.dims[1] {
                for x in 0..d.dims[0] {
                    let cell = d.index(x, y, z);
                    if d.is_solid(cell) {
                        assert_eq!(w[cell], [0.0; 3]);
                        continue;
                    }
                    let e = expected([x as f64, y as f64, z as f64]);
                    for a in 0..3 {
                        worst = worst.max((w[cell][a] - e[a]).abs());
                    }
                }
            }
        }
        worst
    }

    /// A box with walls at its faces and a ball inside (radius 2.2: no one-node gaps, but
    /// nodes with one fluid neighbour on a side).
    fn box_with_ball() -> Domain {
        Domain::from_level_set([11, 10, 9], [false; 3], |p| {
            2.2 - ((p[0] - 5.3).powi(2) + (p[1] - 4.6).powi(2) + (p[2] - 4.1).powi(2)).sqrt()
        })
    }

    /// A solid-body rotation u = Ω × (r − r₀) has ω = 2Ω, and the linear shear u = (γy, 0, 0)
    /// has ω = (0, 0, −γ), at every fluid node, next to the ball and at the box's faces as well:
    /// every stencil is exact for a linear field (round-off only, 1e-15).
    #[test]
    fn the_vorticity_of_linear_flows_is_exact() {
        let d = box_with_ball();
        assert!(d.fluid_count() < d.len());
        let omega = [0.013, -0.021, 0.008];
        let r0 = [4.1, 5.2, 3.3];
        let rotation = field(d.dims, |p| {
            let r = [0, 1, 2].map(|a| p[a] - r0[a]);
            [
                omega[1] * r[2] - omega[2] * r[1],
                omega[2] * r[0] - omega[0] * r[2],
                omega[0] * r[1] - omega[1] * r[0],
            ]
        });
        let w = vorticity(&d, &rotation);
        let error = worst(&d, &w, |_| omega.map(|v| 2.0 * v));
        assert!(error < 1e-15, "{error}");
        let gamma = 0.017;
        let shear = field(d.dims, |p| [gamma * p[1], 0.0, 0.0]);
        let error = worst(&d, &vorticity(&d, &shear), |_| [0.0, 0.0, -gamma]);
        assert!(error < 1e-15, "{error}");
    }

    /// The quadratic u = (y², z², x²) has ω = (−2z, −2x, −2y): exact at every fluid node of a
    /// box with walls at its faces and a solid slab (x ≥ 6), where the one-sided stencils take
    /// over (every node has two fluid nodes on one side along each axis, so none is first
    /// order). Round-off only (values up to 64: 1e-13).
    #[test]
    fn the_one_sided_stencils_are_second_order() {
        let d = Domain::from_level_set([9, 7, 5], [false; 3], |p| p[0] - 5.5);
        let u = field(d.dims, |p| [p[1] * p[1], p[2] * p[2], p[0] * p[0]]);
        let error = worst(&d, &vorticity(&d, &u), |p| {
            [-2.0 * p[2], -2.0 * p[0], -2.0 * p[1]]
        });
        assert!(error < 1e-13, "{error}");
    }

    /// Across a periodic face the stencil wraps: the shear wave u_x = sin(ky), k = 2π/N, on a
    /// box periodic along y has the central difference's ω_z = −sin(k) cos(ky) at every y,
    /// y = 0 and N − 1 included.
    #[test]
    fn the_stencil_wraps_across_periodic_faces() {
        let n = 12;
        let d = Domain::open_box([3, n, 3], [false, true, false]);
        let k = 2.0 * std::f64::consts::PI / n as f64;
        let u = field(d.dims, |p| [(k * p[1]).sin(), 0.0, 0.0]);
        let error = worst(&d, &vorticity(&d, &u), |p| {
            [0.0, 0.0, -k.sin() * (k * p[1]).cos()]
        });
        assert!(error < 1e-15, "{error}");
    }

    fn test_grid() -> Grid {
        Grid {
            origin_mm: [-1.7, 0.4, 2.1],
            dx_mm: 0.3,
            dims: [4, 3, 2],
        }
    }

    /// The one inline piece of the `.vti` at `path`, read by `vtkio`, with the file's extent,
    /// origin and spacing.
    fn read_vti(path: &Path) -> (Extent, [f32; 3], [f32; 3], ImageDataPiece) {
        let vtk = vtkio::Vtk::import(path).expect("vtkio reads the file");
        let DataSet::ImageData {
            extent,
            origin,
            spacing,
            pieces,
            ..
        } = vtk.data
        else {
            panic!("not image data")
        };
        assert_eq!(pieces.len(), 1);
        let Piece::Inline(piece) = pieces.into_iter().next().unwrap() else {
            panic!("piece not inline")
        };
        (extent, origin, spacing, *piece)
    }

    /// The point arrays of `piece` by name: components and values as f64.
    fn arrays(piece: &ImageDataPiece) -> Vec<(String, usize, Vec<f64>)> {
        piece
            .data
            .point
            .iter()
            .map(|a| {
                let Attribute::DataArray(a) = a else {
                    panic!("data array")
                };
                (
                    a.name.clone(),
                    a.num_comp(),
                    a.data.clone().cast_into::<f64>().unwrap(),
                )
            })
            .collect()
    }

    /// A scalar, a vector and a mask written in f64 and f32 and read back by `vtkio` (an
    /// independent reader): the extent, origin and spacing (which `vtkio` holds as f32), and
    /// every value, exactly in Float64 and as rounded to f32 in Float32; two writes give the
    /// same bytes.
    #[test]
    fn a_vti_reads_back_with_vtkio() {
        let dir = tempfile::tempdir().unwrap();
        let g = test_grid();
        let nodes = 24;
        let scalar: Vec<f64> = (0..nodes).map(|i| 0.1 * i as f64 - 1.0 / 3.0).collect();
        let vector: Vec<[f64; 3]> = (0..nodes)
            .map(|i| [i as f64, -(i as f64) * 1e-3, std::f64::consts::PI])
            .collect();
        let mask: Vec<bool> = (0..nodes).map(|i| i % 3 == 0).collect();
        let fields = [
            ("p<a>", FieldData::Scalar(&scalar)),
            ("u", FieldData::Vector(&vector)),
            ("solid", FieldData::Mask(&mask)),
        ];
        for precision in [Precision::Float64, Precision::Float32] {
            let (a, b) = (dir.path().join("a.vti"), dir.path().join("b.vti"));
            write_vti(&a, &g, &fields, precision).unwrap();
            write_vti(&b, &g, &fields, precision).unwrap();
            assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
            let (extent, origin, spacing, piece) = read_vti(&a);
            assert_eq!(extent, Extent::Ranges([0..=3, 0..=2, 0..=1]));
            assert_eq!(origin, [-1.7f32, 0.4, 2.1]);
            assert_eq!(spacing, [0.3f32; 3]);
            let round = |v: f64| match precision {
                Precision::Float64 => v,
                Precision::Float32 => v as f32 as f64,
            };
            let read = arrays(&piece);
            assert_eq!(read.len(), 3);
            assert_eq!(
                (read[0].0.as_str(), read[0].1),
                ("p<a>", 1),
                "the name unescaped"
            );
            assert_eq!(
                read[0].2,
                scalar.iter().map(|&v| round(v)).collect::<Vec<_>>()
            );
            assert_eq!((read[1].0.as_str(), read[1].1), ("u", 3));
            let flat: Vec<f64> = vector.iter().flatten().map(|&v| round(v)).collect();
            assert_eq!(read[1].2, flat);
            assert_eq!((read[2].0.as_str(), read[2].1), ("solid", 1));
            let Attribute::DataArray(m) = &piece.data.point[2] else {
                panic!()
            };
            assert!(matches!(m.data, vtkio::IOBuffer::U8(_)), "UInt8 mask");
            let ones: Vec<f64> = mask.iter().map(|&b| f64::from(u8::from(b))).collect();
            assert_eq!(read[2].2, ones);
            let text = std::fs::read_to_string(&a).unwrap();
            let ty = match precision {
                Precision::Float64 => "type=\"Float64\" Name=\"u\"",
                Precision::Float32 => "type=\"Float32\" Name=\"u\"",
            };
            assert!(text.contains(ty), "{ty}");
            assert!(text.contains("header_type=\"UInt64\""));
        }
    }

    /// Refusals, naming the file: a field of the wrong length, a grid without nodes or with
    /// dx ≤ 0, an unwritable path.
    #[test]
    fn bad_output_is_refused_with_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.vti");
        let g = test_grid();
        let short = vec![0.0; 23];
        let e = write_vti(
            &path,
            &g,
            &[("p", FieldData::Scalar(&short))],
            Precision::Float64,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                OutputError::FieldLength {
                    len: 23,
                    nodes: 24,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("bad.vti"), "{e}");
        assert!(!path.exists());
        for bad in [
            Grid {
                dims: [4, 0, 2],
                ..g
            },
            Grid { dx_mm: 0.0, ..g },
            Grid { dx_mm: -0.3, ..g },
        ] {
            let e = write_vti(&path, &bad, &[], Precision::Float64).unwrap_err();
            assert!(matches!(e, OutputError::Grid { .. }), "{e}");
        }
        let e = write_vti(
            &dir.path().join("missing/x.vti"),
            &g,
            &[],
            Precision::Float64,
        )
        .unwrap_err();
        assert!(matches!(e, OutputError::Io { .. }), "{e}");
    }

    /// Blood at dx = 0.3 mm, u_lat = 0.05.
    fn blood(dx_mm: f64) -> LatticeUnits {
        PhysicalFlow {
            dx_m: dx_mm * 1e-3,
            kinematic_viscosity_m2_per_s: 3.3e-6,
            density_kg_per_m3: 1060.0,
            peak_velocity_m_per_s: 1.0,
            max_pressure_jump_pa: 100.0,
        }
        .lattice_units(0.05, &Limits::default())
        .unwrap()
    }

    fn at_rest(domain: Domain, units: &LatticeUnits) -> Lattice<f64> {
        Lattice::<f64>::new(
            domain,
            Collision {
                tau: units.tau,
                smagorinsky: 0.0,
                body_force: [0.0; 3],
            },
        )
    }

    /// A lattice's flow in SI units. Beside a solid slab, after a few steps of a non-uniform
    /// start: the written fields are the lattice's own [`Lattice::macroscopic`] and
    /// [`vorticity`] times dx/dt, ρ c_s² (dx/dt)² and 1/dt, bit for bit in Float64, zero in
    /// the solid, which the mask marks. In a periodic box at the uniform state δρ = 1e-3,
    /// u = (0.02, −0.01, 0) (which streaming keeps): the velocity, pressure and vorticity
    /// themselves, to round-off.
    #[test]
    fn a_lattice_is_written_in_si_units() {
        let g = Grid {
            dims: [6, 4, 3],
            ..test_grid()
        };
        let units = blood(g.dx_mm);
        let (speed, pa, dt) = (
            units.velocity_scale_m_per_s(),
            units.pressure_scale_pa(),
            units.dt_s,
        );
        let domain = Domain::from_level_set(g.dims, [false; 3], |p| p[0] - 4.5);
        let mut lattice = at_rest(domain, &units);
        lattice.initialize(|x, y, _| Macroscopic {
            drho: 1e-3 * x as f64,
            u: [0.01 * y as f64, 0.0, 0.0],
        });
        for _ in 0..3 {
            lattice.step();
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("flow.vti");
        write_lattice_vti(&path, &lattice, &g, &units, Precision::Float64).unwrap();
        let (_, _, _, piece) = read_vti(&path);
        let read = arrays(&piece);
        let names: Vec<&str> = read.iter().map(|a| a.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "velocity_m_per_s",
                "pressure_pa",
                "vorticity_per_s",
                "solid"
            ]
        );
        let flow = lattice.macroscopic();
        let u: Vec<[f64; 3]> = flow.iter().map(|m| m.u).collect();
        let w = vorticity(&lattice.domain, &u);
        for cell in 0..lattice.domain.len() {
            let solid = lattice.domain.is_solid(cell);
            assert_eq!(read[3].2[cell], if solid { 1.0 } else { 0.0 });
            for a in 0..3 {
                assert_eq!(read[0].2[3 * cell + a], u[cell][a] * speed);
                assert_eq!(read[2].2[3 * cell + a], w[cell][a] / dt);
            }
            assert_eq!(read[1].2[cell], flow[cell].drho * pa);
            if solid {
                assert_eq!(read[1].2[cell], 0.0);
                assert_eq!(read[0].2[3 * cell..3 * cell + 3], [0.0; 3]);
            }
        }
        assert!(read[2].2.iter().any(|&v| v != 0.0));

        let mut uniform = at_rest(Domain::open_box(g.dims, [true; 3]), &units);
        let state = Macroscopic {
            drho: 1e-3,
            u: [0.02, -0.01, 0.0],
        };
        uniform.initialize(|_, _, _| state);
        uniform.step();
        write_lattice_vti(&path, &uniform, &g, &units, Precision::Float64).unwrap();
        let (_, _, _, piece) = read_vti(&path);
        let read = arrays(&piece);
        for cell in 0..24 {
            for a in 0..3 {
                let expected = state.u[a] * speed;
                assert!((read[0].2[3 * cell + a] - expected).abs() < 1e-12 * speed);
                assert!(read[2].2[3 * cell + a].abs() < 1e-12 / dt);
            }
            assert!((read[1].2[cell] - 1e-3 * pa).abs() < 1e-12 * pa);
        }

        let e = write_lattice_vti(
            &path,
            &lattice,
            &Grid { dx_mm: 0.5, ..g },
            &units,
            Precision::Float64,
        )
        .unwrap_err();
        assert!(e.to_string().contains("not the lattice units' dx"), "{e}");
        let e = write_lattice_vti(
            &path,
            &lattice,
            &Grid {
                dims: [6, 4, 4],
                ..g
            },
            &units,
            Precision::Float64,
        )
        .unwrap_err();
        assert!(e.to_string().contains("dims"), "{e}");
    }
}
