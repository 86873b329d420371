//! Stimuli: where (a region of the mesh selected by surface, azimuth, node-field ranges and a
//! box), when (start, duration, optional pacing period) and how strong (a current per unit
//! capacitance in mV/ms, or an initial potential, the paper's alternative of Sect. 2.1.3.5).

use std::collections::BTreeMap;

use mefi_mesh::TetMesh;
use serde::{Deserialize, Serialize};

use crate::CardiacError;

/// A stimulus as `pipeline.yaml` gives it: a region and a pulse.
///
/// Default pulse: 2 ms of 50 mV/ms from t = 0, a depolarization by the full action-potential
/// amplitude (100 mV). (The Niederer et al. 2011 benchmark's 50 000 µA/cm³ over
/// χC_m = 1400 cm⁻¹ · 1 µF/cm² is 35.7 mV/ms, which is near-critical for these kinetics with
/// D = 0.6 mm²/ms: a 1.5 mm cube launches a wave only after 40–65 ms, depending on the mesh.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StimulusRegion {
    /// A name for messages and summaries (`septal`, `apical`).
    pub name: String,
    /// Only nodes of boundary faces with this tag (e.g. `endocardium`); absent: all nodes.
    #[serde(default)]
    pub surface: Option<String>,
    /// Polar angle about the z axis, degrees from +x counter-clockwise, `[from, to)`; may wrap
    /// (`[315, 45]`). The geometry's septum is at 180°.
    #[serde(default)]
    pub azimuth_deg: Option<[f64; 2]>,
    /// Closed ranges of node fields, e.g. `{apicobasal: [0.0, 0.25]}`.
    #[serde(default)]
    pub fields: BTreeMap<String, [f64; 2]>,
    /// An axis-aligned box `[[x0, y0, z0], [x1, y1, z1]]` (mm).
    #[serde(default)]
    pub box_mm: Option<[[f64; 3]; 2]>,
    /// A band of height along z as fractions of the mesh's extent, `(z − z_min)/(z_max − z_min)`
    /// in `[lo, hi]` (for the LV: 0 at the apex, 1 at the top of the mesh).
    #[serde(default)]
    pub height_fraction: Option<[f64; 2]>,
    #[serde(default)]
    pub start_ms: f64,
    #[serde(default = "default_duration")]
    pub duration_ms: f64,
    #[serde(default = "default_amplitude")]
    pub amplitude_mv_per_ms: f64,
    /// Repeat every `period_ms` (pacing); absent: once.
    #[serde(default)]
    pub period_ms: Option<f64>,
    /// Instead of a current: the region starts at this potential (mV) at t = 0.
    #[serde(default)]
    pub initial_potential_mv: Option<f64>,
}

fn default_duration() -> f64 {
    2.0
}

fn default_amplitude() -> f64 {
    50.0
}

impl StimulusRegion {
    /// A region with the default pulse and no selectors.
    pub fn named(name: &str) -> StimulusRegion {
        StimulusRegion {
            name: name.into(),
            surface: None,
            azimuth_deg: None,
            fields: BTreeMap::new(),
            box_mm: None,
            height_fraction: None,
            start_ms: 0.0,
            duration_ms: default_duration(),
            amplitude_mv_per_ms: default_amplitude(),
            period_ms: None,
            initial_potential_mv: None,
        }
    }

    /// The paper's default (Sect. 2.1.3): a short endocardial stimulus in the septal and apical
    /// zones — the subendocardial fifth of the wall (transmural coordinate 0.8–1, 1 on the
    /// endocardium), in the septal quadrant (azimuth 135°–225°) between 20 % and 80 % of the
    /// LV's height, and in its apical fifth (height 0–20 %). A volume rather than the endocardial node
    /// layer: a one-node layer thins with the mesh, and on case 1's level-3 LV it already takes
    /// 25 ms to excite (the source–sink mismatch of a shrinking stimulated volume).
    pub fn lv_default() -> Vec<StimulusRegion> {
        let mut septal = StimulusRegion::named("septal");
        septal.azimuth_deg = Some([135.0, 225.0]);
        septal.fields.insert("transmural".into(), [0.8, 1.0]);
        septal.height_fraction = Some([0.2, 0.8]);
        let mut apical = StimulusRegion::named("apical");
        apical.fields.insert("transmural".into(), [0.8, 1.0]);
        apical.height_fraction = Some([0.0, 0.2]);
        vec![septal, apical]
    }

