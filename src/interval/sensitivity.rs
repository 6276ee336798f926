//! Sensitivity measures computed from the surrogate.
//!
//! **One at a time** (the paper's prioritisation): for each parameter `l`, the range of the
//! surrogate when `κ_l` sweeps its interval and every other parameter sits at its midpoint
//! (scanned exactly as in [`crate::interval::bounds`]); `width_l = max − min`, and the shares
//! `width_l / Σ width`.
//!
//! **Variance shares** (Sobol indices, uniform measure on the box): the Chebyshev expansion is
//! converted exactly to Legendre polynomials per dimension, `T_i = Σ_{j≤i} L_ij P_j` with
//! `L_ij = (2j+1)/2 ∫ T_i P_j dx` by `k+1`-point Gauss–Legendre quadrature (exact to degree
//! `2k+1`). With Legendre coefficients `a_j` and `E[P_j²] = 1/(2j+1)`:
//!
//! ```text
//! mean = a_0,   D = Σ_{j≠0} a_j² Π_l 1/(2j_l+1)
//! S_l  = Σ_{j: j_l>0, j_r=0 (r≠l)} (…) / D     (main effect)
//! ST_l = Σ_{j: j_l>0} (…) / D                  (total effect)
//! ```
//!
//! (The Chebyshev coefficients alone give a variance decomposition under the Chebyshev weight, not
//! the uniform one; the conversion removes that difference.)

use serde::{Deserialize, Serialize};

use super::basis::Basis;
use super::bounds::{BoundsWorkspace, Extremes, Interval, ScanSettings};
use super::error::Result;
use super::fit::Surrogate;

