//! Time integration of the gear–bearing model and the steady-window response.
//!
//! - Start at the static equilibrium ([`crate::model::statics`]) with θ̇_p = ω_p, θ̇_g = ω_p z_p/z_g.
//! - Integrate with the adaptive Runge–Kutta 5(4) pairs of [`switched_rk`] (Tsitouras by default), which hold the mesh mode
//!   (mesh-cycle piece and flank contact) fixed within a step and locates each switch on the dense
//!   output, so that no step straddles a jump of the mesh stiffness or of the mesh-force formula.
//!   The dense output (order 4) also gives the uniform samples at Δt = T_mesh / `samples_per_mesh_period`.
//! - The error norm weighs each component by a scale that makes it O(1): translations and arc lengths
//!   r_b ϑ in µm, velocities as v/ω_ref in µm with ω_ref = `velocity_ref_rad_s` (default 10⁴ rad/s,
//!   1.6 kHz, the order of the highest natural frequencies of these drives). `rtol`/`atol` apply to
//!   these scaled components.
//! - Transient: the first `transient_s` seconds (rounded up to a whole sample) are discarded. The steady
//!   window is `window_revolutions` × the shortest time after which both gears have made whole
//!   revolutions (T_p · z_g / gcd(z_p, z_g)); it is also a whole number of mesh periods.
//! - Divergence, a non-finite state, an impossible geometry reached during the motion or an exhausted
//!   step budget is a [`SimError`] carrying the time at which it happened.
//! - The integration ends exactly at the last sample, so no sample is extrapolated.
//! - The static equilibrium and every sample of the window are checked against physical bounds
//!   ([`sanity`]): an absurd result is [`SimError::Implausible`], not data.

pub mod heap;
pub mod metrics;
pub mod sanity;
pub mod series;
pub mod switched_rk;

use crate::error_kind::ErrorKind;
use crate::model::dynamics::{split_state, Excitation, GearBearing, MeshMode, DOF};
use crate::model::statics::{equilibrium, Equilibrium, StaticsError};
use metrics::Metrics;
use serde::{Deserialize, Serialize};
use series::TimeSeries;
use std::cell::Cell;
use switched_rk::{DenseStep, Failure, Method, SwitchedSystem, Tolerances};
use thiserror::Error;

/// Integrator and window settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSettings {
    /// Transient discarded before the steady window \[s\].
    pub transient_s: f64,
    /// Length of the steady window in whole (pinion and gear) revolutions.
    pub window_revolutions: u32,
    /// Samples per mesh period in the recorded window.
    pub samples_per_mesh_period: u32,
    /// Relative and absolute tolerances on the scaled state (displacements in µm, velocities as
    /// displacement amplitudes v/ω_ref in µm).
    pub rtol: f64,
    /// Absolute tolerance on the scaled state (µm, see `rtol`).
    pub atol: f64,
    /// Runge–Kutta pair: `tsit5` (Tsitouras 5(4), default) or `dopri5` (Dormand–Prince 5(4)).
    pub method: Method,
    /// Reference angular frequency ω_ref \[rad/s\] of the error norm: a velocity error e_v weighs as
    /// the displacement error e_v/ω_ref of an oscillation at ω_ref.
    pub velocity_ref_rad_s: f64,
    /// Largest step as a fraction of the mesh period.
    pub max_step_mesh_periods: f64,
    /// Step budget; exceeding it is an error (a too-stiff or diverging parameter point).
    pub max_steps: u32,
    /// A translation beyond this many metres counts as divergence.
    pub divergence_limit_m: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            transient_s: 0.2,
            window_revolutions: 1,
            samples_per_mesh_period: 256,
            rtol: 1e-5,
            atol: 1e-4,
            velocity_ref_rad_s: 1e4,
            method: Method::Tsit5,
            max_step_mesh_periods: 0.1,
            max_steps: 2_000_000,
            divergence_limit_m: 5e-3,
        }
    }
}

