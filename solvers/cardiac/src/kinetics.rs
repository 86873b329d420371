//! Aliev–Panfilov membrane kinetics in the form of Nash & Panfilov (2004) and Göktepe & Kuhl
//! (2009, 2010), with the paper's stretch-activated current and activation-dependent time scale.
//!
//! Dimensionless potential `u` and recovery `r`; the dimensional potential and time are
//!
//! ```text
//! φ = β_φ·u + φ_r = 100·u − 80 mV,        t = β_t·τ,  β_t = 12.9 ms
//! ```
//!
//! and, in dimensional time `t` (ms), the cell model is (Göktepe & Kuhl 2009, Eqs. 2.4–2.5;
//! svFSI `CEPMOD_AP.f`, which cites it):
//!
//! ```text
//! du/dt = [ c·u·(u − α)·(1 − u) − u·r ] / β_t  +  (I_stim + I_s) / β_φ
//! dr/dt = [ (γ + μ₁·r/(μ₂ + u)) · (−r − c·u·(u − b − 1)) ] / β_t
//! ```
//!
//! with the cubic excitation current (threshold α, steepness c), the recovery current `u·r`, and
//! the restitution factor `γ + μ₁r/(μ₂+u)`; `b` (Nash–Panfilov's decoupling of the threshold in the
//! r-equation) sets the plateau length. `I_stim` and `I_s` are dimensional currents per unit
//! capacitance (mV/ms). The default parameters are the Göktepe–Kuhl set as svFSI codes it
//! (`c = 8, α = 0.01, γ = 0.002, μ₁ = 0.2, μ₂ = 0.3, b = 0.15, β_t = 12.9 ms`); the paper's own
//! values (its Supplementary S1) are lost.

use serde::{Deserialize, Serialize};

/// The Aliev–Panfilov parameters (dimensionless unless named).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AlievPanfilov {
    /// Steepness of the cubic excitation current (Aliev–Panfilov `k`).
    pub c: f64,
    /// Excitation threshold (`a`), 0 < α < 1/2.
    pub alpha: f64,
    /// Baseline recovery rate (`ε₀`).
    pub gamma: f64,
    pub mu1: f64,
    pub mu2: f64,
    /// Threshold shift of the recovery target (plateau length).
    pub b: f64,
    /// β_t: the time scale of a node that has not activated yet (ms).
    pub time_scale_ms: f64,
    /// The paper's activation-dependent time scale: once a node activates at `t_act`, its time
    /// scale becomes `max(β_t − slope·t_act, time_scale_min_ms)`, so that regions that depolarize
    /// last repolarize first. 0 (the default) keeps β_t uniform. Dimensionless (ms per ms).
    pub time_scale_slope: f64,
    /// The floor of the activation-dependent time scale (ms).
    pub time_scale_min_ms: f64,
    /// β_φ (mV).
    pub potential_scale_mv: f64,
    /// φ_r, the potential at u = 0 (mV).
    pub rest_potential_mv: f64,
    /// Hold r at 0 (the Nagumo limit used to verify front speeds).
    pub freeze_recovery: bool,
}

impl Default for AlievPanfilov {
    fn default() -> Self {
        AlievPanfilov {
            c: 8.0,
            alpha: 0.01,
            gamma: 0.002,
            mu1: 0.2,
            mu2: 0.3,
            b: 0.15,
            time_scale_ms: 12.9,
            time_scale_slope: 0.0,
            time_scale_min_ms: 6.45,
            potential_scale_mv: 100.0,
            rest_potential_mv: -80.0,
            freeze_recovery: false,
        }
    }
}

