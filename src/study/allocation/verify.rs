//! Verification on the true model: every round's optimum of the allocator checked at every
//! constrained speed, in two depths ([`crate::allocate::allocate_staged`]):
//!
//! - **screening** ([`Depth::Screen`]): the 2^m box vertices (when they are few:
//!   [`screening_vertices_share`](super::settings::AllocationSettings::screening_vertices_share))
//!   and, per worst-case constraint, the point where the surrogate's extreme over the box lies
//!   ([`SurrogateBounds::arg_extreme`]), and — at a solve's first round — the Monte Carlo parts
//!   of each probability constraint; a later screening reuses the quantile shift last measured
//!   (`Round::probability_check`). Its worst values drive the allocator's tightening and loosening;
//! - **the full sample set** ([`Depth::Full`]): the screening points, the Monte Carlo parts and `verification_points`
//!   Sobol points of the box ([`verification_points`]), the Sobol points in
//!   [`verification_batches`](super::settings::AllocationSettings::verification_batches) batches; a
//!   batch that shows a violation ends the round (the rest cannot make it hold).
//!
//! A design is reported only after its full set holds. A point evaluated earlier in the run (the
//! same vertex of a repeated design, a screening point) is not evaluated again
//! (`Evaluated`). The worst true value (or the true quantile's correction of the surrogate's) per
//! constraint goes back to the allocator, which tightens or loosens the limits and re-solves.

use super::bounds::SurrogateBounds;
use super::outcome::{TrueProbability, VerificationSample};
use super::probability::{true_model_parts, true_probability};
use super::settings::SETTINGS;
use super::surrogates::{AllocationSurrogates, SpeedSurrogate};
use crate::allocate::{
    allocate_staged, AllocSettings, BoundSide, Depth, Probe, TrueWorst, VerifiedAllocation,
    VerifySettings,
};
use crate::interval::{Design, IntervalError, ParamBox};
use crate::study::error::{AllocationError, AnalysisError};
use crate::study::evaluation::evaluate::BatchStats;
use crate::study::evaluation::evaluator::Evaluator;
use crate::study::fitting::TrueModel;
use crate::study::spec::allocation::{boxes, AllocationStudy};
use crate::study::spec::part_distribution::physical_parts;
use crate::study::spec::schema::OnFailure;
use std::collections::HashMap;

/// The verified allocation and what its verification rounds found on the true model.
pub(crate) struct VerifiedRun {
    pub verified: VerifiedAllocation,
    pub samples: Vec<VerificationSample>,
    pub monte_carlo: Vec<TrueProbability>,
    pub stats: Vec<(String, BatchStats)>,
    /// What the rounds evaluated, for a later check of a box inside the verified one.
    pub known: Known,
}

/// The true-model values a run's verification rounds computed, and the parameter box (centre,
/// half-widths) of the last design whose full set held: a box inside it reuses its Sobol points
/// ([`nested_sobol`]).
#[derive(Default)]
pub(crate) struct Known {
    evaluated: Evaluated,
    full_box: Option<(Vec<f64>, Vec<f64>)>,
}

/// What a verification needs from the stage.
struct Verifier<'a> {
    alloc: &'a AllocationStudy,
    surrogates: &'a AllocationSurrogates,
    bounds: &'a SurrogateBounds<'a>,
    evaluator: &'a Evaluator<'a>,
    /// The box whose Sobol points a box inside it reuses (`None`: its own points only).
    outer: Option<&'a (Vec<f64>, Vec<f64>)>,
}

/// The allocator on the surrogate bounds, every round's optimum verified on the true model
/// ([`verify_round`], [`allocate_staged`]); without `confirm`, screened only (the caller checks
/// in full the design it reports: [`super::search::search_or_refine`]).
pub(crate) fn verified_allocation(
    alloc: &AllocationStudy,
    surrogates: &AllocationSurrogates,
    bounds: &SurrogateBounds,
    settings: &AllocSettings,
    evaluator: &Evaluator,
    confirm: bool,
) -> Result<VerifiedRun, AllocationError> {
    let solve = Solve {
        alloc,
        surrogates,
        bounds,
        settings,
        evaluator,
    };
    solve.verified(confirm, Evaluated::new())
}

