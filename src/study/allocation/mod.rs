//! The tolerance allocation stage: surrogates as the inner evaluator, the allocator, verification on
//! the true model, cross-checks on the surrogate, and the statistics of the reported design.
//!
//! 1. Per speed and grade cell, one Chebyshev surrogate of every constrained output over the cell's
//!    box (every continuous tolerance at t_max, every catalogue parameter one grade's interval:
//!    [`grade_cells`]), from one batch of true-model evaluations (cached): [`surrogates`].
//! 2. The allocator ([`crate::allocate`]) asks only for sub-box bounds ([`bounds`]): for the box
//!    nominal ± t, the surrogate's scan maximum (upper constraints) or minimum (lower) and its
//!    gradient with respect to t, from the arg-extreme point
//!    ([`crate::interval::Surrogate::centred_bounds_into`]). An output the surrogate cannot fit
//!    (estimated error above `unfittable_relative_error` of its range in a cell, [`settings`]) gets
//!    a conservative bound there: the scan bound moved `fallback_factor` times the
//!    estimated error towards the unsafe side ([`ConservativeBound`], flagged in the report).
//! 3. Verification, always ([`verify`]): at each round's optimum the true model is evaluated at the
//!    2^m box vertices and `verification_points` Sobol points of the optimal box, at every speed; a
//!    violated constraint has its limit tightened by the observed surrogate error, an active one
//!    with unused true margin is loosened by it, and the problem is re-solved
//!    ([`crate::allocate::allocate_verified`]). The re-solve on surrogates refitted around the
//!    verified design: [`local_refit`]; when the first solve gives no verified design, the search
//!    from true-feasible designs: [`search`].
//! 4. On the surrogate ([`comparisons`]): a Pareto front of cost vs one limit and of every other
//!    active limit; a grid search over tolerance combinations; the tightest uniform design;
//!    optionally a Nelder–Mead cross-check.
//! 5. About the reported design: sensitivity, Sobol shares, gradient checks and a surrogate refitted
//!    on the final samples ([`diagnostics`]); probability constraints ([`probability`]), yields
//!    ([`yields`]), the outputs over the parts ([`output_samples`]); every catalogue grade and the
//!    easiest design judged on the true model ([`alternatives`]); the cost of each binding limit
//!    made 1 % stricter, by re-solving ([`prices`]); the design rounded to the drawing's
//!    precision and re-verified, and the current drawing priced and judged ([`drawing`]);
//!    every grade and process priced by its cheapest verified design ([`alternative_prices`]);
//!    for a statistical study, the worst-case design beside it, verified on the true model
//!    ([`worst_case_companion`]).
//!
//! Everything the stage produces is a value of [`outcome`], a leaf that imports no other file of the
//! stage; [`run_allocation`] (this file) only sequences the steps.

pub mod alternative_prices;
pub mod alternatives;
pub mod bounds;
pub mod comparisons;
pub mod diagnostics;
pub mod drawing;
pub mod grade_cells;
pub mod grid_sample;
pub mod local_refit;
pub mod outcome;
pub mod output_samples;
pub mod prices;
pub mod probability;
pub mod search;
pub mod settings;
pub mod spending;
pub mod surrogates;
pub mod verify;
pub mod worst_case_companion;
pub mod yields;

pub use bounds::{design_boxes, SurrogateBounds};
pub use outcome::{
    AllocationOutcome, ConservativeBound, ConstraintYield, GradeAlternative, GridSearch, Judgement,
    LocalRefit, LocalStep, OutputSample, ProbabilityEstimate, RefitCheck, StricterLimit,
    StricterVerdict, ToleranceSensitivity, TrueProbability, UniformDesign, VarianceShare,
    VerificationSample,
};
pub use settings::{AllocationSettings, SETTINGS};
pub use surrogates::{fit_surrogates, planned, AllocationSurrogates, SpeedSurrogate};
pub use verify::verification_points;

use crate::allocate::AllocSettings;
use crate::study::error::AllocationError;
use crate::study::evaluation::evaluate::BatchStats;
use crate::study::evaluation::evaluator::Evaluator;
use crate::study::fitting::TrueModel;
use crate::study::spec::allocation::AllocationStudy;
use crate::study::spec::schema::OnFailure;
use crate::study::spec::validate::Study;
use comparisons::{active_fronts, cross_check, grid_search, pareto, uniform_tightest};
use diagnostics::{gradient_checks, refit_check, tolerance_sensitivity, variance_shares};
use outcome::StageSpend;
use output_samples::{output_samples, surrogate_probabilities};
use verify::verified_allocation;