/// A parameter that is out of its valid range: `(key, value, what is allowed)`.
pub type RangeIssue = (String, f64, &'static str);

impl AlievPanfilov {
    /// The parameters outside their valid ranges.
    pub fn validate(&self) -> Vec<RangeIssue> {
        let mut out = Vec::new();
        let mut need = |key: &str, v: f64, ok: bool, allowed: &'static str| {
            if !ok || !v.is_finite() {
                out.push((key.to_string(), v, allowed));
            }
        };
        need("c", self.c, self.c > 0.0, "a positive number");
        need(
            "alpha",
            self.alpha,
            self.alpha > 0.0 && self.alpha < 0.5,
            "0 < alpha < 0.5",
        );
        need("gamma", self.gamma, self.gamma > 0.0, "a positive number");
        need("mu1", self.mu1, self.mu1 >= 0.0, "a number ≥ 0");
        need("mu2", self.mu2, self.mu2 > 0.0, "a positive number");
        need("b", self.b, self.b >= 0.0 && self.b < 1.0, "0 ≤ b < 1");
        need(
            "time_scale_ms",
            self.time_scale_ms,
            self.time_scale_ms > 0.0,
            "a positive number of ms",
        );
        need(
            "time_scale_slope",
            self.time_scale_slope,
            self.time_scale_slope >= 0.0,
            "a number ≥ 0",
        );
        need(
            "time_scale_min_ms",
            self.time_scale_min_ms,
            self.time_scale_min_ms > 0.0 && self.time_scale_min_ms <= self.time_scale_ms,
            "0 < time_scale_min_ms ≤ time_scale_ms",
        );
        need(
            "potential_scale_mv",
            self.potential_scale_mv,
            self.potential_scale_mv > 0.0,
            "a positive number of mV",
        );
        need(
            "rest_potential_mv",
            self.rest_potential_mv,
            true,
            "a finite number of mV",
        );
        out
    }

    /// φ = β_φ·u + φ_r (mV).
    #[inline]
    pub fn potential_mv(&self, u: f64) -> f64 {
        self.potential_scale_mv * u + self.rest_potential_mv
    }

    /// u = (φ − φ_r)/β_φ.
    #[inline]
    pub fn dimensionless(&self, phi_mv: f64) -> f64 {
        (phi_mv - self.rest_potential_mv) / self.potential_scale_mv
    }

    /// The time scale (ms) of a node activated at `t_act_ms` (NaN: not yet activated).
    #[inline]
    pub fn time_scale_after(&self, t_act_ms: f64) -> f64 {
        if t_act_ms.is_nan() || self.time_scale_slope == 0.0 {
            self.time_scale_ms
        } else {
            (self.time_scale_ms - self.time_scale_slope * t_act_ms).max(self.time_scale_min_ms)
        }
    }

    /// `(du/dt, dr/dt)` (per ms) at `(u, r)` with time scale `beta_ms` and an external
    /// dimensionless current `i_ext` (per ms, i.e. `(I_stim + I_s)/β_φ`).
    #[inline]
    pub fn rhs(&self, u: f64, r: f64, beta_ms: f64, i_ext: f64) -> (f64, f64) {
        let inv = 1.0 / beta_ms;
        let du = (self.c * u * (u - self.alpha) * (1.0 - u) - u * r) * inv + i_ext;
        let dr = if self.freeze_recovery {
            0.0
        } else {
            (self.gamma + self.mu1 * r / (self.mu2 + u))
                * (-r - self.c * u * (u - self.b - 1.0))
                * inv
        };
        (du, dr)
    }

    /// Advances one cell over `h_ms` with `substeps` classical RK4 steps, the external current
    /// held constant (the caller averages a stimulus over the interval, so its charge is exact).
    #[inline]
    pub fn advance(
        &self,
        u: &mut f64,
        r: &mut f64,
        beta_ms: f64,
        i_ext: f64,
        h_ms: f64,
        substeps: usize,
    ) {
        let h = h_ms / substeps as f64;
        for _ in 0..substeps {
            let (k1u, k1r) = self.rhs(*u, *r, beta_ms, i_ext);
            let (k2u, k2r) = self.rhs(*u + 0.5 * h * k1u, *r + 0.5 * h * k1r, beta_ms, i_ext);
            let (k3u, k3r) = self.rhs(*u + 0.5 * h * k2u, *r + 0.5 * h * k2r, beta_ms, i_ext);
            let (k4u, k4r) = self.rhs(*u + h * k3u, *r + h * k3r, beta_ms, i_ext);
            *u += h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
            *r += h / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
        }
    }

    /// The Nagumo front speed (mm/ms) of the frozen-recovery model with diffusivity `d`
    /// (mm²/ms): `u_t = D u_xx + k u(u−α)(1−u)` with `k = c/β_t` has the travelling wave
    /// `U = 1/(1 + exp(√(k/2D)(x − vt)))`, `v = √(D·k/2)·(1 − 2α)`.
    pub fn nagumo_speed(&self, d_mm2_per_ms: f64) -> f64 {
        let k = self.c / self.time_scale_ms;
        (d_mm2_per_ms * k / 2.0).sqrt() * (1.0 - 2.0 * self.alpha)
    }
}

/// The stretch-activated current, in the paper's form (reconstructed; its symbols were lost):
///
/// ```text
/// I_s = Θ(t) · G_s · (λ(F) − 1) · (φ − φ_s)₊      (mV/ms)
/// ```
///
/// with λ = √(f₀·C f₀) the fibre stretch, `G_s` the gain (1/ms), `φ_s` the threshold below which
/// the current is off, and the window Θ(t) = 1 for `t_act ≤ t ≤ t_act + θ` (the node's own
/// activation time), 0 otherwise: the current acts only after electrical activation, is linear
/// in λ (lengthening depolarizes, shortening repolarizes — the Frank–Starling reading the paper
/// gives), and vanishes at λ = 1. Compare Panfilov, Keldermann & Nash (2005),
/// `I_s = G_s(λ − 1)(E_s − u)` for λ > 1. The paper's values are lost; the defaults are
/// placeholders of modest size (at λ = 1.1, φ − φ_s = 80 mV: 0.08 mV/ms, against a
/// plateau reaction current of several mV/ms).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StretchActivated {
    /// G_s (1/ms); 0 switches the current off.
    pub gain_per_ms: f64,
    /// φ_s (mV).
    pub threshold_mv: f64,
    /// θ (ms).
    pub window_ms: f64,
}

