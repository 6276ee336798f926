//! Bounds of the surrogate over its box and over sub-boxes.
//!
//! **Inclusion** (paper eqs. 24–25, Wu et al. 2013): since `|T_j(x)| ≤ 1` on [−1, 1],
//!
//! ```text
//! f̲ = c_0 − Σ_{i≠0} |c_i|,   f̄ = c_0 + Σ_{i≠0} |c_i|
//! ```
//!
//! Cheap, guaranteed for the polynomial, symmetric about `c_0`, and usually wide (wrapping): for
//! `x³ − 2x` on [−1.5, 1.5] at order 3 it gives ±1.3125 against the true ±1.0886621.
//!
//! **Scanning**: the polynomial is evaluated on a Chebyshev–Lobatto grid per dimension
//! (`u_s = cos(sπ/(G−1))`, mapped to the (sub-)box; both faces included, so every corner is a grid
//! point) by successive one-dimensional contractions of the dense coefficient tensor (or of the
//! index set's prefix tree, `prefix`, when that is cheaper), the best `starts` grid-local maxima (minima) are polished by a
//! projected Newton method (box constraints by an active set: a variable at a face whose gradient
//! points outwards is fixed; Cholesky on the free block, shifted by `τI` where it is indefinite;
//! projected-gradient fallback with Armijo back-tracking; written here because argmin's box
//! handling does not fit a 1–10 variable polish in the µs budget). Polishing only accepts
//! improvements, so the scan bound is a value the polynomial
//! takes: it lies inside the true range of the polynomial and inside the inclusion bound.
//!
//! **Sub-boxes** `[κ̲', κ̄'] ⊂ [κ̲, κ̄]` are handled by (a) scanning the sub-box directly (the
//! allocator's inner call, allocation-free with a [`BoundsWorkspace`]) and (b) re-expanding the
//! polynomial exactly on the sub-box and applying eqs. 24–25: with `x_l = α_l + β_l u_l`,
//! `T_i(α + βu) = Σ_{j≤i} M_ij T_j(u)` (recurrence in [`crate::interval::basis`]).
//!
//! **Half-width gradient**: for a sub-box centred at `c` with half-widths `t`, by the envelope
//! theorem
//!
//! ```text
//! ∂ max/∂t_l = ∂p/∂κ_l(κ*) · sign(κ*_l − c_l)  if κ*_l is on a face of the sub-box, else 0
//! ```
//!
//! (`κ*` = arg max; likewise for the minimum). For `t_l = 0` the one-sided derivative
//! `±|∂p/∂κ_l|` is returned. Units: output unit per parameter unit.

use serde::{Deserialize, Serialize};

use super::basis::{affine_matrix, Basis, BasisScratch};
use super::error::{IntervalError, Result};
use super::fit::Surrogate;

/// A closed interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// `hi − lo`.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }
    /// Whether `v ∈ [lo − tol, hi + tol]`.
    pub fn contains(&self, v: f64, tol: f64) -> bool {
        v >= self.lo - tol && v <= self.hi + tol
    }
}

/// Extremes of one output found by scanning, with the arg points in physical coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Extremes {
    /// Smallest value found.
    pub min: f64,
    /// Largest value found.
    pub max: f64,
    /// Where the minimum is taken (physical coordinates).
    pub argmin: Vec<f64>,
    /// Where the maximum is taken (physical coordinates).
    pub argmax: Vec<f64>,
}

impl Extremes {
    /// Buffers for `dim` parameters.
    pub fn new(dim: usize) -> Self {
        Self {
            min: f64::NAN,
            max: f64::NAN,
            argmin: vec![0.0; dim],
            argmax: vec![0.0; dim],
        }
    }
    /// `[min, max]`.
    pub fn interval(&self) -> Interval {
        Interval {
            lo: self.min,
            hi: self.max,
        }
    }
}

/// Bounds of one output over the fit box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputBounds {
    /// Output index.
    pub output: usize,
    /// Inclusion bound, eqs. 24–25.
    pub inclusion: Interval,
    /// Scan bound with arg points.
    pub scan: Extremes,
}

/// Bounds over a centred sub-box and their gradient with respect to the half-widths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CentredBounds {
    /// Scan extremes over the sub-box.
    pub extremes: Extremes,
    /// `∂ min/∂t_l` (output unit per parameter unit).
    pub dmin_dt: Vec<f64>,
    /// `∂ max/∂t_l` (output unit per parameter unit).
    pub dmax_dt: Vec<f64>,
}

impl CentredBounds {
    /// Buffers for `dim` parameters.
    pub fn new(dim: usize) -> Self {
        Self {
            extremes: Extremes::new(dim),
            dmin_dt: vec![0.0; dim],
            dmax_dt: vec![0.0; dim],
        }
    }
}

/// Which extreme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Extreme {
    /// The minimum.
    Min,
    /// The maximum.
    Max,
}

/// Scan settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScanSettings {
    /// Grid points per dimension per unit of order: `G = points_per_order · k + 1`, capped so that
    /// `G^m ≤ max_grid_points` (at least 2: the faces).
    pub points_per_order: usize,
    /// Cap on the grid size.
    pub max_grid_points: usize,
    /// Grid-local extrema polished per extreme.
    pub starts: usize,
    /// Newton iterations per polish.
    pub max_iterations: usize,
}

impl Default for ScanSettings {
    /// Thorough: `G = 4k + 1`, ≤ 20,000 grid points, 3 starts, 50 iterations.
    fn default() -> Self {
        Self {
            points_per_order: 4,
            max_grid_points: 20_000,
            starts: 3,
            max_iterations: 50,
        }
    }
}

impl ScanSettings {
    /// For the allocator's inner loop: `G = 3k + 1`, ≤ 2,500 grid points, 3 starts, 30
    /// iterations. (`G = 2k + 1` with 2 starts missed the global maximum of adversarial random
    /// polynomials on narrow sub-boxes in about 1 case in 1,000; this setting passed 3,000.)
    pub fn fast() -> Self {
        Self {
            points_per_order: 3,
            max_grid_points: 2_500,
            starts: 3,
            max_iterations: 30,
        }
    }

