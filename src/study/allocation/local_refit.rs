//! Model management: the allocation re-solved on surrogates refitted around its own design.
//!
//! The first solve ([`super::verify`]) uses surrogates fitted over each grade cell's whole
//! box: every continuous tolerance from 0 to `t_max`. Verification makes its answer true on the
//! true model at the active limits, but the trade-off between the tolerances — which one to tighten
//! — is read from those wide surrogates' gradients, whose error is spread over a box far larger
//! than the design's. This stage follows the trust-region approximation-model framework of
//! Alexandrov, Dennis, Lewis & Torczon (1998, *Structural Optimization* 15:16–23; docs/allocation-method.md
//! §8 and ref. 10): around the current design
//! `t*` (its grades fixed), a trust box of half-widths
//!
//! ```text
//!   t ∈ [max(t_min, t*/ρ), min(t_max, ρ t*)],   ρ = TRUST_FACTOR = 1.5,
//! ```
//!
//! a new surrogate per speed fitted over the parameter box those half-widths span (one design of
//! true-model evaluations), and the allocation re-solved in the trust box with the same two-sided
//! verification. A step whose optimum lies on a trust bound that is not the study's own bound only
//! recentres the next step there (at most [`max_local_steps`](super::settings::AllocationSettings::max_local_steps) steps); a step whose optimum lies inside its
//! trust box is a local optimum of the study's problem on a surrogate fitted around it, and it is
//! reported instead of the first solve's design when it is verified on the true model and cheaper.
//! Otherwise the first solve's design stands, and the record says why.
//!
//! Not with process selection (a process choice changes a tolerance's range and cost curve; the
//! first solve's design is then kept). Off with `[allocation] local_refit = false`.

use super::bounds::SurrogateBounds;
use super::outcome::{LocalRefit, LocalStep};
use super::settings::SETTINGS;
use super::surrogates::fit_surrogates;
use super::verify::{verified_again, verified_allocation, VerifiedRun};
use crate::allocate::{AllocSettings, Allocation, Parameter, ParameterKind, Problem};
use crate::study::error::AllocationError;
use crate::study::evaluation::evaluate::BatchStats;
use crate::study::evaluation::evaluator::Evaluator;
use crate::study::spec::allocation::{AllocationStudy, ToleranceKind};
use crate::study::spec::validate::Study;

/// A stage that did not run: the first solve's design stands.
pub(crate) fn skipped(first: &VerifiedRun, message: &str) -> LocalRefit {
    LocalRefit {
        steps: Vec::new(),
        global_cost: first.verified.allocation.total_cost,
        first_solve: first.verified.verification.clone(),
        first_solve_samples: first.samples.len(),
        accepted: false,
        reported_step: 0,
        message: message.to_string(),
    }
}

/// The local refit of `first` (see the module docs): the record and, when accepted, the run to
/// report.
pub(crate) fn refine(
    study: &Study,
    alloc: &AllocationStudy,
    first: &VerifiedRun,
    settings: &AllocSettings,
    evaluator: &Evaluator,
    stats: &mut Vec<(String, BatchStats)>,
) -> Result<(LocalRefit, Option<VerifiedRun>), AllocationError> {
    if let Some(why) = not_refined(alloc, first) {
        return Ok((skipped(first, why), None));
    }
    let ctx = StepContext {
        study,
        alloc,
        settings,
        evaluator,
        pad_unfittable: true,
    };
    let rho = SETTINGS.trust_factor;
    let global_cost = first.verified.allocation.total_cost;
    let mut centre = first.verified.allocation.clone();
    let mut steps = Vec::new();
    let mut message = format!(
        "every local step ({}) ended on a trust bound",
        SETTINGS.max_local_steps
    );
    let mut reported: Option<(usize, VerifiedRun)> = None;
    for step in 1..=SETTINGS.max_local_steps {
        let trust = (&TrustCentre::of(&centre), rho);
        let (record, run) = ctx.step(step, trust, global_cost, stats)?;
        let verdict = judge(step, &record, &run, global_cost);
        steps.push(record);
        match verdict {
            Verdict::Recentre => centre = run.verified.allocation,
            Verdict::Stop { text, accept } => {
                message = text;
                reported = accept.then_some((step, run));
                break;
            }
        }
    }
    let reported_step = reported.as_ref().map_or(0, |r| r.0);
    let run = reported.map(|(_, mut run)| {
        restore_ranges(alloc, &mut run.verified.allocation);
        run
    });
    Ok((
        LocalRefit {
            steps,
            global_cost,
            first_solve: first.verified.verification.clone(),
            first_solve_samples: first.samples.len(),
            accepted: run.is_some(),
            reported_step,
            message,
        },
        run,
    ))
}