impl Default for StretchActivated {
    fn default() -> Self {
        StretchActivated {
            gain_per_ms: 0.01,
            threshold_mv: -60.0,
            window_ms: 300.0,
        }
    }
}

impl StretchActivated {
    /// I_s (mV/ms) at potential `phi_mv`, fibre stretch `lambda`, time `t_ms`, for a node
    /// activated at `t_act_ms` (NaN: not activated, no current).
    #[inline]
    pub fn current_mv_per_ms(&self, phi_mv: f64, lambda: f64, t_ms: f64, t_act_ms: f64) -> f64 {
        if self.gain_per_ms == 0.0 || t_act_ms.is_nan() || t_ms > t_act_ms + self.window_ms {
            return 0.0;
        }
        self.gain_per_ms * (lambda - 1.0) * (phi_mv - self.threshold_mv).max(0.0)
    }

    pub fn validate(&self) -> Vec<RangeIssue> {
        let mut out = Vec::new();
        if !(self.gain_per_ms >= 0.0 && self.gain_per_ms.is_finite()) {
            out.push(("gain_per_ms".into(), self.gain_per_ms, "a number ≥ 0"));
        }
        if !self.threshold_mv.is_finite() {
            out.push(("threshold_mv".into(), self.threshold_mv, "a finite number"));
        }
        if !(self.window_ms >= 0.0 && self.window_ms.is_finite()) {
            out.push(("window_ms".into(), self.window_ms, "a number of ms ≥ 0"));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rest_is_a_fixed_point_and_plateau_attracts_without_recovery() {
        let ap = AlievPanfilov::default();
        assert_eq!(ap.rhs(0.0, 0.0, 12.9, 0.0), (0.0, 0.0));
        let frozen = AlievPanfilov {
            freeze_recovery: true,
            ..ap
        };
        let (mut u, mut r) = (0.3, 0.0);
        frozen.advance(&mut u, &mut r, 12.9, 0.0, 200.0, 4000);
        assert!((u - 1.0).abs() < 1e-9 && r == 0.0, "u = {u}");
        // Below threshold u decays at the rate kα = (c/β_t)α: e^{−12.4} over 2 s.
        let (mut u, mut r) = (0.005, 0.0);
        frozen.advance(&mut u, &mut r, 12.9, 0.0, 2000.0, 40_000);
        assert!(u.abs() < 1e-7, "sub-threshold decays: u = {u}");
    }

    #[test]
    fn potential_transform_round_trips() {
        let ap = AlievPanfilov::default();
        assert_eq!(ap.potential_mv(0.0), -80.0);
        assert_eq!(ap.potential_mv(1.0), 20.0);
        assert!((ap.dimensionless(-30.0) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn time_scale_shortens_with_late_activation_and_has_a_floor() {
        let ap = AlievPanfilov {
            time_scale_slope: 0.02,
            ..Default::default()
        };
        assert_eq!(ap.time_scale_after(f64::NAN), 12.9);
        assert!((ap.time_scale_after(100.0) - 10.9).abs() < 1e-12);
        assert_eq!(ap.time_scale_after(1e6), 6.45);
    }

    #[test]
    fn stretch_current_is_linear_in_stretch_and_windowed() {
        let s = StretchActivated::default();
        let i1 = s.current_mv_per_ms(0.0, 1.1, 10.0, 5.0);
        let i2 = s.current_mv_per_ms(0.0, 1.2, 10.0, 5.0);
        assert!(i1 > 0.0 && (i2 - 2.0 * i1).abs() < 1e-12);
        assert!(s.current_mv_per_ms(0.0, 0.9, 10.0, 5.0) < 0.0);
        assert_eq!(s.current_mv_per_ms(0.0, 1.0, 10.0, 5.0), 0.0);
        assert_eq!(s.current_mv_per_ms(0.0, 1.1, 10.0, f64::NAN), 0.0);
        assert_eq!(s.current_mv_per_ms(0.0, 1.1, 400.0, 5.0), 0.0);
        assert_eq!(s.current_mv_per_ms(-70.0, 1.1, 10.0, 5.0), 0.0);
    }

    #[test]
    fn validation_names_the_key() {
        let bad = AlievPanfilov {
            alpha: 0.6,
            ..Default::default()
        };
        let issues = bad.validate();
        assert_eq!(issues.len(), 1);
        assert_eq!(issues[0].0, "alpha");
    }
}
