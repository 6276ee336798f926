//! Fitting a Chebyshev surrogate to model values at design points.
//!
//! **Quadrature** (paper eq. 18, Wu et al. 2013 eq. 14): on the Gauss–Chebyshev tensor grid with `n`
//! nodes per dimension (`φ_j = (2j−1)π/(2n)`),
//!
//! ```text
//! f_{i_1…i_m} = (2/n)^m Σ_{j_1…j_m} f(x_{j_1}, …, x_{j_m}) Π_l cos(i_l φ_{j_l})
//! p(x) = Σ_i 2^{−p(i)} f_i Π_l T_{i_l}(x_l),    p(i) = #{ l : i_l = 0 }
//! ```
//!
//! The stored coefficient is `c_i = 2^{−p(i)} f_i = Σ_j f(x_j) Π cos(i_l φ_{j_l}) / w_i` with
//! `w_i = Π_l (n if i_l = 0 else n/2)`. For `k ≤ n − 1` the discrete orthogonality of the nodes
//! (`Σ_j cos(aφ_j) cos(bφ_j) = w δ_ab`) makes this the least-squares solution on the grid, so a
//! polynomial with every index `≤ k` is reproduced exactly, and the hat matrix is
//! `h_pp = Σ_i A_pi² / w_i` (used for leave-one-out).
//!
//! **Least squares** (paper eq. 20, `ψ = (QᵀQ)⁻¹QᵀP`) in the Chebyshev basis (not monomials, for
//! conditioning): `A_pt = Π_l T_{i_tl}(x_pl)`, `A = QR` (Householder, nalgebra), `C = R⁻¹ QᵀF`.
//! All outputs share the factorisation (`F` is `N × q`). The hat diagonal is `h_pp = ‖Q_p‖²`.
//! A column with `|R_jj| < 1e-10 max |R|` is reported as [`IntervalError::RankDeficient`].

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::basis::{Basis, BasisScratch};
use super::boxes::ParamBox;
use super::design::{gauss_chebyshev_angle, Design, DesignKind};
use super::error::{IntervalError, Result};
use super::quality::{assess, exceeds, loo_max, warnings, FitWarning, OutputQuality};

/// Fitting method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum FitMethod {
    /// Quadrature on a Gauss–Chebyshev design with enough nodes, else least squares.
    #[default]
    Auto,
    /// Gauss–Chebyshev quadrature, eq. 18.
    Quadrature,
    /// Least squares in the Chebyshev basis, eq. 20.
    LeastSquares,
}

/// Fit settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitSettings {
    /// Method (default [`FitMethod::Auto`]).
    pub method: FitMethod,
    /// Warn when the estimated surrogate error exceeds this fraction of the output's range over
    /// the design (default 0.01, i.e. 1 %).
    pub warn_relative_error: f64,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            method: FitMethod::Auto,
            warn_relative_error: 0.01,
        }
    }
}

impl FitSettings {
    /// Checks the settings, naming the bad field.
    pub fn validate(&self) -> Result<()> {
        if !(self.warn_relative_error.is_finite() && self.warn_relative_error > 0.0) {
            return Err(IntervalError::InvalidSetting {
                name: "warn_relative_error",
                value: self.warn_relative_error,
                reason: "must be a positive finite fraction",
            });
        }
        Ok(())
    }
}

/// A fitted (or given) Chebyshev surrogate of `q` outputs over a box.
///
/// Serialisable (to cache a fit); deserialisation checks the coefficients against the basis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SurrogateWire", into = "SurrogateWire")]
pub struct Surrogate {
    pub(crate) bx: ParamBox,
    pub(crate) basis: Basis,
    pub(crate) outputs: usize,
    /// `outputs × terms`, output-major.
    pub(crate) coeffs: Vec<f64>,
    pub(crate) method: Option<FitMethod>,
    pub(crate) quality: Vec<OutputQuality>,
    pub(crate) warnings: Vec<FitWarning>,
}

/// Wire form of [`Surrogate`].
#[derive(Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct SurrogateWire {
    param_box: ParamBox,
    basis: Basis,
    coefficients: Vec<Vec<f64>>,
    method: Option<FitMethod>,
    quality: Vec<OutputQuality>,
    warnings: Vec<FitWarning>,
}

impl TryFrom<SurrogateWire> for Surrogate {
    type Error = IntervalError;
    fn try_from(w: SurrogateWire) -> Result<Self> {
        let mut s = Surrogate::from_coefficients(&w.param_box, &w.basis, &w.coefficients)?;
        s.method = w.method;
        s.quality = w.quality;
        s.warnings = w.warnings;
        Ok(s)
    }
}