/// Whether the local refit may replace the first solve's design (on, no process selection): the
/// first solve is then screened only, and checked in full only when the refit does not replace it
/// ([`super::search::search_or_refine`]).
pub(crate) fn may_refine(alloc: &AllocationStudy) -> bool {
    alloc.local_refit
        && !alloc
            .tolerances
            .iter()
            .any(|t| matches!(t.kind, ToleranceKind::Processes(_)))
}

/// Why the first solve's design is not refined, `None` when it is.
fn not_refined(alloc: &AllocationStudy, first: &VerifiedRun) -> Option<&'static str> {
    if !alloc.local_refit {
        Some("off ([allocation] local_refit = false)")
    } else if !(first.verified.feasible || first.verified.verification.screened) {
        Some("no verified or screened design to refine")
    } else if alloc
        .tolerances
        .iter()
        .any(|t| matches!(t.kind, ToleranceKind::Processes(_)))
    {
        Some("not with process selection")
    } else {
        None
    }
}

/// The design a trust box is centred on: per tolerance its half-width and (catalogues) its grade.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TrustCentre {
    pub half_widths: Vec<f64>,
    pub grades: Vec<Option<String>>,
}

impl TrustCentre {
    /// The design of an allocation.
    pub fn of(a: &Allocation) -> Self {
        TrustCentre {
            half_widths: a.half_widths(),
            grades: a.tolerances.iter().map(|t| t.grade.clone()).collect(),
        }
    }
}

/// What a local step needs from the study.
pub(crate) struct StepContext<'a> {
    pub study: &'a Study,
    pub alloc: &'a AllocationStudy,
    pub settings: &'a AllocSettings,
    pub evaluator: &'a Evaluator<'a>,
    /// Whether the step's unfittable outputs get conservative bounds
    /// ([`super::allocation_run::SpeedSurrogate::fallback_margin`]).
    pub pad_unfittable: bool,
}

impl StepContext<'_> {
    /// One local step about `centre` with trust ratio `rho` (half-widths from `t*/ρ` to `ρ t*`):
    /// surrogates fitted on its trust box, the verified re-solve ([`Self::verified_step`]: with
    /// `worth_below`, checked in full only when it can replace a design of that cost).
    pub fn step(
        &self,
        step: usize,
        (centre, rho): (&TrustCentre, f64),
        worth_below: Option<f64>,
        stats: &mut Vec<(String, BatchStats)>,
    ) -> Result<(LocalStep, VerifiedRun), AllocationError> {
        let local = trust_study(self.alloc, centre, rho)?;
        let mut surrogates = fit_surrogates(self.study, &local, self.evaluator, stats)?;
        for s in &mut surrogates.speeds {
            s.pad_unfittable = self.pad_unfittable;
        }
        let bounds = SurrogateBounds::new(&local, &surrogates)?;
        let run = self.verified_step(&local, &surrogates, &bounds, worth_below)?;
        stats.extend(run.stats.iter().cloned());
        let a = &run.verified.allocation;
        let record = LocalStep {
            step,
            centre_half_widths: centre.half_widths.clone(),
            t_lower: range_of(&local, |r| r.0),
            t_upper: range_of(&local, |r| r.1),
            surrogate_points_per_speed: surrogates.speeds.first().map_or(0, |s| s.design_size),
            total_cost: run.verified.feasible.then_some(a.total_cost).flatten(),
            half_widths: a.half_widths(),
            at_trust_bound: on_trust_bounds(self.alloc, &local, a),
            fit_warnings: surrogates.fit_warnings(),
        };
        Ok((record, run))
    }
}

