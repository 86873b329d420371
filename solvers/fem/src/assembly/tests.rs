//! Assembly tests on small structured meshes.

use nalgebra::Matrix3;

use super::Assembler;
use crate::element::{Element, Tet4, TetQuadrature};
use crate::structured::{box_mesh, jitter_interior};
use crate::{FemError, SparseColMat};

fn jittered_box() -> mefi_mesh::TetMesh {
    let mut m = box_mesh([5, 4, 3], [1.0, 0.8, 0.6]);
    jitter_interior(&mut m, 0.02, 7);
    m
}

/// An anisotropic, element-varying SPD tensor (fibre-like: σ_l along a rotating direction).
fn tensor(e: usize) -> Matrix3<f64> {
    let t = 0.1 * e as f64;
    let f = nalgebra::Vector3::new(t.cos(), t.sin(), 0.3).normalize();
    Matrix3::identity() * 0.02 + f * f.transpose() * 0.1
}

fn row_sums(k: &SparseColMat<usize, f64>) -> Vec<f64> {
    let mut s = vec![0.0; k.nrows()];
    let k = k.as_ref();
    for j in 0..k.ncols() {
        for (&i, &v) in k
            .symbolic()
            .row_idx_of_col_raw(j)
            .iter()
            .zip(k.val_of_col(j))
        {
            s[i] += v;
        }
    }
    s
}

/// `K·1 = 0`: constants are in the kernel of the stiffness (Σ_a ∇φ_a = 0 per element). Each
/// row sum is a cancellation of O(|K|) terms, so the reference is 0 to 1e-12 relative to max |K|.
#[test]
fn stiffness_rows_sum_to_zero() {
    let asm = Assembler::new(&jittered_box()).unwrap();
    let k = asm.stiffness(&tensor).unwrap();
    let kmax = k.val().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, s) in row_sums(&k).iter().enumerate() {
        assert!(s.abs() <= 1e-12 * kmax, "row {i} sums to {s}");
    }
}

/// `Σ_ij M_ij = ∫_Ω 1 = |Ω|` (box volume 1·0.8·0.6, jitter keeps the boundary, so exact to
/// round-off: 1e-12 relative), and the lumped mass has the same total.
#[test]
fn mass_sums_to_volume() {
    let asm = Assembler::new(&jittered_box()).unwrap();
    let vol = 0.48;
    let m: f64 = asm.mass_matrix().val().iter().sum();
    let l: f64 = asm.lumped_mass().iter().sum();
    let lm: f64 = asm.mass(true).val().iter().sum();
    for (what, s) in [("consistent", m), ("lumped", l), ("lumped matrix", lm)] {
        assert!((s - vol).abs() < 1e-12 * vol, "{what} mass sums to {s}");
    }
}

/// The closed-form element mass `V(1+δ_ab)/20` equals the degree-2 quadrature of `φ_a φ_b`
/// (exact for the quadratic integrand), to round-off.
#[test]
fn element_mass_matches_quadrature() {
    let q = TetQuadrature::degree2();
    for a in 0..4 {
        for b in 0..4 {
            let v = 6.0 * q.integrate(|x| Tet4::shape(x)[a] * Tet4::shape(x)[b]);
            let want = if a == b { 1.0 / 10.0 } else { 1.0 / 20.0 };
            assert!((v - want).abs() < 1e-15, "({a},{b}): {v}");
        }
    }
}

/// Parallel assembly is byte-identical in a 1-thread and a 2-thread pool (the fixed
/// accumulation order of the module doc), and a refill reproduces a fresh assembly.
#[test]
fn parallel_assembly_is_byte_identical() {
    // Enough elements for several chunks of the element buffer.
    let mesh = box_mesh([24, 20, 12], [1.0, 1.0, 1.0]);
    assert!(mesh.tets.len() > 2 * super::CHUNK);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let asm = Assembler::new(&mesh).unwrap();
            asm.stiffness(&tensor).unwrap().val().to_vec()
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));

    let asm = Assembler::new(&mesh).unwrap();
    let mut k = asm.stiffness(&1.0).unwrap();
    asm.refill_stiffness(&mut k, &tensor).unwrap();
    assert!(
        k.val()
            .iter()
            .zip(&a)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
}

