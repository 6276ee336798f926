//! Validated enclosures of a model's outputs over boxes: per-box evidence, adaptive subdivision
//! (the subinterval method) and outer bounds widened by a validated error.
//!
//! A surrogate fitted over a wide box and scanned over a narrower one is only as good as its error
//! *on that narrower box*; for a rough response (a kink, several extrema) it can be wrong by many
//! times the narrow box's width. Every box (a *row*: one deviation rate, one sub-box) therefore gets
//! its own evidence here:
//!
//! 1. **Inherit, if it validates.** The wide fit restricted to the row box is checked at true-model
//!    points inside the box: a structured set ([`structured_points`]: the box's corners, face
//!    centres and centre, or a uniform grid in 1-D), every known point inside (the nominal, design
//!    points of discarded fits), and the surrogate's own arg-min and arg-max over the box.
//! 2. **Refit.** An output whose validated error `e = max |p(κ_j) − f(κ_j)|` exceeds
//!    `tolerance × w` (`w` the row's width) is refitted on the row box itself (same basis and design
//!    rule, scaled to the box) and validated again at the points of step 1 (which are not in the
//!    new design, so they are fresh evidence) plus its own arg-extremes.
//! 3. **Subdivide.** While it still fails, the worst piece is split in half along its worst
//!    parameter (the one whose coefficients decay slowest), each half is refitted and validated;
//!    the row's estimate is the union of the pieces'. This is the subinterval method of the
//!    Chebyshev-interval literature (Wu et al. 2013, §5). It stops when every piece validates, when
//!    `max_pieces` is reached, or when a piece's error is at the model's numerical resolution
//!    (splitting cannot remove noise), and says which.
//!
//! **Estimate and outer enclosure.** On each piece `P` with fit `p_P`:
//!
//! ```text
//! est(P)  = [min, max] of ( scan of p_P over P  ∪  every true value observed in P )
//! e_b(P)  = max( s · e(P),  LOO(p_P),  r )        s: safety factor, r: numerical resolution
//! outer   = ⋃_P [ est_lo(P) − e_b(P),  est_hi(P) + e_b(P) ]
//! ```
//!
//! `LOO(p_P)` is the leave-one-out error estimate of a fit on `P` itself (an inherited fit's
//! estimate belongs to the wide box and is not used). The safety factor covers the error between
//! validation points; the default 2 is a judgement, checked by the brute-force tests.
//!
//! **Status** of a row's output: `verified` when every piece's validated error is at most
//! `tolerance × w`; `inflated` when the budget ran out first (the outer bounds carry the larger
//! error); `below_resolution` when `w ≤ 2 r` (the width is numerical noise, not a fitted
//! interval: the estimate is the observed range, and its outer bounds widen it by `s · e` only —
//! the fits' residuals there measure the model's jitter, while `r` is a systematic discretisation
//! error common to every point); `unverified` without validation points.
//!
//! What this certifies: nothing is proven about the model between the points it was run at; the
//! outer enclosure is an *estimate* validated at those points, with its stated error.
//!
//! Reference: J. Wu, Y. Zhang, L. Chen, Z. Luo, *Appl. Math. Model.* 37 (2013) 4578–4591
//! (subinterval method, §5). See `docs/interval-method.md`.

use std::collections::BTreeMap;
use std::rc::Rc;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::bounds::ScanSettings;
use super::boxes::ParamBox;
use super::design::Design;
use super::error::IntervalError;
use super::fit::{fit, FitMethod, FitSettings, Surrogate};
use super::Basis;

/// Settings of [`Encloser`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnclosureSettings {
    /// Target validated error as a fraction of the row's width (default 0.01).
    pub tolerance: f64,
    /// Factor on the largest validated error in the outer enclosure (default 2).
    pub safety_factor: f64,
    /// Most pieces per row and output (default 8).
    pub max_pieces: usize,
    /// Points of the uniform validation grid of a 1-D piece, both ends included (default 9).
    pub grid_points: usize,
    /// Most true-model evaluations for refits and subdivisions, over all rows of one encloser
    /// (default 1000); validation points of the inherited fit do not count.
    pub max_simulations: usize,
    /// Validate at all (false: every row is `unverified`, estimate = the inherited scan).
    pub validate: bool,
    /// Scan of the fits.
    pub scan: ScanSettings,
}

