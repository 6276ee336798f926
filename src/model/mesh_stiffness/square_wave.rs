//! Square-wave mesh stiffness of Yi et al. (2019) as reproduced by the ROSS package
//! (docs/mesh-stiffness.md §7).
//!
//! ```text
//! K = ε0 B E / 18,  ε0 = ε(L0) fixed;   u = frac(φ/θ_m)
//! u < ε(L) − 1 (double contact):  K (1 + 2a (2 − ε(L)))
//! otherwise   (single contact):   K (1 − 2a (ε(L) − 1))
//! ```
//! The period mean is K for every ε: (ε−1)(1 + 2a(2−ε)) + (2−ε)(1 − 2a(ε−1)) = 1. ε(L) is clamped to [1, 2].

use super::{check, frac, MeshStiffnessError, ToothStiffnessInputs};
use crate::model::geometry::GearPair;

/// Yi/ROSS square-wave mesh stiffness; ε(L) changes only the duty cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SquareWave {
    /// Period mean K \[N/m\].
    mean_n_per_m: f64,
    /// Amplitude ratio a (ROSS's 0.55 is 2a).
    amplitude_ratio: f64,
    inv_theta_m: f64,
    /// (s_E + sqrt(r_ag² − r_bg²)) / p_b and 1/p_b for ε(L) = that − T1T2(L)/p_b.
    eps_offset: f64,
    inv_pb: f64,
    r_sum_sq: f64,
}

impl SquareWave {
    /// Default amplitude ratio a = 0.275 (double/single = 1 ± 0.55 (…) in ROSS).
    pub const DEFAULT_AMPLITUDE_RATIO: f64 = 0.275;

    /// Square wave with mean ε(L0) B E / 18, with face width B in m and Young's modulus E in Pa.
    pub fn new(
        pair: &GearPair,
        face_width_m: f64,
        youngs_pa: f64,
        amplitude_ratio: f64,
    ) -> Result<Self, MeshStiffnessError> {
        check("face_width_m", face_width_m, face_width_m > 0.0, "> 0")?;
        check("youngs_pa", youngs_pa, youngs_pa > 0.0, "> 0")?;
        let eps0 = pair.contact_ratio(pair.centre_distance0_m)?;
        Self::with_mean(
            pair,
            eps0 * face_width_m * youngs_pa / 18.0,
            amplitude_ratio,
        )
    }

    /// Square wave with mean ε(L0) B E / 18 from the PEM material inputs (face width and E).
    pub fn from_inputs(
        pair: &GearPair,
        inputs: &ToothStiffnessInputs,
        amplitude_ratio: f64,
    ) -> Result<Self, MeshStiffnessError> {
        Self::new(pair, inputs.face_width_m, inputs.youngs_pa, amplitude_ratio)
    }

    /// Square wave with a given period mean K \[N/m\].
    pub fn with_mean(
        pair: &GearPair,
        mean_n_per_m: f64,
        amplitude_ratio: f64,
    ) -> Result<Self, MeshStiffnessError> {
        check(
            "mean_stiffness_n_per_m",
            mean_n_per_m,
            mean_n_per_m > 0.0,
            "> 0",
        )?;
        // Single-contact level K(1 − 2a(ε − 1)) must stay positive for ε ≤ 2.
        check(
            "amplitude_ratio",
            amplitude_ratio,
            (0.0..0.5).contains(&amplitude_ratio),
            "0 <= a < 0.5",
        )?;
        let loa = pair.line_of_action(pair.centre_distance0_m)?;
        let c_g = (pair.r_ag * pair.r_ag - pair.r_bg * pair.r_bg).sqrt();
        let r = pair.base_radius_sum();
        Ok(Self {
            mean_n_per_m,
            amplitude_ratio,
            inv_theta_m: 1.0 / pair.mesh_angle(),
            eps_offset: (loa.s_end_m + c_g) / loa.base_pitch_m,
            inv_pb: 1.0 / loa.base_pitch_m,
            r_sum_sq: r * r,
        })
    }

    /// ε(L) clamped to [1, 2].
    #[inline]
    pub fn contact_ratio(&self, centre_distance_m: f64) -> f64 {
        let t1t2 = (centre_distance_m * centre_distance_m - self.r_sum_sq)
            .max(0.0)
            .sqrt();
        (self.eps_offset - t1t2 * self.inv_pb).clamp(1.0, 2.0)
    }

    /// k_m in N/m at mesh phase φ in rad (any real) and centre distance L in m.
    #[inline]
    pub fn stiffness(&self, phase_rad: f64, centre_distance_m: f64) -> f64 {
        let eps = self.contact_ratio(centre_distance_m);
        let u = frac(phase_rad * self.inv_theta_m);
        self.level(eps, u < eps - 1.0)
    }

    /// k_m on the double-contact piece (`multi_pair`) or the single-contact piece at L.
    #[inline(always)]
    pub fn stiffness_on_piece(&self, multi_pair: bool, centre_distance_m: f64) -> f64 {
        self.level(self.contact_ratio(centre_distance_m), multi_pair)
    }

    #[inline(always)]
    fn level(&self, eps: f64, multi_pair: bool) -> f64 {
        let two_a = 2.0 * self.amplitude_ratio;
        let factor = if multi_pair {
            1.0 + two_a * (2.0 - eps)
        } else {
            1.0 - two_a * (eps - 1.0)
        };
        self.mean_n_per_m * factor
    }

    /// 1/θ_m and ε(L) − 1: where the double-contact piece ends, in mesh periods.
    #[inline]
    pub(crate) fn piece_split(&self, centre_distance_m: f64) -> (f64, f64) {
        (
            self.inv_theta_m,
            self.contact_ratio(centre_distance_m) - 1.0,
        )
    }

    /// Pairs in contact: 2 for the first (ε − 1) of the period, 1 otherwise.
    #[inline]
    pub fn contact_pairs(&self, phase_rad: f64, centre_distance_m: f64) -> usize {
        let eps = self.contact_ratio(centre_distance_m);
        if frac(phase_rad * self.inv_theta_m) < eps - 1.0 {
            2
        } else {
            1
        }
    }

    /// Period mean \[N/m\]: K for every L.
    pub fn mean_stiffness(&self, _centre_distance_m: f64) -> f64 {
        self.mean_n_per_m
    }

    /// Amplitude ratio a.
    pub fn amplitude_ratio(&self) -> f64 {
        self.amplitude_ratio
    }
}