/// Runs the allocation of `study`.
pub fn run_allocation(
    study: &Study,
    alloc: &AllocationStudy,
    evaluator: &Evaluator,
) -> Result<AllocationOutcome, AllocationError> {
    let mut evaluations = Vec::new();
    let mut ledger = Vec::new();
    let surrogates = fit_surrogates(study, alloc, evaluator, &mut evaluations)?;
    spending::record(
        &mut ledger,
        &evaluations,
        0,
        "surrogates over the whole box",
        format!(
            "bounds of every limit over the whole box ({} points per speed)",
            surrogates.speeds.first().map_or(0, |s| s.design_size)
        ),
    );
    let bounds = SurrogateBounds::new(alloc, &surrogates)?;
    let settings = AllocSettings::default();
    let found = solve_and_refine(
        study,
        alloc,
        (&surrogates, &settings),
        evaluator,
        (&mut evaluations, &mut ledger),
    )?;
    let judged = judge_after(
        alloc,
        (&surrogates, &bounds, &settings),
        &found.run,
        evaluator,
        (&mut evaluations, &mut ledger),
    )?;
    assemble(
        study,
        alloc,
        (&surrogates, &bounds, &settings),
        (found, judged),
        (evaluations, ledger),
    )
}

/// The verified run to report, with the search and local-refit records.
struct Found {
    search: outcome::Search,
    local_refit: LocalRefit,
    run: verify::VerifiedRun,
}

/// The first solve verified on the true model, then the local refit or the search
/// ([`search::search_or_refine`]); each stage's evaluations recorded in the ledger.
fn solve_and_refine(
    study: &Study,
    alloc: &AllocationStudy,
    (surrogates, settings): (&AllocationSurrogates, &AllocSettings),
    evaluator: &Evaluator,
    (evaluations, ledger): (&mut Vec<(String, BatchStats)>, &mut Vec<StageSpend>),
) -> Result<Found, AllocationError> {
    let bounds = SurrogateBounds::new(alloc, surrogates)?;
    // screened only when the local refit may replace its design (checked in full otherwise)
    let confirm = !local_refit::may_refine(alloc);
    let mark = evaluations.len();
    let first = verified_allocation(alloc, surrogates, &bounds, settings, evaluator, confirm)?;
    evaluations.extend(first.stats.iter().cloned());
    let bought = spending::first_solve_bought(&first);
    spending::record(
        ledger,
        evaluations,
        mark,
        "first solve: verification rounds",
        bought,
    );
    let mark = evaluations.len();
    let (search, local_refit, run) = search::search_or_refine(
        &local_refit::StepContext {
            study,
            alloc,
            settings,
            evaluator,
            pad_unfittable: true,
        },
        surrogates,
        first,
        evaluations,
    )?;
    let bought = spending::refit_bought(&local_refit, &search, run.verified.allocation.total_cost);
    spending::record(
        ledger,
        evaluations,
        mark,
        "local refit or search (surrogates and verification)",
        bought,
    );
    Ok(Found {
        search,
        local_refit,
        run,
    })
}

/// What the stages after the allocation judge on the true model.
struct Judged {
    easiest_design: Option<Judgement>,
    alternatives: Vec<GradeAlternative>,
    stricter_limits: Vec<StricterLimit>,
    drawing: outcome::DrawingOutcome,
    alternative_prices: Vec<outcome::PricedChoice>,
    worst_case_companion: Option<outcome::WorstCaseCompanion>,
}

/// The catalogue grades and the easiest design, the stricter-limit prices, the drawing and the
/// alternatives' prices, each stage recorded in the ledger.
fn judge_after(
    alloc: &AllocationStudy,
    (surrogates, bounds, settings): (&AllocationSurrogates, &SurrogateBounds, &AllocSettings),
    run: &verify::VerifiedRun,
    evaluator: &Evaluator,
    (evaluations, ledger): (&mut Vec<(String, BatchStats)>, &mut Vec<StageSpend>),
) -> Result<Judged, AllocationError> {
    let verified = &run.verified;
    let mut true_model = TrueModel::new(evaluator, OnFailure::Fail);
    let mark = evaluations.len();
    let (easiest_design, alternatives) =
        alternatives::judged_designs(alloc, surrogates, verified, &mut true_model)?;
    evaluations.append(&mut true_model.batches);
    let bought = spending::alternatives_bought(alternatives.len(), easiest_design.is_some());
    let stage = "catalogue grades and easiest design";
    spending::record(ledger, evaluations, mark, stage, bought);
    let mark = evaluations.len();
    let stricter_limits = prices::stricter_limits(
        &prices::PriceContext {
            alloc,
            bounds,
            surrogates,
            verified,
            settings,
        },
        &mut true_model,
    )?;
    evaluations.append(&mut true_model.batches);
    let bought = spending::prices_bought(&stricter_limits);
    spending::record(
        ledger,
        evaluations,
        mark,
        "cost of a stricter limit",
        bought,
    );
    let cx = drawing::DrawingContext {
        alloc,
        surrogates,
        bounds,
        evaluator,
        known: Some(&run.known),
    };
    let (drawing, alternative_prices) = draw_and_price(
        &cx,
        settings,
        verified,
        &alternatives,
        (evaluations, ledger),
    )?;
    let worst_case_companion = companion(&cx, settings, verified, (evaluations, ledger))?;
    Ok(Judged {
        easiest_design,
        alternatives,
        stricter_limits,
        drawing,
        alternative_prices,
        worst_case_companion,
    })
}