    /// Checks the settings, naming the bad field.
    pub fn validate(&self) -> Result<()> {
        let checks: [(&'static str, usize, usize); 4] = [
            ("points_per_order", self.points_per_order, 1),
            ("max_grid_points", self.max_grid_points, 2),
            ("starts", self.starts, 1),
            ("max_iterations", self.max_iterations, 1),
        ];
        for (name, v, min) in checks {
            if v < min {
                return Err(IntervalError::InvalidSetting {
                    name,
                    value: v as f64,
                    reason: "too small (points_per_order, starts, max_iterations >= 1; max_grid_points >= 2)",
                });
            }
        }
        Ok(())
    }

    /// Grid points per (non-degenerate) dimension for `m` parameters and order `k`.
    pub fn grid_per_dim(&self, m: usize, k: usize) -> usize {
        let target = self.points_per_order * k + 1;
        let cap = (self.max_grid_points as f64).powf(1.0 / m as f64).floor() as usize;
        // guard powf round-off
        let mut cap = cap.max(1);
        while cap > 1
            && cap
                .checked_pow(m as u32)
                .is_none_or(|v| v > self.max_grid_points)
        {
            cap -= 1;
        }
        while (cap + 1)
            .checked_pow(m as u32)
            .is_some_and(|v| v <= self.max_grid_points)
        {
            cap += 1;
        }
        target.min(cap).max(2)
    }
}

/// Reusable buffers: make one per thread and reuse it for every call (no allocation after the
/// first call of a given size).
#[derive(Debug, Clone)]
pub struct BoundsWorkspace {
    pub(crate) dim: usize,
    pub(crate) order: usize,
    pub(crate) s: BasisScratch,
    pub(crate) ulo: Vec<f64>,
    pub(crate) uhi: Vec<f64>,
    pub(crate) plo: Vec<f64>,
    pub(crate) phi: Vec<f64>,
    pub(crate) x: Vec<f64>,
    pub(crate) xn: Vec<f64>,
    pub(crate) g: Vec<f64>,
    pub(crate) h: Vec<f64>,
    pub(crate) d: Vec<f64>,
    pub(crate) chol: Vec<f64>,
    pub(crate) free: Vec<usize>,
    pub(crate) gsize: Vec<usize>,
    pub(crate) gpts: Vec<f64>,
    pub(crate) vtab: Vec<f64>,
    pub(crate) dense: Vec<f64>,
    pub(crate) buf_a: Vec<f64>,
    pub(crate) buf_b: Vec<f64>,
    pub(crate) cand_max: Vec<(f64, usize)>,
    pub(crate) mask_max: Vec<u8>,
    pub(crate) mask_min: Vec<u8>,
    pub(crate) cand_min: Vec<(f64, usize)>,
    pub(crate) mats: Vec<f64>,
    pub(crate) tc: Vec<f64>,
    pub(crate) tt: Vec<f64>,
}

impl BoundsWorkspace {
    /// Workspace for a basis.
    pub fn new(basis: &Basis) -> Self {
        let m = basis.dim();
        let k1 = basis.order() + 1;
        let nt = basis.len();
        Self {
            dim: m,
            order: basis.order(),
            s: basis.scratch(),
            ulo: vec![0.0; m],
            uhi: vec![0.0; m],
            plo: vec![0.0; m],
            phi: vec![0.0; m],
            x: vec![0.0; m],
            xn: vec![0.0; m],
            g: vec![0.0; m],
            h: vec![0.0; m * m],
            d: vec![0.0; m],
            chol: vec![0.0; m * m],
            free: Vec::with_capacity(m),
            gsize: vec![0; m],
            gpts: Vec::new(),
            vtab: Vec::new(),
            dense: Vec::new(),
            buf_a: Vec::new(),
            buf_b: Vec::new(),
            cand_max: Vec::new(),
            mask_max: Vec::new(),
            mask_min: Vec::new(),
            cand_min: Vec::new(),
            mats: vec![0.0; m * k1 * k1],
            tc: vec![0.0; nt],
            tt: vec![0.0; nt],
        }
    }

    pub(crate) fn check(&self, basis: &Basis) -> Result<()> {
        if self.dim != basis.dim() || self.order != basis.order() || self.tc.len() != basis.len() {
            return Err(IntervalError::DimensionMismatch {
                what: "workspace (made for another surrogate)",
                expected: basis.dim(),
                got: self.dim,
            });
        }
        Ok(())
    }
}

/// Inclusion bound of a coefficient vector (term 0 is the constant).
#[inline]
pub fn inclusion_of(coeffs: &[f64]) -> Interval {
    let c0 = coeffs[0];
    let r: f64 = coeffs[1..].iter().map(|c| c.abs()).sum();
    Interval {
        lo: c0 - r,
        hi: c0 + r,
    }
}

impl Surrogate {
    /// A workspace sized for this surrogate.
    pub fn workspace(&self) -> BoundsWorkspace {
        BoundsWorkspace::new(&self.basis)
    }

    /// Inclusion bound over the fit box (eqs. 24–25).
    pub fn inclusion(&self, output: usize) -> Result<Interval> {
        self.check_output(output)?;
        Ok(inclusion_of(self.coeffs_of(output)))
    }

    /// Inclusion and scan bounds of one output over the fit box.
    pub fn bounds(&self, output: usize, settings: &ScanSettings) -> Result<OutputBounds> {
        let mut ws = self.workspace();
        self.bounds_with(output, settings, &mut ws)
    }

    /// As [`Surrogate::bounds`], with a caller's workspace.
    pub fn bounds_with(
        &self,
        output: usize,
        settings: &ScanSettings,
        ws: &mut BoundsWorkspace,
    ) -> Result<OutputBounds> {
        let inclusion = self.inclusion(output)?;
        let mut scan = Extremes::new(self.dim());
        let lo = self.bx.lower();
        let hi = self.bx.upper();
        self.sub_box_extremes_into(output, &lo, &hi, settings, ws, &mut scan)?;
        Ok(OutputBounds {
            output,
            inclusion,
            scan,
        })
    }

