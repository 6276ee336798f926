//! Static equilibrium under gravity and the mean torques (docs/model.md §10: solved for, never guessed).
//!
//! Unknowns z = (x_p, y_p, ϑ_p, x_g, y_g) with the gear's rotation fixed (ϑ_g = 0 removes the rigid-body
//! rotation). Equations: the static generalised forces of [`GearBearing::generalized_force`] with
//! `statics = true` (mean torques, e = 0, period-mean mesh stiffness at the current centre distance,
//! no damping) on those five coordinates vanish. The sixth (the gear's torque balance) vanishes too when
//! T_o2 = T_o1 r_bg / r_bp; otherwise the gears would accelerate and [`Equilibrium::torque_imbalance`]
//! reports the mismatch.
//!
//! Solved by damped Newton on variables scaled to µm (the pinion rotation as arc length r_bp ϑ_p), with a
//! central-difference Jacobian. The residual is reported relative to the load scale
//! max(|T_o1|/r_bp, m_p g, m_g g) \[N\]; convergence requires ≤ 1e-9 of it.

use super::dynamics::{GearBearing, DOF};
use super::geometry::GeometryError;
use nalgebra::{SMatrix, SVector};
use thiserror::Error;

/// Failure to find the static equilibrium.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StaticsError {
    /// Newton's method stopped with a residual above its tolerance.
    #[error("static equilibrium did not converge: residual {residual_rel:.3e} of the load after {iterations} Newton steps")]
    NotConverged {
        /// Largest residual force component relative to the load scale at the last step.
        residual_rel: f64,
        /// Newton steps taken.
        iterations: usize,
    },
    /// An iterate left the valid geometry (centre distance or contact ratio).
    #[error("static equilibrium left the valid geometry: {0}")]
    Geometry(#[from] GeometryError),
    /// The mesh force is zero at equilibrium: the teeth separated under the mean torques.
    #[error(
        "the mesh carries no load at equilibrium (teeth separated): check torques and backlash"
    )]
    NoMeshContact,
}

/// The static equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// Positions q (relative angles; ϑ_g = 0) [m, rad].
    pub q: [f64; DOF],
    /// Largest residual force component relative to the load scale.
    pub residual_rel: f64,
    /// Load scale used for the residual \[N\].
    pub load_scale_n: f64,
    /// Gear torque balance residual \[N m\] (non-zero if the mean torques are inconsistent).
    pub torque_imbalance: f64,
    /// Static mesh force \[N\], half backlash \[m\], DTE \[m\], centre distance \[m\], pressure angle \[rad\].
    pub mesh_force: f64,
    /// Static half backlash b, in m.
    pub half_backlash: f64,
    /// Transmission error δ at equilibrium, in m.
    pub dte: f64,
    /// Static centre distance L, in m.
    pub centre_distance: f64,
    /// Static operating pressure angle α, in rad.
    pub pressure_angle: f64,
    /// Mean mesh stiffness used \[N/m\].
    pub mesh_stiffness: f64,
    /// Newton steps taken to converge.
    pub iterations: usize,
}

const SCALE: f64 = 1e-6;

fn to_q(model: &GearBearing, z: &SVector<f64, 5>) -> [f64; DOF] {
    [
        z[0] * SCALE,
        z[1] * SCALE,
        z[2] * SCALE / model.pair.r_bp,
        z[3] * SCALE,
        z[4] * SCALE,
        0.0,
    ]
}

fn residual(model: &GearBearing, z: &SVector<f64, 5>) -> Result<SVector<f64, 5>, GeometryError> {
    let q = to_q(model, z);
    let (f, _) = model.generalized_force(0.0, &q, &[0.0; DOF], true, None)?;
    Ok(SVector::<f64, 5>::new(
        f[0],
        f[1],
        f[2] / model.pair.r_bp,
        f[3],
        f[4],
    ))
}

/// Initial guess: mesh force along the nominal line of action, supports deflected by the load.
fn initial_guess(model: &GearBearing) -> SVector<f64, 5> {
    let p = &model.params;
    let f0 = p.pinion_torque_mean / model.pair.r_bp;
    let (s, c) = model.pair.alpha0_rad.sin_cos();
    let k_mesh = model
        .mesh
        .mean_stiffness_interpolated(model.pair.centre_distance0_m);
    let deflect = |support: &super::bearing::Support, fx: f64, fy: f64| {
        let mag = fx.hypot(fy).max(1e-9);
        let d = match support {
            super::bearing::Support::Ball { bearing, .. } => {
                bearing.clearance + (mag / (bearing.hertz_stiffness * 2.5)).powf(2.0 / 3.0)
            }
            super::bearing::Support::Linear { stiffness, .. } => mag / stiffness,
        };
        (d * fx / mag, d * fy / mag)
    };
    // Applied loads (mesh + gravity); the support must carry them.
    let (xp, yp) = deflect(
        &model.pinion_support,
        -f0 * s,
        -f0 * c - model.mass[0] * p.gravity,
    );
    let (xg, yg) = deflect(
        &model.gear_support,
        f0 * s,
        f0 * c - model.mass[3] * p.gravity,
    );
    // Pinion twist: put the teeth in contact with the static compression F/k, using δ and b of the
    // guessed centre positions (the backlash grows with the centre distance).
    let q = [xp, yp, 0.0, xg, yg, 0.0];
    let arc = match model.mesh_state(0.0, &q, &[0.0; DOF], Some(k_mesh), false) {
        Ok(ms) => ms.half_backlash - ms.dte + f0 / k_mesh,
        Err(_) => p.half_backlash + f0 / k_mesh - ((xp - xg) * s + (yp - yg) * c),
    };
    SVector::<f64, 5>::new(xp, yp, arc, xg, yg) / SCALE
}

