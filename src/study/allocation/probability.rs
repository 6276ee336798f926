//! Probability constraints: `P(output on the right side of its limit) ≥ P₀` over the parts' joint
//! distribution, evaluated on the surrogate and verified by a Monte Carlo on the true model.
//!
//! ## As a quantile constraint
//!
//! `P(y ≤ L) ≥ P₀` holds exactly when the `P₀`-quantile of `y` is at most `L` (and `P(y ≥ L) ≥ P₀`
//! when the `(1 − P₀)`-quantile is at least `L`). The allocator therefore sees a probability
//! constraint as an ordinary bound in the output's own unit, `q(t) ≤ L` or `q(t) ≥ L`, so its margin,
//! shadow price and verification read like those of a worst-case constraint. The worst case is the
//! limit `P₀ → 1` of the same constraint.
//!
//! ## On the surrogate
//!
//! `N` quasi-random standardised parts `u_k` ([`standard_parts`], the same for every design: common
//! random numbers) give `y_k(t) = p(c + t ∘ u_k)` with the allocation surrogate `p`. The quantile is
//! the kernel-smoothed L-estimator
//!
//! ```text
//!   q(t) = Σ_r w_r y_(r)(t),   w_r ∝ exp(−½ ((r + ½)/N − level)² / h²),   h = √(level (1 − level)/N)
//! ```
//!
//! over the order statistics `y_(r)` within `±4h` of the level (Sheather & Marron, *Kernel quantile
//! estimators*, JASA 85, 1990, 410–416): a weighted sum of order statistics, continuous in `t` and
//! differentiable wherever no two weighted parts swap order, with
//! `∂q/∂t_i = Σ_r w_r (∂p/∂x_i)(x_(r)) u_(r),i`. `h` is the standard deviation of the empirical
//! level in rank space, so the smoothing is no coarser than the sample's own resolution.
//! `N = clamp(2^⌈log₂(80/(1 − P₀))⌉, 4096, 65536)`: at least 80 expected failures at the target.
//! The probability itself is the fraction of parts meeting the limit, with the binomial standard
//! error `√(p(1 − p)/N)` (conservative for quasi-random points). A target whose failure share is
//! below `3/N` for the largest `N` (the rule of three,
//! [`crate::study::spec::allocation::parts_to_resolve`]) is refused when the study is read: no
//! count of these parts resolves it.
//!
//! ## On the true model
//!
//! `n = clamp(⌈ln 0.05 / ln P₀⌉, 100, 1000)` independent random parts per speed ([`random_parts`];
//! 299 for `P₀ = 0.99`: the zero-failure demonstration size at 95 % confidence) are evaluated on the
//! true model at the design. Above `P₀ = 0.997` the 1000 parts cannot demonstrate the target (the
//! rule of three needs `3/(1 − P₀)`): the report flags it, the verdict then rests on the surrogate. Reported: the fraction meeting the limit with its Wilson 95 % interval.
//! For the verification loop the same parts are evaluated on the surrogate, and the true quantile is
//! estimated as `q(t) + (q̂_true − q̂_sur)` — the paired difference of the two models' quantile
//! estimates on the *same* parts, so the sampling noise of `n` parts largely cancels and the shift
//! measures the surrogate's error. A constraint whose true quantile misses the limit is tightened and
//! re-solved, as for the worst case ([`crate::allocate::allocate_verified`]). The parts are
//! evaluated at a solve's first round and at every full check; the screenings between reuse the
//! shift last measured (`super::verify`), so the reported design's Monte Carlo is always its own.

use super::outcome::{ProbabilityEstimate, TrueProbability};
use crate::allocate::BoundSide;
use crate::interval::{BoundsWorkspace, IntervalError, Surrogate};
use crate::study::spec::allocation::{AllocationStudy, ConstraintDef, MAX_SURROGATE_PARTS};
use crate::study::spec::part_distribution::{
    physical_parts, random_parts, standard_parts, PartDistribution,
};

/// The quantile level a probability constraint bounds: `P₀` for an upper limit, `1 − P₀` for a lower.
pub fn level(bound: BoundSide, probability: f64) -> f64 {
    match bound {
        BoundSide::Upper => probability,
        BoundSide::Lower => 1.0 - probability,
    }
}

/// Surrogate parts for a target `P₀` (see the module docs).
pub fn surrogate_sample_size(probability: f64) -> usize {
    let n = (80.0 / (1.0 - probability)).ceil().max(1.0) as usize;
    n.next_power_of_two().clamp(4096, MAX_SURROGATE_PARTS)
}

/// True-model parts per speed for a target `P₀`: the zero-failure demonstration size at 95 %.
pub fn true_sample_size(probability: f64) -> usize {
    let n = (0.05f64.ln() / probability.ln()).ceil();
    (n as usize).clamp(100, 1000)
}