/// [`verified_allocation`] checked in full (`confirm`), reusing the true values an `earlier` solve
/// of the same study on the same surrogates computed: its rounds repeat the earlier solve's (the
/// same designs, the same screening points and Monte Carlo parts), so only the points the earlier
/// solve did not evaluate — the full set of a design it only screened — are bought. The values are
/// the same true-model values, so the result is the one a fresh solve gives.
pub(crate) fn verified_again(
    alloc: &AllocationStudy,
    surrogates: &AllocationSurrogates,
    bounds: &SurrogateBounds,
    settings: &AllocSettings,
    evaluator: &Evaluator,
    earlier: &Known,
) -> Result<VerifiedRun, AllocationError> {
    let solve = Solve {
        alloc,
        surrogates,
        bounds,
        settings,
        evaluator,
    };
    solve.verified(true, earlier.evaluated.clone())
}

/// One verified solve's inputs ([`verified_allocation`], [`verified_again`]).
struct Solve<'a> {
    alloc: &'a AllocationStudy,
    surrogates: &'a AllocationSurrogates,
    bounds: &'a SurrogateBounds<'a>,
    settings: &'a AllocSettings,
    evaluator: &'a Evaluator<'a>,
}

impl Solve<'_> {
    /// The staged allocation verified round by round, the points in `evaluated` not bought again.
    fn verified(
        &self,
        confirm: bool,
        evaluated: Evaluated,
    ) -> Result<VerifiedRun, AllocationError> {
        let Solve {
            alloc,
            surrogates,
            bounds,
            settings,
            evaluator,
        } = *self;
        let ctx = Verifier {
            alloc,
            surrogates,
            bounds,
            evaluator,
            outer: None,
        };
        let mut found = Found {
            evaluated,
            ..Found::default()
        };
        let verifier = |probe: &Probe| -> Result<TrueWorst, AnalysisError> {
            let check = verify_round(&ctx, probe, &mut found.evaluated, &mut found.shifts)?;
            Ok(found.record(probe, check))
        };
        let verified = allocate_staged(
            &alloc.problem,
            bounds,
            verifier,
            settings,
            &VerifySettings {
                max_rounds: alloc.verification_rounds as usize,
                confirm,
                ..VerifySettings::default()
            },
        )
        .map_err(|source| AllocationError::Allocator {
            during: "allocation",
            source,
        })?;
        Ok(VerifiedRun {
            verified,
            samples: found.samples,
            monte_carlo: found.probabilities,
            stats: found.stats,
            known: Known {
                evaluated: found.evaluated,
                full_box: found.full_box,
            },
        })
    }
}

/// Every point the verification has evaluated in this run, per speed: its true outputs.
type Evaluated = HashMap<(usize, Vec<u64>), Vec<f64>>;

/// What the rounds found so far: a full check of a round replaces its screening's samples (the
/// full set contains them).
#[derive(Default)]
struct Found {
    samples: Vec<VerificationSample>,
    probabilities: Vec<TrueProbability>,
    stats: Vec<(String, BatchStats)>,
    evaluated: Evaluated,
    shifts: Shifts,
    full_box: Option<(Vec<f64>, Vec<f64>)>,
}

impl Found {
    fn record(&mut self, probe: &Probe, check: RoundCheck) -> TrueWorst {
        if probe.depth == Depth::Full {
            self.samples.retain(|s| s.round != probe.round);
            self.probabilities.retain(|p| p.round != probe.round);
        }
        self.samples.extend(check.samples);
        self.probabilities.extend(check.probabilities);
        self.stats.extend(check.stats);
        if probe.depth == Depth::Full && check.complete && check.held {
            self.full_box = check.param_box;
        }
        TrueWorst {
            values: check.worst,
            complete: check.complete,
        }
    }
}

/// What one verification round found on the true model.
struct RoundCheck {
    /// Per constraint, the true model's value to compare with the limit: the worst value over the
    /// points evaluated (worst case) or the estimated quantile (probability constraint).
    worst: Vec<f64>,
    /// Whether the points were the design's full sample set.
    complete: bool,
    /// Whether no limit was broken at the points evaluated.
    held: bool,
    /// The design's parameter box (centre, half-widths).
    param_box: Option<(Vec<f64>, Vec<f64>)>,
    samples: Vec<VerificationSample>,
    probabilities: Vec<TrueProbability>,
    stats: Vec<(String, BatchStats)>,
}