impl SimSettings {
    /// Checks every field, naming the bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |field: &'static str, value: f64, allowed: &'static str| {
            Err(SimError::BadSetting {
                field,
                value,
                allowed,
            })
        };
        if !(self.transient_s.is_finite() && self.transient_s >= 0.0 && self.transient_s <= 100.0) {
            return bad("transient_s", self.transient_s, "[0, 100] s");
        }
        if self.window_revolutions == 0 || self.window_revolutions > 1000 {
            return bad(
                "window_revolutions",
                self.window_revolutions as f64,
                "1..=1000",
            );
        }
        if self.samples_per_mesh_period < 4 || self.samples_per_mesh_period > 10_000 {
            return bad(
                "samples_per_mesh_period",
                self.samples_per_mesh_period as f64,
                "4..=10000",
            );
        }
        if !(self.rtol > 0.0 && self.rtol < 1e-2) {
            return bad("rtol", self.rtol, "(0, 1e-2)");
        }
        if !(self.atol > 0.0 && self.atol < 1.0) {
            return bad("atol", self.atol, "(0, 1)");
        }
        if !(self.velocity_ref_rad_s >= 1.0 && self.velocity_ref_rad_s <= 1e7) {
            return bad(
                "velocity_ref_rad_s",
                self.velocity_ref_rad_s,
                "[1, 1e7] rad/s",
            );
        }
        if !(self.max_step_mesh_periods > 0.0 && self.max_step_mesh_periods <= 10.0) {
            return bad(
                "max_step_mesh_periods",
                self.max_step_mesh_periods,
                "(0, 10]",
            );
        }
        if self.max_steps < 1000 {
            return bad("max_steps", self.max_steps as f64, ">= 1000");
        }
        if !(self.divergence_limit_m > 0.0 && self.divergence_limit_m.is_finite()) {
            return bad("divergence_limit_m", self.divergence_limit_m, "> 0");
        }
        Ok(())
    }
}

/// Why a simulation failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A simulation setting is out of its range.
    #[error("simulation setting {field} = {value} is out of range: allowed {allowed}")]
    BadSetting {
        /// The setting's name (a `[simulation]` key).
        field: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range as text.
        allowed: &'static str,
    },
    /// The static equilibrium (the initial state) could not be found.
    #[error(transparent)]
    Statics(#[from] StaticsError),
    /// The state left the valid region (e.g. the geometry became impossible).
    #[error("simulation diverged at t = {t_s:.6} s: {reason}")]
    Diverged {
        /// Simulated time at which the state left the valid region, in s.
        t_s: f64,
        /// What went wrong (e.g. the geometry became impossible).
        reason: String,
    },
    /// The integration used up its step budget.
    #[error("integration needed more than {max_steps} steps (stopped near t = {t_s:.6} s): the parameter point is too stiff or diverging")]
    StepBudget {
        /// The step budget (`max_steps`).
        max_steps: u32,
        /// Simulated time reached, in s.
        t_s: f64,
    },
    /// The step size fell below round-off of t.
    #[error("integration step became too small at t = {t_s:.6} s (the system is too stiff for the explicit integrator)")]
    StepTooSmall {
        /// Simulated time at which the step fell below round-off, in s.
        t_s: f64,
    },
    /// A result outside the physical sanity bounds of [`sanity`] (a numerical failure).
    #[error(transparent)]
    Implausible(#[from] sanity::Implausible),
}

impl SimError {
    /// A setting out of range is bad input; everything else is a numerical failure.
    pub fn kind(&self) -> ErrorKind {
        match self {
            SimError::BadSetting { .. } => ErrorKind::BadInput,
            _ => ErrorKind::Numerical,
        }
    }
}

/// Integration statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SimStats {
    /// Right-hand side evaluations of the integrator.
    pub rhs_evaluations: u32,
    /// Accepted integrator steps.
    pub accepted_steps: u32,
    /// Rejected integrator steps (error estimate above tolerance).
    pub rejected_steps: u32,
    /// Located switches of the mesh mode (stiffness piece or flank contact).
    pub mode_switches: u32,
    /// Simulated time \[s\].
    pub simulated_s: f64,
}

/// A steady-state response.
#[derive(Debug, Clone)]
pub struct Response {
    /// The static equilibrium the integration started from.
    pub equilibrium: Equilibrium,
    /// The recorded steady-window time series.
    pub series: TimeSeries,
    /// Metrics (RMS, peak-to-peak, …) of the steady window.
    pub metrics: Metrics,
    /// Integration statistics.
    pub stats: SimStats,
    /// Sample spacing Δt \[s\] and the window \[s\].
    pub sample_dt_s: f64,
    /// Start and end of the steady window, in s.
    pub window_s: (f64, f64),
}