/// The kernel-smoothed quantile estimator of one level for `n` samples.
#[derive(Debug, Clone)]
pub struct SmoothQuantile {
    /// First rank with a weight.
    first: usize,
    /// Weights of ranks `first, first + 1, …` (sum 1).
    weights: Vec<f64>,
}

impl SmoothQuantile {
    /// The estimator of the quantile at `level` (0–1) for `n` samples: kernel weights on the ranks
    /// around `level · n`.
    pub fn new(level: f64, n: usize) -> Self {
        let nf = n as f64;
        let h = (level * (1.0 - level) / nf).sqrt().max(0.5 / nf);
        let pos = |r: usize| (r as f64 + 0.5) / nf;
        let ranks: Vec<usize> = (0..n)
            .filter(|&r| (pos(r) - level).abs() <= 4.0 * h)
            .collect();
        let ranks = if ranks.is_empty() {
            // a level beyond the sample's ends: the extreme order statistic
            vec![if level < 0.5 { 0 } else { n - 1 }]
        } else {
            ranks
        };
        let mut weights: Vec<f64> = ranks
            .iter()
            .map(|&r| (-0.5 * ((pos(r) - level) / h).powi(2)).exp())
            .collect();
        let sum: f64 = weights.iter().sum();
        weights.iter_mut().for_each(|w| *w /= sum);
        SmoothQuantile {
            first: ranks[0],
            weights,
        }
    }

    /// `(index into y, weight)` of the weighted order statistics, given `order` (indices sorted by y).
    pub fn terms<'a>(&'a self, order: &'a [usize]) -> impl Iterator<Item = (usize, f64)> + 'a {
        self.weights
            .iter()
            .enumerate()
            .map(move |(k, &w)| (order[self.first + k], w))
    }

    /// The estimate from values `y`; `order` is filled with the ascending order (ties by index).
    pub fn estimate(&self, y: &[f64], order: &mut Vec<usize>) -> f64 {
        sort_order(y, order);
        self.terms(order).map(|(i, w)| w * y[i]).sum()
    }
}

fn sort_order(y: &[f64], order: &mut Vec<usize>) {
    order.clear();
    order.extend(0..y.len());
    order.sort_by(|&a, &b| y[a].total_cmp(&y[b]).then(a.cmp(&b)));
}

/// A probability constraint's evaluation on the surrogate: its parts and estimator.
#[derive(Debug, Clone)]
pub struct QuantileBound {
    /// The constraint's target probability `P₀` of meeting the limit (0–1).
    pub probability: f64,
    /// The smoothed quantile estimator at the constraint's level, for the surrogate parts.
    pub estimator: SmoothQuantile,
}

/// Reused buffers of [`quantile_with_gradient`].
#[derive(Debug, Default)]
pub struct QuantileScratch {
    x: Vec<f64>,
    y: Vec<f64>,
    g: Vec<f64>,
    order: Vec<usize>,
}

/// The smoothed quantile of output `oi` over the parts `centre + t ∘ u_k`, and its gradients with
/// respect to `t` (written to `grad`) and, if asked, to the centre (`grad_centre`).
#[allow(clippy::too_many_arguments)]
pub fn quantile_with_gradient(
    s: &Surrogate,
    oi: usize,
    centre: &[f64],
    t: &[f64],
    parts: &[Vec<f64>],
    q: &SmoothQuantile,
    ws: &mut BoundsWorkspace,
    scratch: &mut QuantileScratch,
    grad: &mut [f64],
    mut grad_centre: Option<&mut [f64]>,
) -> Result<f64, IntervalError> {
    let m = centre.len();
    scratch.x.resize(m, 0.0);
    scratch.g.resize(m, 0.0);
    scratch.y.clear();
    for u in parts {
        for l in 0..m {
            scratch.x[l] = centre[l] + t[l] * u[l];
        }
        scratch.y.push(s.value_with(oi, &scratch.x, ws)?);
    }
    sort_order(&scratch.y, &mut scratch.order);
    grad.iter_mut().for_each(|g| *g = 0.0);
    if let Some(gc) = grad_centre.as_deref_mut() {
        gc.iter_mut().for_each(|g| *g = 0.0);
    }
    let mut value = 0.0;
    for (k, w) in q.terms(&scratch.order) {
        let u = &parts[k];
        for l in 0..m {
            scratch.x[l] = centre[l] + t[l] * u[l];
        }
        value += w * s.gradient_with(oi, &scratch.x, ws, &mut scratch.g)?;
        for l in 0..m {
            grad[l] += w * scratch.g[l] * u[l];
        }
        if let Some(gc) = grad_centre.as_deref_mut() {
            for (c, g) in gc.iter_mut().zip(&scratch.g) {
                *c += w * g;
            }
        }
    }
    Ok(value)
}