    /// Bounds of every output over the fit box, in parallel over outputs (rayon), collected in
    /// output order; each output is computed serially, so the result does not depend on the
    /// number of threads.
    pub fn bounds_all(&self, settings: &ScanSettings) -> Result<Vec<OutputBounds>> {
        let lo = self.bx.lower();
        let hi = self.bx.upper();
        self.sub_box_bounds_all(&lo, &hi, settings)
    }

    /// Inclusion (re-expanded) and scan bounds of every output over a sub-box, in parallel.
    pub fn sub_box_bounds_all(
        &self,
        lo: &[f64],
        hi: &[f64],
        settings: &ScanSettings,
    ) -> Result<Vec<OutputBounds>> {
        use rayon::prelude::*;
        settings.validate()?;
        // Validate once up front so that every error is reported the same way.
        let mut ws = self.workspace();
        self.bx.sub_box_to_unit(lo, hi, &mut ws.ulo, &mut ws.uhi)?;
        (0..self.outputs)
            .into_par_iter()
            .map_init(
                || self.workspace(),
                |ws, o| {
                    let inclusion = self.sub_box_inclusion(o, lo, hi, ws)?;
                    let mut scan = Extremes::new(self.dim());
                    self.sub_box_extremes_into(o, lo, hi, settings, ws, &mut scan)?;
                    Ok(OutputBounds {
                        output: o,
                        inclusion,
                        scan,
                    })
                },
            )
            .collect()
    }

    /// Inclusion bound (eqs. 24–25) of the polynomial re-expanded exactly on the sub-box
    /// `[lo, hi]` (physical). Guaranteed to contain the polynomial's range on the sub-box (so the
    /// sub-box scan bound); usually much tighter than the fit-box inclusion bound.
    pub fn sub_box_inclusion(
        &self,
        output: usize,
        lo: &[f64],
        hi: &[f64],
        ws: &mut BoundsWorkspace,
    ) -> Result<Interval> {
        self.check_output(output)?;
        ws.check(&self.basis)?;
        self.bx.sub_box_to_unit(lo, hi, &mut ws.ulo, &mut ws.uhi)?;
        self.re_expand_unit(output, ws);
        Ok(inclusion_of(&ws.tc))
    }

    /// Re-expands output `output` on the unit sub-box in `ws.ulo/uhi`; result in `ws.tc`.
    fn re_expand_unit(&self, output: usize, ws: &mut BoundsWorkspace) {
        let k = self.basis.order();
        let k1 = k + 1;
        for l in 0..self.dim() {
            let alpha = 0.5 * (ws.ulo[l] + ws.uhi[l]);
            let beta = 0.5 * (ws.uhi[l] - ws.ulo[l]);
            affine_matrix(alpha, beta, k, &mut ws.mats[l * k1 * k1..(l + 1) * k1 * k1]);
        }
        let c = self.coeffs_of(output);
        self.basis.transform(c, &ws.mats, &mut ws.tc, &mut ws.tt);
    }

    /// A new surrogate on the sub-box `[lo, hi]` (non-degenerate), exactly equal to this one there.
    pub fn restrict(&self, lo: &[f64], hi: &[f64]) -> Result<Surrogate> {
        let params: Vec<_> = self
            .bx
            .params()
            .iter()
            .enumerate()
            .map(|(i, p)| {
                (
                    p.name.clone(),
                    lo.get(i).copied().unwrap_or(f64::NAN),
                    hi.get(i).copied().unwrap_or(f64::NAN),
                )
            })
            .collect();
        let mut ws = self.workspace();
        self.bx.sub_box_to_unit(lo, hi, &mut ws.ulo, &mut ws.uhi)?;
        let sub = super::boxes::ParamBox::new(params)?;
        let mut coeffs = Vec::with_capacity(self.outputs);
        for o in 0..self.outputs {
            self.re_expand_unit(o, &mut ws);
            coeffs.push(ws.tc.clone());
        }
        Surrogate::from_coefficients(&sub, &self.basis, &coeffs)
    }

    /// Scan extremes of one output over the sub-box `[lo, hi]` (physical; degenerate intervals
    /// allowed), written into `out` (made by [`Extremes::new`]). Allocation-free once `ws` has
    /// grown to the grid size.
    pub fn sub_box_extremes_into(
        &self,
        output: usize,
        lo: &[f64],
        hi: &[f64],
        settings: &ScanSettings,
        ws: &mut BoundsWorkspace,
        out: &mut Extremes,
    ) -> Result<()> {
        self.check_output(output)?;
        ws.check(&self.basis)?;
        settings.validate()?;
        if out.argmin.len() != self.dim() || out.argmax.len() != self.dim() {
            return Err(IntervalError::LengthMismatch {
                what: "Extremes buffers (use Extremes::new(dim))",
                expected: self.dim(),
                got: out.argmin.len().min(out.argmax.len()),
            });
        }
        self.bx.sub_box_to_unit(lo, hi, &mut ws.ulo, &mut ws.uhi)?;
        scan_unit(&self.basis, self.coeffs_of(output), settings, ws, out);
        // to physical
        let (c, r) = (self.bx.centre(), self.bx.radius());
        // A unit coordinate on a face maps to exactly that face of the physical sub-box.
        let phys = |l: usize, u: f64, ws: &BoundsWorkspace| {
            if u <= ws.ulo[l] {
                lo[l]
            } else if u >= ws.uhi[l] {
                hi[l]
            } else {
                (c[l] + r[l] * u).clamp(lo[l], hi[l])
            }
        };
        for l in 0..self.dim() {
            out.argmin[l] = phys(l, out.argmin[l], ws);
            out.argmax[l] = phys(l, out.argmax[l], ws);
        }
        Ok(())
    }