/// One verification round of `probe` (module docs): per speed, the true model at the box's
/// screening points and (unless a screening reuses the `shifts` measured earlier) its Monte Carlo
/// parts, and (full depth, until a violation shows) its Sobol points.
fn verify_round(
    ctx: &Verifier,
    probe: &Probe,
    evaluated: &mut Evaluated,
    shifts: &mut Shifts,
) -> Result<RoundCheck, AnalysisError> {
    let alloc = ctx.alloc;
    let (box_centre, box_half_width) = boxes(alloc, probe.centre, probe.half_width);
    let sobol = round_sobol(ctx, &box_centre, &box_half_width)?;
    let mut true_model = TrueModel::new(ctx.evaluator, OnFailure::Fail);
    let mut round = Round::new(
        alloc,
        probe,
        ctx.bounds.cell_of(&box_centre, &box_half_width),
    );
    // the surrogate's quantiles at the design (the allocator's own values)
    let quantiles = ctx.bounds.values(probe.centre, probe.half_width)?;
    let mut probabilities = Vec::new();
    let mut complete = probe.depth == Depth::Full || sobol.is_empty();
    let bx = (box_centre.as_slice(), box_half_width.as_slice());
    for si in 0..ctx.surrogates.speeds.len() {
        let mut at = AtSpeed {
            si,
            evaluated: &mut *evaluated,
            true_model: &mut true_model,
        };
        round.screen(ctx, &mut at, bx)?;
        probabilities.extend(round.probability_check(ctx, &mut at, bx, &quantiles, shifts)?);
    }
    if probe.depth == Depth::Full {
        complete = round.full_sets(ctx, &sobol, evaluated, &mut true_model)?;
    }
    Ok(RoundCheck {
        held: !round.violated(alloc),
        param_box: Some((box_centre, box_half_width)),
        worst: round.worst,
        complete,
        samples: round.samples,
        probabilities,
        stats: true_model.batches,
    })
}

/// Per probability constraint (index into the study's constraints), the true model's quantile
/// minus the surrogate's over the Monte Carlo parts of the solve's last design that measured it
/// ([`Round::probability_check`]).
type Shifts = HashMap<usize, f64>;

/// One speed of a round: its index, the run's evaluated points and the round's true model.
struct AtSpeed<'e, 'm, 't> {
    si: usize,
    evaluated: &'e mut Evaluated,
    true_model: &'t mut TrueModel<'m>,
}

/// The Sobol points of a round's box `c ± t`: its own, or those nested in the verifier's `outer`
/// box ([`nested_sobol`]).
fn round_sobol(ctx: &Verifier, c: &[f64], t: &[f64]) -> Result<Vec<Vec<f64>>, IntervalError> {
    let n = ctx.alloc.verification_points as usize;
    match ctx.outer {
        Some(outer) => nested_sobol(c, t, outer, n),
        None => sobol_points(c, t, n),
    }
}

/// A round's screening points at one speed: the box's vertices (full depth, or when they are few:
/// [`screens_vertices`]) and the surrogate's extreme of each `worst_case` constraint.
fn screening_points(
    ctx: &Verifier,
    probe: &Probe,
    worst_case: &[usize],
    cell: usize,
    (c, t): (&[f64], &[f64]),
) -> Result<Vec<Vec<f64>>, AnalysisError> {
    let mut screen = if probe.depth == Depth::Full || screens_vertices(ctx.alloc) {
        vertices(c, t)
    } else {
        Vec::new()
    };
    for &j in worst_case {
        screen.push(ctx.bounds.arg_extreme(j, cell, c, t)?);
    }
    Ok(screen)
}

/// One round in progress: the worst values and the samples so far.
struct Round<'p> {
    worst: Vec<f64>,
    samples: Vec<VerificationSample>,
    probe: Probe<'p>,
    cell: usize,
}