/// The distributions of the toleranced parameters, in tolerance order.
pub fn distributions(alloc: &AllocationStudy) -> Vec<PartDistribution> {
    alloc.tolerances.iter().map(|t| t.distribution).collect()
}

/// The surrogate's standardised parts for the study's probability constraints (`None` without any).
pub fn surrogate_parts(alloc: &AllocationStudy) -> Result<Option<Vec<Vec<f64>>>, IntervalError> {
    let Some(p) = max_probability(alloc.constraints.iter()) else {
        return Ok(None);
    };
    standard_parts(&distributions(alloc), surrogate_sample_size(p)).map(Some)
}

fn max_probability<'a>(cs: impl Iterator<Item = &'a ConstraintDef>) -> Option<f64> {
    cs.filter_map(|c| c.probability).reduce(f64::max)
}

/// The fraction of `y` meeting the limit of `c`.
pub fn fraction_meeting(c: &ConstraintDef, y: &[f64]) -> usize {
    y.iter()
        .filter(|&&v| match c.bound {
            BoundSide::Upper => v <= c.limit,
            BoundSide::Lower => v >= c.limit,
        })
        .count()
}

/// The surrogate's values of output `oi` at the parts `centre + t ∘ u_k`.
fn part_values(
    s: &Surrogate,
    oi: usize,
    centre: &[f64],
    t: &[f64],
    parts: &[Vec<f64>],
) -> Result<Vec<f64>, IntervalError> {
    let mut ws = s.workspace();
    physical_parts(centre, t, parts)
        .iter()
        .map(|x| s.value_with(oi, x, &mut ws))
        .collect()
}

/// The smoothed quantile of probability constraint `c` on surrogate `s` at `centre ± t`.
pub fn surrogate_quantile(
    s: &Surrogate,
    oi: usize,
    c: &ConstraintDef,
    centre: &[f64],
    t: &[f64],
    parts: &[Vec<f64>],
) -> Result<f64, IntervalError> {
    let y = part_values(s, oi, centre, t, parts)?;
    let q = SmoothQuantile::new(level(c.bound, c.probability.unwrap_or(1.0)), y.len());
    Ok(q.estimate(&y, &mut Vec::new()))
}

/// The surrogate's probability of meeting the limit of `c` from its values `y` at the parts, with
/// the binomial standard error.
pub fn surrogate_probability(c: &ConstraintDef, y: &[f64]) -> ProbabilityEstimate {
    let n = y.len();
    let p = fraction_meeting(c, y) as f64 / n.max(1) as f64;
    ProbabilityEstimate {
        value: p,
        standard_error: Some((p * (1.0 - p) / n.max(1) as f64).sqrt()),
        ci95: None,
        samples: n,
    }
}

/// How many true-model Monte Carlo parts one speed's check of a design evaluates: the
/// [`true_sample_size`] of the highest target among `constraints_here` (`None` without a
/// probability constraint there). [`true_model_parts`] draws this many, and the job size counts
/// them ([`crate::study::job`]).
pub fn true_part_count(alloc: &AllocationStudy, constraints_here: &[usize]) -> Option<usize> {
    max_probability(constraints_here.iter().map(|&j| &alloc.constraints[j])).map(true_sample_size)
}

/// The true-model Monte Carlo parts of one speed (standardised), drawn once per study:
/// [`true_part_count`] of them.
pub fn true_model_parts(
    alloc: &AllocationStudy,
    constraints_here: &[usize],
    speed_rpm: f64,
) -> Option<Vec<Vec<f64>>> {
    let n = true_part_count(alloc, constraints_here)?;
    // the seed names the speed, so two speeds draw different parts and a rerun the same ones
    let seed = 0x6765_6172_746f_6c00 ^ speed_rpm.to_bits();
    Some(random_parts(&distributions(alloc), n, seed))
}

/// The Monte Carlo record of constraint `c` from true and surrogate values at the same parts.
pub fn true_probability(
    c: &ConstraintDef,
    round: usize,
    true_values: &[f64],
    surrogate_values: &[f64],
) -> TrueProbability {
    let n = true_values.len();
    let p0 = c.probability.unwrap_or(1.0);
    let q = SmoothQuantile::new(level(c.bound, p0), n);
    let mut order = Vec::new();
    let k = fraction_meeting(c, true_values);
    TrueProbability {
        constraint: c.name.clone(),
        round,
        probability: ProbabilityEstimate {
            value: k as f64 / n as f64,
            standard_error: None,
            ci95: Some(wilson95(k, n)),
            samples: n,
        },
        true_quantile: q.estimate(true_values, &mut order),
        surrogate_quantile: q.estimate(surrogate_values, &mut order),
    }
}