impl Default for EnclosureSettings {
    fn default() -> Self {
        Self {
            tolerance: 0.01,
            safety_factor: 2.0,
            max_pieces: 8,
            grid_points: 9,
            max_simulations: 1000,
            validate: true,
            scan: ScanSettings::default(),
        }
    }
}

/// Widths at most this many numerical resolutions are reported as `below_resolution`.
pub const RESOLUTION_WIDTHS: f64 = 2.0;

/// How far a row's bounds can be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundStatus {
    /// Validated error ≤ tolerance × width on every piece.
    Verified,
    /// The error is larger; the outer bounds carry it.
    Inflated,
    /// No validation evidence.
    Unverified,
    /// The width is at the model's numerical resolution.
    BelowResolution,
}

impl BoundStatus {
    pub fn name(self) -> &'static str {
        match self {
            Self::Verified => "verified",
            Self::Inflated => "inflated",
            Self::Unverified => "unverified",
            Self::BelowResolution => "below_resolution",
        }
    }
}

/// Why the refinement of a row's output stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Every piece validated.
    Tolerance,
    /// `max_pieces` or `max_simulations` reached.
    Budget,
    /// The worst piece's error is at the numerical resolution; splitting cannot remove noise.
    Resolution,
    /// A refit was impossible (a failed design point under collocation).
    FitFailed,
    /// Validation is off.
    NoValidation,
}

/// The enclosure of one output over one row box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputEnclosure {
    /// Estimate: union of the pieces' scan bounds and the observed true values.
    pub lower: f64,
    pub upper: f64,
    /// The estimate widened by each piece's error bound.
    pub outer_lower: f64,
    pub outer_upper: f64,
    /// Largest error bound of a piece.
    pub error_bound: f64,
    /// Largest validated |surrogate − true model| over the pieces.
    pub max_abs_error: f64,
    /// `max_abs_error / (upper − lower)` (0 for a zero width).
    pub error_fraction_of_width: f64,
    /// Range of the true values observed in the box.
    pub true_lower: f64,
    pub true_upper: f64,
    pub status: BoundStatus,
    pub stop: StopReason,
    /// Pieces of the final estimate; `refitted` whether the wide fit was replaced.
    pub pieces: usize,
    pub refitted: bool,
    /// Validation points behind the final estimate.
    pub points: usize,
}

/// Evidence at one validation point of a row: where, the true values and the final surrogate's.
#[derive(Debug, Clone, PartialEq)]
pub struct RowPoint {
    pub point: Vec<f64>,
    pub truth: Vec<f64>,
    pub surrogate: Vec<f64>,
}

/// The enclosures of every output over one row box, and the evidence behind them.
#[derive(Debug, Clone)]
pub struct RowEnclosure {
    pub outputs: Vec<OutputEnclosure>,
    /// Every validation point in the box, with each output's final prediction there.
    pub points: Vec<RowPoint>,
}

/// Why an enclosure could not be computed.
#[derive(Debug, Error)]
pub enum EncloseError<E: std::error::Error + 'static> {
    #[error(transparent)]
    Model(E),
    #[error(transparent)]
    Interval(#[from] IntervalError),
}

/// True-model values (the first `outputs` of each vector are enclosed) at each point, in input
/// order; `None` for a point that failed and is excluded.
pub type Batch = Vec<Option<Vec<f64>>>;