impl<'p> Round<'p> {
    /// A round of `probe` in grade cell `cell` before any sample.
    fn new(alloc: &AllocationStudy, probe: &Probe<'p>, cell: usize) -> Self {
        Round {
            worst: alloc
                .constraints
                .iter()
                .map(|c| nothing_seen(c.bound))
                .collect(),
            samples: Vec::new(),
            probe: *probe,
            cell,
        }
    }

    /// The true model at `points` of speed `si`, folded into the worst values of its
    /// `worst_case` constraints.
    #[allow(clippy::too_many_arguments)]
    fn points(
        &mut self,
        ctx: &Verifier,
        si: usize,
        worst_case: &[usize],
        points: &[Vec<f64>],
        name: &str,
        evaluated: &mut Evaluated,
        true_model: &mut TrueModel,
    ) -> Result<(), AnalysisError> {
        let sp = &ctx.surrogates.speeds[si];
        let stage = format!("verification round {}: {name}", self.probe.round);
        let on_box = round_samples(sp, si, self, points, false, &stage, evaluated, true_model)?;
        for &j in worst_case {
            let (side, oi) = (ctx.alloc.constraints[j].bound, ctx.surrogates.site(j).1);
            self.worst[j] = worst_of(
                side,
                self.worst[j],
                on_box.iter().map(|s| s.true_values[oi]),
            );
        }
        self.samples.extend(on_box);
        Ok(())
    }

    /// The screening points of the box `c ± t` at one speed (vertices and surrogate extremes),
    /// folded into the worst values of its worst-case constraints.
    fn screen(
        &mut self,
        ctx: &Verifier,
        at: &mut AtSpeed,
        (c, t): (&[f64], &[f64]),
    ) -> Result<(), AnalysisError> {
        let worst_case: Vec<usize> = ctx
            .surrogates
            .constraints_at(at.si)
            .into_iter()
            .filter(|&j| ctx.alloc.constraints[j].probability.is_none())
            .collect();
        let screen = screening_points(ctx, &self.probe, &worst_case, self.cell, (c, t))?;
        let name = "vertices and surrogate extremes";
        self.points(
            ctx,
            at.si,
            &worst_case,
            &screen,
            name,
            at.evaluated,
            at.true_model,
        )
    }

    /// The probability constraints at one speed: a full check, or a screening before any shift
    /// of them was measured, evaluates the true model at the Monte Carlo parts of the box `c ± t`
    /// and measures each constraint's shift (its records returned); a later screening reuses the
    /// shifts measured (no evaluation: the shift is the surrogate's error at the quantile, which
    /// moves little between the rounds' nearby designs, and a full check measures it again at the
    /// design it reports).
    fn probability_check(
        &mut self,
        ctx: &Verifier,
        at: &mut AtSpeed,
        (c, t): (&[f64], &[f64]),
        quantiles: &[f64],
        shifts: &mut Shifts,
    ) -> Result<Vec<TrueProbability>, AnalysisError> {
        let here = ctx.surrogates.constraints_at(at.si);
        let probability: Vec<usize> = here
            .iter()
            .copied()
            .filter(|&j| ctx.alloc.constraints[j].probability.is_some())
            .collect();
        let measured = probability.iter().all(|j| shifts.contains_key(j));
        if self.probe.depth == Depth::Screen && measured {
            for &j in &probability {
                self.worst[j] = quantiles[j] + shifts[&j];
            }
            return Ok(Vec::new());
        }
        let speed_rpm = ctx.surrogates.speeds[at.si].ctx.speed_rpm;
        let parts = true_model_parts(ctx.alloc, &here, speed_rpm)
            .map(|u| physical_parts(c, t, &u))
            .unwrap_or_default();
        let on_parts = self.parts(ctx, at.si, &parts, at.evaluated, at.true_model)?;
        let records = self.quantiles(ctx, &probability, &on_parts, quantiles, shifts);
        self.samples.extend(on_parts);
        Ok(records)
    }

