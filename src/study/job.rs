//! The size of a study's job, known before anything runs, and an estimate of its time.
//!
//! **Size** ([`JobSize::of`]) is counted arithmetically from the validated study, without building
//! a single point, so that a hostile file cannot make the count itself exhaust memory:
//!
//! - analyses: per speed (every speed when responses are analysed or a Campbell diagram is drawn,
//!   else the first; `Study::analysed_speeds`), the nominal,
//!   the surrogate's design ([`design_point_count`]) and the validation points
//!   ([`validation_point_count`]);
//!   plus at most `refinement_budget` evaluations per such speed for the refits and subdivisions of
//!   rows that fail their validation (an upper bound: most rows validate at once);
//! - allocation: per speed that carries a constraint, the allocation surrogate's design; then at most
//!   `verification_rounds` × (2^m vertices + one surrogate extreme per constraint +
//!   `verification_points` + the Monte Carlo parts of the speed's probability constraints,
//!   [`monte_carlo_parts`]) true-model points per such speed for the verification
//!   ([`round_points_at_most`]; an upper bound: a round's screening that fails skips its Sobol
//!   points, and the allocator stops at the first verified round),
//!   and (2^m + `verification_points`/4 + the Monte Carlo parts) points per judged design ([`crate::study::allocation::alternatives`]):
//!   every catalogue grade (always), and the easiest design (only when no verified design is found)
//!   or, for the cost of a stricter limit, the easiest design of every grade combination;
//!   and one verification round per design the drawing checks (the rounded design, the current one:
//!   [`crate::study::allocation::drawing::checked_designs`]) and per grade or process priced
//!   ([`crate::study::allocation::alternative_prices::priced_choices`]), and the worst-case
//!   companion's rounds of a statistical study
//!   ([`crate::study::allocation::worst_case_companion::rounds_at_most`]).
//!
//! Repeated points are answered once and cached points cost nothing, so the count is an upper bound.
//!
//! **Time** ([`estimate`]) is the count times a *measured* cost. At each of the study's speeds (at
//! most [`CALIBRATION_SPEEDS`] of them, spread over the range; the others take the nearest), two
//! short simulations of the study's own model at its nominal point (the study's settings with one
//! window revolution, without and with a [`CALIBRATION_TRANSIENT_S`] transient) give the cost of
//! one evaluation as `fixed + rate × simulated time` (fixed: equilibrium, modes, mesh-stiffness
//! table; rate: CPU seconds per simulated second; each the fastest of [`CALIBRATION_REPEATS`]
//! calls), which is applied to the simulated time of each
//! evaluation (transient + window); a modal evaluation is timed once. The sum is divided by the
//! worker threads. It is an estimate: the simulation cost varies with the parameter point (contact
//! loss, backside contact) by tens of percent, and with the machine's other load. The *expected*
//! time counts one verification round (most allocations verify in the first); the *maximum* counts
//! every round.

use crate::model::GearBearing;
use crate::simulate::{Sampling, SimSettings};
use crate::study::allocation::alternatives::{evaluations_per_design, grades};
use crate::study::allocation::grade_cells::GradeCells;
use crate::study::allocation::probability::true_part_count;
use crate::study::allocation::settings::SETTINGS;
use crate::study::allocation::surrogates::surrogate_layout;
use crate::study::allocation::verify::round_points_at_most;
use crate::study::analysis::validation_point_count;
use crate::study::error::JobError;
use crate::study::evaluation::cache::Cache;
use crate::study::evaluation::evaluate::EvalKind;
use crate::study::fitting::design_point_count;
use crate::study::spec::allocation::AllocationStudy;
use crate::study::spec::validate::{Analyses, Study};
use crate::study::spec::views::AnalysisView;
use crate::study::truth::gear::GearModel;
use std::time::Instant;

/// Transient of the second calibration simulation, which measures the cost per simulated second \[s\].
pub const CALIBRATION_TRANSIENT_S: f64 = 0.1;

