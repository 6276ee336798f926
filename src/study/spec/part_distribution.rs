//! How manufactured parts scatter inside their tolerance: the declared distribution of each
//! toleranced parameter, and samples of parts drawn from it.
//!
//! A part of parameter `i` is `x_i = c_i + t_i u_i`, with `c_i` the box centre, `t_i` the box
//! half-width (for a one-sided zone, the zone's own centre and half-width: the process is described
//! over its tolerance zone) and `u_i ∈ [−1, 1]` a **standardised deviate** drawn from the parameter's
//! distribution:
//!
//! - `uniform` (the default): `u ~ U(−1, 1)` — the worst-case box itself, every part equally likely.
//! - `normal`: a process centred at `δ` (the `mean_shift`, a fraction of `t`) with standard deviation
//!   `σ = 1/(3 Cp)` (in units of `t`: a capable process with `Cp = 1` puts ±3σ on the tolerance), whose
//!   parts outside `±t` are rejected by inspection — a normal truncated to `[−1, 1]`:
//!
//!   ```text
//!     F(u) = (Φ((u − δ)/σ) − Φ(α)) / (Φ(β) − Φ(α)),   α = (−1 − δ)/σ,  β = (1 − δ)/σ
//!     u(v) = δ + σ Φ⁻¹(Φ(α) + v (Φ(β) − Φ(α)))        (inverse transform, v ∈ [0, 1])
//!   ```
//!
//!   (Johnson, Kotz & Balakrishnan, *Continuous Univariate Distributions* vol. 1, 2nd ed., 1994,
//!   §13.10; the Cp convention is ISO 22514-2.) Parts are independent across parameters.
//!
//! Two kinds of samples: [`standard_parts`] are `n` Sobol points of `[−1, 1]^m` mapped through each
//! deviate's inverse CDF (quasi-Monte Carlo on the surrogate: deterministic, low variance), and
//! [`random_parts`] are pseudo-random (xoshiro256++, fixed seed) for a Monte Carlo on the true model
//! whose binomial confidence interval is valid because the parts are independent draws.

use crate::interval::{Design, IntervalError, ParamBox};
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, Normal};

/// The distribution of one parameter's parts inside its tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PartDistribution {
    /// Every part in the box equally likely.
    Uniform,
    /// A normal process truncated to the tolerance: `σ = t/(3 cp)`, mean `nominal + mean_shift·t`.
    Normal {
        /// Process capability Cp: `σ = t/(3 cp)`.
        cp: f64,
        /// Mean off the zone's centre, as a fraction of the half-width `t`.
        mean_shift: f64,
    },
}

impl PartDistribution {
    /// The standardised deviate `u ∈ [−1, 1]` at cumulative probability `v ∈ [0, 1]`.
    pub fn deviate(&self, v: f64) -> f64 {
        match *self {
            PartDistribution::Uniform => 2.0 * v - 1.0,
            PartDistribution::Normal { cp, mean_shift } => {
                let sigma = 1.0 / (3.0 * cp);
                let phi = standard_normal();
                let lo = phi.cdf((-1.0 - mean_shift) / sigma);
                let hi = phi.cdf((1.0 - mean_shift) / sigma);
                let p = (lo + v.clamp(0.0, 1.0) * (hi - lo)).clamp(f64::MIN_POSITIVE, 1.0 - 1e-16);
                (mean_shift + sigma * phi.inverse_cdf(p)).clamp(-1.0, 1.0)
            }
        }
    }

    /// The text of the report's call-out, e.g. `uniform` or `normal, Cp 1.33, mean +0.1 t`.
    pub fn label(&self) -> String {
        match *self {
            PartDistribution::Uniform => "uniform".into(),
            PartDistribution::Normal {
                cp,
                mean_shift: 0.0,
            } => {
                format!("normal, Cp {cp}")
            }
            PartDistribution::Normal { cp, mean_shift } => {
                format!("normal, Cp {cp}, mean {mean_shift:+} t")
            }
        }
    }

    /// Whether this is the uniform default.
    pub fn is_uniform(&self) -> bool {
        matches!(self, PartDistribution::Uniform)
    }
}

fn standard_normal() -> Normal {
    Normal::new(0.0, 1.0).expect("N(0, 1) is a valid normal")
}