    /// Each `probability` constraint's true-model record over the Monte Carlo samples `on_parts`,
    /// its worst value the surrogate's quantile (`quantiles`) corrected by the true one; the
    /// correction is kept in `shifts`.
    fn quantiles(
        &mut self,
        ctx: &Verifier,
        probability: &[usize],
        on_parts: &[VerificationSample],
        quantiles: &[f64],
        shifts: &mut Shifts,
    ) -> Vec<TrueProbability> {
        let mut records = Vec::new();
        for &j in probability {
            let (c, oi) = (&ctx.alloc.constraints[j], ctx.surrogates.site(j).1);
            let truth: Vec<f64> = on_parts.iter().map(|s| s.true_values[oi]).collect();
            let sur: Vec<f64> = on_parts.iter().map(|s| s.surrogate_values[oi]).collect();
            let record = true_probability(c, self.probe.round, &truth, &sur);
            let shift = record.true_quantile - record.surrogate_quantile;
            self.worst[j] = quantiles[j] + shift;
            shifts.insert(j, shift);
            records.push(record);
        }
        records
    }

    /// The true model at the Monte Carlo `parts` of speed `si`.
    fn parts(
        &self,
        ctx: &Verifier,
        si: usize,
        parts: &[Vec<f64>],
        evaluated: &mut Evaluated,
        true_model: &mut TrueModel,
    ) -> Result<Vec<VerificationSample>, AnalysisError> {
        let sp = &ctx.surrogates.speeds[si];
        let stage = format!("verification round {}, Monte Carlo parts", self.probe.round);
        round_samples(sp, si, self, parts, true, &stage, evaluated, true_model)
    }

    /// The Sobol points of the full set at every speed, batch by batch until a violation shows:
    /// whether every batch was evaluated.
    fn full_sets(
        &mut self,
        ctx: &Verifier,
        sobol: &[Vec<f64>],
        evaluated: &mut Evaluated,
        true_model: &mut TrueModel,
    ) -> Result<bool, AnalysisError> {
        let size = sobol
            .len()
            .div_ceil(SETTINGS.verification_batches.max(1))
            .max(1);
        for (b, batch) in sobol.chunks(size).enumerate() {
            if self.violated(ctx.alloc) {
                return Ok(false);
            }
            let name = format!("Sobol points {}-{}", b * size + 1, b * size + batch.len());
            for si in 0..ctx.surrogates.speeds.len() {
                let worst_case: Vec<usize> = ctx
                    .surrogates
                    .constraints_at(si)
                    .into_iter()
                    .filter(|&j| ctx.alloc.constraints[j].probability.is_none())
                    .collect();
                self.points(ctx, si, &worst_case, batch, &name, evaluated, true_model)?;
            }
        }
        Ok(!self.violated(ctx.alloc))
    }

    /// Whether some constraint's true value so far breaks its (original) limit.
    fn violated(&self, alloc: &AllocationStudy) -> bool {
        alloc
            .constraints
            .iter()
            .zip(&self.worst)
            .any(|(c, &w)| match c.bound {
                BoundSide::Upper => w > c.limit,
                BoundSide::Lower => w < c.limit,
            })
    }
}

/// The worst of `so_far` and `values` for a constraint on `side`: the largest for an upper limit,
/// the smallest for a lower one (start from [`nothing_seen`]).
fn worst_of(side: BoundSide, so_far: f64, values: impl Iterator<Item = f64>) -> f64 {
    values.fold(so_far, |w, y| match side {
        BoundSide::Upper => w.max(y),
        BoundSide::Lower => w.min(y),
    })
}

/// The worst value of a constraint on `side` before any sample: −∞ (upper), +∞ (lower).
fn nothing_seen(side: BoundSide) -> f64 {
    match side {
        BoundSide::Upper => f64::NEG_INFINITY,
        BoundSide::Lower => f64::INFINITY,
    }
}