impl StepContext<'_> {
    /// A step's verified re-solve on its trust box `local`. With `worth_below` (the cost of the
    /// design the step may replace), the rounds are screened first; a screened design inside its
    /// trust box that costs at least `worth_below` cannot be reported (the refit reports only a
    /// cheaper one, [`judge`]), so its full set is not bought. Otherwise the design is checked in
    /// full by the same rounds again, reusing the screening's true values
    /// ([`super::verify::verified_again`]: only the full set is new); its result is the one a
    /// checked solve gives.
    fn verified_step(
        &self,
        local: &AllocationStudy,
        surrogates: &super::surrogates::AllocationSurrogates,
        bounds: &SurrogateBounds,
        worth_below: Option<f64>,
    ) -> Result<VerifiedRun, AllocationError> {
        let (settings, evaluator) = (self.settings, self.evaluator);
        let Some(ceiling) = worth_below else {
            return verified_allocation(local, surrogates, bounds, settings, evaluator, true);
        };
        let screened = verified_allocation(local, surrogates, bounds, settings, evaluator, false)?;
        let a = &screened.verified.allocation;
        let dearer = a.total_cost.is_some_and(|c| c >= ceiling);
        if screened.verified.verification.screened
            && dearer
            && on_trust_bounds(self.alloc, local, a).is_empty()
        {
            return Ok(screened);
        }
        let mut run = verified_again(
            local,
            surrogates,
            bounds,
            settings,
            evaluator,
            &screened.known,
        )?;
        // the screening's batches were bought too
        run.stats = screened.stats.into_iter().chain(run.stats).collect();
        Ok(run)
    }
}

/// What one step's result decides.
enum Verdict {
    /// Its optimum is on a trust bound: the next step is centred there.
    Recentre,
    /// The refit ends; `accept`: the step's design is reported.
    Stop { text: String, accept: bool },
}

/// The verdict on a step: unverified → stop; on a trust bound → recentre; inside its trust box →
/// report it when cheaper than the first solve's `global_cost`.
fn judge(step: usize, record: &LocalStep, run: &VerifiedRun, global_cost: Option<f64>) -> Verdict {
    let v = &run.verified;
    if !v.feasible && v.verification.screened && record.at_trust_bound.is_empty() {
        // [`StepContext::verified_step`] did not check it in full: it cannot be cheaper
        let cost = v.allocation.total_cost.unwrap_or(f64::NAN);
        return Verdict::Stop {
            text: format!("step {step}: a local optimum inside its trust box at {cost:.6} on its screening, not cheaper than the first solve's design (so not checked in full); that design stands"),
            accept: false,
        };
    }
    let Some(cost) = record.total_cost else {
        return Verdict::Stop {
            text: format!(
                "step {step} was not verified on the true model: {}",
                run.verified.verification.message
            ),
            accept: false,
        };
    };
    if !record.at_trust_bound.is_empty() {
        return Verdict::Recentre;
    }
    match global_cost {
        Some(g) if cost < g => Verdict::Stop {
            text: format!("step {step}: a local optimum inside its trust box, verified, at {cost:.6} instead of {g:.6}"),
            accept: true,
        },
        _ => Verdict::Stop {
            text: format!("step {step}: a local optimum inside its trust box at {cost:.6}, not cheaper than the first solve's design; that design stands"),
            accept: false,
        },
    }
}