/// True-model evaluations at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedLoad {
    /// Operating speed, in rpm.
    pub speed_rpm: f64,
    /// Evaluations that simulate the response (the plan's share).
    pub response: u128,
    /// Evaluations of the natural frequencies only.
    pub modal: u128,
    /// At most this many verification evaluations (responses) of the allocator, all rounds.
    pub verification: u128,
    /// Verification evaluations of one round.
    pub verification_round: u128,
    /// At most this many refinement evaluations of the analyses (responses or modes, as planned).
    pub refinement: u128,
    /// Whether the verification at this speed computes natural frequencies only.
    pub verification_modal: bool,
    /// Simulated time of one response evaluation \[s\].
    pub simulated_s: f64,
    /// Samples in one simulation's steady window.
    pub window_samples: u64,
}

/// The evaluations a study asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct JobSize {
    /// The evaluations at each speed, in study order.
    pub speeds: Vec<SpeedLoad>,
}

impl JobSize {
    /// Counts the evaluations of `study` (see the module docs). `Err` only for a model that cannot
    /// be built at a speed (already excluded by validation).
    pub fn of(study: &Study) -> Result<Self, JobError> {
        let mut speeds: Vec<SpeedLoad> = Vec::new();
        for &s in &study.model.speeds_rpm {
            let model = GearBearing::new(&study.model.params, s)?;
            let sampling = Sampling::of(&model, &study.model.settings);
            speeds.push(SpeedLoad {
                speed_rpm: s,
                response: 0,
                modal: 0,
                verification: 0,
                verification_round: 0,
                refinement: 0,
                verification_modal: false,
                simulated_s: sampling.simulated_s(),
                window_samples: sampling.n_window as u64,
            });
        }
        if let Some(a) = &study.analyses {
            add_analyses(study, a, &mut speeds)?;
        }
        if let Some(a) = &study.allocation {
            add_allocation(study, a, &mut speeds)?;
        }
        Ok(Self { speeds })
    }

    /// Evaluations of the plan (analyses and allocation surrogates).
    pub fn planned(&self) -> u128 {
        self.speeds.iter().fold(0u128, |n, l| {
            n.saturating_add(l.response).saturating_add(l.modal)
        })
    }

    /// At most this many allocator verification evaluations.
    pub fn verification_max(&self) -> u128 {
        self.speeds
            .iter()
            .fold(0u128, |n, l| n.saturating_add(l.verification))
    }

    /// At most this many refinement evaluations of the analyses.
    pub fn refinement_max(&self) -> u128 {
        self.speeds
            .iter()
            .fold(0u128, |n, l| n.saturating_add(l.refinement))
    }

    /// Every evaluation, planned and at most verification and refinement.
    pub fn total(&self) -> u128 {
        self.planned()
            .saturating_add(self.verification_max())
            .saturating_add(self.refinement_max())
    }

    /// Memory the plan and the records need, from [`crate::study::spec::limits`]' per-evaluation sizes and
    /// the envelope samples the analyses keep \[bytes\].
    pub fn memory_bytes(&self, study: &Study) -> u128 {
        use crate::study::spec::limits::{PLAN_BYTES_PER_EVALUATION, RECORD_BYTES_PER_EVALUATION};
        let (channels, stride) = study.analyses.as_ref().map_or((0, 1), |a| {
            (
                a.envelope_channels.len() as u128,
                a.envelope_stride.max(1) as u128,
            )
        });
        self.speeds.iter().fold(0u128, |m, l| {
            let series = 8 * channels * (l.window_samples as u128).div_ceil(stride);
            let plan = l
                .response
                .saturating_add(l.modal)
                .saturating_add(l.refinement);
            m.saturating_add(
                plan.saturating_mul(
                    PLAN_BYTES_PER_EVALUATION + RECORD_BYTES_PER_EVALUATION + series,
                ),
            )
            .saturating_add(l.verification.saturating_mul(RECORD_BYTES_PER_EVALUATION))
        })
    }
}

/// The measured cost of one evaluation at a speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost {
    /// Operating speed, in rpm.
    pub speed_rpm: f64,
    /// Cost independent of the simulated time: equilibrium, modes, mesh-stiffness table \[s\].
    pub fixed_s: f64,
    /// CPU seconds per simulated second \[s/s\].
    pub per_simulated_s: f64,
}