/// The true model and the surrogate (of the round's grade cell) of speed `si` at `points` (no
/// batch when there are none; a point `evaluated` before is not evaluated again): the box's
/// screening or Sobol points, or the Monte Carlo parts (`is_part`).
#[allow(clippy::too_many_arguments)]
fn round_samples(
    sp: &SpeedSurrogate,
    si: usize,
    round: &Round,
    points: &[Vec<f64>],
    is_part: bool,
    stage: &str,
    evaluated: &mut Evaluated,
    true_model: &mut TrueModel,
) -> Result<Vec<VerificationSample>, AnalysisError> {
    let key = |p: &[f64]| (si, p.iter().map(|x| x.to_bits()).collect::<Vec<u64>>());
    let mut fresh: Vec<Vec<f64>> = Vec::new();
    for p in points {
        if !evaluated.contains_key(&key(p)) && !fresh.contains(p) {
            fresh.push(p.clone());
        }
    }
    if !fresh.is_empty() {
        let values = true_model.named_outputs(&sp.ctx, stage, &fresh, &sp.outputs)?;
        for (p, v) in fresh.iter().zip(values) {
            evaluated.insert(key(p), v);
        }
    }
    let mut seen = std::collections::HashSet::new();
    points
        .iter()
        .filter(|p| is_part || seen.insert(key(p)))
        .map(|p| {
            Ok(VerificationSample {
                round: round.probe.round,
                speed_rpm: sp.ctx.speed_rpm,
                point: p.clone(),
                true_values: evaluated[&key(p)].clone(),
                surrogate_values: sp.surrogate(round.cell).values(p)?,
                monte_carlo_part: is_part,
            })
        })
        .collect()
}

/// Whether a round's screening includes the box's vertices
/// ([`screening_vertices_share`](super::settings::AllocationSettings::screening_vertices_share)).
fn screens_vertices(alloc: &AllocationStudy) -> bool {
    let vertices = 2f64.powi(alloc.tolerances.len().min(1000) as i32);
    vertices <= SETTINGS.screening_vertices_share * alloc.verification_points as f64
}

/// The 2^m vertices of the box centre ± t.
fn vertices(centre: &[f64], t: &[f64]) -> Vec<Vec<f64>> {
    let m = centre.len();
    (0..(1usize << m))
        .map(|idx| {
            (0..m)
                .map(|l| centre[l] + if idx >> l & 1 == 1 { t[l] } else { -t[l] })
                .collect()
        })
        .collect()
}

/// `n` Sobol points of the box centre ± t.
fn sobol_points(centre: &[f64], t: &[f64], n: usize) -> Result<Vec<Vec<f64>>, IntervalError> {
    let m = centre.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    let unit = ParamBox::new((0..m).map(|l| (format!("u{l}"), -1.0, 1.0)))?;
    let d = Design::sobol(&unit, n)?;
    Ok(d.physical_points()
        .into_iter()
        .map(|u| (0..m).map(|l| centre[l] + t[l] * u[l]).collect())
        .collect())
}

/// `n` Sobol points of the box `centre ± t` that reuse those of an `outer` box containing it (the
/// same unit points `u_k` mapped to both): the k-th point is the outer box's k-th, `c_o + t_o u_k`,
/// when that lies inside this box, else this box's own, `c + t u_k`. The reused points are the
/// outer set restricted to this box, evenly spread over it as a low-discrepancy set's points in a
/// sub-box are (their count in any sub-box is its volume share of `n` to within the set's
/// discrepancy); the others, scaled in from the outer box's shell, lie near this box's faces, where
/// a response monotone in a parameter has its extremes. Its own points when `outer` does not
/// contain the box (docs/allocation-method.md, "the drawn design's samples").
fn nested_sobol(
    centre: &[f64],
    t: &[f64],
    (outer_centre, outer_t): &(Vec<f64>, Vec<f64>),
    n: usize,
) -> Result<Vec<Vec<f64>>, IntervalError> {
    let own = sobol_points(centre, t, n)?;
    let inside = |p: &[f64], c: &[f64], h: &[f64]| {
        p.iter()
            .zip(c)
            .zip(h)
            .all(|((x, c), h)| (x - c).abs() <= *h)
    };
    let contained = (0..centre.len()).all(|l| {
        centre[l] - t[l] >= outer_centre[l] - outer_t[l]
            && centre[l] + t[l] <= outer_centre[l] + outer_t[l]
    });
    if !contained || outer_centre.len() != centre.len() {
        return Ok(own);
    }
    let outer = sobol_points(outer_centre, outer_t, n)?;
    Ok(own
        .into_iter()
        .zip(outer)
        .map(|(p, q)| if inside(&q, centre, t) { q } else { p })
        .collect())
}

/// Verification points of the box centre ± t: the 2^m vertices then `n` Sobol points (the full
/// set without the surrogate's extremes, which depend on the surrogate).
pub fn verification_points(
    centre: &[f64],
    t: &[f64],
    n: usize,
) -> Result<Vec<Vec<f64>>, IntervalError> {
    let mut pts = vertices(centre, t);
    pts.extend(sobol_points(centre, t, n)?);
    Ok(pts)
}

