//! Time integration of the gear–bearing model and the steady-window response.
//!
//! - Start at the static equilibrium ([`crate::model::statics`]) with θ̇_p = ω_p, θ̇_g = ω_p z_p/z_g.
//! - Integrate with the adaptive Dormand–Prince 5(4) method of the `ode_solvers` crate, using its dense
//!   output (order 4) to sample uniformly at Δt = T_mesh / `samples_per_mesh_period`.
//! - The state is scaled so that its components are O(1): translations and arc lengths r_b ϑ in µm,
//!   velocities in mm/s. `rtol`/`atol` apply to these scaled components.
//! - Transient: the first `transient_s` seconds (rounded up to a whole sample) are discarded. The steady
//!   window is `window_revolutions` × the shortest time after which both gears have made whole
//!   revolutions (T_p · z_g / gcd(z_p, z_g)); it is also a whole number of mesh periods.
//! - Divergence, a non-finite state, an impossible geometry reached during the motion or an exhausted
//!   step budget is a [`SimError`] carrying the time at which it happened.
//!
//! Trap handled (DEPENDENCIES.md): the dense output's last sample can be extrapolated when the grid ends
//! at `x_end`, so we integrate to t_end + Δt/2 and keep samples by index.

pub mod metrics;
pub mod series;

use crate::model::dynamics::{GearBearing, DOF};
use crate::model::statics::{equilibrium, Equilibrium, StaticsError};
use metrics::Metrics;
use ode_solvers::dop_shared::{IntegrationError, OutputType};
use ode_solvers::{Dopri5, SVector, System};
use serde::{Deserialize, Serialize};
use series::TimeSeries;
use std::cell::RefCell;
use thiserror::Error;

/// Integrator and window settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSettings {
    /// Transient discarded before the steady window [s].
    pub transient_s: f64,
    /// Length of the steady window in whole (pinion and gear) revolutions.
    pub window_revolutions: u32,
    /// Samples per mesh period in the recorded window.
    pub samples_per_mesh_period: u32,
    /// Relative and absolute tolerances on the scaled state (µm, mm/s).
    pub rtol: f64,
    pub atol: f64,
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
            rtol: 1e-6,
            atol: 1e-5,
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
    #[error("simulation setting {field} = {value} is out of range: allowed {allowed}")]
    BadSetting {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    #[error(transparent)]
    Statics(#[from] StaticsError),
    #[error("simulation diverged at t = {t_s:.6} s: {reason}")]
    Diverged { t_s: f64, reason: String },
    #[error("integration needed more than {max_steps} steps (stopped near t = {t_s:.6} s): the parameter point is too stiff or diverging")]
    StepBudget { max_steps: u32, t_s: f64 },
    #[error("integration step became too small at t = {t_s:.6} s (the system is too stiff for the explicit integrator)")]
    StepTooSmall { t_s: f64 },
}

/// Integration statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SimStats {
    pub rhs_evaluations: u32,
    pub accepted_steps: u32,
    pub rejected_steps: u32,
    /// Simulated time [s].
    pub simulated_s: f64,
}

/// A steady-state response.
#[derive(Debug, Clone)]
pub struct Response {
    pub equilibrium: Equilibrium,
    pub series: TimeSeries,
    pub metrics: Metrics,
    pub stats: SimStats,
    /// Sample spacing Δt [s] and the window [s].
    pub sample_dt_s: f64,
    pub window_s: (f64, f64),
}

type State = SVector<f64, { 2 * DOF }>;

/// Scale factors: scaled = physical × scale.
fn scales(model: &GearBearing) -> [f64; 2 * DOF] {
    let (rp, rg) = (model.pair.r_bp, model.pair.r_bg);
    let pos = [1e6, 1e6, 1e6 * rp, 1e6, 1e6, 1e6 * rg];
    let mut s = [0.0; 2 * DOF];
    for i in 0..DOF {
        s[i] = pos[i];
        s[DOF + i] = pos[i] * 1e-3;
    }
    s
}

struct Ode<'a> {
    model: &'a GearBearing,
    scale: [f64; 2 * DOF],
    failure: &'a RefCell<Option<(f64, String)>>,
    divergence_limit: f64,
}