/// Scale factors of the error norm: scaled = physical × scale. Translations and arc lengths r_b ϑ are
/// in µm; a velocity counts as the displacement amplitude v/ω_ref \[µm\] of an oscillation at ω_ref,
/// so that position and velocity errors of a mode near ω_ref weigh alike.
fn scales(model: &GearBearing, velocity_ref_rad_s: f64) -> [f64; 2 * DOF] {
    let (rp, rg) = (model.pair.r_bp, model.pair.r_bg);
    let pos = [1e6, 1e6, 1e6 * rp, 1e6, 1e6, 1e6 * rg];
    let mut s = [0.0; 2 * DOF];
    for i in 0..DOF {
        s[i] = pos[i];
        s[DOF + i] = pos[i] / velocity_ref_rad_s;
    }
    s
}

/// The integrator tolerances of `settings` for `model`: per-component absolute tolerances from the
/// scales of the error norm, and the largest step as a fraction of the mesh period.
pub fn tolerances(model: &GearBearing, settings: &SimSettings) -> Tolerances<{ 2 * DOF }> {
    Tolerances {
        rtol: settings.rtol,
        atol: scales(model, settings.velocity_ref_rad_s).map(|s| settings.atol / s),
        h_max: settings.max_step_mesh_periods * mesh_period_s(model),
        max_steps: settings.max_steps,
    }
}

/// The model as a switched system for [`switched_rk`]: state [q; v] in SI units (relative angles),
/// mode = mesh mode, guards [`crate::model::dynamics::GUARD_PIECE`] and `GUARD_CONTACT`.
pub struct GearSystem<'a> {
    model: &'a GearBearing,
    /// The time-only excitations at the announced stage times of the current step
    /// ([`SwitchedSystem::stage_times`]), evaluated together.
    stage_times: Cell<[f64; 6]>,
    stage_excitations: [Cell<Excitation>; 6],
    /// The last other instant's excitations (a restart's first stage, the guards of a search).
    excitation: Cell<(f64, Excitation)>,
}

impl<'a> GearSystem<'a> {
    /// Wraps the model; the excitation caches start at t = 0.
    pub fn new(model: &'a GearBearing) -> Self {
        let ex = model.excitation(0.0);
        Self {
            model,
            stage_times: Cell::new([f64::NAN; 6]),
            stage_excitations: std::array::from_fn(|_| Cell::new(ex)),
            excitation: Cell::new((f64::NAN, ex)),
        }
    }

    /// The excitations at t: from the step's stage batch, else from (or into) the one-instant cache.
    #[inline]
    fn excitation(&self, t: f64) -> Excitation {
        if let Some(i) = self.stage_times.get().iter().position(|&ts| ts == t) {
            return self.stage_excitations[i].get();
        }
        let (t_last, ex) = self.excitation.get();
        if t_last == t {
            return ex;
        }
        let ex = self.model.excitation(t);
        self.excitation.set((t, ex));
        ex
    }

    fn failed(t: f64, e: impl std::fmt::Display) -> SimError {
        SimError::Diverged {
            t_s: t,
            reason: e.to_string(),
        }
    }
}

