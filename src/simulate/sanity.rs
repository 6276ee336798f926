//! Physical sanity bounds on every true-model evaluation: a result no gear pair can produce is a
//! numerical failure ([`SimError::Implausible`](super::SimError::Implausible), exit 4), never data.
//!
//! The bounds are deliberately wide: they catch results that are absurd for *any* gear pair (a
//! transmission error of 3e15 µm, natural frequencies of 0 Hz), not merely unusual designs.
//!
//! - **Natural frequencies** f1 … f5: finite and within [`MIN_FREQUENCY_HZ`] … [`MAX_FREQUENCY_HZ`].
//! - **Lengths** (centre displacements, transmission error, backlash, bearing gaps), at the static
//!   equilibrium and at every sample of the steady window: finite and smaller in magnitude than the
//!   larger gear's outside radius ([`length_bound_m`]): the gears cannot move, or their teeth
//!   overlap, by more than the gear itself.
//! - **Forces** (mesh force, bearing reactions): finite and below [`FORCE_FACTOR`] × the largest
//!   force the loads can produce ([`force_bound_n`]).
//! - Every other channel (mesh stiffness, centre distance, angles, contact ratio): finite.
//!
//! A channel that is entirely NaN is *not defined* for the model (ball gaps with linear supports)
//! and is not checked; its metrics are `null`, as documented in [`metrics`](super::metrics).

use super::series::{Channel, TimeSeries};
use crate::model::dynamics::GearBearing;
use crate::model::modal::{modes_at, Modes};
use crate::model::statics::{equilibrium, Equilibrium};
use std::fmt;
use thiserror::Error;

/// Lowest plausible natural frequency \[Hz\]. A mode below it has (numerically) no stiffness or an
/// absurd mass; 0 Hz is also what a failed eigen-decomposition (NaN) shows as.
pub const MIN_FREQUENCY_HZ: f64 = 1e-3;
/// Highest plausible natural frequency \[Hz\] of a gear–bearing drive (these drives have f5 of a
/// few kHz; 10 MHz is far beyond any rigid-body model of a gear pair).
pub const MAX_FREQUENCY_HZ: f64 = 1e7;
/// Forces may exceed the largest load-derived force ([`force_bound_n`]) by at most this factor
/// (dynamic factors of real drives are below 10).
pub const FORCE_FACTOR: f64 = 1e3;

/// A result outside the physical sanity bounds.
#[derive(Debug, Clone, PartialEq, Error)]
pub struct Implausible {
    /// The quantity (a channel, metric or mode name with its unit in the name, e.g. `dte_um`).
    pub quantity: String,
    /// The implausible value, in the quantity's unit.
    pub value: f64,
    /// The bound it violates, with its reason.
    pub bound: String,
    /// Where: `static equilibrium`, `linearised modes` or the time \[s\] in the steady window.
    pub at: String,
    /// The parameter point, when the caller knows it (empty otherwise; a study's evaluation error
    /// names its point itself).
    pub point: String,
}

impl fmt::Display for Implausible {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "physically implausible result ({}): {} = {:.6e} violates {}",
            self.at, self.quantity, self.value, self.bound
        )?;
        if !self.point.is_empty() {
            write!(f, " at {}", self.point)?;
        }
        Ok(())
    }
}

impl Implausible {
    /// Names the parameter point.
    pub fn at_point(mut self, point: impl Into<String>) -> Self {
        self.point = point.into();
        self
    }
}

/// Largest plausible displacement, transmission error, backlash or bearing gap \[m\]: the larger
/// gear's outside radius.
pub fn length_bound_m(model: &GearBearing) -> f64 {
    model.pair.r_ap.max(model.pair.r_ag)
}