/// `n` quasi-random standardised parts: Sobol points of `[−1, 1]^m` (the same points for every
/// distribution), each coordinate mapped through its deviate's inverse CDF. With every distribution
/// uniform these are exactly the Sobol points of the box.
pub fn standard_parts(
    dists: &[PartDistribution],
    n: usize,
) -> Result<Vec<Vec<f64>>, IntervalError> {
    let unit = ParamBox::new((0..dists.len()).map(|l| (format!("u{l}"), -1.0, 1.0)))?;
    let design = Design::sobol(&unit, n)?;
    Ok(design
        .physical_points()
        .into_iter()
        .map(|u| {
            u.iter()
                .zip(dists)
                .map(|(&x, d)| match d {
                    PartDistribution::Uniform => x,
                    _ => d.deviate(0.5 * (x + 1.0)),
                })
                .collect()
        })
        .collect())
}

/// `n` independent pseudo-random standardised parts (xoshiro256++ seeded with `seed`).
pub fn random_parts(dists: &[PartDistribution], n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            dists
                .iter()
                .map(|d| {
                    // 53 random bits → v ∈ [0, 1)
                    let v = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                    d.deviate(v)
                })
                .collect()
        })
        .collect()
}

/// The parts `centre + t ∘ u` of standardised parts `u`.
pub fn physical_parts(centre: &[f64], t: &[f64], parts: &[Vec<f64>]) -> Vec<Vec<f64>> {
    parts
        .iter()
        .map(|u| {
            u.iter()
                .zip(centre.iter().zip(t))
                .map(|(&u, (&c, &t))| c + t * u)
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_deviates_span_the_box() {
        let d = PartDistribution::Uniform;
        assert_eq!(d.deviate(0.0), -1.0);
        assert_eq!(d.deviate(0.5), 0.0);
        assert_eq!(d.deviate(1.0), 1.0);
    }

    #[test]
    fn truncated_normal_matches_its_closed_form_moments() {
        // Cp = 1: σ = 1/3, truncated at ±3σ. The variance of a normal truncated at ±a σ is
        // σ²(1 − 2a φ(a)/(2Φ(a) − 1)).
        let d = PartDistribution::Normal {
            cp: 1.0,
            mean_shift: 0.0,
        };
        let parts = random_parts(&[d], 200_000, 7);
        let n = parts.len() as f64;
        let mean = parts.iter().map(|u| u[0]).sum::<f64>() / n;
        let var = parts.iter().map(|u| (u[0] - mean).powi(2)).sum::<f64>() / n;
        let a: f64 = 3.0;
        let phi = (-0.5 * a * a).exp() / (2.0 * std::f64::consts::PI).sqrt();
        let big_phi = standard_normal().cdf(a);
        let expected = (1.0 / 9.0) * (1.0 - 2.0 * a * phi / (2.0 * big_phi - 1.0));
        assert!(mean.abs() < 3e-3, "mean {mean}");
        assert!(
            (var - expected).abs() < 0.01 * expected,
            "{var} vs {expected}"
        );
        assert!(parts.iter().all(|u| u[0].abs() <= 1.0));
    }

    #[test]
    fn a_mean_shift_moves_the_median_and_the_inverse_cdf_round_trips() {
        let (cp, shift) = (1.0, 0.2);
        let d = PartDistribution::Normal {
            cp,
            mean_shift: shift,
        };
        // the truncated CDF F(u) = (Φ((u − δ)/σ) − Φ(α)) / (Φ(β) − Φ(α)) undoes the deviate
        let sigma = 1.0 / (3.0 * cp);
        let phi = standard_normal();
        let (lo, hi) = (
            phi.cdf((-1.0 - shift) / sigma),
            phi.cdf((1.0 - shift) / sigma),
        );
        for k in 1..100 {
            let v = k as f64 / 100.0;
            let f = (phi.cdf((d.deviate(v) - shift) / sigma) - lo) / (hi - lo);
            assert!((f - v).abs() < 1e-9, "F(u({v})) = {f}");
        }
        // the cut at +1 (2.4σ above the mean) removes more than the cut at −1 (3.6σ below), so the
        // median sits a little below the mean
        let median = d.deviate(0.5);
        assert!(median < shift && median > shift - 0.01, "median {median}");
        assert!(d.deviate(0.0) >= -1.0 && d.deviate(1.0) <= 1.0);
    }

    #[test]
    fn uniform_standard_parts_are_the_sobol_points_of_the_box() {
        let u = standard_parts(&[PartDistribution::Uniform; 2], 64).unwrap();
        let unit =
            ParamBox::new([("u0".to_string(), -1.0, 1.0), ("u1".to_string(), -1.0, 1.0)]).unwrap();
        assert_eq!(u, Design::sobol(&unit, 64).unwrap().physical_points());
    }
}