    /// Scan extremes of one output over a sub-box (allocating convenience).
    pub fn sub_box_extremes(
        &self,
        output: usize,
        lo: &[f64],
        hi: &[f64],
        settings: &ScanSettings,
    ) -> Result<Extremes> {
        let mut ws = self.workspace();
        let mut out = Extremes::new(self.dim());
        self.sub_box_extremes_into(output, lo, hi, settings, &mut ws, &mut out)?;
        Ok(out)
    }

    /// The allocator's inner call: extremes over the sub-box `centre ± half_widths` and their
    /// gradients with respect to the half-widths (see the module docs). Allocation-free with a
    /// reused `ws` and `out` (made by [`CentredBounds::new`]).
    pub fn centred_bounds_into(
        &self,
        output: usize,
        centre: &[f64],
        half_widths: &[f64],
        settings: &ScanSettings,
        ws: &mut BoundsWorkspace,
        out: &mut CentredBounds,
    ) -> Result<()> {
        ws.check(&self.basis)?;
        self.bx.check_len("centre", centre.len())?;
        self.bx.check_len("half-widths", half_widths.len())?;
        if out.dmin_dt.len() != self.dim() || out.dmax_dt.len() != self.dim() {
            return Err(IntervalError::LengthMismatch {
                what: "CentredBounds buffers (use CentredBounds::new(dim))",
                expected: self.dim(),
                got: out.dmin_dt.len().min(out.dmax_dt.len()),
            });
        }
        self.centred_sub_box(centre, half_widths, ws)?;
        let plo = std::mem::take(&mut ws.plo);
        let phi = std::mem::take(&mut ws.phi);
        let res = self.sub_box_extremes_into(output, &plo, &phi, settings, ws, &mut out.extremes);
        ws.plo = plo;
        ws.phi = phi;
        res?;
        let CentredBounds {
            extremes,
            dmin_dt,
            dmax_dt,
        } = out;
        self.gradient_core(
            output,
            centre,
            half_widths,
            &extremes.argmax,
            Extreme::Max,
            ws,
            dmax_dt,
        );
        self.gradient_core(
            output,
            centre,
            half_widths,
            &extremes.argmin,
            Extreme::Min,
            ws,
            dmin_dt,
        );
        Ok(())
    }

    /// The sub-box `centre ± half_widths` into `ws.plo`/`ws.phi`; errors name the parameter of a
    /// non-finite centre or half-width, or a negative half-width.
    fn centred_sub_box(
        &self,
        centre: &[f64],
        half_widths: &[f64],
        ws: &mut BoundsWorkspace,
    ) -> Result<()> {
        for l in 0..self.dim() {
            let t = half_widths[l];
            if !t.is_finite() || !centre[l].is_finite() {
                return Err(IntervalError::NonFiniteParameter {
                    param: self.bx.params()[l].name.clone(),
                    index: l,
                    what: if t.is_finite() {
                        "centre"
                    } else {
                        "half-width"
                    },
                    value: if t.is_finite() { centre[l] } else { t },
                });
            }
            if t < 0.0 {
                return Err(IntervalError::NegativeDeviation {
                    param: self.bx.params()[l].name.clone(),
                    index: l,
                    what: "half-width",
                    value: t,
                });
            }
            ws.plo[l] = centre[l] - t;
            ws.phi[l] = centre[l] + t;
        }
        Ok(())
    }