/// The drawn and current designs ([`drawing`]) and the alternatives' prices
/// ([`alternative_prices`]: their own samples, `known` not reused), each recorded in the ledger.
fn draw_and_price(
    cx: &drawing::DrawingContext,
    settings: &AllocSettings,
    verified: &crate::allocate::VerifiedAllocation,
    alternatives: &[GradeAlternative],
    (evaluations, ledger): (&mut Vec<(String, BatchStats)>, &mut Vec<StageSpend>),
) -> Result<(outcome::DrawingOutcome, Vec<outcome::PricedChoice>), AllocationError> {
    let mark = evaluations.len();
    let drawing = drawing::drawing_outcome(cx, verified, evaluations)?;
    let bought = spending::drawing_bought(&drawing);
    let stage = "drawing: the drawn and the current design";
    spending::record(ledger, evaluations, mark, stage, bought);
    let mark = evaluations.len();
    let alternative_prices = alternative_prices::priced_alternatives(
        &drawing::DrawingContext { known: None, ..*cx },
        settings,
        verified,
        alternatives,
        evaluations,
    )?;
    let bought = format!(
        "{} grade or process choice(s) priced",
        alternative_prices.len()
    );
    spending::record(
        ledger,
        evaluations,
        mark,
        "prices of the alternatives",
        bought,
    );
    Ok((drawing, alternative_prices))
}

/// The worst-case design beside a statistical one ([`worst_case_companion`]), recorded in the
/// ledger when the study has one.
fn companion(
    cx: &drawing::DrawingContext,
    settings: &AllocSettings,
    verified: &crate::allocate::VerifiedAllocation,
    (evaluations, ledger): (&mut Vec<(String, BatchStats)>, &mut Vec<StageSpend>),
) -> Result<Option<outcome::WorstCaseCompanion>, AllocationError> {
    let mark = evaluations.len();
    let found = worst_case_companion::worst_case_companion(
        cx,
        settings,
        verified.feasible.then_some(verified.allocation.design_cost),
        evaluations,
    )?;
    if let Some(c) = &found {
        let bought = format!(
            "the worst-case design beside the statistical one: cost {} ({})",
            crate::report::format_short(c.verified.allocation.design_cost, 6),
            if c.verified.feasible {
                "verified on the true model"
            } else {
                "not verified"
            }
        );
        spending::record(
            ledger,
            evaluations,
            mark,
            worst_case_companion::STAGE,
            bought,
        );
    }
    Ok(found)
}

/// The outcome from the verified run, the judged stages and the surrogate-side cross-checks.
fn assemble(
    study: &Study,
    alloc: &AllocationStudy,
    (surrogates, bounds, settings): (&AllocationSurrogates, &SurrogateBounds, &AllocSettings),
    (found, judged): (Found, Judged),
    (evaluations, spending): (Vec<(String, BatchStats)>, Vec<StageSpend>),
) -> Result<AllocationOutcome, AllocationError> {
    let (verified, samples) = (found.run.verified, found.run.samples);
    let output_samples = output_samples(alloc, bounds, &verified, &samples, surrogates)?;
    Ok(AllocationOutcome {
        pareto: pareto(alloc, bounds, &verified, settings)?,
        comparison: cross_check(alloc, bounds, settings),
        grid: (alloc.grid_points > 0).then(|| grid_search(alloc, bounds)),
        tightest_uniform: uniform_tightest(alloc, bounds),
        // Second opinion: refit on the last round's samples over the final box.
        refit: refit_check(study, alloc, surrogates, bounds, &samples, &verified)
            .unwrap_or_default(),
        evaluations,
        spending,
        fit_warnings: surrogates.fit_warnings(),
        conservative_bounds: surrogates.conservative_bounds(),
        local_refit: found.local_refit,
        stricter_limits: judged.stricter_limits,
        search: found.search,
        surrogate_points_per_speed: surrogates.speeds.first().map_or(0, |s| s.design_size),
        speed_outputs: surrogates.speed_outputs(),
        sensitivity: tolerance_sensitivity(alloc, bounds, &verified),
        variance_shares: variance_shares(alloc, bounds, &verified),
        active_fronts: active_fronts(alloc, bounds, &verified, settings),
        easiest_design: judged.easiest_design,
        gradient_checks: gradient_checks(alloc, bounds, &verified),
        yields: yields::design_yields(alloc, surrogates, &verified, &samples),
        alternatives: judged.alternatives,
        surrogate_probabilities: surrogate_probabilities(alloc, &output_samples),
        output_samples,
        monte_carlo: found.run.monte_carlo,
        samples,
        verified,
        drawing: judged.drawing,
        alternative_prices: judged.alternative_prices,
        worst_case_companion: judged.worst_case_companion,
    })
}