    /// Checks the pulse parameters, naming the key.
    pub fn validate(&self) -> Result<(), CardiacError> {
        let bad = |key: &str, value: f64, allowed| CardiacError::Parameter {
            key: format!("stimulus `{}`.{key}", self.name),
            value,
            allowed,
        };
        if !(self.start_ms >= 0.0 && self.start_ms.is_finite()) {
            return Err(bad("start_ms", self.start_ms, "a time ≥ 0 ms"));
        }
        if !(self.duration_ms > 0.0 && self.duration_ms.is_finite()) {
            return Err(bad("duration_ms", self.duration_ms, "a positive duration"));
        }
        if !self.amplitude_mv_per_ms.is_finite() {
            return Err(bad(
                "amplitude_mv_per_ms",
                self.amplitude_mv_per_ms,
                "a finite current",
            ));
        }
        if let Some(p) = self.period_ms
            && !(p > self.duration_ms && p.is_finite())
        {
            return Err(bad("period_ms", p, "a period longer than duration_ms"));
        }
        Ok(())
    }

    /// The nodes of `mesh` the region selects (sorted) and the fraction of each node's lumped
    /// volume the stimulus covers, or an error naming the region when it selects none or names a
    /// surface or field the mesh does not have.
    ///
    /// With a `surface`, the selection is of surface nodes (weight 1: a one-node layer, as
    /// node-set stimuli in openCARP). Without one it is a volume: the elements whose centroid
    /// (and mean node-field value) satisfies the criteria, each node weighted by the share of its
    /// lumped volume `Σ V_e/4` that lies in selected elements — so the stimulated volume, and
    /// the delivered charge, converge to the region's under refinement instead of jumping with
    /// the node lattice.
    pub fn select(&self, mesh: &TetMesh) -> Result<(Vec<u32>, Vec<f64>), CardiacError> {
        let n = mesh.nodes.len();
        let fields = self
            .fields
            .iter()
            .map(|(name, range)| {
                mesh.node_fields
                    .iter()
                    .find(|f| &f.name == name && f.components == 1)
                    .map(|f| (&f.values, *range))
                    .ok_or_else(|| {
                        CardiacError::Mesh(format!(
                            "stimulus `{}`: the mesh has no scalar node field `{name}`",
                            self.name
                        ))
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let (z_min, z_max) = mesh
            .nodes
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[2]), b.max(p[2]))
            });
        let geometric = |p: [f64; 3]| {
            let height = self.height_fraction.is_none_or(|[lo, hi]| {
                let h = (p[2] - z_min) / (z_max - z_min).max(f64::MIN_POSITIVE);
                h >= lo && h <= hi
            });
            let azimuth = self.azimuth_deg.is_none_or(|[from, to]| {
                let a = p[1].atan2(p[0]).to_degrees().rem_euclid(360.0);
                let (from, to) = (from.rem_euclid(360.0), to.rem_euclid(360.0));
                if from <= to {
                    a >= from && a < to
                } else {
                    a >= from || a < to
                }
            });
            let inside = self
                .box_mm
                .is_none_or(|[lo, hi]| (0..3).all(|d| p[d] >= lo[d] && p[d] <= hi[d]));
            azimuth && inside && height
        };
        let (nodes, weights): (Vec<u32>, Vec<f64>) = if let Some(surface) = &self.surface {
            let tag = mesh.tag(surface).ok_or_else(|| {
                CardiacError::Mesh(format!(
                    "stimulus `{}`: the mesh has no surface `{surface}` (it has: {})",
                    self.name,
                    mesh.tags.values().cloned().collect::<Vec<_>>().join(", ")
                ))
            })?;
            let mut on = vec![false; n];
            for (f, &t) in mesh.faces.iter().zip(&mesh.face_tags) {
                if t == tag {
                    for &v in f {
                        on[v as usize] = true;
                    }
                }
            }
            (0..n as u32)
                .filter(|&i| {
                    let i = i as usize;
                    on[i]
                        && geometric(mesh.nodes[i])
                        && fields
                            .iter()
                            .all(|(v, [lo, hi])| v[i] >= *lo && v[i] <= *hi)
                })
                .map(|i| (i, 1.0))
                .unzip()
        } else {
            let mut covered = vec![0.0; n];
            let mut total = vec![0.0; n];
            for t in &mesh.tets {
                let p = t.map(|v| mesh.nodes[v as usize]);
                let volume = mefi_mesh::tet_signed_volume(p).abs() / 4.0;
                let centroid = [0, 1, 2].map(|d| p.iter().map(|q| q[d]).sum::<f64>() / 4.0);
                let selected = geometric(centroid)
                    && fields.iter().all(|(v, [lo, hi])| {
                        let mean = t.iter().map(|&i| v[i as usize]).sum::<f64>() / 4.0;
                        mean >= *lo && mean <= *hi
                    });
                for &v in t {
                    total[v as usize] += volume;
                    if selected {
                        covered[v as usize] += volume;
                    }
                }
            }
            (0..n as u32)
                .filter(|&i| covered[i as usize] > 0.0)
                .map(|i| (i, covered[i as usize] / total[i as usize]))
                .unzip()
        };
        if nodes.is_empty() {
            return Err(CardiacError::EmptyRegion {
                name: self.name.clone(),
                detail: format!(
                    "surface {:?}, azimuth {:?} deg, fields {:?}, box {:?} mm, height fraction {:?}",
                    self.surface, self.azimuth_deg, self.fields, self.box_mm, self.height_fraction
                ),
            });
        }
        Ok((nodes, weights))
    }

