//! Statistical results in words that hold: what the true-model Monte Carlo of a probability limit
//! says about its target, and yields as expected out-of-limit rates.
//!
//! A probability limit `P(y on the admissible side) ≥ P₀` is checked on the true model at `n`
//! random parts; `k` of them meet the limit and the Wilson 95 % interval `[p_lo, p_hi]` of `k/n`
//! bounds the share. The verdict follows the interval, not the point estimate:
//!
//! - `p_lo ≥ P₀`: **meets the target** (the whole interval is at or above it);
//! - `p_hi < P₀`: **below the target** (the whole interval is under it);
//! - otherwise **consistent with the target**: the sample neither confirms nor rejects it.
//!
//! The **expected out-of-limit rate** is `(1 − p)·10⁶` ppm with the interval
//! `[(1 − p_hi)·10⁶, (1 − p_lo)·10⁶]`. It replaces a capability index where the parts are not
//! normal: for parts spread uniformly over `c ± t` the standard deviation is `t/√3`, so a limit at
//! the box edge gives `Cpk = t/(3·t/√3) = 1/√3 ≈ 0.577` at 100 % yield — Cpk's normal-theory reading
//! (`Cpk 1.33 ⇔ 32 ppm`) does not apply.

use crate::report::format_short;
use crate::study::allocation::TrueProbability;
use crate::study::spec::allocation::ConstraintDef;

/// Cpk of parts uniform over their tolerance box with the limit at the box edge: `1/√3`.
pub const UNIFORM_EDGE_CPK: f64 = 0.577_350_269_189_625_8;

/// What a true-model interval says about a probability target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetVerdict {
    /// The whole 95 % interval is at or above the target.
    Meets,
    /// The interval contains the target: the samples cannot tell.
    Consistent,
    /// The whole interval is below the target.
    Below,
}

impl TargetVerdict {
    /// The verdict of the 95 % interval `(lo, hi)` against the target `p0` (all shares in 0 … 1).
    pub fn of(ci95: (f64, f64), p0: f64) -> TargetVerdict {
        if ci95.0 >= p0 {
            TargetVerdict::Meets
        } else if ci95.1 < p0 {
            TargetVerdict::Below
        } else {
            TargetVerdict::Consistent
        }
    }

    /// The verdict as the report and results.json write it.
    pub fn words(self) -> &'static str {
        match self {
            TargetVerdict::Meets => "meets the target",
            TargetVerdict::Consistent => "consistent with the target",
            TargetVerdict::Below => "below the target",
        }
    }
}

/// `P = 98.3 % [96.2, 99.3] on the true model (299 parts), target 99 %: consistent with the
/// target` — `None` without a true-model interval.
pub fn probability_sentence(def: &ConstraintDef, m: &TrueProbability) -> Option<String> {
    let p0 = def.probability?;
    let ci = m.probability.ci95?;
    let pct = |x: f64| format_short(x * 100.0, 3);
    Some(format!(
        "{}: P = {} % [{}, {}] on the true model ({} parts), target {} %: {}",
        def.name,
        pct(m.probability.value),
        pct(ci.0),
        pct(ci.1),
        m.probability.samples,
        format_short(p0 * 100.0, 4),
        TargetVerdict::of(ci, p0).words()
    ))
}

/// The expected out-of-limit rate \[ppm\] of a yield and of its 95 % interval: `(rate, (lo, hi))`.
pub fn out_of_limit_ppm(yield_share: f64, ci95: (f64, f64)) -> (f64, (f64, f64)) {
    let ppm = |p: f64| ((1.0 - p) * 1e6).max(0.0);
    (ppm(yield_share), (ppm(ci95.1), ppm(ci95.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_verdict_follows_the_interval() {
        // The case: 98.33 % [96.15, 99.28] against 99 %.
        assert_eq!(
            TargetVerdict::of((0.9615, 0.9928), 0.99),
            TargetVerdict::Consistent
        );
        assert_eq!(TargetVerdict::of((0.95, 0.985), 0.99), TargetVerdict::Below);
        assert_eq!(TargetVerdict::of((0.99, 1.0), 0.99), TargetVerdict::Meets);
    }

    #[test]
    fn ppm_interval_is_ordered() {
        let (r, (lo, hi)) = out_of_limit_ppm(0.99, (0.98, 0.995));
        assert!((r - 1e4).abs() < 1e-6);
        assert!((lo - 5e3).abs() < 1e-6 && (hi - 2e4).abs() < 1e-6);
        assert_eq!(out_of_limit_ppm(1.0, (0.97, 1.0)).0, 0.0);
    }

    #[test]
    fn uniform_edge_cpk_is_one_over_root_three() {
        // Uniform on [−t, t] with t = 1: σ = 1/√3, limit at 1, mean 0.
        let n = 100_000;
        let x: Vec<f64> = (0..n)
            .map(|i| -1.0 + 2.0 * (i as f64 + 0.5) / n as f64)
            .collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        let cpk = (1.0 - mean) / (3.0 * sd);
        assert!((cpk - UNIFORM_EDGE_CPK).abs() < 1e-6, "{cpk}");
    }
}