/// Sensitivity of one output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sensitivity {
    /// Output index.
    pub output: usize,
    /// Range with only parameter `l` varying (others at midpoint).
    pub one_at_a_time: Vec<Interval>,
    /// `width_l` of those ranges (output units).
    pub widths: Vec<f64>,
    /// `width_l / Σ width` (0 when all widths vanish).
    pub width_shares: Vec<f64>,
    /// Parameter indices ordered by decreasing width.
    pub ranking: Vec<usize>,
    /// Mean of the surrogate under the uniform measure.
    pub mean: f64,
    /// Variance under the uniform measure.
    pub variance: f64,
    /// Main-effect (first-order) Sobol indices.
    pub main: Vec<f64>,
    /// Total-effect Sobol indices.
    pub total: Vec<f64>,
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on `P_n`, Golub–Welsch-free).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (p, d) = legendre_and_derivative(n, z);
            dp = d;
            let dz = p / d;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        let (_, d) = legendre_and_derivative(n, z);
        if d.is_finite() {
            dp = d;
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

fn legendre_and_derivative(n: usize, z: f64) -> (f64, f64) {
    let mut p0 = 1.0;
    let mut p1 = z;
    if n == 0 {
        return (1.0, 0.0);
    }
    for j in 2..=n {
        let p2 = ((2 * j - 1) as f64 * z * p1 - (j - 1) as f64 * p0) / j as f64;
        p0 = p1;
        p1 = p2;
    }
    // P_n' = n (z P_n − P_{n−1}) / (z² − 1)
    let d = n as f64 * (z * p1 - p0) / (z * z - 1.0);
    (p1, d)
}

/// `P_0..P_k` at `x`.
fn legendre_values(x: f64, out: &mut [f64]) {
    let n = out.len();
    out[0] = 1.0;
    if n > 1 {
        out[1] = x;
    }
    for j in 2..n {
        out[j] = ((2 * j - 1) as f64 * x * out[j - 1] - (j - 1) as f64 * out[j - 2]) / j as f64;
    }
}

/// Row-major `(k+1)²` matrix `L_ij` of `T_i = Σ_j L_ij P_j`.
pub(crate) fn chebyshev_to_legendre(k: usize) -> Vec<f64> {
    let k1 = k + 1;
    let (x, w) = gauss_legendre(k1);
    let mut l = vec![0.0; k1 * k1];
    let mut t = vec![0.0; k1];
    let mut p = vec![0.0; k1];
    for q in 0..k1 {
        super::basis::chebyshev_t(x[q], &mut t);
        legendre_values(x[q], &mut p);
        for i in 0..k1 {
            for j in 0..=i {
                l[i * k1 + j] += (2 * j + 1) as f64 / 2.0 * w[q] * t[i] * p[j];
            }
        }
    }
    // exact zeros above the diagonal and for odd i − j (parity)
    for i in 0..k1 {
        for j in 0..k1 {
            if j > i || (i + j) % 2 == 1 {
                l[i * k1 + j] = 0.0;
            }
        }
    }
    l
}

impl Surrogate {
    /// Legendre coefficients of one output (same term order as the basis).
    pub fn legendre_coefficients(&self, output: usize) -> Result<Vec<f64>> {
        self.check_output(output)?;
        let m = self.dim();
        let k1 = self.basis.order() + 1;
        let l = chebyshev_to_legendre(self.basis.order());
        let mut mats = vec![0.0; m * k1 * k1];
        for d in 0..m {
            mats[d * k1 * k1..(d + 1) * k1 * k1].copy_from_slice(&l);
        }
        let mut out = vec![0.0; self.basis.len()];
        let mut tmp = vec![0.0; self.basis.len()];
        self.basis
            .transform(self.coeffs_of(output), &mats, &mut out, &mut tmp);
        Ok(out)
    }

    /// One-at-a-time ranges and Sobol indices of one output.
    pub fn sensitivity(&self, output: usize, settings: &ScanSettings) -> Result<Sensitivity> {
        self.check_output(output)?;
        let m = self.dim();
        let one_at_a_time = self.one_at_a_time(output, settings)?;
        let widths: Vec<f64> = one_at_a_time.iter().map(Interval::width).collect();
        let sum: f64 = widths.iter().sum();
        let width_shares = widths
            .iter()
            .map(|w| if sum > 0.0 { w / sum } else { 0.0 })
            .collect();
        let mut ranking: Vec<usize> = (0..m).collect();
        ranking.sort_by(|&a, &b| widths[b].total_cmp(&widths[a]).then(a.cmp(&b)));

        let a = self.legendre_coefficients(output)?;
        let (variance, main, total) = sobol_indices(&self.basis, &a, m);
        Ok(Sensitivity {
            output,
            one_at_a_time,
            widths,
            width_shares,
            ranking,
            mean: a[0],
            variance,
            main,
            total,
        })
    }

    /// The range of one output along each parameter alone, the others at the box centre.
    fn one_at_a_time(&self, output: usize, settings: &ScanSettings) -> Result<Vec<Interval>> {
        let m = self.dim();
        let mut ws = BoundsWorkspace::new(&self.basis);
        let mut ext = Extremes::new(m);
        let centre = self.bx.centre().to_vec();
        let mut lo = centre.clone();
        let mut hi = centre.clone();
        let mut one_at_a_time = Vec::with_capacity(m);
        for l in 0..m {
            lo.copy_from_slice(&centre);
            hi.copy_from_slice(&centre);
            lo[l] = self.bx.params()[l].lo;
            hi[l] = self.bx.params()[l].hi;
            self.sub_box_extremes_into(output, &lo, &hi, settings, &mut ws, &mut ext)?;
            one_at_a_time.push(ext.interval());
        }
        Ok(one_at_a_time)
    }
}

/// The variance and the main and total Sobol indices from the Legendre coefficients `a` of
/// `basis`: term `t` contributes `a_t² · Π_l 1/(2 j_l + 1)` to the variance, to the total index
/// of every parameter it involves and to the main index when it involves only one; `m` is the
/// number of parameters.
fn sobol_indices(basis: &Basis, a: &[f64], m: usize) -> (f64, Vec<f64>, Vec<f64>) {
    let mut variance = 0.0;
    let mut main = vec![0.0; m];
    let mut total = vec![0.0; m];
    for (t, &at) in a.iter().enumerate().skip(1) {
        let idx = basis.multi_index(t);
        let norm: f64 = idx
            .iter()
            .map(|&j| 1.0 / (2 * j as usize + 1) as f64)
            .product();
        let v = at * at * norm;
        variance += v;
        let nz = idx.iter().filter(|&&j| j > 0).count();
        for l in 0..m {
            if idx[l] > 0 {
                total[l] += v;
                if nz == 1 {
                    main[l] += v;
                }
            }
        }
    }
    if variance > 0.0 {
        main.iter_mut().for_each(|s| *s /= variance);
        total.iter_mut().for_each(|s| *s /= variance);
    }
    (variance, main, total)
}