    /// Resolves the region on `mesh` into a [`Stimulus`].
    pub fn resolve(&self, mesh: &TetMesh) -> Result<Stimulus, CardiacError> {
        self.validate()?;
        let (nodes, weights) = self.select(mesh)?;
        Ok(Stimulus {
            name: self.name.clone(),
            nodes,
            weights,
            start_ms: self.start_ms,
            duration_ms: self.duration_ms,
            amplitude_mv_per_ms: self.amplitude_mv_per_ms,
            period_ms: self.period_ms,
            initial_potential_mv: self.initial_potential_mv,
        })
    }
}

/// A stimulus on a resolved set of nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Stimulus {
    pub name: String,
    pub nodes: Vec<u32>,
    /// The share of each node's volume the stimulus covers (1 for surface and node stimuli).
    pub weights: Vec<f64>,
    pub start_ms: f64,
    pub duration_ms: f64,
    pub amplitude_mv_per_ms: f64,
    pub period_ms: Option<f64>,
    pub initial_potential_mv: Option<f64>,
}

impl Stimulus {
    /// The length of `[t0, t1]` (ms) during which the pulse is on (0 for an initial-potential
    /// stimulus): the solver applies `amplitude · overlap / (t1 − t0)` over the interval, so the
    /// delivered charge is exact whatever the time step.
    pub fn overlap_ms(&self, t0: f64, t1: f64) -> f64 {
        if self.initial_potential_mv.is_some() || t1 <= self.start_ms {
            return 0.0;
        }
        let on = |a: f64| ((t1.min(a + self.duration_ms)) - t0.max(a)).max(0.0);
        match self.period_ms {
            None => on(self.start_ms),
            Some(p) => {
                let first = ((t0 - self.start_ms - self.duration_ms) / p)
                    .floor()
                    .max(0.0) as u64;
                let mut total = 0.0;
                let mut k = first;
                loop {
                    let a = self.start_ms + k as f64 * p;
                    if a >= t1 {
                        break;
                    }
                    total += on(a);
                    k += 1;
                }
                total
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stim(period: Option<f64>) -> Stimulus {
        Stimulus {
            name: "s".into(),
            nodes: vec![0],
            weights: vec![1.0],
            start_ms: 1.0,
            duration_ms: 2.0,
            amplitude_mv_per_ms: 10.0,
            period_ms: period,
            initial_potential_mv: None,
        }
    }

    #[test]
    fn overlap_is_exact_for_any_step() {
        let s = stim(None);
        assert_eq!(s.overlap_ms(0.0, 0.5), 0.0);
        assert_eq!(s.overlap_ms(0.5, 1.5), 0.5);
        assert_eq!(s.overlap_ms(1.5, 2.0), 0.5);
        assert_eq!(s.overlap_ms(0.0, 10.0), 2.0);
        let total: f64 = (0..70)
            .map(|i| s.overlap_ms(i as f64 * 0.07, (i + 1) as f64 * 0.07))
            .sum();
        assert!((total - 2.0).abs() < 1e-12);
        let p = stim(Some(10.0));
        assert_eq!(p.overlap_ms(11.5, 12.0), 0.5);
        assert_eq!(p.overlap_ms(0.0, 30.0), 6.0);
    }

    #[test]
    fn regions_select_by_surface_field_azimuth_and_box() {
        let mut mesh = mefi_fem::structured::box_mesh([4, 4, 2], [4.0, 4.0, 2.0]);
        for p in &mut mesh.nodes {
            p[0] -= 2.0;
            p[1] -= 2.0;
        }
        let xs: Vec<f64> = mesh.nodes.iter().map(|p| p[0]).collect();
        mesh.node_fields
            .push(mefi_mesh::Field::scalar("xcoord", xs));
        let mut r = StimulusRegion::named("r");
        r.surface = Some("z_min".into());
        let (all_bottom, w) = r.select(&mesh).unwrap();
        assert_eq!(all_bottom.len(), 25);
        assert!(w.iter().all(|&w| w == 1.0));
        r.azimuth_deg = Some([135.0, 225.0]);
        let (west, _) = r.select(&mesh).unwrap();
        assert!(west.iter().all(|&i| mesh.nodes[i as usize][0] < 0.0));
        // The x = −2 edge of the bottom: y = −2 lies at 225°, outside [135°, 225°).
        r.fields.insert("xcoord".into(), [-2.0, -2.0]);
        assert_eq!(r.select(&mesh).unwrap().0.len(), 4);
        r.box_mm = Some([[5.0, 5.0, 5.0], [6.0, 6.0, 6.0]]);
        let e = r.select(&mesh).unwrap_err().to_string();
        assert!(e.contains("`r` selects no node"), "{e}");
        r.surface = Some("endocardium".into());
        let e = r.select(&mesh).unwrap_err().to_string();
        assert!(e.contains("no surface `endocardium`"), "{e}");
    }

    /// A volume region covers nodes by volume share: the covered volume is the box's when the
    /// box is aligned with the elements, and the weights are 1 inside, fractional on its faces.
    #[test]
    fn volume_regions_weight_nodes_by_covered_volume() {
        let mesh = mefi_fem::structured::box_mesh([4, 4, 4], [2.0, 2.0, 2.0]);
        let mut r = StimulusRegion::named("cube");
        r.box_mm = Some([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]]);
        let (nodes, w) = r.select(&mesh).unwrap();
        let assembler = mefi_fem::Assembler::new(&mesh).unwrap();
        let m = assembler.lumped_mass();
        let covered: f64 = nodes.iter().zip(&w).map(|(&i, w)| w * m[i as usize]).sum();
        assert!((covered - 1.0).abs() < 1e-12, "covered {covered} mm³");
        assert_eq!(w[0], 1.0);
        assert!(w.iter().any(|&w| w < 1.0));
    }
}