/// Largest plausible mesh or bearing force \[N\] with mesh stiffness `mesh_stiffness_n_per_m`:
/// [`FORCE_FACTOR`] × the largest of the peak torques over their base radii, the weights, the
/// unbalance forces and the mesh stiffness times the static transmission error plus the backlash
/// (the force the excitation and rattling can produce without load), and at least 1 N.
pub fn force_bound_n(model: &GearBearing, mesh_stiffness_n_per_m: f64) -> f64 {
    let p = &model.params;
    let torque_p = (p.pinion_torque_mean.abs() + p.pinion_torque_amplitude) / model.pair.r_bp;
    let torque_g = (p.gear_torque_mean.abs() + p.gear_torque_amplitude) / model.pair.r_bg;
    let weight = (p.pinion_mass + p.gear_mass) * p.gravity;
    let unbalance = p.pinion_mass * p.pinion_eccentricity * model.omega_p.powi(2)
        + p.gear_mass * p.gear_eccentricity * model.omega_g.powi(2);
    let k = if mesh_stiffness_n_per_m.is_finite() {
        mesh_stiffness_n_per_m.abs()
    } else {
        0.0
    };
    let runout_offsets = 0.5 * (p.pinion_runout + p.gear_runout);
    let excitation = k * (p.te_amplitude() + runout_offsets + p.half_backlash);
    let largest = [torque_p, torque_g, weight, unbalance, excitation, 1.0]
        .into_iter()
        .fold(0.0, f64::max);
    FORCE_FACTOR * largest
}

fn fail(quantity: &str, value: f64, bound: String, at: String) -> Implausible {
    Implausible {
        quantity: quantity.to_string(),
        value,
        bound,
        at,
        point: String::new(),
    }
}

/// A length `value_m` \[m\], reported as `name` in µm; `at` names where (formatted only on failure:
/// the series check calls this for every sample).
fn check_length(
    model: &GearBearing,
    name: &str,
    value_m: f64,
    at: impl FnOnce() -> String,
) -> Result<(), Implausible> {
    let bound = length_bound_m(model);
    if value_m.is_finite() && value_m.abs() < bound {
        return Ok(());
    }
    Err(fail(
        name,
        value_m * 1e6,
        format!(
            "|{name}| < {:.6e} µm (the larger gear's outside radius)",
            bound * 1e6
        ),
        at(),
    ))
}

fn check_force(
    model: &GearBearing,
    mesh_stiffness_n_per_m: f64,
    name: &str,
    value_n: f64,
    at: impl FnOnce() -> String,
) -> Result<(), Implausible> {
    let bound = force_bound_n(model, mesh_stiffness_n_per_m);
    if value_n.is_finite() && value_n.abs() < bound {
        return Ok(());
    }
    Err(fail(
        name,
        value_n,
        format!(
            "|{name}| < {bound:.6e} N ({FORCE_FACTOR:e} × the largest load: torque over base radius, weight, unbalance, or mesh stiffness × (static TE + backlash))"
        ),
        at(),
    ))
}

/// Checks the static equilibrium: centre displacements, transmission error and backlash within
/// [`length_bound_m`], the mesh force within [`force_bound_n`], a finite positive centre distance.
pub fn check_equilibrium(model: &GearBearing, eq: &Equilibrium) -> Result<(), Implausible> {
    let at = || "static equilibrium".to_string();
    for (name, i) in [("x_p_um", 0), ("y_p_um", 1), ("x_g_um", 3), ("y_g_um", 4)] {
        check_length(model, name, eq.q[i], at)?;
    }
    check_length(model, "dte_um", eq.dte, at)?;
    check_length(model, "half_backlash_um", eq.half_backlash, at)?;
    check_force(model, eq.mesh_stiffness, "mesh_force_n", eq.mesh_force, at)?;
    if !(eq.centre_distance.is_finite() && eq.centre_distance > 0.0) {
        return Err(fail(
            "centre_distance_mm",
            eq.centre_distance * 1e3,
            "a finite, positive centre distance".into(),
            at(),
        ));
    }
    Ok(())
}

/// Checks the natural frequencies: each finite and in [`MIN_FREQUENCY_HZ`] … [`MAX_FREQUENCY_HZ`].
pub fn check_modes(modes: &Modes) -> Result<(), Implausible> {
    for (i, &f) in modes.natural_frequencies_hz.iter().enumerate() {
        if !(f.is_finite() && f > MIN_FREQUENCY_HZ && f < MAX_FREQUENCY_HZ) {
            return Err(fail(
                &format!("f{}_hz", i + 1),
                f,
                format!(
                    "{MIN_FREQUENCY_HZ:e} Hz < f < {MAX_FREQUENCY_HZ:e} Hz (a finite, positive natural frequency of a gear drive)"
                ),
                "linearised modes".into(),
            ));
        }
    }
    Ok(())
}