impl SwitchedSystem<{ 2 * DOF }, 2> for GearSystem<'_> {
    type Mode = MeshMode;
    type Error = SimError;

    #[inline]
    fn rhs(
        &self,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: MeshMode,
        dy: &mut [f64; 2 * DOF],
    ) -> Result<(), SimError> {
        self.model
            .rhs_with(t, y, Some(mode), &self.excitation(t), dy)
            .map_err(|e| Self::failed(t, e))
    }

    #[inline]
    fn guards(
        &self,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: MeshMode,
    ) -> Result<[(f64, f64); 2], SimError> {
        let (q, v) = split_state(y);
        self.model
            .mode_guards(t, q, v, mode, self.excitation(t).te)
            .map_err(|e| Self::failed(t, e))
    }

    #[inline]
    fn guard(
        &self,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: MeshMode,
        which: usize,
    ) -> Result<f64, SimError> {
        self.model
            .mode_guard(t, split_state(y).0, mode, self.excitation(t).te, which)
            .map_err(|e| Self::failed(t, e))
    }

    #[inline]
    fn rhs_and_guards(
        &self,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: MeshMode,
        dy: &mut [f64; 2 * DOF],
    ) -> Result<[(f64, f64); 2], SimError> {
        self.model
            .rhs_and_guards(t, y, mode, &self.excitation(t), dy)
            .map_err(|e| Self::failed(t, e))
    }

    #[inline]
    fn stage_times(&self, times: &[f64; 6]) {
        // All six lanes, although the last two are both the step's end: a five-lane batch vectorises
        // worse (measured: +12 % instructions in this function).
        let batch = self.model.excitations(times);
        for (cell, ex) in self.stage_excitations.iter().zip(batch) {
            cell.set(ex);
        }
        self.stage_times.set(*times);
    }

    #[inline]
    fn stage_rhs(
        &self,
        stage: usize,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: MeshMode,
        dy: &mut [f64; 2 * DOF],
    ) -> Result<(), SimError> {
        debug_assert_eq!(self.stage_times.get()[stage], t);
        let ex = self.stage_excitations[stage].get();
        self.model
            .rhs_with(t, y, Some(mode), &ex, dy)
            .map_err(|e| Self::failed(t, e))
    }

    #[inline]
    fn last_stage_rhs_and_guards(
        &self,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: MeshMode,
        dy: &mut [f64; 2 * DOF],
    ) -> Result<[(f64, f64); 2], SimError> {
        let ex = self.stage_excitations[5].get();
        self.model
            .rhs_and_guards(t, y, mode, &ex, dy)
            .map_err(|e| Self::failed(t, e))
    }

    fn next_mode(
        &self,
        t: f64,
        y: &[f64; 2 * DOF],
        mode: MeshMode,
        which: usize,
    ) -> Result<MeshMode, SimError> {
        self.model
            .next_mode(t, split_state(y).0, mode, which)
            .map_err(|e| Self::failed(t, e))
    }
}

/// Pinion revolution over z_p \[s\].
fn mesh_period_s(model: &GearBearing) -> f64 {
    std::f64::consts::TAU / model.omega_p / model.pair.z_p.round()
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// The time grid of one simulation: the sample step, the discarded transient and the steady window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    /// Sample step Δt = T_mesh / `samples_per_mesh_period` \[s\].
    pub dt: f64,
    /// Samples of the transient (`transient_s` rounded up to a whole sample).
    pub n_transient: usize,
    /// Samples of the steady window (`window_revolutions` × T_p · z_g / gcd(z_p, z_g) / Δt).
    pub n_window: usize,
}

impl Sampling {
    /// The grid of `model` under `settings` (see the module docs).
    pub fn of(model: &GearBearing, settings: &SimSettings) -> Self {
        let zp = model.pair.z_p.round() as u64;
        let zg = model.pair.z_g.round() as u64;
        let rev_p = std::f64::consts::TAU / model.omega_p;
        let both_whole = rev_p * (zg / gcd(zp, zg).max(1)) as f64;
        let dt = mesh_period_s(model) / settings.samples_per_mesh_period as f64;
        Self {
            dt,
            n_transient: (settings.transient_s / dt).ceil() as usize,
            n_window: (settings.window_revolutions as f64 * both_whole / dt).round() as usize,
        }
    }

    /// Simulated time, transient and window \[s\].
    pub fn simulated_s(&self) -> f64 {
        (self.n_transient + self.n_window) as f64 * self.dt
    }
}

/// Simulates `model` from its static equilibrium and returns the steady-window response.
pub fn simulate(model: &GearBearing, settings: &SimSettings) -> Result<Response, SimError> {
    heap::keep_freed_memory();
    settings.validate()?;
    let eq = equilibrium(model)?;
    sanity::check_equilibrium(model, &eq)?;
    let Sampling {
        dt,
        n_transient,
        n_window,
    } = Sampling::of(model, settings);
    let t0 = n_transient as f64 * dt;
    let t_end = (n_transient + n_window) as f64 * dt;

    let (samples, counts) = integrate_window(model, settings, &eq, n_transient, n_window, dt)?;
    let t_last = (n_transient + n_window - 1) as f64 * dt;
    let stats = SimStats {
        rhs_evaluations: counts.rhs_evaluations,
        accepted_steps: counts.accepted_steps,
        rejected_steps: counts.rejected_steps,
        mode_switches: counts.switches,
        simulated_s: t_last,
    };
    if samples.len() < n_window {
        return Err(SimError::Diverged {
            t_s: t_last,
            reason: format!(
                "integration stopped early ({} of {} samples)",
                samples.len(),
                n_window
            ),
        });
    }
    let series = window_series(model, &samples, n_transient, dt)?;
    sanity::check_series(model, &series)?;
    let metrics = metrics::compute(&series, model.pair.centre_distance0_m * 1e3);
    Ok(Response {
        equilibrium: eq,
        series,
        metrics,
        stats,
        sample_dt_s: dt,
        window_s: (t0, t_end),
    })
}