/// An estimate of a job's time.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The evaluations the job asks for.
    pub size: JobSize,
    /// Planned evaluations already in the cache (counted by entry presence, not verified).
    pub cached: u128,
    /// Measured cost of a response evaluation at each speed that simulates.
    pub costs: Vec<Cost>,
    /// Measured CPU cost of one modal evaluation \[s\].
    pub modal_cost_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// Evaluations to compute: the plan less the cache, plus one verification round.
    pub expected_evaluations: u128,
    /// Estimated wall time of the plan less the cache \[s\].
    pub plan_wall_s: f64,
    /// Estimated wall time of one verification round \[s\].
    pub round_wall_s: f64,
    /// Estimated wall time of the plan and one verification round \[s\].
    pub expected_wall_s: f64,
    /// Estimated wall time if every verification round is needed \[s\].
    pub max_wall_s: f64,
    /// The shards the plan is split into (the figures are one shard's share; 1: the whole job).
    pub shards: usize,
    /// Why the cost could not be measured (the nominal point failed, or the model is a command,
    /// which is not started before the run): the times are then 0.
    pub calibration_failure: Option<String>,
}

/// Timed calls per calibration simulation (the fastest counts).
pub const CALIBRATION_REPEATS: usize = 3;
/// Most speeds calibrated; the others take the cost of the nearest calibrated speed.
pub const CALIBRATION_SPEEDS: usize = 4;

/// Up to [`CALIBRATION_SPEEDS`] of `speeds`, spread over their range (lowest and highest included).
fn calibration_speeds(speeds: &[f64]) -> Vec<f64> {
    let mut sorted = speeds.to_vec();
    sorted.sort_by(f64::total_cmp);
    if sorted.len() <= CALIBRATION_SPEEDS {
        return sorted;
    }
    let last = sorted.len() - 1;
    let mut picked: Vec<f64> = (0..CALIBRATION_SPEEDS)
        .map(|i| sorted[i * last / (CALIBRATION_SPEEDS - 1)])
        .collect();
    picked.dedup();
    picked
}

/// Times one evaluation of the gear model at its base parameters and `speed_rpm` \[s\].
fn time_one(model: &GearModel, speed_rpm: f64) -> Result<f64, JobError> {
    let start = Instant::now();
    model
        .compute(&model.base, speed_rpm)
        .map_err(JobError::Nominal)?;
    Ok(start.elapsed().as_secs_f64())
}

/// How many of the planned evaluations of `study` are in `cache`: none without a cache, past the
/// size at which a plan is built only after confirmation, or when the plan cannot be built (the run
/// reports why).
fn cached_count(study: &Study, size: &JobSize, cache: Option<&Cache>) -> u128 {
    let Some(c) = cache else {
        return 0;
    };
    if size.planned() > crate::study::spec::limits::CONFIRM_EVALUATIONS {
        return 0;
    }
    crate::study::plan::planned_evaluations(study).map_or(0, |plan| {
        plan.iter()
            .filter(|(ctx, point)| ctx.cache_key(point).is_ok_and(|k| c.contains(&k)))
            .count() as u128
    })
}

/// Measures the cost of `study`'s evaluations on this machine and estimates its time (see the
/// module docs). `cache`: planned evaluations found there are not counted.
pub fn estimate(study: &Study, cache: Option<&Cache>) -> Result<Estimate, JobError> {
    let size = JobSize::of(study)?;
    // A calibration that fails (the nominal point itself fails) leaves the time unknown: the run
    // then meets the same failure and reports it with its point.
    let (costs, modal_cost_s, calibration_failure) = match calibrate(study, &size) {
        Ok((costs, modal)) => (costs, modal, None),
        Err(e) => (Vec::new(), 0.0, Some(e.to_string())),
    };
    let cached = cached_count(study, &size, cache);
    let threads = rayon::current_num_threads().max(1);
    // CPU seconds of the plan, and of one and of every verification round.
    let (mut plan_s, mut round_s, mut rounds_s) = (0.0, 0.0, 0.0);
    let mut refinement_s = 0.0;
    for l in &size.speeds {
        // The cost measured at the nearest calibrated speed.
        let response_s = costs
            .iter()
            .min_by(|a, b| {
                (a.speed_rpm - l.speed_rpm)
                    .abs()
                    .total_cmp(&(b.speed_rpm - l.speed_rpm).abs())
            })
            .map_or(0.0, |c| c.fixed_s + c.per_simulated_s * l.simulated_s);
        let verify_s = if l.verification_modal {
            modal_cost_s
        } else {
            response_s
        };
        plan_s += l.response as f64 * response_s + l.modal as f64 * modal_cost_s;
        let refine_s = if l.response > 0 {
            response_s
        } else {
            modal_cost_s
        };
        refinement_s += l.refinement as f64 * refine_s;
        round_s += l.verification_round as f64 * verify_s;
        rounds_s += l.verification as f64 * verify_s;
    }
    let planned = size.planned();
    // Cached evaluations are taken off at the mean cost of a planned one.
    let uncached_plan_s = plan_s * (1.0 - (cached as f64 / planned.max(1) as f64).min(1.0));
    let round: u128 = size.speeds.iter().map(|l| l.verification_round).sum();
    let threads_f = threads as f64;
    Ok(Estimate {
        expected_evaluations: planned.saturating_sub(cached).saturating_add(round),
        plan_wall_s: uncached_plan_s / threads_f,
        round_wall_s: round_s / threads_f,
        expected_wall_s: (uncached_plan_s + round_s) / threads_f,
        max_wall_s: (uncached_plan_s + rounds_s + refinement_s) / threads_f,
        shards: 1,
        size,
        cached,
        costs,
        modal_cost_s,
        threads,
        calibration_failure,
    })
}