impl From<Surrogate> for SurrogateWire {
    fn from(s: Surrogate) -> Self {
        let t = s.basis.len();
        SurrogateWire {
            coefficients: s.coeffs.chunks_exact(t).map(<[f64]>::to_vec).collect(),
            param_box: s.bx,
            basis: s.basis,
            method: s.method,
            quality: s.quality,
            warnings: s.warnings,
        }
    }
}

/// Fits a surrogate to `values[p]` = model outputs at design point `p` (physical point
/// `design.physical_point(p)`).
///
/// Errors name the offending point: [`IntervalError::ValueCountMismatch`],
/// [`IntervalError::NoOutputs`], [`IntervalError::OutputLengthMismatch`],
/// [`IntervalError::NonFiniteValue`]; method errors: [`IntervalError::TooFewNodes`],
/// [`IntervalError::TooFewPoints`], [`IntervalError::QuadratureNeedsGaussChebyshev`],
/// [`IntervalError::RankDeficient`].
pub fn fit(
    design: &Design,
    basis: &Basis,
    values: &[Vec<f64>],
    settings: &FitSettings,
) -> Result<Surrogate> {
    settings.validate()?;
    if basis.dim() != design.dim() {
        return Err(IntervalError::DimensionMismatch {
            what: "basis",
            expected: design.dim(),
            got: basis.dim(),
        });
    }
    let f = values_matrix(design, values)?;
    let method = resolve_method(settings.method, design, basis);
    let (a, coef, hat) = run_method(method, design, basis, &f)?;
    let resid = &f - &a * &coef;
    let q = f.ncols();
    let coeffs = output_major(&coef, q, basis.len());
    let bx = design.param_box().clone();
    let mut quality = assess(basis, &coeffs, &f, &resid, &hat);
    add_order_gains(method, design, basis, &f, settings, &mut quality)?;
    let warnings = warnings(&bx, basis, &quality, settings.warn_relative_error);
    Ok(Surrogate {
        bx,
        basis: basis.clone(),
        outputs: q,
        coeffs,
        method: Some(method),
        quality,
        warnings,
    })
}

/// The method `Auto` stands for: quadrature on a Gauss–Chebyshev design with more nodes than the
/// order, least squares otherwise; any other method is itself.
fn resolve_method(method: FitMethod, design: &Design, basis: &Basis) -> FitMethod {
    match method {
        FitMethod::Auto => match design.kind() {
            DesignKind::GaussChebyshev { nodes } if nodes > basis.order() => FitMethod::Quadrature,
            _ => FitMethod::LeastSquares,
        },
        m => m,
    }
}

/// The `t × q` coefficient matrix `coef` laid out output-major: entry `o * t + j` is `coef[(j, o)]`.
fn output_major(coef: &DMatrix<f64>, q: usize, t: usize) -> Vec<f64> {
    let mut coeffs = vec![0.0; q * t];
    for o in 0..q {
        for j in 0..t {
            coeffs[o * t + j] = coef[(j, o)];
        }
    }
    coeffs
}

/// For outputs above the warning threshold, refits them two orders lower and records the gain
/// of the last two orders (`order_gain` = lower-order LOO max / this order's LOO max), which
/// decides the suggestion.
fn add_order_gains(
    method: FitMethod,
    design: &Design,
    basis: &Basis,
    f: &DMatrix<f64>,
    settings: &FitSettings,
    quality: &mut [OutputQuality],
) -> Result<()> {
    let flagged: Vec<usize> = quality
        .iter()
        .filter(|qq| qq.loo_max.is_some() && exceeds(qq, settings.warn_relative_error))
        .map(|qq| qq.output)
        .collect();
    if flagged.is_empty() || basis.order() < 2 {
        return Ok(());
    }
    let low = Basis::new(
        basis.kind(),
        basis.dim(),
        basis.order().saturating_sub(2).max(1),
    )?;
    let fsub = f.select_columns(&flagged);
    let (al, cl, hl) = run_method(method, design, &low, &fsub)?;
    let rl = &fsub - &al * &cl;
    for (j, &o) in flagged.iter().enumerate() {
        let col: Vec<f64> = rl.column(j).iter().copied().collect();
        if let (Some(el), Some(ek)) = (loo_max(&col, &hl), quality[o].loo_max) {
            quality[o].order_gain = Some(if ek > 0.0 { el / ek } else { f64::INFINITY });
        }
    }
    Ok(())
}