/// A per-element tensor slice of the wrong length is an error, not a panic; so is a matrix
/// from another mesh handed to `refill_stiffness`.
#[test]
fn conductivity_length_and_pattern_are_checked() {
    let asm = Assembler::new(&box_mesh([2, 2, 2], [1.0; 3])).unwrap();
    let d = vec![Matrix3::identity(); asm.n_elements() - 1];
    assert!(matches!(
        asm.stiffness(&d[..]),
        Err(FemError::LengthMismatch { .. })
    ));
    let other = Assembler::new(&box_mesh([3, 2, 2], [1.0; 3])).unwrap();
    let mut k = other.stiffness(&1.0).unwrap();
    assert!(matches!(
        asm.refill_stiffness(&mut k, &1.0),
        Err(FemError::PatternMismatch { .. })
    ));
    let d = vec![Matrix3::identity() * f64::NAN; asm.n_elements()];
    assert_eq!(
        asm.stiffness(&d).err(),
        Some(FemError::NonFinite {
            what: "conductivity tensor of element",
            index: 0
        })
    );
}

/// An inverted tet and a flat tet are reported by element index.
#[test]
fn bad_elements_are_named() {
    let mut m = box_mesh([2, 1, 1], [1.0; 3]);
    m.tets[5].swap(0, 1);
    assert!(matches!(
        Assembler::new(&m),
        Err(FemError::InvertedElement { element: 5, .. })
    ));
    let mut m = box_mesh([2, 1, 1], [1.0; 3]);
    let t = m.tets[3];
    m.nodes[t[3] as usize] = m.nodes[t[0] as usize];
    match Assembler::new(&m) {
        Err(FemError::DegenerateElement { element, .. }) => assert!(element <= 3),
        other => panic!("expected a degenerate element, got {other:?}"),
    }
    let mut m = box_mesh([1, 1, 1], [1.0; 3]);
    m.tets[2][1] = 99;
    assert!(matches!(
        Assembler::new(&m),
        Err(FemError::NodeOutOfRange {
            index: 2,
            node: 99,
            ..
        })
    ));
}

/// Gradients of a linear field are exact on every element and node (P1 reproduces linears:
/// 1e-12 for O(1) coefficients on a jittered mesh).
#[test]
fn gradients_of_linear_fields_are_exact() {
    let mesh = jittered_box();
    let asm = Assembler::new(&mesh).unwrap();
    let g = [0.3, -1.2, 2.5];
    let u: Vec<f64> = mesh
        .nodes
        .iter()
        .map(|p| 1.0 + g[0] * p[0] + g[1] * p[1] + g[2] * p[2])
        .collect();
    for d in asm
        .element_gradient(&u)
        .unwrap()
        .iter()
        .chain(&asm.nodal_gradient(&u).unwrap())
    {
        for k in 0..3 {
            assert!((d[k] - g[k]).abs() < 1e-12, "{d:?}");
        }
    }
    assert!(matches!(
        asm.element_gradient(&u[1..]),
        Err(FemError::LengthMismatch { .. })
    ));
}

/// `∫ 1·φ_i` sums to the volume; the Neumann vector of flux `g` on the `x_max` face sums to
/// `g · area` (0.8·0.6); both exact to round-off (1e-12 relative).
#[test]
fn load_and_neumann_vectors_integrate_exactly() {
    let mesh = jittered_box();
    let asm = Assembler::new(&mesh).unwrap();
    let b = asm.load_vector(&vec![1.0; asm.n_nodes()]).unwrap();
    assert!((b.iter().sum::<f64>() - 0.48).abs() < 1e-12);
    let tag = mesh.tag("x_max").unwrap();
    let faces: Vec<[u32; 3]> = mesh
        .faces
        .iter()
        .zip(&mesh.face_tags)
        .filter(|(_, t)| **t == tag)
        .map(|(f, _)| *f)
        .collect();
    let g = 2.5;
    let n = asm.neumann(&faces, g).unwrap();
    assert!((n.iter().sum::<f64>() - g * 0.48).abs() < 1e-12);
    let per = asm.neumann_per_face(&faces, &vec![g; faces.len()]).unwrap();
    assert_eq!(n, per);
    assert!(matches!(
        asm.neumann(&[[0, 1, 10_000]], 1.0),
        Err(FemError::NodeOutOfRange { what: "face", .. })
    ));
}