/// The measured costs of a response evaluation at the calibration speeds, and of a modal one.
fn calibrate(study: &Study, size: &JobSize) -> Result<(Vec<Cost>, f64), JobError> {
    if study.model.command.is_some() {
        // `check` and `plan` never start a user's command.
        return Err(JobError::CommandModel);
    }
    let ctx = |kind: EvalKind, transient_s: f64| GearModel {
        base: study.model.params.clone(),
        settings: SimSettings {
            transient_s,
            window_revolutions: 1,
            ..study.model.settings.clone()
        },
        keys: Vec::new(),
        kind,
        channels: Vec::new(),
        series_stride: 1,
    };
    let simulating: Vec<f64> = size
        .speeds
        .iter()
        .filter(|l| l.response > 0 || l.verification > 0)
        .map(|l| l.speed_rpm)
        .collect();
    let mut costs = Vec::new();
    for speed_rpm in calibration_speeds(&simulating) {
        let model = GearBearing::new(&study.model.params, speed_rpm)
            .map_err(|e| JobError::Nominal(e.into()))?;
        let (short, long) = (
            ctx(EvalKind::Response, 0.0),
            ctx(EvalKind::Response, CALIBRATION_TRANSIENT_S),
        );
        // The fastest of a few calls: the others carry one-time set-up or the machine's other load.
        let fastest = |c: &GearModel| -> Result<f64, JobError> {
            (0..CALIBRATION_REPEATS)
                .try_fold(f64::INFINITY, |m, _| Ok(m.min(time_one(c, speed_rpm)?)))
        };
        let t_short = fastest(&short)?;
        let t_long = fastest(&long)?;
        let sim_short = Sampling::of(&model, &short.settings).simulated_s();
        let sim_long = Sampling::of(&model, &long.settings).simulated_s();
        let per_simulated_s = ((t_long - t_short) / (sim_long - sim_short).max(1e-9)).max(0.0);
        costs.push(Cost {
            speed_rpm,
            fixed_s: (t_short - per_simulated_s * sim_short).max(0.0),
            per_simulated_s,
        });
    }
    let modal_cost_s = time_one(&ctx(EvalKind::Modes, 0.0), study.model.speeds_rpm[0])?;
    Ok((costs, modal_cost_s))
}

