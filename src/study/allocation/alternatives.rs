//! Every catalogue grade judged on the true model: can a design with this grade meet the limits, and
//! if not, which limit rules it out.
//!
//! For grade `g` of catalogue parameter `p`, the easiest design holding `g` has every continuous
//! tolerance at `t_min` (the other catalogue parameters keep their allocated grade; the catalogues
//! linked to one gear's class take `g` together). Every admissible
//! box with `g` contains that design's box (all boxes are `nominal ± t`, `t ≥ t_min`), so its true worst
//! case is a lower bound on the worst case of any design with `g`:
//!
//! - if a limit is violated there, no design with `g` meets it: the grade is ruled out, and the most
//!   violated limit (normalised by its scale, as the allocator does) is named;
//! - if every limit holds there, a design with `g` exists (`feasible`), at the cost of the tightest
//!   continuous tolerances at worst.
//!
//! The box is sampled as the verification samples it: its 2^m vertices and `verification_points / 4`
//! (at least 8) Sobol points, at every constrained speed. "Feasible" is therefore a statement about
//! those samples, like the verification itself. A probability constraint is judged by its quantile
//! over the true model's Monte Carlo parts of the box, as in verification
//! ([`super::probability`]) — an estimate, and (unlike a worst case) not monotone in the
//! box in general, so a grade it rules out is ruled out at its easiest design only.

use super::outcome::{GradeAlternative, Judgement};
use super::probability::{level, true_model_parts, SmoothQuantile};
use super::surrogates::AllocationSurrogates;
use super::verify::verification_points;
use crate::allocate::{BoundSide, VerifiedAllocation};
use crate::study::error::AnalysisError;
use crate::study::fitting::TrueModel;
use crate::study::spec::allocation::{catalogue_axes, AllocationStudy, ToleranceKind};
use crate::study::spec::part_distribution::physical_parts;

/// Sobol points per grade, from the study's verification density.
pub fn sobol_points(alloc: &AllocationStudy) -> usize {
    (alloc.verification_points as usize / 4).max(8)
}

/// True-model evaluations of one judged design per constrained speed: its vertices and Sobol points.
pub fn evaluations_per_design(alloc: &AllocationStudy) -> u128 {
    let vertices = 1u128 << alloc.tolerances.len().min(100);
    vertices.saturating_add(sobol_points(alloc) as u128)
}

/// The catalogue grades judged per run (0 without catalogues): one per grade of each axis of
/// [`catalogue_axes`] (a link's catalogues are judged together, at the same grade index).
pub fn grades(alloc: &AllocationStudy) -> u128 {
    catalogue_axes(&alloc.tolerances)
        .iter()
        .map(|a| match &alloc.tolerances[a[0]].kind {
            ToleranceKind::Catalogue(c) => c.grades.len() as u128,
            ToleranceKind::Continuous { .. } | ToleranceKind::Processes(_) => 0,
        })
        .sum()
}

/// Judges every grade of every catalogue parameter (see the module docs); linked catalogues (one
/// gear's class) are judged together at each grade index, and each gets its own entry. `chosen`
/// holds the allocated grade of each parameter (`None` for continuous ones or when no design was
/// found).
pub fn grade_alternatives(
    alloc: &AllocationStudy,
    chosen: &[Option<String>],
    surrogates: &AllocationSurrogates,
    true_model: &mut TrueModel,
) -> Result<Vec<GradeAlternative>, AnalysisError> {
    let base = easiest_design(alloc, chosen);
    let catalogue = |i: usize| match &alloc.tolerances[i].kind {
        ToleranceKind::Catalogue(cat) => Some(cat),
        _ => None,
    };
    let mut out = Vec::new();
    for axis in catalogue_axes(&alloc.tolerances) {
        let count = catalogue(axis[0]).map_or(0, |c| c.grades.len());
        for g in 0..count {
            let mut design = base.clone();
            let mut named = Vec::new();
            for &i in &axis {
                let grade = &catalogue(i).expect("an axis holds catalogues").grades[g];
                design[i] = grade.centre_half_width(alloc.tolerances[i].nominal);
                named.push(format!(
                    "grade {} of {}",
                    grade.name, alloc.tolerances[i].key
                ));
            }
            let (centre, t): (Vec<f64>, Vec<f64>) = design.into_iter().unzip();
            let j = judge(
                alloc,
                surrogates,
                &centre,
                &t,
                &named.join(", "),
                true_model,
            )?;
            for &i in &axis {
                let grade = &catalogue(i).expect("an axis holds catalogues").grades[g];
                out.push(GradeAlternative {
                    parameter: alloc.tolerances[i].key.clone(),
                    grade: grade.name.clone(),
                    cost: grade.cost,
                    chosen: chosen[i].as_ref() == Some(&grade.name),
                    feasible: j.feasible,
                    ruling_limit: j.ruling_limit.clone(),
                    ruling_true_worst: j.ruling_true_worst,
                    samples: j.samples,
                });
            }
        }
    }
    Ok(out)
}

/// Judges the box `centre ± t` on the true model: its vertices and [`sobol_points`] Sobol points at
/// every constrained speed, each limit against its true worst value there.
pub fn judge(
    alloc: &AllocationStudy,
    surrogates: &AllocationSurrogates,
    centre: &[f64],
    t: &[f64],
    label: &str,
    true_model: &mut TrueModel,
) -> Result<Judgement, AnalysisError> {
    let (worst, samples) = true_worst(alloc, surrogates, centre, t, label, true_model)?;
    let ruling = alloc
        .constraints
        .iter()
        .zip(&worst)
        .filter_map(|(c, w)| {
            let w = (*w)?;
            let violation = match c.bound {
                BoundSide::Upper => w - c.limit,
                BoundSide::Lower => c.limit - w,
            } / c.limit.abs().max(1e-12);
            (violation > 0.0).then_some((c, w, violation))
        })
        .max_by(|a, b| a.2.total_cmp(&b.2));
    Ok(Judgement {
        feasible: ruling.is_none(),
        ruling_limit: ruling.map(|r| r.0.name.clone()),
        ruling_true_worst: ruling.map(|r| r.1),
        samples,
    })
}