/// Integrates `model` from its equilibrium `eq` to the last sample of the window and returns the
/// window's samples (from the dense output) and the integrator's counts. A non-finite state or a
/// gear centre beyond the divergence limit at a step's end stops the integration.
fn integrate_window(
    model: &GearBearing,
    settings: &SimSettings,
    eq: &Equilibrium,
    n_transient: usize,
    n_window: usize,
    dt: f64,
) -> Result<(Vec<[f64; 2 * DOF]>, switched_rk::Counts), SimError> {
    let tol = tolerances(model, settings);
    let mut y0 = [0.0; 2 * DOF];
    y0[..DOF].copy_from_slice(&eq.q);
    let ode = GearSystem::new(model);
    let mode0 = model
        .mesh_mode(0.0, &eq.q)
        .map_err(|e| GearSystem::failed(0.0, e))?;
    let limit = settings.divergence_limit_m;
    let t_last = (n_transient + n_window - 1) as f64 * dt;
    let mut samples: Vec<[f64; 2 * DOF]> = Vec::with_capacity(n_window);
    let observe = |step: &DenseStep<{ 2 * DOF }>, _mode: MeshMode| -> Result<(), SimError> {
        let y = step.y_end();
        if y.iter().any(|v| !v.is_finite()) {
            return Err(GearSystem::failed(
                step.end(),
                "the state became non-finite",
            ));
        }
        if [0, 1, 3, 4].iter().any(|&i| y[i].abs() > limit) {
            return Err(GearSystem::failed(
                step.end(),
                format!(
                    "a gear centre moved more than {:.3} mm from its housing",
                    limit * 1e3
                ),
            ));
        }
        // Samples t_i = (n_transient + i) Δt inside this step, from its dense output.
        while samples.len() < n_window {
            let t = (n_transient + samples.len()) as f64 * dt;
            if t > step.end() {
                break;
            }
            samples.push(step.at(t));
        }
        Ok(())
    };
    let counts =
        switched_rk::integrate(&ode, settings.method, 0.0, y0, mode0, t_last, &tol, observe)
            .map_err(|f| sim_error(f, settings.max_steps))?
            .counts;
    Ok((samples, counts))
}

/// The [`SimError`] of an integrator failure.
fn sim_error(f: Failure<SimError>, max_steps: u32) -> SimError {
    match f {
        Failure::System(e) => e,
        Failure::StepBudget { t } => SimError::StepBudget { max_steps, t_s: t },
        Failure::StepTooSmall { t } => SimError::StepTooSmall { t_s: t },
        Failure::Chattering { t } => SimError::Diverged {
            t_s: t,
            reason: "the mesh contact switched back and forth at one instant".into(),
        },
    }
}

/// The time series of the window's samples (sample i at (n_transient + i) Δt); a non-finite
/// state or an impossible geometry is divergence at that time.
fn window_series(
    model: &GearBearing,
    samples: &[[f64; 2 * DOF]],
    n_transient: usize,
    dt: f64,
) -> Result<TimeSeries, SimError> {
    /// Samples whose excitations are evaluated together (the last chunk's spare lanes are unused).
    const CHUNK: usize = 8;
    let mut series = TimeSeries::with_capacity(samples.len());
    for (c, chunk) in samples.chunks(CHUNK).enumerate() {
        let times: [f64; CHUNK] =
            std::array::from_fn(|j| (n_transient + c * CHUNK + j) as f64 * dt);
        let excitations = model.excitations(&times);
        for ((y, &t), ex) in chunk.iter().zip(&times).zip(&excitations) {
            // One pass over y = [q; v] (a chained iterator over q and v was not unrolled).
            if y.iter().any(|x| !x.is_finite()) {
                return Err(SimError::Diverged {
                    t_s: t,
                    reason: "the state became non-finite".into(),
                });
            }
            let (q, v) = split_state(y);
            series
                .push_with(model, ex, t, q, v)
                .map_err(|e| SimError::Diverged {
                    t_s: t,
                    reason: e.to_string(),
                })?;
        }
    }
    Ok(series)
}