/// A duration in words: "40 ms", "3.2 s", "12 min", "5.3 h".
pub fn duration_text(s: f64) -> String {
    if s < 0.01 {
        format!("{:.2} ms", s * 1e3)
    } else if s < 1.0 {
        format!("{:.0} ms", s * 1e3)
    } else if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

impl Estimate {
    /// One line for stderr, e.g. "job: 140 planned true-model evaluations (0 cached) and 416 to 1664
    /// for verification; estimated 3.1 s on 2 threads, at most 9.0 s (measured: …)".
    pub fn summary(&self) -> String {
        let costs: Vec<String> = self
            .costs
            .iter()
            .map(|c| {
                format!(
                    "{} + {} per simulated second at {} rpm",
                    duration_text(c.fixed_s),
                    duration_text(c.per_simulated_s),
                    c.speed_rpm
                )
            })
            .collect();
        let round: u128 = self.size.speeds.iter().map(|l| l.verification_round).sum();
        let verification = if self.shards > 1 {
            format!(
                "; this shard of {}: about {} of them",
                self.shards, self.expected_evaluations
            )
        } else if self.size.verification_max() > 0 {
            format!(
                " and {round} to {} for verification",
                self.size.verification_max()
            )
        } else {
            String::new()
        };
        let verification = if self.size.refinement_max() > 0 && self.shards == 1 {
            format!(
                "{verification}, up to {} more to refine rows that fail validation",
                self.size.refinement_max()
            )
        } else {
            verification
        };
        let max = if self.max_wall_s > self.expected_wall_s * 1.05 {
            format!(", at most {}", duration_text(self.max_wall_s))
        } else {
            String::new()
        };
        if let Some(e) = &self.calibration_failure {
            return format!(
                "job: {} planned true-model evaluations ({} cached){verification}; time not estimated ({e})",
                self.size.planned(),
                self.cached
            );
        }
        format!(
            "job: {} planned true-model evaluations ({} cached){verification}; estimated {}{max} on {} thread(s) (measured cost of an evaluation: {})",
            self.size.planned(),
            self.cached,
            duration_text(self.expected_wall_s),
            self.threads,
            if costs.is_empty() {
                format!("{} for the natural frequencies", duration_text(self.modal_cost_s))
            } else {
                costs.join("; ")
            }
        )
    }

    /// The share of one shard of `n` of the plan (`geartol eval`): the planned evaluations and
    /// their time divided by `n`, no verification (the final `run` does it).
    pub fn shard_share(mut self, n: usize) -> Self {
        let n = n.max(1);
        let round: u128 = self.size.speeds.iter().map(|l| l.verification_round).sum();
        self.expected_evaluations = self
            .expected_evaluations
            .saturating_sub(round)
            .div_ceil(n as u128);
        self.plan_wall_s /= n as f64;
        self.round_wall_s = 0.0;
        self.expected_wall_s = self.plan_wall_s;
        self.max_wall_s = self.plan_wall_s;
        self.shards = n;
        self
    }

    /// Whether the job is past the caps that need `--yes` ([`crate::study::spec::limits::CONFIRM_EVALUATIONS`]
    /// evaluations to compute, or [`crate::study::spec::limits::CONFIRM_WALL_S`] of expected time), and why.
    pub fn needs_confirmation(&self) -> Option<String> {
        use crate::study::spec::limits::{CONFIRM_EVALUATIONS, CONFIRM_WALL_S};
        if self.expected_evaluations > CONFIRM_EVALUATIONS {
            Some(format!(
                "{} evaluations to compute exceed {CONFIRM_EVALUATIONS}",
                self.expected_evaluations
            ))
        } else if self.expected_wall_s > CONFIRM_WALL_S {
            Some(format!(
                "the estimated {} exceeds {}",
                duration_text(self.expected_wall_s),
                duration_text(CONFIRM_WALL_S)
            ))
        } else {
            None
        }
    }
}

/// The analyses' evaluations at each analysed speed: the design, the validation points and at
/// most the refinement budget.
fn add_analyses(study: &Study, a: &Analyses, speeds: &mut [SpeedLoad]) -> Result<(), JobError> {
    let m = a.uncertain.len();
    let per_speed = 1u128
        .saturating_add(design_point_count(study, m)?)
        .saturating_add(if study.surrogate.validation {
            validation_point_count(&AnalysisView { study, analyses: a }, m)
        } else {
            0
        });
    let responses = a.needs_response();
    let refinement = if study.surrogate.validation {
        study.surrogate.refinement_budget as u128
    } else {
        0
    };
    let analysed = a.analysed_speeds(&study.model.speeds_rpm);
    for l in speeds
        .iter_mut()
        .filter(|l| analysed.contains(&l.speed_rpm))
    {
        if responses {
            l.response = l.response.saturating_add(per_speed);
        } else {
            l.modal = l.modal.saturating_add(per_speed);
        }
        l.refinement = refinement;
    }
    Ok(())
}

/// The allocation's evaluations at each constrained speed: one surrogate design per grade cell
/// (`crate::study::allocation::grade_cells`); at most, the verification rounds, the judged grades, the easiest design
/// (and the drawing's checks of the rounded and the current design, one round each) and the local refit's steps (`crate::study::allocation::local_refit`: per step, one design and its rounds) or the
/// search's screening and steps (`crate::study::allocation::search`), whichever is larger
/// ([`verification_at_most`]), each check of a design with the Monte Carlo parts of the speed's
/// probability constraints ([`monte_carlo_parts`]).
fn add_allocation(
    study: &Study,
    a: &AllocationStudy,
    speeds: &mut [SpeedLoad],
) -> Result<(), JobError> {
    let m = a.tolerances.len();
    let cells = GradeCells::new(a).len() as u128;
    let per_cell = design_point_count(study, m)?;
    let design = per_cell.saturating_mul(cells);
    for (s, outputs) in surrogate_layout(study, a).speeds {
        let speed = study.model.speeds_rpm[s];
        let Some(l) = speeds.iter_mut().find(|l| l.speed_rpm == speed) else {
            continue;
        };
        let modal_only = outputs.iter().all(|o| o.is_natural_frequency());
        if modal_only {
            l.modal = l.modal.saturating_add(design);
        } else {
            l.response = l.response.saturating_add(design);
        }
        let (verification, round) =
            verification_at_most(a, (cells, per_cell), monte_carlo_parts(a, s));
        l.verification = l.verification.saturating_add(verification);
        l.verification_round = l.verification_round.saturating_add(round);
        l.verification_modal = modal_only;
    }
    Ok(())
}

/// The true-model Monte Carlo parts one check of a design evaluates at the study's speed index
/// `speed` (0 without a probability constraint there): what the verification draws
/// ([`crate::study::allocation::probability::true_part_count`]), in every round, screening or full,
/// and in every judged design.
pub fn monte_carlo_parts(a: &AllocationStudy, speed: usize) -> u128 {
    let here: Vec<usize> = (0..a.constraints.len())
        .filter(|&j| a.constraints[j].speed == speed)
        .collect();
    true_part_count(a, &here).map_or(0, |n| n as u128)
}

/// At most this many verification evaluations at one constrained speed over the run, and those of
/// one round with the judged grades (the expected share); `(cells, per_cell)`: the grade cells and
/// the surrogate design of each; `parts`: the Monte Carlo parts of one check of a design
/// ([`monte_carlo_parts`]; the worst-case companion has none).
fn verification_at_most(
    a: &AllocationStudy,
    (cells, per_cell): (u128, u128),
    parts: u128,
) -> (u128, u128) {
    let box_points = round_points_at_most(
        a.tolerances.len(),
        a.constraints.len(),
        a.verification_points,
    );
    let round = box_points.saturating_add(parts);
    let rounds = (a.verification_rounds as u128).saturating_mul(round);
    let per_design = evaluations_per_design(a).saturating_add(parts);
    // Every catalogue grade is judged once after the verified optimum; the easiest design only
    // when no verified design is found, or for the cost of a stricter limit
    // (`crate::study::allocation::prices`: the easiest design of every grade cell) after a verified
    // one: never both (in the maximum, not in one round).
    let judged = grades(a).saturating_mul(per_design);
    // The local refit follows a verified first solve, the search (`crate::study::allocation::search`) one without:
    // at most one of them runs. The search screens every cell's easiest and loosest design.
    let step = per_cell.saturating_add(rounds);
    let local = if a.local_refit {
        let refit = (SETTINGS.max_local_steps as u128).saturating_mul(step);
        let screening = cells.saturating_mul(2u128.saturating_mul(per_design));
        let search = (SETTINGS.max_search_steps as u128)
            .saturating_mul(step)
            .saturating_add(screening);
        refit.max(search)
    } else {
        0
    };
    // the drawing's checks and the priced grades / processes: one verification round each; the
    // worst-case companion's rounds, without Monte Carlo parts
    let drawing = crate::study::allocation::drawing::checked_designs(a)
        .saturating_add(crate::study::allocation::alternative_prices::priced_choices(a))
        .saturating_mul(round)
        .saturating_add(
            crate::study::allocation::worst_case_companion::rounds_at_most(a)
                .saturating_mul(box_points),
        );
    let verification = rounds
        .saturating_add(drawing)
        .saturating_add(judged)
        .saturating_add(cells.saturating_mul(per_design))
        .saturating_add(local);
    (verification, round.saturating_add(judged))
}