/// Every constraint's true worst value over the box `centre ± t` (the maximum for an upper limit,
/// the minimum for a lower one; a probability constraint's quantile over the Monte Carlo parts),
/// `None` where it was not evaluated, and the samples per constrained speed ([`judge`]'s points).
pub fn true_worst(
    alloc: &AllocationStudy,
    surrogates: &AllocationSurrogates,
    centre: &[f64],
    t: &[f64],
    label: &str,
    true_model: &mut TrueModel,
) -> Result<(Vec<Option<f64>>, usize), AnalysisError> {
    let (centre, t) = crate::study::spec::allocation::boxes(alloc, centre, t);
    let pts = verification_points(&centre, &t, sobol_points(alloc))?;
    let mut worst: Vec<Option<f64>> = vec![None; alloc.constraints.len()];
    for (si, sp) in surrogates.speeds.iter().enumerate() {
        let here = surrogates.constraints_at(si);
        for vals in true_model.named_outputs(&sp.ctx, label, &pts, &sp.outputs)? {
            for &j in &here {
                let c = &alloc.constraints[j];
                if c.probability.is_some() {
                    continue;
                }
                let v = vals[surrogates.site(j).1];
                worst[j] = Some(match (worst[j], c.bound) {
                    (None, _) => v,
                    (Some(w), BoundSide::Upper) => w.max(v),
                    (Some(w), BoundSide::Lower) => w.min(v),
                });
            }
        }
    }
    judge_probabilities(
        alloc, surrogates, &centre, &t, label, true_model, &mut worst,
    )?;
    Ok((worst, pts.len()))
}

/// The probability constraints of [`judge`]: the true model at the Monte Carlo parts of each speed
/// (as in verification), each constraint's quantile estimate written to `worst`.
#[allow(clippy::too_many_arguments)]
fn judge_probabilities(
    alloc: &AllocationStudy,
    surrogates: &AllocationSurrogates,
    centre: &[f64],
    t: &[f64],
    label: &str,
    true_model: &mut TrueModel,
    worst: &mut [Option<f64>],
) -> Result<(), AnalysisError> {
    for (si, sp) in surrogates.speeds.iter().enumerate() {
        let here = surrogates.constraints_at(si);
        let Some(u) = true_model_parts(alloc, &here, sp.ctx.speed_rpm) else {
            continue;
        };
        let parts = physical_parts(centre, t, &u);
        let stage = format!("{label}, Monte Carlo parts");
        let values = true_model.named_outputs(&sp.ctx, &stage, &parts, &sp.outputs)?;
        for &j in &here {
            let c = &alloc.constraints[j];
            let Some(p0) = c.probability else {
                continue;
            };
            let oi = surrogates.site(j).1;
            let y: Vec<f64> = values.iter().map(|v| v[oi]).collect();
            let q = SmoothQuantile::new(level(c.bound, p0), y.len());
            worst[j] = Some(q.estimate(&y, &mut Vec::new()));
        }
    }
    Ok(())
}

/// The easiest design about `verified`'s catalogue grades ([`easiest_design`]), as (centres,
/// half-widths).
pub fn easiest_about(
    alloc: &AllocationStudy,
    verified: &VerifiedAllocation,
) -> (Vec<f64>, Vec<f64>) {
    easiest_design(alloc, &chosen_grades(verified))
        .into_iter()
        .unzip()
}

/// The catalogue grade `verified` chose for each tolerance (`None` for a continuous one).
fn chosen_grades(verified: &VerifiedAllocation) -> Vec<Option<String>> {
    verified
        .allocation
        .tolerances
        .iter()
        .map(|t| t.grade.clone())
        .collect()
}

/// The easiest design of the allocation: every continuous tolerance at `t_min` (a tolerance with
/// processes at the smallest `t_min` of any process), every catalogue at its grade in `chosen` (else
/// its first grade), as (centre, half-width) per parameter.
pub fn easiest_design(alloc: &AllocationStudy, chosen: &[Option<String>]) -> Vec<(f64, f64)> {
    alloc
        .tolerances
        .iter()
        .zip(chosen)
        .map(|(p, ch)| match &p.kind {
            ToleranceKind::Continuous { .. } | ToleranceKind::Processes(_) => (
                p.nominal,
                p.kind.half_width_span().map_or(f64::NAN, |s| s.0),
            ),
            ToleranceKind::Catalogue(c) => c
                .grades
                .iter()
                .find(|g| Some(&g.name) == ch.as_ref())
                .unwrap_or(&c.grades[0])
                .centre_half_width(p.nominal),
        })
        .collect()
}

/// On the true model: the easiest design when no verified design was found, and every catalogue
/// grade.
pub(crate) fn judged_designs(
    alloc: &AllocationStudy,
    surrogates: &AllocationSurrogates,
    verified: &VerifiedAllocation,
    true_model: &mut TrueModel,
) -> Result<(Option<Judgement>, Vec<GradeAlternative>), AnalysisError> {
    let chosen = chosen_grades(verified);
    let easiest = if verified.feasible {
        None
    } else {
        let (centre, t) = easiest_about(alloc, verified);
        Some(judge(
            alloc,
            surrogates,
            &centre,
            &t,
            "easiest design",
            true_model,
        )?)
    };
    let alternatives = grade_alternatives(alloc, &chosen, surrogates, true_model)?;
    Ok((easiest, alternatives))
}