/// Wilson score interval (95 %) of `k` successes in `n` trials.
pub fn wilson95(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (z, n_f) = (1.959_963_984_540_054_f64, n as f64);
    let p = k as f64 / n_f;
    let d = 1.0 + z * z / n_f;
    let c = (p + z * z / (2.0 * n_f)) / d;
    let h = z * ((p * (1.0 - p) + z * z / (4.0 * n_f)) / n_f).sqrt() / d;
    // Exactly 0 and 1 at the ends (where c ∓ h is 0 or 1 up to round-off).
    let lo = if k == 0 { 0.0 } else { (c - h).max(0.0) };
    let hi = if k == n { 1.0 } else { (c + h).min(1.0) };
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_quantile_of_a_uniform_sample_is_its_level() {
        let n = 8192;
        let y: Vec<f64> = (0..n).map(|k| (k as f64 + 0.5) / n as f64).rev().collect();
        let mut order = Vec::new();
        for level in [0.01, 0.5, 0.99] {
            let q = SmoothQuantile::new(level, n);
            let v = q.estimate(&y, &mut order);
            assert!((v - level).abs() < 2.0 / n as f64, "{level}: {v}");
        }
    }

    #[test]
    fn weights_are_a_partition_of_unity_near_the_level() {
        let q = SmoothQuantile::new(0.99, 299);
        let sum: f64 = q.weights.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12);
        assert!(q.first + q.weights.len() <= 299);
        assert!(q.first > 280);
    }

    #[test]
    fn sample_sizes_follow_the_target() {
        assert_eq!(true_sample_size(0.99), 299);
        assert_eq!(true_sample_size(0.5), 100);
        assert_eq!(surrogate_sample_size(0.99), 8192);
        assert_eq!(surrogate_sample_size(0.9), 4096);
        assert_eq!(surrogate_sample_size(0.99999), 65536);
    }

    /// y = 3 + 2 x₁ − x₂ with normal parts: the quantile over the parts against the closed form of a
    /// single truncated normal (x₂ fixed by a zero half-width), and its gradient against central
    /// differences.
    #[test]
    fn quantile_of_a_linear_output_matches_the_truncated_normal_closed_form() {
        use crate::interval::{fit, Basis, BasisKind, Design, FitSettings, ParamBox};
        let bx =
            ParamBox::new([("a".to_string(), -1.0, 1.0), ("b".to_string(), -1.0, 1.0)]).unwrap();
        let design = Design::gauss_chebyshev(&bx, 3).unwrap();
        let values: Vec<Vec<f64>> = design
            .physical_points()
            .iter()
            .map(|x| vec![3.0 + 2.0 * x[0] - x[1]])
            .collect();
        let basis = Basis::new(BasisKind::Tensor, 2, 2).unwrap();
        let s = fit(&design, &basis, &values, &FitSettings::default()).unwrap();
        let d = PartDistribution::Normal {
            cp: 1.0,
            mean_shift: 0.1,
        };
        let parts = standard_parts(&[d, d], 16384).unwrap();
        let level = 0.99;
        let q = SmoothQuantile::new(level, parts.len());
        let (centre, t) = ([0.1, 0.0], [0.6, 0.0]);
        let mut ws = s.workspace();
        let mut scratch = QuantileScratch::default();
        let mut grad = [0.0; 2];
        let v = quantile_with_gradient(
            &s,
            0,
            &centre,
            &t,
            &parts,
            &q,
            &mut ws,
            &mut scratch,
            &mut grad,
            None,
        )
        .unwrap();
        // closed form: y = 3 + 2 (c + t u) with u the deviate at cumulative probability 0.99
        let exact = 3.0 + 2.0 * (centre[0] + t[0] * d.deviate(level));
        assert!((v - exact).abs() < 2e-3, "{v} vs {exact}");
        // ∂q/∂t₁ = 2 u(0.99)
        assert!((grad[0] - 2.0 * d.deviate(level)).abs() < 5e-3, "{grad:?}");
        let h = 1e-6;
        let mut at = |t1: f64| {
            let mut g = [0.0; 2];
            quantile_with_gradient(
                &s,
                0,
                &centre,
                &[t1, 0.0],
                &parts,
                &q,
                &mut ws,
                &mut scratch,
                &mut g,
                None,
            )
            .unwrap()
        };
        let (up, down) = (at(t[0] + h), at(t[0] - h));
        let fd = (up - down) / (2.0 * h);
        assert!((fd - grad[0]).abs() < 1e-6, "{fd} vs {}", grad[0]);
    }

    #[test]
    fn levels_by_side() {
        assert_eq!(level(BoundSide::Upper, 0.99), 0.99);
        assert!((level(BoundSide::Lower, 0.99) - 0.01).abs() < 1e-15);
    }
}
