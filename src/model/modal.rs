//! Natural frequencies from the linearisation at the static equilibrium (docs/model.md §8, paper Table 2).
//!
//! ```text
//! K = blockdiag(K_sp, 0, K_sg, 0) + k̄_m v vᵀ,   v = (sin ψ, cos ψ, r_bp, −sin ψ, −cos ψ, −r_bg)
//! K φ = ω² M φ   solved as the symmetric problem  M^{-1/2} K M^{-1/2} u = ω² u
//! ```
//!
//! K_sp, K_sg are the supports' tangent stiffnesses at the equilibrium (for Hertz bearings the analytic
//! ∂F_b/∂(x, y) with the balls where they are at t = 0; for linear supports k I), k̄_m is the period-mean
//! mesh stiffness at the equilibrium centre distance and ψ the equilibrium line-of-action angle. The
//! rigid-body rotation (ω ≈ 0) is dropped, leaving f1 … f5. With k̄_m = 5.1845e8 N/m and isotropic
//! supports 2e9 N/m (pinion) / 1e8 N/m (gear) this reproduces Table 2 to five digits.

use super::dynamics::{GearBearing, DOF};
use super::statics::{equilibrium, Equilibrium, StaticsError};
use nalgebra::{SMatrix, SymmetricEigen};
use serde::Serialize;

/// Natural frequencies and what they were computed from.
#[derive(Debug, Clone, Serialize)]
pub struct Modes {
    /// f1 … f5 \[Hz\], ascending.
    pub natural_frequencies_hz: Vec<f64>,
    /// The dropped rigid-body frequency \[Hz\] (≈ 0; a check).
    pub rigid_body_hz: f64,
    /// Mean mesh stiffness used \[N/m\].
    pub mesh_stiffness_n_per_m: f64,
    /// Support tangent stiffness [[kxx, kxy], [kyx, kyy]] of the pinion and gear \[N/m\].
    pub pinion_support_stiffness_n_per_m: [[f64; 2]; 2],
    /// Support tangent stiffness `[[kxx, kxy], [kyx, kyy]]` of the gear, in N/m.
    pub gear_support_stiffness_n_per_m: [[f64; 2]; 2],
    /// Line-of-action angle ψ at equilibrium \[rad\].
    pub line_of_action_angle_rad: f64,
    /// Static residual relative to the load.
    pub static_residual_rel: f64,
}

/// Computes the natural frequencies of `model` at its static equilibrium.
pub fn natural_frequencies(model: &GearBearing) -> Result<Modes, StaticsError> {
    let eq = equilibrium(model)?;
    Ok(modes_at(model, &eq))
}

/// Natural frequencies at a given equilibrium.
pub fn modes_at(model: &GearBearing, eq: &Equilibrium) -> Modes {
    let q = &eq.q;
    let ksp = model.pinion_support.tangent_stiffness(0.0, q[0], q[1]);
    let ksg = model.gear_support.tangent_stiffness(0.0, q[3], q[4]);
    let psi = eq.pressure_angle - (q[4] - q[1]).atan2(model.pair.centre_distance0_m + q[3] - q[0]);
    let (s, c) = psi.sin_cos();
    let v = [s, c, model.pair.r_bp, -s, -c, -model.pair.r_bg];
    let km = eq.mesh_stiffness;
    let mut k = SMatrix::<f64, DOF, DOF>::zeros();
    for i in 0..2 {
        for j in 0..2 {
            k[(i, j)] += ksp[i][j];
            k[(3 + i, 3 + j)] += ksg[i][j];
        }
    }
    for i in 0..DOF {
        for j in 0..DOF {
            k[(i, j)] += km * v[i] * v[j];
        }
    }
    let inv_sqrt_m: Vec<f64> = model.mass.iter().map(|m| 1.0 / m.sqrt()).collect();
    let a = SMatrix::<f64, DOF, DOF>::from_fn(|i, j| k[(i, j)] * inv_sqrt_m[i] * inv_sqrt_m[j]);
    let eig = SymmetricEigen::new(a);
    let mut freqs: Vec<f64> = eig
        .eigenvalues
        .iter()
        .map(|&l| l.max(0.0).sqrt() / std::f64::consts::TAU)
        .collect();
    freqs.sort_by(f64::total_cmp);
    let rigid = freqs.remove(0);
    Modes {
        natural_frequencies_hz: freqs,
        rigid_body_hz: rigid,
        mesh_stiffness_n_per_m: km,
        pinion_support_stiffness_n_per_m: ksp,
        gear_support_stiffness_n_per_m: ksg,
        line_of_action_angle_rad: psi,
        static_residual_rel: eq.residual_rel,
    }
}