    /// Gradient of the sub-box maximum (or minimum) with respect to the half-widths `t` of the
    /// sub-box `centre ± t`, given its arg point (physical): `∂p/∂κ_l(arg)·sign(arg_l − c_l)` on a
    /// face, 0 inside, `±|∂p/∂κ_l|` for `t_l = 0`.
    #[allow(clippy::too_many_arguments)]
    pub fn half_width_gradient(
        &self,
        output: usize,
        centre: &[f64],
        half_widths: &[f64],
        arg: &[f64],
        extreme: Extreme,
        ws: &mut BoundsWorkspace,
        out: &mut [f64],
    ) -> Result<()> {
        self.check_output(output)?;
        ws.check(&self.basis)?;
        self.bx.check_len("centre", centre.len())?;
        self.bx.check_len("half-widths", half_widths.len())?;
        self.bx.check_len("arg point", arg.len())?;
        self.bx.check_len("gradient output", out.len())?;
        self.gradient_core(output, centre, half_widths, arg, extreme, ws, out);
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn gradient_core(
        &self,
        output: usize,
        centre: &[f64],
        half_widths: &[f64],
        arg: &[f64],
        extreme: Extreme,
        ws: &mut BoundsWorkspace,
        out: &mut [f64],
    ) {
        let m = self.dim();
        self.bx.to_unit_into(arg, &mut ws.x);
        for l in 0..m {
            ws.x[l] = ws.x[l].clamp(-1.0, 1.0);
        }
        self.basis
            .eval_grad(self.coeffs_of(output), &ws.x, &mut ws.s, &mut ws.g);
        let r = self.bx.radius();
        for l in 0..m {
            let dp = ws.g[l] / r[l];
            let t = half_widths[l];
            let d = arg[l] - centre[l];
            let tol = 1e-9 * r[l];
            out[l] = if t <= tol {
                match extreme {
                    Extreme::Max => dp.abs(),
                    Extreme::Min => -dp.abs(),
                }
            } else if d.abs() >= t - tol {
                dp * d.signum()
            } else {
                0.0
            };
        }
    }
}

/// Scan + polish in unit coordinates over `ws.ulo..ws.uhi`. Arg points are written in unit
/// coordinates.
fn scan_unit(
    basis: &Basis,
    c: &[f64],
    settings: &ScanSettings,
    ws: &mut BoundsWorkspace,
    out: &mut Extremes,
) {
    let g_nd = settings.grid_per_dim(basis.dim(), basis.order());
    let total = tabulate_grid(basis, g_nd, ws);
    evaluate_grid(basis, c, ws, total);
    grid_local_extrema(basis.dim(), settings.starts, ws, total);
    let scale: f64 = c
        .iter()
        .map(|v| v.abs())
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    for kind in [Extreme::Max, Extreme::Min] {
        polish_starts(basis, c, settings, kind, scale, ws, out);
    }
}

/// The grid: `g_nd` Chebyshev–Lobatto points per non-degenerate dimension (one for a degenerate
/// interval) into `ws.gsize`/`ws.gpts`, and their `T_j` tables into `ws.vtab`. Returns the number
/// of grid points.
fn tabulate_grid(basis: &Basis, g_nd: usize, ws: &mut BoundsWorkspace) -> usize {
    let m = basis.dim();
    let k1 = basis.order() + 1;
    let mut total = 1usize;
    let mut offs = 0usize;
    for l in 0..m {
        ws.gsize[l] = if ws.uhi[l] > ws.ulo[l] { g_nd } else { 1 };
        total *= ws.gsize[l];
        offs += ws.gsize[l];
    }
    ws.gpts.resize(offs, 0.0);
    ws.vtab.resize(offs * k1, 0.0);
    let mut o = 0;
    for l in 0..m {
        let gl = ws.gsize[l];
        let (a, b) = (ws.ulo[l], ws.uhi[l]);
        for s in 0..gl {
            let u = if gl == 1 || s == 0 {
                a
            } else if s == gl - 1 {
                b
            } else {
                // Chebyshev–Lobatto, ascending
                let t = -(s as f64 * std::f64::consts::PI / (gl - 1) as f64).cos();
                (0.5 * (a + b) + 0.5 * (b - a) * t).clamp(a, b)
            };
            ws.gpts[o + s] = u;
            super::basis::chebyshev_t(u, &mut ws.vtab[(o + s) * k1..(o + s + 1) * k1]);
        }
        o += gl;
    }
    total
}

/// Grid values into `ws.buf_a`: the dense contraction where it beats term-by-term summation (the
/// rule it was chosen by before the prefix tree existed, kept so that those scans stay
/// bit-identical), else sum factorisation over the prefix tree (never dearer than term by term).
fn evaluate_grid(basis: &Basis, c: &[f64], ws: &mut BoundsWorkspace, total: usize) {
    let m = basis.dim();
    let k1 = basis.order() + 1;
    let dense_len = k1.checked_pow(m as u32).unwrap_or(usize::MAX);
    let mut cost_dense = 0f64;
    let mut pre = 1f64;
    for l in 0..m {
        let gl = ws.gsize[l] as f64;
        cost_dense += pre * gl * (k1 as f64).powi((m - l) as i32);
        pre *= gl;
    }
    let cost_terms = total as f64 * basis.len() as f64 * m as f64;
    if dense_len <= (1 << 20) && cost_dense <= cost_terms {
        grid_dense(basis, c, ws, total);
    } else {
        grid_tree(basis, c, ws, total);
    }
}

/// Grid-local extrema (no axis neighbour larger, resp. smaller), the best `starts` of each kind
/// into `ws.cand_max` and `ws.cand_min`, by vectorisable passes, one per axis over the layout
/// (outer, `G_l`, inner).
fn grid_local_extrema(m: usize, starts: usize, ws: &mut BoundsWorkspace, total: usize) {
    ws.cand_max.clear();
    ws.cand_min.clear();
    ws.mask_max.clear();
    ws.mask_max.resize(total, 1);
    ws.mask_min.clear();
    ws.mask_min.resize(total, 1);
    let vals = &ws.buf_a[..total];
    let mut inner = 1usize;
    for l in (0..m).rev() {
        let gl = ws.gsize[l];
        let outer = total / (gl * inner);
        for a in 0..outer {
            let base = a * gl * inner;
            for g in 1..gl {
                let cur = base + g * inner;
                let prev = cur - inner;
                let (vp, vc) = (&vals[prev..cur], &vals[cur..cur + inner]);
                let (mx_prev, mx_cur) = ws.mask_max[prev..cur + inner].split_at_mut(inner);
                let (mn_prev, mn_cur) = ws.mask_min[prev..cur + inner].split_at_mut(inner);
                for j in 0..inner {
                    let (x, y) = (vp[j], vc[j]);
                    // y ≥ x keeps y a max candidate and x a min candidate, and vice versa
                    mx_cur[j] &= (y >= x) as u8;
                    mn_prev[j] &= (x <= y) as u8;
                    mx_prev[j] &= (x >= y) as u8;
                    mn_cur[j] &= (y <= x) as u8;
                }
            }
        }
        inner *= gl;
    }
    for p in 0..total {
        if ws.mask_max[p] != 0 {
            push_best(&mut ws.cand_max, starts, vals[p], p, true);
        }
        if ws.mask_min[p] != 0 {
            push_best(&mut ws.cand_min, starts, vals[p], p, false);
        }
    }
}

/// Polishes every start of one kind and writes the best value and its arg point into `out`.
fn polish_starts(
    basis: &Basis,
    c: &[f64],
    settings: &ScanSettings,
    kind: Extreme,
    scale: f64,
    ws: &mut BoundsWorkspace,
    out: &mut Extremes,
) {
    let sign = match kind {
        Extreme::Max => -1.0,
        Extreme::Min => 1.0,
    };
    let ncand = match kind {
        Extreme::Max => ws.cand_max.len(),
        Extreme::Min => ws.cand_min.len(),
    };
    let mut best = f64::INFINITY; // of sign·p
    for ci in 0..ncand {
        let (_, p) = match kind {
            Extreme::Max => ws.cand_max[ci],
            Extreme::Min => ws.cand_min[ci],
        };
        grid_point(basis.dim(), p, ws);
        let v = polish(basis, c, sign, settings.max_iterations, scale, ws);
        if v < best {
            best = v;
            let dst = match kind {
                Extreme::Max => &mut out.argmax,
                Extreme::Min => &mut out.argmin,
            };
            dst.copy_from_slice(&ws.x);
        }
    }
    match kind {
        Extreme::Max => out.max = -best,
        Extreme::Min => out.min = best,
    }
}

/// Grid point `p` (last dimension fastest) into `ws.x`.
fn grid_point(m: usize, p: usize, ws: &mut BoundsWorkspace) {
    let mut r = p;
    let mut off = ws.gpts.len();
    for l in (0..m).rev() {
        let gl = ws.gsize[l];
        off -= gl;
        ws.x[l] = ws.gpts[off + r % gl];
        r /= gl;
    }
}

fn push_best(list: &mut Vec<(f64, usize)>, cap: usize, v: f64, p: usize, larger: bool) {
    let better = |a: f64, b: f64| if larger { a > b } else { a < b };
    if list.len() == cap {
        if !better(v, list[cap - 1].0) {
            return;
        }
        list.pop();
    }
    let pos = list
        .iter()
        .position(|&(w, _)| better(v, w))
        .unwrap_or(list.len());
    list.insert(pos, (v, p));
}

/// Grid values by successive contractions of the dense coefficient tensor; result in `buf_a`.
fn grid_dense(basis: &Basis, c: &[f64], ws: &mut BoundsWorkspace, total: usize) {
    let m = basis.dim();
    let k1 = basis.order() + 1;
    fill_dense(basis, c, &mut ws.dense, k1);
    // shapes: (P, K, R) -> (P, G, R)
    let mut cur_is_dense = true;
    let mut pre = 1usize;
    let mut off = 0usize;
    for l in 0..m {
        let gl = ws.gsize[l];
        let rest = k1.pow((m - l - 1) as u32);
        let new_len = pre * gl * rest;
        let (src, dst): (&[f64], &mut Vec<f64>) = if cur_is_dense {
            (&ws.dense, &mut ws.buf_a)
        } else if l % 2 == 1 {
            (&ws.buf_a, &mut ws.buf_b)
        } else {
            (&ws.buf_b, &mut ws.buf_a)
        };
        // ping-pong: dense -> a -> b -> a ...
        dst.clear();
        dst.resize(new_len, 0.0);
        let vt = &ws.vtab[off * k1..(off + gl) * k1];
        contract_axis(src, dst, vt, Contraction { pre, gl, k1, rest });
        cur_is_dense = false;
        pre *= gl;
        off += gl;
    }
    debug_assert_eq!(pre, total);
    // Result is in buf_a if m is odd (dense->a, a->b, b->a ...), in buf_b if m is even.
    if m.is_multiple_of(2) {
        std::mem::swap(&mut ws.buf_a, &mut ws.buf_b);
    }
}

/// Scatters the coefficients `c` into the dense `k1^m` tensor `dense` (row-major over the
/// multi-index, zero where the basis has no term).
fn fill_dense(basis: &Basis, c: &[f64], dense: &mut Vec<f64>, k1: usize) {
    let dense_len = k1.pow(basis.dim() as u32);
    dense.clear();
    dense.resize(dense_len, 0.0);
    for (t, &ct) in c.iter().enumerate() {
        let idx = basis.multi_index(t);
        let mut d = 0usize;
        for &i in idx {
            d = d * k1 + i as usize;
        }
        dense[d] = ct;
    }
}

/// Shape of one contraction step of [`grid_dense`]: `(pre, k1, rest) -> (pre, gl, rest)`.
#[derive(Clone, Copy)]
struct Contraction {
    pre: usize,
    gl: usize,
    k1: usize,
    rest: usize,
}

/// Contracts one axis of `src` (shape `(pre, k1, rest)`) with the `gl × k1` value table `vt`
/// into the zeroed `dst` (shape `(pre, gl, rest)`).
fn contract_axis(src: &[f64], dst: &mut [f64], vt: &[f64], shape: Contraction) {
    let Contraction { pre, gl, k1, rest } = shape;
    if rest == 1 {
        // last axis: one dot product of length K per output entry
        for a in 0..pre {
            let inp = &src[a * k1..(a + 1) * k1];
            let out = &mut dst[a * gl..(a + 1) * gl];
            for (g, o) in out.iter_mut().enumerate() {
                let vrow = &vt[g * k1..(g + 1) * k1];
                *o = inp.iter().zip(vrow).map(|(x, v)| x * v).sum();
            }
        }
    } else {
        for a in 0..pre {
            let blk = &src[a * k1 * rest..(a + 1) * k1 * rest];
            for g in 0..gl {
                let vrow = &vt[g * k1..(g + 1) * k1];
                let out = &mut dst[(a * gl + g) * rest..(a * gl + g + 1) * rest];
                for (i, &vi) in vrow.iter().enumerate() {
                    let inp = &blk[i * rest..(i + 1) * rest];
                    for (o, &x) in out.iter_mut().zip(inp) {
                        *o += vi * x;
                    }
                }
            }
        }
    }
}

/// Grid values by sum factorisation over the basis's prefix tree (`prefix`); result in
/// `buf_a`.
fn grid_tree(basis: &Basis, c: &[f64], ws: &mut BoundsWorkspace, total: usize) {
    let m = basis.dim();
    basis.prefix_tree().grid_values(
        c,
        &ws.gsize[..m],
        &ws.vtab,
        basis.order() + 1,
        &mut ws.buf_a,
        &mut ws.buf_b,
    );
    debug_assert_eq!(ws.buf_a.len(), total);
}

/// Projected Newton polish of `sign·p` (minimised) from `ws.x` within `[ws.ulo, ws.uhi]`.
/// Returns `sign·p` at the final point (never larger than at the start by more than `ρ`, below).
///
/// Stops at the first of: the projected gradient below `10⁻¹⁴·Σ|c_i|`; a positive definite free block whose Newton
/// decrement `λ² = g_Fᵀ H_FF⁻¹ g_F` has `λ²/2`, the decrease the quadratic model promises, below
/// the value's resolution `ρ = ε·Σ|c_i|` (after one last full step, [`full_step`]:
/// Boyd & Vandenberghe, *Convex Optimization*, §9.5.1); no step that lowers the value; `max_iter`
/// iterations. Without the decrement test a point already minimal to round-off kept iterating on
/// rounding noise where the curvature is small (the gradient stays far above its threshold there
/// while `λ²` is at 10⁻¹⁹), each iteration a Hessian and up to 80 line-search evaluations.
fn polish(
    basis: &Basis,
    c: &[f64],
    sign: f64,
    max_iter: usize,
    scale: f64,
    ws: &mut BoundsWorkspace,
) -> f64 {
    let m = basis.dim();
    let tol = 1e-14 * scale;
    let resolution = f64::EPSILON * scale;
    // The gradient pass first (no Hessian at a grid point that satisfies the KKT conditions, the
    // common case for monotone responses); after a step the Hessian pass gives the value (bit for
    // bit the gradient pass's) and the gradient too.
    let mut fx = sign * basis.eval_grad(c, &ws.x, &mut ws.s, &mut ws.g);
    scale_grad(sign, ws);
    let mut hessian_at_x = false;
    for _ in 0..max_iter {
        if free_variables(m, ws) <= tol {
            break;
        }
        if !hessian_at_x {
            fx = value_grad_hess(basis, c, sign, ws);
        }
        let mut accepted = false;
        match newton_direction(m, ws) {
            Some(shift) if shift == 0.0 && newton_decrease(ws) <= resolution => {
                full_step(basis, c, sign, &mut fx, ws, resolution);
                break;
            }
            Some(_) => accepted = line_search(basis, c, sign, &mut fx, ws, 1.0, resolution),
            None => {}
        }
        if !accepted {
            steepest_descent_direction(m, ws);
            let step = steepest_descent_step(m, ws);
            accepted = line_search(basis, c, sign, &mut fx, ws, step, resolution);
        }
        if !accepted {
            break;
        }
        fx = value_grad_hess(basis, c, sign, ws);
        hessian_at_x = true;
    }
    fx
}

/// `sign·p`, with its gradient and Hessian into `ws.g` and `ws.h`, at `ws.x`.
fn value_grad_hess(basis: &Basis, c: &[f64], sign: f64, ws: &mut BoundsWorkspace) -> f64 {
    let v = basis.eval_hess(c, &ws.x, &mut ws.s, &mut ws.g, &mut ws.h);
    scale_grad(sign, ws);
    if sign != 1.0 {
        ws.h.iter_mut().for_each(|v| *v *= sign);
    }
    sign * v
}

/// Active set of the projected method into `ws.free`: the variables of a non-degenerate interval
/// except those at a face whose gradient points outwards. Returns the projected gradient's size
/// `max_F |g_l|·(b_l − a_l)/2`.
fn free_variables(m: usize, ws: &mut BoundsWorkspace) -> f64 {
    ws.free.clear();
    let mut pg: f64 = 0.0;
    for l in 0..m {
        let (a, b, x, g) = (ws.ulo[l], ws.uhi[l], ws.x[l], ws.g[l]);
        if b <= a || (x <= a && g > 0.0) || (x >= b && g < 0.0) {
            continue;
        }
        ws.free.push(l);
        pg = pg.max(g.abs() * 0.5 * (b - a));
    }
    pg
}

/// `λ²/2 = −g·d/2` for the Newton direction `d` in `ws.d`: the decrease of the quadratic model
/// at its minimum on the free variables.
fn newton_decrease(ws: &BoundsWorkspace) -> f64 {
    -0.5 * ws.free.iter().map(|&l| ws.g[l] * ws.d[l]).sum::<f64>()
}

/// `ws.d = −g` on the free variables, 0 elsewhere.
fn steepest_descent_direction(m: usize, ws: &mut BoundsWorkspace) {
    ws.d[..m].iter_mut().for_each(|v| *v = 0.0);
    for &l in &ws.free {
        ws.d[l] = -ws.g[l];
    }
}

/// First trial step along `d = −g_F`: the model minimiser `gᵀg / gᵀHg` where the curvature along
/// `d` is positive, else `2/max|g_F|` (a move of 2 in the largest component: the unit box's width).
fn steepest_descent_step(m: usize, ws: &BoundsWorkspace) -> f64 {
    let mut gg = 0.0;
    let mut ghg = 0.0;
    for &l in &ws.free {
        gg += ws.g[l] * ws.g[l];
        for &q in &ws.free {
            ghg += ws.d[l] * ws.h[l * m + q] * ws.d[q];
        }
    }
    let gmax = ws.free.iter().map(|&l| ws.g[l].abs()).fold(0.0, f64::max);
    if ghg > 0.0 {
        gg / ghg
    } else {
        2.0 / gmax
    }
}

fn scale_grad(sign: f64, ws: &mut BoundsWorkspace) {
    if sign != 1.0 {
        ws.g.iter_mut().for_each(|v| *v *= sign);
    }
}

/// Newton direction on the free variables by Cholesky of the free Hessian block `H_FF + τI`, with
/// `τ = 0` first and, while the block is not positive definite, `τ = 10⁻³·max|H_FF|` doubled until
/// it is (Nocedal & Wright, *Numerical Optimization*, 2nd ed., Algorithm 3.3). Without the shift an
/// indefinite block (a saddle, or a valley with slight negative curvature whose minimum lies on a
/// face) left only projected steepest descent, which zig-zags across the valley and used up the
/// iteration budget far from the minimum. Returns the shift `τ` used, `None` when no shift gives a
/// finite direction.
fn newton_direction(m: usize, ws: &mut BoundsWorkspace) -> Option<f64> {
    let nf = ws.free.len();
    let hmax = ws
        .free
        .iter()
        .flat_map(|&la| ws.free.iter().map(move |&lb| (la, lb)))
        .map(|(la, lb)| ws.h[la * m + lb].abs())
        .fold(0.0f64, f64::max);
    let tau0 = if hmax > 0.0 && hmax.is_finite() {
        1e-3 * hmax
    } else {
        1.0
    };
    let mut tau = 0.0;
    let mut factored = false;
    for _ in 0..=MAX_HESSIAN_SHIFTS {
        // gather H_FF + τI into chol (nf × nf)
        for (a, &la) in ws.free.iter().enumerate() {
            for (b, &lb) in ws.free.iter().enumerate() {
                ws.chol[a * nf + b] = ws.h[la * m + lb] + if a == b { tau } else { 0.0 };
            }
        }
        if cholesky_in_place(nf, &mut ws.chol) {
            factored = true;
            break;
        }
        tau = if tau == 0.0 { tau0 } else { 2.0 * tau };
    }
    if !factored {
        return None;
    }
    // solve L y = −g_F, Lᵀ d = y, store into ws.d (full length)
    ws.d.iter_mut().for_each(|v| *v = 0.0);
    // forward, using xn as temporary y
    for i in 0..nf {
        let mut s = -ws.g[ws.free[i]];
        for p in 0..i {
            s -= ws.chol[i * nf + p] * ws.xn[p];
        }
        ws.xn[i] = s / ws.chol[i * nf + i];
    }
    for i in (0..nf).rev() {
        let mut s = ws.xn[i];
        for p in i + 1..nf {
            s -= ws.chol[p * nf + i] * ws.xn[p];
        }
        ws.xn[i] = s / ws.chol[i * nf + i];
    }
    for i in 0..nf {
        ws.d[ws.free[i]] = ws.xn[i];
    }
    ws.d.iter().all(|v| v.is_finite()).then_some(tau)
}

/// Largest number of diagonal shifts tried by [`newton_direction`] (`τ` up to `2³⁹·10⁻³·max|H|`).
const MAX_HESSIAN_SHIFTS: usize = 40;

/// In-place lower Cholesky factor of the `n × n` row-major matrix `a`; false when it is not
/// (numerically) positive definite.
fn cholesky_in_place(n: usize, a: &mut [f64]) -> bool {
    for j in 0..n {
        let mut s = a[j * n + j];
        for p in 0..j {
            s -= a[j * n + p] * a[j * n + p];
        }
        if s.is_nan() || s <= 0.0 {
            return false;
        }
        let d = s.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for p in 0..j {
                s -= a[i * n + p] * a[j * n + p];
            }
            a[i * n + j] = s / d;
        }
    }
    true
}

/// Armijo back-tracking along the projection arc `P(x + α·step·d)`, `α = 1, ½, ¼, …`; on success
/// moves `ws.x`. Gives up once the descent part of the first-order change, `Σ max(0, −g_l s_l)`
/// with `s = P(x + α·step·d) − x`, is at most `floor`: every `|s_l|` shrinks with `α`, so no shorter
/// step can lower the value by more than that, to first order, and below the value's resolution
/// the comparisons only see rounding.
fn line_search(
    basis: &Basis,
    c: &[f64],
    sign: f64,
    fx: &mut f64,
    ws: &mut BoundsWorkspace,
    step: f64,
    floor: f64,
) -> bool {
    let mut alpha = step;
    for _ in 0..MAX_HALVINGS {
        let Some(change) = project_step(basis.dim(), alpha, ws) else {
            return false;
        };
        let fnew = sign * basis.eval(c, &ws.xn, &mut ws.s);
        if armijo(fnew, *fx, &change) {
            *fx = fnew;
            ws.x.copy_from_slice(&ws.xn);
            return true;
        }
        if change.descent <= floor {
            return false;
        }
        alpha *= 0.5;
    }
    false
}

/// Largest number of step halvings in [`line_search`].
const MAX_HALVINGS: usize = 40;

/// The projected full step `P(x + d)`, taken when it passes the line search's test at `α = 1` or,
/// failing that, raises the value by at most `resolution`: the model promises a change below the
/// resolution, so the comparison sees rounding, and the Newton point is the more accurate arg
/// point (its error is quadratic in the last one's). On a step, `fx` is the gradient pass's value
/// there, as after any other step.
fn full_step(
    basis: &Basis,
    c: &[f64],
    sign: f64,
    fx: &mut f64,
    ws: &mut BoundsWorkspace,
    resolution: f64,
) {
    let Some(change) = project_step(basis.dim(), 1.0, ws) else {
        return;
    };
    let fnew = sign * basis.eval(c, &ws.xn, &mut ws.s);
    if armijo(fnew, *fx, &change) || fnew <= *fx + resolution {
        ws.x.copy_from_slice(&ws.xn);
        *fx = sign * basis.eval_grad(c, &ws.x, &mut ws.s, &mut ws.g);
        scale_grad(sign, ws);
    }
}

/// Armijo's sufficient decrease, and a strict one: `f_new < f` and `f_new ≤ f + 10⁻⁴·g·s`.
fn armijo(fnew: f64, fx: f64, change: &StepChange) -> bool {
    fnew < fx && fnew <= fx + 1e-4 * change.linear.min(0.0)
}

/// First-order change of the value along a projected step.
struct StepChange {
    /// `g·s`.
    linear: f64,
    /// `Σ max(0, −g_l s_l)`.
    descent: f64,
}

/// `ws.xn = P(x + α·d)`, the projection onto `[ws.ulo, ws.uhi]`; `None` when it equals `x`.
fn project_step(m: usize, alpha: f64, ws: &mut BoundsWorkspace) -> Option<StepChange> {
    let mut change = StepChange {
        linear: 0.0,
        descent: 0.0,
    };
    let mut moved = false;
    for l in 0..m {
        let v = (ws.x[l] + alpha * ws.d[l]).clamp(ws.ulo[l], ws.uhi[l]);
        ws.xn[l] = v;
        let gs = ws.g[l] * (v - ws.x[l]);
        change.linear += gs;
        change.descent -= gs.min(0.0);
        moved |= v != ws.x[l];
    }
    moved.then_some(change)
}