/// One design `centre ± t` (the allocator's variables) checked on the true model by one
/// verification round, as the allocator's rounds check theirs: per constraint the true worst value
/// over the box's vertices and Sobol points (worst case) or the corrected quantile over the Monte
/// Carlo parts (probability constraint), and the samples. Used for designs the allocator did not
/// propose (the rounded drawing, the current drawing: [`super::drawing`]); `stage` names its
/// batches.
#[allow(clippy::too_many_arguments)]
pub(crate) fn verify_design(
    alloc: &AllocationStudy,
    surrogates: &AllocationSurrogates,
    bounds: &SurrogateBounds,
    stage: &str,
    centre: &[f64],
    t: &[f64],
    evaluator: &Evaluator,
    known: Option<&Known>,
) -> Result<CheckedDesign, AnalysisError> {
    let ctx = Verifier {
        alloc,
        surrogates,
        bounds,
        evaluator,
        outer: known.and_then(|k| k.full_box.as_ref()),
    };
    // round 0: outside the allocator's rounds (which count from 1); the full sample set
    let probe = Probe {
        round: 0,
        centre,
        half_width: t,
        depth: Depth::Full,
    };
    let mut evaluated = known.map_or_else(Evaluated::new, |k| k.evaluated.clone());
    let check = verify_round(&ctx, &probe, &mut evaluated, &mut Shifts::new())?;
    Ok(CheckedDesign {
        complete: check.complete,
        worst: check.worst,
        samples: check.samples.len(),
        stats: check
            .stats
            .into_iter()
            .map(|(label, s)| (label.replacen("verification round 0", stage, 1), s))
            .collect(),
    })
}

/// What [`verify_design`] found: per constraint the true value to compare with its limit, the
/// number of true-model samples, and the batches' statistics.
pub(crate) struct CheckedDesign {
    /// Whether its full sample set was evaluated (a batch that shows a violation ends the check:
    /// the worst values are then a bound, the true worst at least as bad).
    pub complete: bool,
    pub worst: Vec<f64>,
    pub samples: usize,
    pub stats: Vec<(String, BatchStats)>,
}

/// At most this many points of one verification round at one speed: the 2^m vertices, one
/// surrogate extreme per worst-case constraint there and `verification_points` Sobol points (the
/// Monte Carlo parts are counted apart). Each round's design is checked on its full set at most
/// once, so `rounds ×` this bounds the rounds' box points.
pub fn round_points_at_most(m: usize, constraints: usize, verification_points: u32) -> u128 {
    (1u128 << m.min(100))
        .saturating_add(constraints as u128)
        .saturating_add(verification_points as u128)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_inside_the_verified_one_reuses_its_points_there() {
        let outer = (vec![6.57, 50.0, 30.0], vec![0.1765, 6.597, 4.166]);
        let (c, t) = (vec![6.57, 50.0, 30.0], vec![0.17, 6.5, 4.0]);
        let own = sobol_points(&c, &t, 200).unwrap();
        let theirs = sobol_points(&outer.0, &outer.1, 200).unwrap();
        let nested = nested_sobol(&c, &t, &outer, 200).unwrap();
        assert_eq!(nested.len(), 200);
        let inside = |p: &[f64]| (0..3).all(|l| (p[l] - c[l]).abs() <= t[l]);
        let mut reused = 0;
        for ((p, mine), q) in nested.iter().zip(&own).zip(&theirs) {
            assert!(inside(p), "{p:?} outside the box");
            if inside(q) {
                assert_eq!(p, q);
                reused += 1;
            } else {
                assert_eq!(p, mine);
            }
        }
        // the volume share (0.96 · 0.985 · 0.96 ≈ 0.91) of the verified set lies inside
        assert!((170..200).contains(&reused), "{reused}");
        // a box not inside the verified one has its own points only
        let wider = vec![0.2, 6.5, 4.0];
        assert_eq!(
            nested_sobol(&c, &wider, &outer, 200).unwrap(),
            sobol_points(&c, &wider, 200).unwrap()
        );
    }
}