/// The structured validation points of the box `[lo, hi]`: in 1-D a uniform grid of `grid_points`
/// (ends included); for 2–3 parameters the 3^m grid (corners, face centres, centre); above, the
/// 2^m corners (m ≤ 6) or the 2m face centres, plus the centre.
pub fn structured_points(lo: &[f64], hi: &[f64], grid_points: usize) -> Vec<Vec<f64>> {
    let m = lo.len();
    let at = |l: usize, s: f64| lo[l] + s * (hi[l] - lo[l]);
    match m {
        0 => Vec::new(),
        1 => {
            let n = grid_points.max(2);
            (0..n)
                .map(|i| vec![at(0, i as f64 / (n - 1) as f64)])
                .collect()
        }
        2 | 3 => (0..3usize.pow(m as u32))
            .map(|idx| {
                let mut rem = idx;
                (0..m)
                    .map(|l| {
                        let i = rem % 3;
                        rem /= 3;
                        at(l, i as f64 / 2.0)
                    })
                    .collect()
            })
            .collect(),
        _ => {
            let centre: Vec<f64> = (0..m).map(|l| at(l, 0.5)).collect();
            let mut pts: Vec<Vec<f64>> = if m <= 6 {
                (0..1usize << m)
                    .map(|idx| {
                        (0..m)
                            .map(|l| if idx >> l & 1 == 1 { hi[l] } else { lo[l] })
                            .collect()
                    })
                    .collect()
            } else {
                (0..2 * m)
                    .map(|k| {
                        let mut p = centre.clone();
                        p[k / 2] = if k % 2 == 0 { lo[k / 2] } else { hi[k / 2] };
                        p
                    })
                    .collect()
            };
            pts.push(centre);
            pts
        }
    }
}

/// How many points [`structured_points`] gives for `m` parameters, without making them (so a
/// hostile parameter count cannot allocate).
pub fn structured_point_count(m: usize, grid_points: usize) -> u128 {
    match m {
        0 => 0,
        1 => grid_points.max(2) as u128,
        2 | 3 => 3u128.pow(m as u32),
        4..=6 => (1u128 << m) + 1,
        _ => 2 * m as u128 + 1,
    }
}

/// A piece of a row: its box, its fit, and the design points the fit was made from (not
/// evidence for it).
struct Piece {
    lo: Vec<f64>,
    hi: Vec<f64>,
    fit: Rc<Surrogate>,
    own: bool,
    design: Vec<Vec<u64>>,
}

/// One output's assessment of one piece.
#[derive(Debug, Clone, Copy)]
struct Verdict {
    lo: f64,
    hi: f64,
    error: f64,
    loo: f64,
    points: usize,
    own: bool,
}

/// The fit rule on a box: basis, design and settings.
pub type FitRule<'f> =
    dyn Fn(&ParamBox) -> Result<(Basis, Design, FitSettings), IntervalError> + 'f;

/// Computes [`RowEnclosure`]s with per-box evidence; remembers every true-model value it obtained.
pub struct Encloser<'a, E, M>
where
    E: std::error::Error + 'static,
    M: FnMut(&[Vec<f64>]) -> Result<Batch, E>,
{
    model: M,
    rule: &'a FitRule<'a>,
    settings: &'a EnclosureSettings,
    names: Vec<String>,
    outputs: usize,
    resolution: Vec<f64>,
    /// Every true value known, by the bits of its point.
    known: BTreeMap<Vec<u64>, Option<Vec<f64>>>,
    simulations: usize,
}

fn key(p: &[f64]) -> Vec<u64> {
    p.iter().map(|v| v.to_bits()).collect()
}

fn inside(p: &[f64], lo: &[f64], hi: &[f64]) -> bool {
    p.iter()
        .zip(lo.iter().zip(hi))
        .all(|(v, (a, b))| *v >= *a && *v <= *b)
}

