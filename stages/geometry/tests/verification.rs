//! Verification of the geometry stage against analytic values and the study's targets.

mod common;

use mefi_geometry::lv::fit::{Clinical, FitError, fit};
use mefi_geometry::lv::lvot::{Lvot, LvotParams};
use mefi_geometry::lv::mesh::{Resolution, cavity, wall};
use mefi_geometry::lv::surface::{LvSurfaces, SectionStack};
use std::f64::consts::PI;

/// Concentric half-ellipsoids (a, b, c) inside (a + t, b + t, c + t), base z = 0.
fn shell(a: f64, b: f64, c: f64, t: f64) -> SectionStack {
    SectionStack::truncated_ellipsoids(a, b, c, t, 12)
}

fn order(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn the_meshed_volume_of_a_thick_ellipsoidal_shell_converges_at_second_order() {
    // Reference: the exact shell volume 2/3·π·((a+t)(b+t)(c+t) − abc) of two half-ellipsoids.
    // Linear elements on a curved boundary: the volume error is O(h²), so halving h divides it by
    // ≈ 4; the observed order must lie in [1.8, 2.2].
    let (a, b, c, t) = (26.0, 23.0, 72.0, 8.0);
    let s = LvSurfaces::new(&shell(a, b, c, t)).expect("valid shell");
    let exact = 2.0 / 3.0 * PI * ((a + t) * (b + t) * (c + t) - a * b * c);
    let mut errors = Vec::new();
    for (n, layers) in [(8, 2), (16, 4), (32, 8), (64, 16)] {
        let w = wall(
            &s,
            Resolution {
                n,
                layers,
                lvot_rows: 2,
            },
        );
        let q = mefi_mesh::tet_quality(&w.mesh);
        assert_eq!(q.inverted, 0);
        errors.push((q.volume_mm3 - exact).abs() / exact);
    }
    let p = order(&errors);
    assert!(
        p.iter().all(|&p| (1.8..=2.2).contains(&p)),
        "errors {errors:?}, orders {p:?}"
    );
    assert!(errors[3] < 1e-3, "{errors:?}");
}

#[test]
fn the_cavity_surface_is_closed_and_its_volume_converges() {
    // Reference: 2/3·π·abc for the half-ellipsoid plus the LVOT duct, whose volume is the limit
    // of the sequence itself (Richardson: differences shrink ≈ 4× per level).
    let (a, b, c) = (26.0, 23.0, 72.0);
    let s = LvSurfaces::new(&shell(a, b, c, 8.0)).expect("valid shell");
    let mut volumes = Vec::new();
    for n in [8, 16, 32, 64] {
        let res = Resolution {
            n,
            layers: 1,
            lvot_rows: n / 2,
        };
        let w = wall(&s, res);
        let lvot = Lvot::new(
            &s.endo,
            LvotParams {
                radius_mm: 11.0,
                inclination_deg: 15.0,
                length_mm: 12.0,
                azimuth_deg: 135.0,
            },
        );
        let cav = cavity(&s, &lvot, &w, res.lvot_rows);
        assert_eq!(
            mefi_mesh::boundary_check(&cav),
            (0, 0),
            "n = {n}: not closed and manifold"
        );
        volumes.push(mefi_mesh::closed_surface_volume(&cav, None));
    }
    let diffs: Vec<f64> = volumes.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let ratios: Vec<f64> = diffs.windows(2).map(|d| d[0] / d[1]).collect();
    assert!(
        ratios.iter().all(|&r| (3.0..=5.5).contains(&r)),
        "{volumes:?} {ratios:?}"
    );
    let lv = 2.0 / 3.0 * PI * a * b * c;
    assert!(volumes[3] > lv, "the LVOT adds volume");
}

#[test]
fn the_wall_mesh_is_conforming() {
    // Every interior face is shared by exactly two tetrahedra: the boundary faces are exactly the
    // endocardial and epicardial triangles and the base quads (two triangles per ring edge and layer).
    let s = LvSurfaces::new(&shell(26.0, 23.0, 72.0, 8.0)).expect("valid shell");
    for (n, layers) in [(4, 1), (8, 3), (12, 5)] {
        let w = wall(
            &s,
            Resolution {
                n,
                layers,
                lvot_rows: 2,
            },
        );
        let surface = w.surface_tris.len();
        let base = 2 * 4 * n * layers;
        assert_eq!(
            w.mesh.faces.len(),
            2 * surface + base,
            "n {n}, layers {layers}"
        );
        let count = |tag| w.mesh.face_tags.iter().filter(|&&t| t == tag).count();
        assert_eq!((count(1), count(2), count(3)), (surface, surface, base));
        assert_eq!(w.mesh.tets.len(), 3 * surface * layers);
    }
}

#[test]
fn the_five_cases_meet_the_acceptance_tolerances() {
    // Acceptance (issue 3) at level 3: EDV ±2 %, long axis ±1 mm, LVID ±1 mm, mean wall thickness
    // ±0.5 mm. Table 1's mass is not reachable together with its wall thickness (see mass_note):
    // it must be reported as missed with the reason, never dropped.
    for case in common::CASES {
        let p = common::case_params(case, &common::lvot_of(case));
        let dir = tempfile::tempdir().expect("temp dir");
        let s = common::run(&p, 3, dir.path());
        let num = |k: &str| s.number(k).unwrap_or_else(|| panic!("{case}: no {k}"));
        assert!(
            num("edv_ml_rel_diff_pct").abs() <= 2.0,
            "{case}: EDV {}",
            num("edv_ml")
        );
        assert!(num("long_axis_mm_diff").abs() <= 1.0, "{case}");
        assert!(num("lvid_mm_diff").abs() <= 1.0, "{case}");
        assert!(
            num("wt_avg_mm_diff").abs() <= 0.5,
            "{case}: wt {}",
            num("wt_avg_mm")
        );
        assert!(num("wt_min_mm_diff").abs() <= 0.5, "{case}");
        assert_eq!(num("inverted_elements"), 0.0);
        assert!(num("quality_min") > 0.15, "{case}: {}", num("quality_min"));
        let missed = s
            .get("targets_missed")
            .map(|m| m.to_string())
            .unwrap_or_default();
        if num("mass_g_rel_diff_pct").abs() > 5.0 {
            assert!(
                missed.contains("mass_g") && s.get("mass_note").is_some(),
                "{case}: {missed}"
            );
        }
        assert!(
            !missed.contains("edv_ml") && !missed.contains("wt_avg_mm"),
            "{case}: {missed}"
        );
    }
}

#[test]
fn an_unreachable_volume_is_refused_with_the_best_value() {
    let c: Clinical = serde_json::from_value(serde_json::json!({
        "edv_ml": 900.0, "long_axis_mm": 60.0, "lvid_mm": 40.0, "wt_avg_mm": 6.0, "wt_min_mm": 3.0, "wt_max_mm": 8.0
    }))
    .expect("clinical");
    let lvot = LvotParams {
        radius_mm: 11.0,
        inclination_deg: 0.0,
        length_mm: 12.0,
        azimuth_deg: 0.0,
    };
    match fit(&c, lvot) {
        Err(FitError::Volume { best_ml, .. }) => assert!(best_ml < 900.0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_stage_writes_meshes_that_load_back_and_vtu_for_paraview() {
    let mut p = common::case_params("case1", &[]);
    p.write_vtu = true;
    let dir = tempfile::tempdir().expect("temp dir");
    let s = common::run(&p, 1, dir.path());
    let m = mefi_mesh::load_tet_mesh(dir.path(), "myocardium").expect("myocardium loads");
    assert_eq!(m.tets.len() as f64, s.number("tets").expect("tets"));
    let cav = mefi_mesh::load_tri_mesh(dir.path(), "cavity").expect("cavity loads");
    assert_eq!(cav.tag("lvot_outlet"), Some(3));
    for f in [
        "myocardium.vtu",
        "myocardium_boundary.vtu",
        "cavity.vtu",
        "root_lumen.vtu",
        "leaflets.vtu",
        "geometry.pvd",
        "sections.json",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    for k in 1..=3 {
        mefi_mesh::load_tri_mesh(dir.path(), &format!("leaflet_{k}")).expect("leaflet loads");
    }
    // The fitted sections are themselves a valid input.
    let text = std::fs::read_to_string(dir.path().join("sections.json")).expect("sections.json");
    let stack: SectionStack = serde_json::from_str(&text).expect("sections parse");
    LvSurfaces::new(&stack).expect("fitted sections are valid");
}

#[test]
fn the_stage_vtu_files_parse_with_an_independent_reader() {
    // vtkio (a separate VTK implementation) must read what ParaView will be given.
    let mut p = common::case_params("case4", &common::lvot_of("case4"));
    p.write_vtu = true;
    let dir = tempfile::tempdir().expect("temp dir");
    common::run(&p, 1, dir.path());
    let myocardium = mefi_mesh::load_tet_mesh(dir.path(), "myocardium").expect("loads");
    for (file, points) in [
        ("myocardium.vtu", myocardium.nodes.len()),
        ("cavity.vtu", 0),
        ("leaflets.vtu", 0),
        ("root_lumen.vtu", 0),
    ] {
        let vtk =
            vtkio::Vtk::import(dir.path().join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        let vtkio::model::DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("{file}: not an unstructured grid");
        };
        let vtkio::model::Piece::Inline(piece) = &pieces[0] else {
            panic!("{file}: not inline");
        };
        assert!(piece.num_points() > 0, "{file}");
        if points > 0 {
            assert_eq!(piece.num_points(), points, "{file}");
            assert_eq!(piece.cells.types.len(), myocardium.tets.len());
            let names: Vec<&str> = piece.data.point.iter().map(|a| a.name()).collect();
            assert!(names.contains(&"wall_thickness_mm"), "{names:?}");
        }
    }
}