/// Central-difference Jacobian of the residual at `z` (step 1e-4 µm).
fn jacobian(model: &GearBearing, z: &SVector<f64, 5>) -> Result<SMatrix<f64, 5, 5>, GeometryError> {
    let mut jac = SMatrix::<f64, 5, 5>::zeros();
    let h = 1e-4; // µm
    for j in 0..5 {
        let mut zp = *z;
        let mut zm = *z;
        zp[j] += h;
        zm[j] -= h;
        let col = (residual(model, &zp)? - residual(model, &zm)?) / (2.0 * h);
        jac.set_column(j, &col);
    }
    Ok(jac)
}

/// The Newton step `−J⁻¹ r`; when `J` is singular (e.g. no ball loaded), with Levenberg-style
/// regularisation `J + μ I`, μ = 1e-3 max(max|J|, 1). `None` if that is singular too.
fn newton_step(jac: &SMatrix<f64, 5, 5>, r: &SVector<f64, 5>) -> Option<SVector<f64, 5>> {
    match jac.lu().solve(&(-r)) {
        Some(s) => Some(s),
        None => {
            let mu = jac.amax().max(1.0) * 1e-3;
            (jac + SMatrix::<f64, 5, 5>::identity() * mu)
                .lu()
                .solve(&(-r))
        }
    }
}

/// Backtracking on the residual's max norm from `z` along `step`, capped at 50 µm: the first
/// halving λ whose residual is smaller than `r`'s (or any valid one once λ < 1e-4), with its
/// residual. `None` when λ falls below 1e-6 first.
fn backtrack(
    model: &GearBearing,
    z: &SVector<f64, 5>,
    r: &SVector<f64, 5>,
    step: &SVector<f64, 5>,
) -> Option<(SVector<f64, 5>, SVector<f64, 5>)> {
    let cap = 50.0 / step.amax().max(50.0);
    let mut lambda = cap;
    let norm0 = r.amax();
    loop {
        let trial = z + step * lambda;
        if let Ok(rt) = residual(model, &trial) {
            if rt.amax() < norm0 || lambda < 1e-4 {
                return Some((trial, rt));
            }
        }
        lambda *= 0.5;
        if lambda < 1e-6 {
            return None;
        }
    }
}

/// Solves the static equilibrium of `model`.
pub fn equilibrium(model: &GearBearing) -> Result<Equilibrium, StaticsError> {
    let p = &model.params;
    let load = (p.pinion_torque_mean.abs() / model.pair.r_bp)
        .max(model.mass[0] * p.gravity)
        .max(model.mass[3] * p.gravity)
        .max(1.0);
    let mut z = initial_guess(model);
    let mut r = residual(model, &z)?;
    let max_iter = 100;
    let mut iterations = 0;
    while r.amax() > 1e-10 * load && iterations < max_iter {
        iterations += 1;
        let jac = jacobian(model, &z)?;
        let not_converged = || StaticsError::NotConverged {
            residual_rel: r.amax() / load,
            iterations,
        };
        let step = newton_step(&jac, &r).ok_or_else(not_converged)?;
        (z, r) = backtrack(model, &z, &r, &step).ok_or_else(not_converged)?;
    }
    let residual_rel = r.amax() / load;
    if residual_rel > 1e-9 {
        return Err(StaticsError::NotConverged {
            residual_rel,
            iterations,
        });
    }
    let q = to_q(model, &z);
    let (f, ms) = model.generalized_force(0.0, &q, &[0.0; DOF], true, None)?;
    if ms.force <= 0.0 {
        return Err(StaticsError::NoMeshContact);
    }
    Ok(Equilibrium {
        q,
        residual_rel,
        load_scale_n: load,
        torque_imbalance: f[5],
        mesh_force: ms.force,
        half_backlash: ms.half_backlash,
        dte: ms.dte,
        centre_distance: ms.kin.centre_distance_m,
        pressure_angle: ms.kin.alpha_rad,
        mesh_stiffness: ms.stiffness,
        iterations,
    })
}