impl System<f64, State> for Ode<'_> {
    fn system(&self, t: f64, y: &State, dy: &mut State) {
        let mut phys = [0.0; 2 * DOF];
        for i in 0..2 * DOF {
            phys[i] = y[i] / self.scale[i];
        }
        let mut d = [0.0; 2 * DOF];
        match self.model.rhs(t, &phys, &mut d) {
            Ok(()) => {
                for i in 0..2 * DOF {
                    dy[i] = d[i] * self.scale[i];
                }
            }
            Err(e) => {
                let mut failure = self.failure.borrow_mut();
                if failure.is_none() {
                    *failure = Some((t, e.to_string()));
                }
                dy.fill(0.0);
            }
        }
    }

    fn solout(&mut self, t: f64, y: &State, _dy: &State) -> bool {
        let mut failure = self.failure.borrow_mut();
        if failure.is_some() {
            return true;
        }
        if y.iter().any(|v| !v.is_finite()) {
            *failure = Some((t, "the state became non-finite".into()));
            return true;
        }
        let limit = self.divergence_limit * 1e6;
        if [0, 1, 3, 4].iter().any(|&i| y[i].abs() > limit) {
            *failure = Some((
                t,
                format!(
                    "a gear centre moved more than {:.3} mm from its housing",
                    self.divergence_limit * 1e3
                ),
            ));
            return true;
        }
        false
    }
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// Simulates `model` from its static equilibrium and returns the steady-window response.
pub fn simulate(model: &GearBearing, settings: &SimSettings) -> Result<Response, SimError> {
    settings.validate()?;
    let eq = equilibrium(model)?;
    let zp = model.pair.z_p.round() as u64;
    let zg = model.pair.z_g.round() as u64;
    let rev_p = std::f64::consts::TAU / model.omega_p;
    let mesh_period = rev_p / zp as f64;
    let both_whole = rev_p * (zg / gcd(zp, zg)) as f64;
    let dt = mesh_period / settings.samples_per_mesh_period as f64;
    let n_transient = (settings.transient_s / dt).ceil() as usize;
    let n_window = (settings.window_revolutions as f64 * both_whole / dt).round() as usize;
    let t0 = n_transient as f64 * dt;
    let t_end = (n_transient + n_window) as f64 * dt;

    let scale = scales(model);
    let mut y0 = State::zeros();
    for i in 0..DOF {
        y0[i] = eq.q[i] * scale[i];
    }
    let failure = RefCell::new(None);
    let h_max = settings.max_step_mesh_periods * mesh_period;
    let budget = std::cell::Cell::new(settings.max_steps);
    // One integration from t_start, with dense output every dx; returns the samples and statistics.
    let phase = |t_start: f64,
                 t_stop: f64,
                 dx: f64,
                 y: State|
     -> Result<(Vec<State>, SimStats), SimError> {
        let ode = Ode {
            model,
            scale,
            failure: &failure,
            divergence_limit: settings.divergence_limit_m,
        };
        let mut stepper = Dopri5::from_param(
            ode,
            t_start,
            t_stop + 0.5 * dt, // past the last sample: the final dense sample is not extrapolated
            dx,
            y,
            settings.rtol,
            settings.atol,
            0.9,
            0.04,
            0.2,
            10.0,
            h_max,
            0.0,
            budget.get(),
            u32::MAX, // stiffness detection off: the step budget catches stiff points
            OutputType::Dense,
        );
        let result = stepper.integrate();
        if let Some((t_s, reason)) = failure.take() {
            return Err(SimError::Diverged { t_s, reason });
        }
        let st = match result {
            Ok(st) => st,
            Err(IntegrationError::MaxNumStepReached { x, .. }) => {
                return Err(SimError::StepBudget {
                    max_steps: settings.max_steps,
                    t_s: x,
                })
            }
            Err(IntegrationError::StepSizeUnderflow { x })
            | Err(IntegrationError::StiffnessDetected { x }) => {
                return Err(SimError::StepTooSmall { t_s: x })
            }
        };
        budget.set(
            budget
                .get()
                .saturating_sub(st.accepted_steps + st.rejected_steps),
        );
        Ok((
            stepper.y_out().clone(),
            SimStats {
                rhs_evaluations: st.num_eval,
                accepted_steps: st.accepted_steps,
                rejected_steps: st.rejected_steps,
                simulated_s: t_stop - t_start,
            },
        ))
    };
    // The transient needs no samples: dense output only at its end (t0); then the window, sampled.
    let (y_t0, s1) = if n_transient > 0 {
        let (ys, s1) = phase(0.0, t0, t0, y0)?;
        let y = *ys.get(1).ok_or_else(|| SimError::Diverged {
            t_s: t0,
            reason: "the transient integration stopped early".into(),
        })?;
        (y, s1)
    } else {
        (y0, SimStats::default())
    };
    let (y_out, s2) = phase(t0, t_end, dt, y_t0)?;
    let stats = SimStats {
        rhs_evaluations: s1.rhs_evaluations + s2.rhs_evaluations,
        accepted_steps: s1.accepted_steps + s2.accepted_steps,
        rejected_steps: s1.rejected_steps + s2.rejected_steps,
        simulated_s: t_end,
    };
    if y_out.len() < n_window {
        return Err(SimError::Diverged {
            t_s: t_end,
            reason: format!(
                "integration stopped early ({} of {} samples)",
                y_out.len(),
                n_window
            ),
        });
    }
    let mut series = TimeSeries::with_capacity(n_window);
    for (i, y) in y_out.iter().enumerate().take(n_window) {
        let t = (n_transient + i) as f64 * dt;
        let mut q = [0.0; DOF];
        let mut v = [0.0; DOF];
        for k in 0..DOF {
            q[k] = y[k] / scale[k];
            v[k] = y[DOF + k] / scale[DOF + k];
        }
        if q.iter().chain(&v).any(|x| !x.is_finite()) {
            return Err(SimError::Diverged {
                t_s: t,
                reason: "the state became non-finite".into(),
            });
        }
        series
            .push(model, t, &q, &v)
            .map_err(|e| SimError::Diverged {
                t_s: t,
                reason: e.to_string(),
            })?;
    }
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
