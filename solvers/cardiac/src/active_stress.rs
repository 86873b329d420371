//! Active-stress dynamics of Göktepe & Kuhl (2010, Comput Mech 45:227, Eqs. 22–23), as the paper
//! uses it (its Eqs. 12–13):
//!
//! ```text
//! dT_a/dt = ε(φ) · ( k_T·(φ − φ_r) − T_a )
//! ε(φ)    = ε₀ + (ε_∞ − ε₀) · exp( −exp( −ξ·(φ − φ̄) ) )
//! ```
//!
//! ε is the delay function: ε ≈ ε₀ (slow) at rest and ε ≈ ε_∞ (fast) once φ passes φ̄, with
//! transition rate ξ. The target `k_T(φ − φ_r)` reaches the saturated active stress `k` at the
//! peak potential: `k_T = k/(φ_peak − φ_r)`, so `T_a` saturates at `k` (kPa). The paper tunes `k`
//! to each case's ejection fraction. Defaults: ε₀ = 0.1, ε_∞ = 1 ms⁻¹, ξ = 1 mV⁻¹ (svFSI
//! `AP_ACTVSTRS`); φ̄ = 0 mV (Göktepe–Kuhl's switch potential as usually quoted; unverified).
//!
//! Integration: with φ held at its value at the end of the step the equation is linear in T_a,
//! and its exact solution over `Δt` is used,
//! `T_a ← T* + (T_a − T*)·exp(−ε(φ)Δt)`, `T* = k_T(φ − φ_r)` — unconditionally stable and
//! exact for piecewise-constant φ.

use serde::{Deserialize, Serialize};

use crate::kinetics::RangeIssue;

/// The Göktepe–Kuhl active-stress parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActiveStress {
    /// `k`: the saturated active stress (kPa), reached at the peak potential.
    pub saturation_kpa: f64,
    /// ε₀ (1/ms).
    pub rate_rest_per_ms: f64,
    /// ε_∞ (1/ms).
    pub rate_active_per_ms: f64,
    /// ξ (1/mV).
    pub transition_per_mv: f64,
    /// φ̄ (mV).
    pub switch_potential_mv: f64,
    /// φ_r (mV): no active stress at rest.
    pub rest_potential_mv: f64,
    /// φ_peak (mV): the potential at which the target reaches `k`.
    pub peak_potential_mv: f64,
}

impl Default for ActiveStress {
    fn default() -> Self {
        ActiveStress {
            saturation_kpa: 60.0,
            rate_rest_per_ms: 0.1,
            rate_active_per_ms: 1.0,
            transition_per_mv: 1.0,
            switch_potential_mv: 0.0,
            rest_potential_mv: -80.0,
            peak_potential_mv: 20.0,
        }
    }
}

impl ActiveStress {
    /// k_T (kPa/mV).
    pub fn gain_kpa_per_mv(&self) -> f64 {
        self.saturation_kpa / (self.peak_potential_mv - self.rest_potential_mv)
    }

    /// ε(φ) (1/ms).
    #[inline]
    pub fn rate_per_ms(&self, phi_mv: f64) -> f64 {
        let s = (-(-self.transition_per_mv * (phi_mv - self.switch_potential_mv)).exp()).exp();
        self.rate_rest_per_ms + (self.rate_active_per_ms - self.rate_rest_per_ms) * s
    }

    /// dT_a/dt (kPa/ms).
    #[inline]
    pub fn rhs(&self, t_a_kpa: f64, phi_mv: f64) -> f64 {
        self.rate_per_ms(phi_mv)
            * (self.gain_kpa_per_mv() * (phi_mv - self.rest_potential_mv) - t_a_kpa)
    }

    /// T_a after `dt_ms` with φ held at `phi_mv` (exact; see the module doc).
    #[inline]
    pub fn advance(&self, t_a_kpa: f64, phi_mv: f64, dt_ms: f64) -> f64 {
        let target = self.gain_kpa_per_mv() * (phi_mv - self.rest_potential_mv);
        target + (t_a_kpa - target) * (-self.rate_per_ms(phi_mv) * dt_ms).exp()
    }

    pub fn validate(&self) -> Vec<RangeIssue> {
        let mut out = Vec::new();
        let mut need = |key: &str, v: f64, ok: bool, allowed: &'static str| {
            if !ok || !v.is_finite() {
                out.push((key.to_string(), v, allowed));
            }
        };
        need(
            "saturation_kpa",
            self.saturation_kpa,
            self.saturation_kpa >= 0.0,
            "a number of kPa ≥ 0",
        );
        need(
            "rate_rest_per_ms",
            self.rate_rest_per_ms,
            self.rate_rest_per_ms > 0.0,
            "a positive rate",
        );
        need(
            "rate_active_per_ms",
            self.rate_active_per_ms,
            self.rate_active_per_ms > 0.0,
            "a positive rate",
        );
        need(
            "transition_per_mv",
            self.transition_per_mv,
            self.transition_per_mv > 0.0,
            "a positive number",
        );
        need(
            "switch_potential_mv",
            self.switch_potential_mv,
            true,
            "a finite number",
        );
        need(
            "peak_potential_mv",
            self.peak_potential_mv,
            self.peak_potential_mv > self.rest_potential_mv,
            "a potential above rest_potential_mv",
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_function_switches_between_the_two_rates() {
        let a = ActiveStress::default();
        assert!((a.rate_per_ms(-80.0) - 0.1).abs() < 1e-12);
        assert!((a.rate_per_ms(20.0) - 1.0).abs() < 1e-8);
        let mid = a.rate_per_ms(0.0);
        assert!((mid - (0.1 + 0.9 / std::f64::consts::E)).abs() < 1e-12);
    }

    #[test]
    fn saturates_at_k_at_the_peak_potential_and_vanishes_at_rest() {
        let a = ActiveStress::default();
        let mut t = 0.0;
        for _ in 0..1000 {
            t = a.advance(t, 20.0, 0.1);
        }
        assert!((t - 60.0).abs() < 1e-9);
        for _ in 0..2000 {
            t = a.advance(t, -80.0, 0.1);
        }
        assert!(t.abs() < 1e-6);
    }

    /// The exact update against RK4 on the ODE with φ(t) a smooth action-potential-like pulse
    /// (φ changes every step, so the update's error is the piecewise-constant-φ error, O(Δt)).
    #[test]
    fn exact_update_converges_to_the_ode_solution() {
        let a = ActiveStress::default();
        let phi = |t: f64| -80.0 + 100.0 * (-(t - 50.0).powi(2) / 800.0).exp();
        let reference = {
            let (mut t, mut ta, h) = (0.0, 0.0, 1e-3);
            while t < 150.0 - 1e-12 {
                let k1 = a.rhs(ta, phi(t));
                let k2 = a.rhs(ta + 0.5 * h * k1, phi(t + 0.5 * h));
                let k3 = a.rhs(ta + 0.5 * h * k2, phi(t + 0.5 * h));
                let k4 = a.rhs(ta + h * k3, phi(t + h));
                ta += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                t += h;
            }
            ta
        };
        let err = |dt: f64| {
            let n = (150.0 / dt).round() as usize;
            let mut ta = 0.0;
            for i in 0..n {
                ta = a.advance(ta, phi((i + 1) as f64 * dt), dt);
            }
            (ta - reference).abs()
        };
        let (e1, e2) = (err(0.1), err(0.05));
        assert!(e2 < 0.02, "error {e2} kPa at dt 0.05 ms");
        let order = (e1 / e2).log2();
        assert!(order > 0.8, "order {order}");
    }
}