/// The static equilibrium and the natural frequencies of `model`, both checked
/// ([`check_equilibrium`], [`check_modes`]); what every true-model evaluation of the modes uses.
pub fn checked_modes(model: &GearBearing) -> Result<Modes, super::SimError> {
    let eq = equilibrium(model)?;
    check_equilibrium(model, &eq)?;
    let modes = modes_at(model, &eq);
    check_modes(&modes)?;
    Ok(modes)
}

/// Checks every sample of the steady-window series (see the module docs).
pub fn check_series(model: &GearBearing, series: &TimeSeries) -> Result<(), Implausible> {
    use Channel::*;
    let k_max = series
        .channel(MeshStiffness)
        .iter()
        .copied()
        .filter(|k| k.is_finite())
        .fold(0.0, f64::max);
    for c in Channel::ALL {
        let values = series.channel(c);
        if values.iter().all(|v| v.is_nan()) {
            continue; // not defined for this model
        }
        let name = c.spec().name;
        for (i, &v) in values.iter().enumerate() {
            // Formatted only for a failure (every sample passes through here).
            let at = || format!("t = {:.6} s", series.t.get(i).copied().unwrap_or(f64::NAN));
            let ok = match c {
                PinionX | PinionY | GearX | GearY | Dte | HalfBacklash | PinionBall1Gap
                | GearBall1Gap | PinionMeanBallGap => {
                    check_length(model, name, v * 1e-6, at)?;
                    true
                }
                MeshForce | PinionBearingForce | GearBearingForce => {
                    check_force(model, k_max, name, v, at)?;
                    true
                }
                MeshStiffness => v.is_finite() && v >= 0.0,
                CentreDistance => v.is_finite() && v > 0.0,
                _ => v.is_finite(),
            };
            if !ok {
                return Err(fail(
                    name,
                    v,
                    "a finite value (non-negative for a stiffness, positive for a distance)".into(),
                    at(),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ModelParams;

    fn model() -> GearBearing {
        GearBearing::new(&ModelParams::song2025(), 1000.0).unwrap()
    }

    #[test]
    fn bounds_of_the_song2025_pair() {
        let m = model();
        // Outside radius m (z/2 + 1) = 110 mm.
        assert!(
            (length_bound_m(&m) - 0.110).abs() < 1e-9,
            "{}",
            length_bound_m(&m)
        );
        // (300 + 100) N m over r_b = 94 mm: 4.26 kN; × 1e3.
        let f = force_bound_n(&m, 0.0);
        assert!(f > 4.0e6 && f < 4.5e6, "{f}");
        // 5e8 N/m × (20 + 50) µm = 35 kN dominates.
        let f = force_bound_n(&m, 5e8);
        assert!((f - 3.5e7).abs() < 1e3, "{f}");
    }

    #[test]
    fn the_nominal_point_passes_and_absurd_values_fail() {
        let m = model();
        let modes = checked_modes(&m).unwrap();
        let mut bad = modes.clone();
        for f in [0.0, 1e-4, f64::NAN, f64::INFINITY, 2e7, -5.0] {
            bad.natural_frequencies_hz[2] = f;
            let e = check_modes(&bad).unwrap_err();
            assert_eq!(e.quantity, "f3_hz");
            assert!(e.to_string().contains("f3_hz"), "{e}");
        }
        let eq = equilibrium(&m).unwrap();
        check_equilibrium(&m, &eq).unwrap();
        for (field, value) in [("dte", 3e9), ("dte", f64::NAN), ("backlash", -0.2)] {
            let mut e2 = eq.clone();
            match field {
                "dte" => e2.dte = value,
                _ => e2.half_backlash = value,
            }
            let e = check_equilibrium(&m, &e2).unwrap_err();
            assert!(e.bound.contains("outside radius"), "{e}");
        }
        let mut e2 = eq.clone();
        e2.mesh_force = 1e12;
        let e = check_equilibrium(&m, &e2).unwrap_err();
        assert_eq!(e.quantity, "mesh_force_n");
        let e = e.at_point("preset song2025");
        assert!(e.to_string().ends_with("at preset song2025"), "{e}");
    }
}