/// The allocation restricted to the trust box about `design`: every continuous half-width in
/// `[max(t_min, t*/ρ), min(t_max, ρ t*)]`, every catalogue at its chosen grade; the surrogate box
/// is the parameter range those half-widths span in each tolerance's zone.
fn trust_study(
    alloc: &AllocationStudy,
    design: &TrustCentre,
    rho: f64,
) -> Result<AllocationStudy, AllocationError> {
    let mut local = alloc.clone();
    let mut parameters: Vec<Parameter> = alloc.problem.parameters().to_vec();
    for (((t, p), half_width), grade) in local
        .tolerances
        .iter_mut()
        .zip(parameters.iter_mut())
        .zip(&design.half_widths)
        .zip(&design.grades)
    {
        match (&mut t.kind, &mut p.kind) {
            (
                ToleranceKind::Continuous { t_min, t_max, .. },
                ParameterKind::Continuous {
                    t_min: pmin,
                    t_max: pmax,
                    ..
                },
            ) => {
                let lo = t_min.max(half_width / rho);
                let hi = t_max.min(half_width * rho);
                (*t_min, *t_max, *pmin, *pmax) = (lo, hi, lo, hi);
                t.box_lo = t.nominal + t.zone.lower * hi;
                t.box_hi = t.nominal + t.zone.upper * hi;
            }
            (ToleranceKind::Catalogue(cat), ParameterKind::Catalogue(pcat)) => {
                cat.grades.retain(|g| Some(&g.name) == grade.as_ref());
                pcat.grades.retain(|g| Some(&g.name) == grade.as_ref());
                if let Some(g) = cat.grades.first() {
                    let (c, h) = g.centre_half_width(t.nominal);
                    (t.box_lo, t.box_hi) = (c - h, c + h);
                }
            }
            _ => {}
        }
    }
    local.problem = Problem::new(parameters, alloc.problem.constraints().to_vec())
        .map_err(AllocationError::TrustProblem)?;
    Ok(local)
}

/// Per tolerance, one end of the trust range (`pick` of (t_min, t_max)); a catalogue's grade
/// half-width.
fn range_of(local: &AllocationStudy, pick: impl Fn((f64, f64)) -> f64) -> Vec<f64> {
    local
        .tolerances
        .iter()
        .map(|t| match &t.kind {
            ToleranceKind::Catalogue(c) => c
                .grades
                .first()
                .map_or(f64::NAN, |g| g.centre_half_width(t.nominal).1),
            k => k.half_width_span().map_or(f64::NAN, &pick),
        })
        .collect()
}

/// The tolerances whose half-width in `a` lies on a bound of the trust box that is not a bound of
/// the study's own range.
pub(crate) fn on_trust_bounds(
    alloc: &AllocationStudy,
    local: &AllocationStudy,
    a: &Allocation,
) -> Vec<String> {
    alloc
        .tolerances
        .iter()
        .zip(&local.tolerances)
        .zip(&a.tolerances)
        .filter_map(|((own, trust), r)| {
            let (Some((lo, hi)), Some((tlo, thi))) =
                (own.kind.half_width_span(), trust.kind.half_width_span())
            else {
                return None;
            };
            let near = |x: f64, b: f64| {
                (x - b).abs() <= SETTINGS.on_trust_bound * b.abs().max(f64::MIN_POSITIVE)
            };
            let on = (near(r.half_width, tlo) && !near(tlo, lo))
                || (near(r.half_width, thi) && !near(thi, hi));
            on.then(|| own.key.clone())
        })
        .collect()
}

/// The study's own half-width ranges in a local step's result (the trust box's are in the record).
pub(crate) fn restore_ranges(alloc: &AllocationStudy, a: &mut Allocation) {
    for (own, r) in alloc.tolerances.iter().zip(a.tolerances.iter_mut()) {
        if let Some((lo, hi)) = own.kind.half_width_span() {
            (r.t_min, r.t_max) = (Some(lo), Some(hi));
        }
    }
}