/// Validates the values and packs them into an `N × q` matrix.
fn values_matrix(design: &Design, values: &[Vec<f64>]) -> Result<DMatrix<f64>> {
    if values.len() != design.len() {
        return Err(IntervalError::ValueCountMismatch {
            expected: design.len(),
            got: values.len(),
        });
    }
    let q = values[0].len();
    if q == 0 {
        return Err(IntervalError::NoOutputs {
            index: 0,
            point: design.physical_point(0),
        });
    }
    for (p, v) in values.iter().enumerate() {
        if v.len() != q {
            return Err(IntervalError::OutputLengthMismatch {
                index: p,
                point: design.physical_point(p),
                expected: q,
                got: v.len(),
            });
        }
        if let Some((o, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(IntervalError::NonFiniteValue {
                index: p,
                point: design.physical_point(p),
                output: o,
                value,
            });
        }
    }
    Ok(DMatrix::from_fn(values.len(), q, |p, o| values[p][o]))
}

type Fitted = (DMatrix<f64>, DMatrix<f64>, Vec<f64>);

fn run_method(
    method: FitMethod,
    design: &Design,
    basis: &Basis,
    f: &DMatrix<f64>,
) -> Result<Fitted> {
    match method {
        FitMethod::Quadrature => quadrature(design, basis, f),
        _ => least_squares(design, basis, f),
    }
}

/// Eq. 18 on a Gauss–Chebyshev grid. Returns (collocation matrix, coefficients `T × q`, hat
/// diagonal).
fn quadrature(design: &Design, basis: &Basis, f: &DMatrix<f64>) -> Result<Fitted> {
    let n = match design.kind() {
        DesignKind::GaussChebyshev { nodes } => nodes,
        k => {
            return Err(IntervalError::QuadratureNeedsGaussChebyshev { design: k.name() });
        }
    };
    let k = basis.order();
    if n < k + 1 {
        return Err(IntervalError::TooFewNodes { nodes: n, order: k });
    }
    let m = basis.dim();
    let k1 = k + 1;
    // cos(i φ_j), exact trigonometric form of T_i(x_j).
    let mut cosines = vec![0.0; n * k1];
    for j in 0..n {
        let phi = gauss_chebyshev_angle(j, n);
        for i in 0..k1 {
            cosines[j * k1 + i] = (i as f64 * phi).cos();
        }
    }
    let npts = design.len();
    let nt = basis.len();
    let mut a = DMatrix::<f64>::zeros(npts, nt);
    let mut node = vec![0usize; m];
    for p in 0..npts {
        // decode node indices (last parameter fastest)
        let mut r = p;
        for l in (0..m).rev() {
            node[l] = r % n;
            r /= n;
        }
        for t in 0..nt {
            let idx = basis.multi_index(t);
            let mut v = 1.0;
            for l in 0..m {
                v *= cosines[node[l] * k1 + idx[l] as usize];
            }
            a[(p, t)] = v;
        }
    }
    let w: Vec<f64> = (0..nt)
        .map(|t| {
            basis
                .multi_index(t)
                .iter()
                .map(|&i| if i == 0 { n as f64 } else { 0.5 * n as f64 })
                .product()
        })
        .collect();
    let mut coef = a.tr_mul(f);
    for t in 0..nt {
        let inv = 1.0 / w[t];
        coef.row_mut(t).scale_mut(inv);
    }
    let hat = (0..npts)
        .map(|p| (0..nt).map(|t| a[(p, t)] * a[(p, t)] / w[t]).sum())
        .collect();
    Ok((a, coef, hat))
}

/// Eq. 20 in the Chebyshev basis by Householder QR.
fn least_squares(design: &Design, basis: &Basis, f: &DMatrix<f64>) -> Result<Fitted> {
    let npts = design.len();
    let nt = basis.len();
    if npts < nt {
        return Err(IntervalError::TooFewPoints {
            points: npts,
            terms: nt,
            recommended: Design::recommended_points(basis, 1.5),
        });
    }
    let a = collocation_matrix(design, basis);
    let qr = a.clone().qr();
    let r = qr.r();
    let rmax = (0..nt).map(|j| r[(j, j)].abs()).fold(0.0, f64::max);
    for j in 0..nt {
        let rj = r[(j, j)].abs();
        if rj.is_nan() || rj <= 1e-10 * rmax {
            return Err(IntervalError::RankDeficient {
                column: j,
                r_min: rj,
                r_max: rmax,
            });
        }
    }
    let qm = qr.q();
    let qtf = qm.tr_mul(f);
    let coef = r
        .solve_upper_triangular(&qtf)
        .ok_or(IntervalError::RankDeficient {
            column: 0,
            r_min: 0.0,
            r_max: rmax,
        })?;
    let hat = (0..npts)
        .map(|p| (0..nt).map(|t| qm[(p, t)] * qm[(p, t)]).sum())
        .collect();
    Ok((a, coef, hat))
}

/// `A_pt = Π_l T_{i_tl}(x_pl)` at the design's unit points.
pub fn collocation_matrix(design: &Design, basis: &Basis) -> DMatrix<f64> {
    let npts = design.len();
    let nt = basis.len();
    let mut a = DMatrix::<f64>::zeros(npts, nt);
    let mut s = BasisScratch::new(basis.dim(), basis.order());
    let mut row = vec![0.0; nt];
    for p in 0..npts {
        basis.eval_basis(design.unit_point(p), &mut s, &mut row);
        for t in 0..nt {
            a[(p, t)] = row[t];
        }
    }
    a
}

impl Surrogate {
    /// Fits; see [`fit`].
    pub fn fit(
        design: &Design,
        basis: &Basis,
        values: &[Vec<f64>],
        settings: &FitSettings,
    ) -> Result<Self> {
        fit(design, basis, values, settings)
    }

    /// A surrogate from given coefficients (`coeffs[o]` has `basis.len()` entries, in the basis'
    /// term order). No quality information.
    pub fn from_coefficients(bx: &ParamBox, basis: &Basis, coeffs: &[Vec<f64>]) -> Result<Self> {
        if basis.dim() != bx.dim() {
            return Err(IntervalError::DimensionMismatch {
                what: "basis",
                expected: bx.dim(),
                got: basis.dim(),
            });
        }
        if coeffs.is_empty() {
            return Err(IntervalError::LengthMismatch {
                what: "coefficient vectors (at least one output)",
                expected: 1,
                got: 0,
            });
        }
        let t = basis.len();
        let mut flat = Vec::with_capacity(coeffs.len() * t);
        for (o, c) in coeffs.iter().enumerate() {
            if c.len() != t {
                return Err(IntervalError::LengthMismatch {
                    what: "coefficients of one output",
                    expected: t,
                    got: c.len(),
                });
            }
            if let Some((term, &value)) = c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(IntervalError::NonFiniteCoefficient {
                    output: o,
                    term,
                    value,
                });
            }
            flat.extend_from_slice(c);
        }
        Ok(Self {
            bx: bx.clone(),
            basis: basis.clone(),
            outputs: coeffs.len(),
            coeffs: flat,
            method: None,
            quality: Vec::new(),
            warnings: Vec::new(),
        })
    }

    /// The box the surrogate is valid on.
    pub fn param_box(&self) -> &ParamBox {
        &self.bx
    }
    /// The basis.
    pub fn basis(&self) -> &Basis {
        &self.basis
    }
    /// Number of outputs `q`.
    pub fn outputs(&self) -> usize {
        self.outputs
    }
    /// Number of parameters `m`.
    pub fn dim(&self) -> usize {
        self.bx.dim()
    }
    /// Method used for the fit (`None` when built from coefficients).
    pub fn method(&self) -> Option<FitMethod> {
        self.method
    }
    /// Coefficients of one output (basis term order; halving of eq. 18 already applied).
    pub fn coefficients(&self, output: usize) -> Result<&[f64]> {
        self.check_output(output)?;
        let t = self.basis.len();
        Ok(&self.coeffs[output * t..(output + 1) * t])
    }
    /// Per-output fit quality (empty when built from coefficients).
    pub fn quality(&self) -> &[OutputQuality] {
        &self.quality
    }
    /// Fit-quality warnings, in output order.
    pub fn warnings(&self) -> &[FitWarning] {
        &self.warnings
    }

    pub(crate) fn check_output(&self, output: usize) -> Result<()> {
        if output >= self.outputs {
            return Err(IntervalError::NoSuchOutput {
                output,
                outputs: self.outputs,
            });
        }
        Ok(())
    }

    #[inline]
    pub(crate) fn coeffs_of(&self, output: usize) -> &[f64] {
        let t = self.basis.len();
        &self.coeffs[output * t..(output + 1) * t]
    }
}