impl<'a, E, M> Encloser<'a, E, M>
where
    E: std::error::Error + 'static,
    M: FnMut(&[Vec<f64>]) -> Result<Batch, E>,
{
    /// An encloser of the first `outputs` outputs over boxes of the parameters `names`, with the
    /// numerical resolution (absolute, per output) of the model.
    pub fn new(
        names: Vec<String>,
        outputs: usize,
        resolution: Vec<f64>,
        model: M,
        rule: &'a FitRule<'a>,
        settings: &'a EnclosureSettings,
    ) -> Self {
        Self {
            model,
            rule,
            settings,
            names,
            outputs,
            resolution,
            known: BTreeMap::new(),
            simulations: 0,
        }
    }

    /// Records true values obtained elsewhere (the nominal, validation points of the plan): they
    /// are evidence for every piece that contains them. Not for the wide fit's design points.
    pub fn add_known(&mut self, point: &[f64], values: Option<&[f64]>) {
        let v = values.map(|v| v[..self.outputs].to_vec());
        self.known.insert(key(point), v);
    }

    /// True-model evaluations made by this encloser so far (known points excluded).
    pub fn simulations(&self) -> usize {
        self.simulations
    }

    fn evaluate(&mut self, points: &[Vec<f64>]) -> Result<(), EncloseError<E>> {
        let mut todo: Vec<Vec<f64>> = Vec::new();
        for p in points {
            let k = key(p);
            if !self.known.contains_key(&k) && !todo.iter().any(|q| key(q) == k) {
                todo.push(p.clone());
            }
        }
        if todo.is_empty() {
            return Ok(());
        }
        let values = (self.model)(&todo).map_err(EncloseError::Model)?;
        self.simulations += todo.len();
        for (p, v) in todo.iter().zip(values) {
            let v = v.map(|v| v[..self.outputs].to_vec());
            self.known.insert(key(p), v);
        }
        Ok(())
    }

    /// A fit on `[lo, hi]` by the rule, or `None` if a design point failed under collocation.
    fn refit(&mut self, lo: &[f64], hi: &[f64]) -> Result<Option<Piece>, EncloseError<E>> {
        let bx = ParamBox::new(
            self.names
                .iter()
                .zip(lo.iter().zip(hi))
                .map(|(n, (a, b))| (n.clone(), *a, *b)),
        )?;
        let (basis, design, fit_settings) = (self.rule)(&bx)?;
        let pts = design.physical_points();
        self.evaluate(&pts)?;
        let mut kept = Vec::with_capacity(pts.len());
        let mut values = Vec::with_capacity(pts.len());
        for p in &pts {
            if let Some(Some(v)) = self.known.get(&key(p)) {
                kept.push(p.clone());
                values.push(v.clone());
            }
        }
        let design = if kept.len() == pts.len() {
            design
        } else if fit_settings.method == FitMethod::LeastSquares && kept.len() > basis.len() {
            Design::from_physical(&bx, &kept)?
        } else {
            return Ok(None);
        };
        let fit = fit(&design, &basis, &values, &fit_settings)?;
        Ok(Some(Piece {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
            fit: Rc::new(fit),
            own: true,
            design: kept.iter().map(|p| key(p)).collect(),
        }))
    }

    /// Evidence of `piece` for output `o`: structured points, known points inside, and the fit's
    /// arg-extremes (evaluated here if new).
    fn assess(&mut self, piece: &Piece, o: usize) -> Result<Verdict, EncloseError<E>> {
        let ext = piece
            .fit
            .sub_box_extremes(o, &piece.lo, &piece.hi, &self.settings.scan)?;
        if self.settings.validate {
            let mut pts = structured_points(&piece.lo, &piece.hi, self.settings.grid_points);
            pts.push(ext.argmin.clone());
            pts.push(ext.argmax.clone());
            pts.retain(|p| !piece.design.contains(&key(p)));
            self.evaluate(&pts)?;
        }
        let (mut lo, mut hi) = (ext.min, ext.max);
        let mut error: f64 = 0.0;
        let mut points = 0;
        let mut ws = piece.fit.workspace();
        let mut x = vec![0.0; piece.lo.len()];
        for (k, v) in &self.known {
            let p: Vec<f64> = k.iter().map(|b| f64::from_bits(*b)).collect();
            let Some(v) = v else { continue };
            if !inside(&p, &piece.lo, &piece.hi) || piece.design.contains(k) {
                continue;
            }
            piece.fit.param_box().to_unit_into(&p, &mut x);
            let s = piece.fit.value_unit(o, &x, &mut ws);
            error = error.max((s - v[o]).abs());
            lo = lo.min(v[o]);
            hi = hi.max(v[o]);
            points += 1;
        }
        let loo = if piece.own {
            piece.fit.quality()[o].estimated_error
        } else {
            0.0
        };
        Ok(Verdict {
            lo,
            hi,
            error,
            loo,
            points,
            own: piece.own,
        })
    }

    /// The enclosures of every output over the row box `[lo, hi]`, starting from the wide fit.
    pub fn row(
        &mut self,
        wide: &Rc<Surrogate>,
        lo: &[f64],
        hi: &[f64],
    ) -> Result<RowEnclosure, EncloseError<E>> {
        let start = Piece {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
            fit: Rc::clone(wide),
            own: false,
            design: Vec::new(),
        };
        // Pieces made for one output are offered to the next (same box, same rule).
        let mut made: Vec<Rc<Piece>> = Vec::new();
        let start = Rc::new(start);
        let mut outputs = Vec::with_capacity(self.outputs);
        let mut finals = Vec::with_capacity(self.outputs);
        for o in 0..self.outputs {
            let (enclosure, pieces) = self.output(o, &start, &mut made)?;
            outputs.push(enclosure);
            finals.push(pieces);
        }
        let points = self
            .known_inside(lo, hi)
            .map(|(p, truth)| RowPoint {
                surrogate: finals
                    .iter()
                    .enumerate()
                    .map(|(o, pieces)| {
                        pieces
                            .iter()
                            .find(|q| inside(&p, &q.lo, &q.hi))
                            .map_or(f64::NAN, |q| q.fit.value(o, &p).unwrap_or(f64::NAN))
                    })
                    .collect(),
                truth: truth.clone(),
                point: p,
            })
            .collect();
        Ok(RowEnclosure { outputs, points })
    }

    fn piece_on(
        &mut self,
        lo: &[f64],
        hi: &[f64],
        made: &mut Vec<Rc<Piece>>,
    ) -> Result<Option<Rc<Piece>>, EncloseError<E>> {
        if let Some(p) = made.iter().find(|p| p.lo == lo && p.hi == hi) {
            return Ok(Some(Rc::clone(p)));
        }
        Ok(self.refit(lo, hi)?.map(|p| {
            let p = Rc::new(p);
            made.push(Rc::clone(&p));
            p
        }))
    }

    fn output(
        &mut self,
        o: usize,
        start: &Rc<Piece>,
        made: &mut Vec<Rc<Piece>>,
    ) -> Result<(OutputEnclosure, Vec<Rc<Piece>>), EncloseError<E>> {
        let s = self.settings;
        let mut pieces = vec![Rc::clone(start)];
        let mut verdicts = vec![self.assess(start, o)?];
        let res = self.resolution_of(o, &verdicts[0]);
        let stop = loop {
            if !s.validate {
                break StopReason::NoValidation;
            }
            let (elo, ehi) = union(&verdicts);
            let width = ehi - elo;
            if width <= RESOLUTION_WIDTHS * res {
                break StopReason::Resolution;
            }
            let worst = (0..verdicts.len())
                .max_by(|&a, &b| verdicts[a].error.total_cmp(&verdicts[b].error))
                .expect("a piece");
            if verdicts[worst].error <= s.tolerance * width {
                break StopReason::Tolerance;
            }
            let piece = Rc::clone(&pieces[worst]);
            if self.simulations >= s.max_simulations {
                break StopReason::Budget;
            }
            if !piece.own {
                match self.piece_on(&piece.lo, &piece.hi, made)? {
                    Some(p) => {
                        verdicts[worst] = self.assess(&p, o)?;
                        pieces[worst] = p;
                        continue;
                    }
                    None => break StopReason::FitFailed,
                }
            }
            if verdicts[worst].error <= RESOLUTION_WIDTHS * res {
                break StopReason::Resolution;
            }
            if pieces.len() >= s.max_pieces {
                break StopReason::Budget;
            }
            let axis = piece.fit.quality()[o].worst_parameter;
            let mid = 0.5 * (piece.lo[axis] + piece.hi[axis]);
            let (mut hi_a, mut lo_b) = (piece.hi.clone(), piece.lo.clone());
            hi_a[axis] = mid;
            lo_b[axis] = mid;
            let (Some(a), Some(b)) = (
                self.piece_on(&piece.lo, &hi_a, made)?,
                self.piece_on(&lo_b, &piece.hi, made)?,
            ) else {
                break StopReason::FitFailed;
            };
            let (va, vb) = (self.assess(&a, o)?, self.assess(&b, o)?);
            pieces[worst] = a;
            verdicts[worst] = va;
            pieces.insert(worst + 1, b);
            verdicts.insert(worst + 1, vb);
        };
        let (lo, hi) = (start.lo.clone(), start.hi.clone());
        Ok((self.summarise(o, &lo, &hi, &verdicts, stop), pieces))
    }

    /// The resolution of output `o`, at least the rounding of its values (a few ulps).
    fn resolution_of(&self, o: usize, v: &Verdict) -> f64 {
        self.resolution[o].max(4.0 * f64::EPSILON * v.lo.abs().max(v.hi.abs()))
    }

    fn summarise(
        &self,
        o: usize,
        lo: &[f64],
        hi: &[f64],
        verdicts: &[Verdict],
        stop: StopReason,
    ) -> OutputEnclosure {
        let s = self.settings;
        let res = self.resolution_of(o, &verdicts[0]);
        let (lower, upper) = union(verdicts);
        let width = upper - lower;
        let status = match stop {
            StopReason::NoValidation => BoundStatus::Unverified,
            StopReason::Resolution if width <= RESOLUTION_WIDTHS * res => {
                BoundStatus::BelowResolution
            }
            StopReason::Tolerance => BoundStatus::Verified,
            _ if verdicts.iter().all(|v| v.points == 0) => BoundStatus::Unverified,
            _ => BoundStatus::Inflated,
        };
        let mut outer_lower = f64::INFINITY;
        let mut outer_upper = f64::NEG_INFINITY;
        let mut error_bound: f64 = 0.0;
        let mut max_abs_error: f64 = 0.0;
        // Rounding of the values themselves: a few ulps.
        let rounding = 4.0 * f64::EPSILON * lower.abs().max(upper.abs());
        for v in verdicts {
            let eb = if status == BoundStatus::BelowResolution {
                // The estimate is the observed range; the fits' residuals there measure the
                // model's jitter (the resolution itself is a systematic discretisation error).
                (s.safety_factor * v.error).max(rounding)
            } else {
                (s.safety_factor * v.error)
                    .max(v.loo)
                    .max(res)
                    .max(rounding)
            };
            outer_lower = outer_lower.min(v.lo - eb);
            outer_upper = outer_upper.max(v.hi + eb);
            error_bound = error_bound.max(eb);
            max_abs_error = max_abs_error.max(v.error);
        }
        let (mut true_lower, mut true_upper) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, v) in self.known_inside(lo, hi) {
            true_lower = true_lower.min(v[o]);
            true_upper = true_upper.max(v[o]);
        }
        OutputEnclosure {
            lower,
            upper,
            outer_lower,
            outer_upper,
            error_bound,
            max_abs_error,
            error_fraction_of_width: if width > 0.0 {
                max_abs_error / width
            } else {
                0.0
            },
            true_lower,
            true_upper,
            status,
            stop,
            pieces: verdicts.len(),
            refitted: verdicts.iter().any(|v| v.own),
            points: verdicts.iter().map(|v| v.points).sum(),
        }
    }

    /// Every successful known point inside `[lo, hi]` with its values, in a fixed order.
    fn known_inside<'k>(
        &'k self,
        lo: &'k [f64],
        hi: &'k [f64],
    ) -> impl Iterator<Item = (Vec<f64>, &'k Vec<f64>)> + 'k {
        self.known.iter().filter_map(move |(k, v)| {
            let p: Vec<f64> = k.iter().map(|b| f64::from_bits(*b)).collect();
            let v = v.as_ref()?;
            inside(&p, lo, hi).then_some((p, v))
        })
    }
}

fn union(verdicts: &[Verdict]) -> (f64, f64) {
    verdicts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v.lo), b.max(v.hi))
        })
}
