//! Validated enclosures of a model's outputs over boxes: per-box evidence, adaptive subdivision
//! (the subinterval method) and outer bounds widened by a validated error.
//!
//! A surrogate fitted over a wide box and scanned over a narrower one is only as good as its error
//! *on that narrower box*; for a rough response (a kink, several extrema) it can be wrong by many
//! times the narrow box's width. Every box (a *row*: one deviation rate, one sub-box) therefore gets
//! its own evidence here:
//!
//! 1. **Inherit, if it validates.** The wide fit restricted to the row box is checked at true-model
//!    points inside the box: the piece's validation design ([`structured_points`], see
//!    [`super::evidence`]: a grid or corners and face centres, and a Latin hypercube of 10 points
//!    per parameter), every known point inside (the nominal, design points of discarded fits), and
//!    the surrogate's own arg-min and arg-max over the box.
//! 2. **Refit.** An output whose validated error `e = max |p(κ_j) − f(κ_j)|` exceeds
//!    `tolerance × w` (`w` the row's width) is refitted on the row box itself (same basis and design
//!    rule, scaled to the box) and validated again at the points of step 1 (which are not in the
//!    new design, so they are fresh evidence) plus its own arg-extremes.
//! 3. **Subdivide.** While it still fails, the worst piece is split in half along its worst
//!    parameter (the one whose coefficients decay slowest), each half is refitted and validated;
//!    the row's estimate is the union of the pieces'. This is the subinterval method of the
//!    Chebyshev-interval literature (Wu et al. 2013, §5). It stops when every piece validates, when
//!    `max_pieces` is reached, or when a piece's error is at the model's numerical resolution and
//!    splitting no longer reduces it (the two splits that made the piece left it above
//!    [`SPLIT_GAIN`] of the error two splits up: noise does not shrink with the piece, a fit error
//!    does; the resolution `r` alone is a systematic integrator error and does not stop a
//!    refinement), and says which.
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
//! **Status** of a row's output, decided in this order: `unverified` when validation is off;
//! `below_resolution` when `w ≤ 2 r` (the width is numerical noise, not a fitted interval: the
//! estimate is the observed range, and its outer bounds widen it by `s · e` only — the fits'
//! residuals there measure the model's jitter, while `r` is a systematic discretisation error
//! common to every point); `unverified` when fewer than [`MIN_VERIFIED_POINTS`] distinct successful
//! true-model points lie in the row or a piece has none (an error of 0 over 0 points shows
//! nothing); `verified` when every piece's validated error is at most `tolerance × w`, with the
//! row's [`Evidence`] (the rule-of-three statement of [`super::evidence`]); otherwise `inflated`
//! (the budget, or noise at the resolution, stopped the refinement first: the outer bounds carry
//! the larger error).
//!
//! **Budget.** `max_simulations` counts the true-model evaluations of refits and subdivisions: the
//! design points of every new fit and the validation points evaluated for it. The validation of
//! the inherited wide fit does not count ([`Encloser::validation_simulations`] reports it). Before
//! each refit or split the encloser computes what it would cost at most (the new design points,
//! the new validation points and two arg-extremes per new piece) and stops with
//! [`StopReason::Budget`] if that would exceed the budget, so the budget is never overrun.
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
pub use super::evidence::{structured_point_count, structured_points};
use super::evidence::{Evidence, MIN_VERIFIED_POINTS};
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
    /// Most true-model evaluations for refits and subdivisions (their design and validation
    /// points), over all rows of one encloser (default 1000); never exceeded. The validation of
    /// the inherited fit does not count.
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

/// Two splits whose worst quarter keeps more than this fraction of the error of the piece they
/// split, at the numerical resolution, show noise: the refinement stops there
/// ([`StopReason::Resolution`]). A fit error shrinks with the piece (by about 4 per two halvings at
/// a kink — one halving alone can raise it by up to 1.35× as the kink's place in the piece moves —
/// far more where the response is smooth); noise does not.
pub const SPLIT_GAIN: f64 = 0.75;

/// How far a row's bounds can be trusted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundStatus {
    /// Validated error ≤ tolerance × width on every piece, at no fewer than
    /// [`MIN_VERIFIED_POINTS`] true-model points.
    Verified,
    /// The error is larger; the outer bounds carry it.
    Inflated,
    /// Too little validation evidence (validation off, or fewer than [`MIN_VERIFIED_POINTS`]
    /// successful points).
    Unverified,
    /// The width is at the model's numerical resolution.
    BelowResolution,
}

impl BoundStatus {
    /// The snake_case name written to results.json and the report (`"verified"`, `"inflated"`,
    /// `"unverified"`, `"below_resolution"`).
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
    /// The row's width is at the numerical resolution, or the worst piece's error is and two
    /// splits did not reduce it (noise; see [`SPLIT_GAIN`]).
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
    /// Upper end of the estimate (`lower` is the lower end), in the output's unit.
    pub upper: f64,
    /// The estimate widened by each piece's error bound.
    pub outer_lower: f64,
    /// Upper end of the outer enclosure (`outer_lower` is the lower end), in the output's unit.
    pub outer_upper: f64,
    /// Largest error bound of a piece.
    pub error_bound: f64,
    /// Largest validated |surrogate − true model| over the pieces.
    pub max_abs_error: f64,
    /// `max_abs_error / (upper − lower)` (0 for a zero width).
    pub error_fraction_of_width: f64,
    /// Range of the true values observed in the box.
    pub true_lower: f64,
    /// Largest true value observed in the box (`true_lower` is the smallest), in the output's unit.
    pub true_upper: f64,
    /// How far the bounds can be trusted.
    pub status: BoundStatus,
    /// Why the refinement stopped.
    pub stop: StopReason,
    /// Pieces of the final estimate; `refitted` whether the wide fit was replaced.
    pub pieces: usize,
    /// Whether the inherited wide fit was replaced by refits or subdivisions.
    pub refitted: bool,
    /// Validation points behind the final estimate (summed over the pieces).
    pub points: usize,
    /// What a `verified` row's validation shows (`None` for any other status).
    pub evidence: Option<Evidence>,
}

/// Evidence at one validation point of a row: where, the true values and the final surrogate's.
#[derive(Debug, Clone, PartialEq)]
pub struct RowPoint {
    /// Physical coordinates of the point, one per parameter of the row box.
    pub point: Vec<f64>,
    /// True-model values of every output at the point.
    pub truth: Vec<f64>,
    /// Final surrogate's prediction of every output at the point.
    pub surrogate: Vec<f64>,
}

/// The enclosures of every output over one row box, and the evidence behind them.
#[derive(Debug, Clone)]
pub struct RowEnclosure {
    /// One enclosure per output, in output order.
    pub outputs: Vec<OutputEnclosure>,
    /// Every validation point in the box, with each output's final prediction there.
    pub points: Vec<RowPoint>,
}

/// Why an enclosure could not be computed.
#[derive(Debug, Error)]
pub enum EncloseError<E: std::error::Error + 'static> {
    /// The true model failed at a validation or design point.
    #[error(transparent)]
    Model(E),
    /// The interval engine rejected a box, design or fit.
    #[error(transparent)]
    Interval(#[from] IntervalError),
}

/// True-model values (the first `outputs` of each vector are enclosed) at each point, in input
/// order; `None` for a point that failed and is excluded.
pub type Batch = Vec<Option<Vec<f64>>>;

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
#[derive(Debug, Clone)]
struct Verdict {
    lo: f64,
    hi: f64,
    error: f64,
    loo: f64,
    /// The successful validation points used, by their bits.
    points: Vec<Vec<u64>>,
    own: bool,
}

/// The outcome of [`Encloser::split`]: both halves with their verdicts, or why not.
enum Split {
    Done([(Rc<Piece>, Verdict); 2]),
    Stopped(StopReason),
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
    /// Evaluations counted against `max_simulations` (refits and subdivisions).
    simulations: usize,
    /// Evaluations for validating the inherited fit (not counted).
    validation_simulations: usize,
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
            validation_simulations: 0,
        }
    }

    /// Records true values obtained elsewhere (the nominal, validation points of the plan): they
    /// are evidence for every piece that contains them. Not for the wide fit's design points.
    pub fn add_known(&mut self, point: &[f64], values: Option<&[f64]>) {
        let v = values.map(|v| v[..self.outputs].to_vec());
        self.known.insert(key(point), v);
    }

    /// True-model evaluations of refits and subdivisions so far: what `max_simulations` counts
    /// (never more than it).
    pub fn simulations(&self) -> usize {
        self.simulations
    }

    /// True-model evaluations made to validate the inherited fit (not counted by the budget).
    pub fn validation_simulations(&self) -> usize {
        self.validation_simulations
    }

    /// The distinct points of `points` without a known value.
    fn unknown(&self, points: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let mut todo: Vec<Vec<f64>> = Vec::new();
        for p in points {
            let k = key(p);
            if !self.known.contains_key(&k) && !todo.iter().any(|q| key(q) == k) {
                todo.push(p.clone());
            }
        }
        todo
    }

    /// Runs the model at the unknown points of `points`; `counted`: against the budget.
    fn evaluate(&mut self, points: &[Vec<f64>], counted: bool) -> Result<(), EncloseError<E>> {
        let todo = self.unknown(points);
        if todo.is_empty() {
            return Ok(());
        }
        let values = (self.model)(&todo).map_err(EncloseError::Model)?;
        if counted {
            self.simulations += todo.len();
        } else {
            self.validation_simulations += todo.len();
        }
        for (p, v) in todo.iter().zip(values) {
            let v = v.map(|v| v[..self.outputs].to_vec());
            self.known.insert(key(p), v);
        }
        Ok(())
    }

    /// The box `[lo, hi]` with the encloser's parameter names.
    fn param_box(&self, lo: &[f64], hi: &[f64]) -> Result<ParamBox, IntervalError> {
        ParamBox::new(
            self.names
                .iter()
                .zip(lo.iter().zip(hi))
                .map(|(n, (a, b))| (n.clone(), *a, *b)),
        )
    }

    /// The most a new piece on each box of `boxes` can cost the budget: the unknown points of its
    /// design (unless already made) and of its validation design, plus two arg-extremes each.
    fn refine_cost(
        &self,
        boxes: &[(&[f64], &[f64])],
        made: &[Rc<Piece>],
    ) -> Result<usize, IntervalError> {
        let mut pts = Vec::new();
        for &(lo, hi) in boxes {
            if !made.iter().any(|p| p.lo == lo && p.hi == hi) {
                let (_, design, _) = (self.rule)(&self.param_box(lo, hi)?)?;
                pts.extend(design.physical_points());
            }
            pts.extend(structured_points(lo, hi, self.settings.grid_points));
        }
        Ok(self.unknown(&pts).len() + 2 * boxes.len())
    }

    /// Whether refining `boxes` would overrun the budget (checked before any evaluation).
    fn over_budget(
        &self,
        boxes: &[(&[f64], &[f64])],
        made: &[Rc<Piece>],
    ) -> Result<bool, IntervalError> {
        let cost = self.refine_cost(boxes, made)?;
        Ok(self.simulations.saturating_add(cost) > self.settings.max_simulations)
    }

    /// A fit on `[lo, hi]` by the rule, or `None` if a design point failed under collocation.
    fn refit(&mut self, lo: &[f64], hi: &[f64]) -> Result<Option<Piece>, EncloseError<E>> {
        let bx = self.param_box(lo, hi)?;
        let (basis, design, fit_settings) = (self.rule)(&bx)?;
        let pts = design.physical_points();
        self.evaluate(&pts, true)?;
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
            self.evaluate(&pts, piece.own)?;
        }
        let (mut lo, mut hi) = (ext.min, ext.max);
        let mut error: f64 = 0.0;
        let mut points = Vec::new();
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
            points.push(k.clone());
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

    /// Refines output `o` from the inherited piece `start` until a stop rule holds (module docs).
    fn output(
        &mut self,
        o: usize,
        start: &Rc<Piece>,
        made: &mut Vec<Rc<Piece>>,
    ) -> Result<(OutputEnclosure, Vec<Rc<Piece>>), EncloseError<E>> {
        let mut pieces = vec![Rc::clone(start)];
        let mut verdicts = vec![self.assess(start, o)?];
        // each piece's ancestors' errors: the piece it was split from, and that piece's parent
        let mut ancestors = vec![(f64::INFINITY, f64::INFINITY)];
        let res = self.resolution_of(o, &verdicts[0]);
        let stop = loop {
            if let Some(reason) = self.settled(&verdicts, res) {
                break reason;
            }
            let worst = worst_piece(&verdicts);
            let piece = Rc::clone(&pieces[worst]);
            if !piece.own {
                if self.over_budget(&[(&piece.lo, &piece.hi)], made)? {
                    break StopReason::Budget;
                }
                match self.piece_on(&piece.lo, &piece.hi, made)? {
                    Some(p) => {
                        verdicts[worst] = self.assess(&p, o)?;
                        pieces[worst] = p;
                        continue;
                    }
                    None => break StopReason::FitFailed,
                }
            }
            if at_noise(verdicts[worst].error, ancestors[worst].1, res) {
                break StopReason::Resolution;
            }
            if pieces.len() >= self.settings.max_pieces {
                break StopReason::Budget;
            }
            match self.split(o, &piece, made)? {
                Split::Done([(a, va), (b, vb)]) => {
                    let up = (verdicts[worst].error, ancestors[worst].0);
                    pieces[worst] = a;
                    verdicts[worst] = va;
                    ancestors[worst] = up;
                    pieces.insert(worst + 1, b);
                    verdicts.insert(worst + 1, vb);
                    ancestors.insert(worst + 1, up);
                }
                Split::Stopped(reason) => break reason,
            }
        };
        let (lo, hi) = (start.lo.clone(), start.hi.clone());
        Ok((self.summarise(o, &lo, &hi, &verdicts, stop), pieces))
    }

    /// The stop reason that holds without refining: validation off, the row's width at the
    /// resolution, or every piece's error within the tolerance.
    fn settled(&self, verdicts: &[Verdict], res: f64) -> Option<StopReason> {
        if !self.settings.validate {
            return Some(StopReason::NoValidation);
        }
        let (elo, ehi) = union(verdicts);
        let width = ehi - elo;
        if width <= RESOLUTION_WIDTHS * res {
            return Some(StopReason::Resolution);
        }
        let worst = worst_piece(verdicts);
        (verdicts[worst].error <= self.settings.tolerance * width).then_some(StopReason::Tolerance)
    }

    /// Splits `piece` in half along output `o`'s worst parameter (the one whose coefficients decay
    /// slowest) and assesses both halves, unless that would overrun the budget or a fit fails.
    fn split(
        &mut self,
        o: usize,
        piece: &Piece,
        made: &mut Vec<Rc<Piece>>,
    ) -> Result<Split, EncloseError<E>> {
        let axis = piece.fit.quality()[o].worst_parameter;
        let mid = 0.5 * (piece.lo[axis] + piece.hi[axis]);
        let (mut hi_a, mut lo_b) = (piece.hi.clone(), piece.lo.clone());
        hi_a[axis] = mid;
        lo_b[axis] = mid;
        if self.over_budget(&[(&piece.lo, &hi_a), (&lo_b, &piece.hi)], made)? {
            return Ok(Split::Stopped(StopReason::Budget));
        }
        let (Some(a), Some(b)) = (
            self.piece_on(&piece.lo, &hi_a, made)?,
            self.piece_on(&lo_b, &piece.hi, made)?,
        ) else {
            return Ok(Split::Stopped(StopReason::FitFailed));
        };
        let (va, vb) = (self.assess(&a, o)?, self.assess(&b, o)?);
        Ok(Split::Done([(a, va), (b, vb)]))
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
        let distinct = distinct_points(verdicts);
        let status = status(stop, width <= RESOLUTION_WIDTHS * res, distinct, verdicts);
        // Rounding of the values themselves: a few ulps.
        let rounding = 4.0 * f64::EPSILON * lower.abs().max(upper.abs());
        let below = status == BoundStatus::BelowResolution;
        let (outer_lower, outer_upper, error_bound, max_abs_error) =
            outer(verdicts, s.safety_factor, below, res, rounding);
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
            points: verdicts.iter().map(|v| v.points.len()).sum(),
            evidence: (status == BoundStatus::Verified)
                .then(|| Evidence::new(distinct, s.tolerance)),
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

/// The status of a row's output (the order of the module docs): validation off, the width at the
/// resolution, too few points (fewer than [`MIN_VERIFIED_POINTS`] distinct successful points, or a
/// piece without any) for `verified`, no point at all for anything else, then the stop reason.
fn status(
    stop: StopReason,
    at_resolution: bool,
    distinct: usize,
    verdicts: &[Verdict],
) -> BoundStatus {
    let every_piece = verdicts.iter().all(|v| !v.points.is_empty());
    match stop {
        StopReason::NoValidation => BoundStatus::Unverified,
        StopReason::Resolution if at_resolution => BoundStatus::BelowResolution,
        StopReason::Tolerance if every_piece && distinct >= MIN_VERIFIED_POINTS => {
            BoundStatus::Verified
        }
        StopReason::Tolerance => BoundStatus::Unverified,
        _ if distinct == 0 => BoundStatus::Unverified,
        _ => BoundStatus::Inflated,
    }
}

/// The outer enclosure over the pieces, the largest error bound and the largest validated error:
/// each piece's estimate widened by `max(s · e, LOO, r, rounding)`, or by `max(s · e, rounding)`
/// when the row is `below` the resolution (the estimate is then the observed range; the fits'
/// residuals there measure the model's jitter, the resolution a systematic discretisation error).
fn outer(
    verdicts: &[Verdict],
    safety: f64,
    below: bool,
    res: f64,
    rounding: f64,
) -> (f64, f64, f64, f64) {
    let mut acc = (f64::INFINITY, f64::NEG_INFINITY, 0.0_f64, 0.0_f64);
    for v in verdicts {
        let eb = if below {
            (safety * v.error).max(rounding)
        } else {
            (safety * v.error).max(v.loo).max(res).max(rounding)
        };
        acc = (
            acc.0.min(v.lo - eb),
            acc.1.max(v.hi + eb),
            acc.2.max(eb),
            acc.3.max(v.error),
        );
    }
    acc
}

/// The piece with the largest validated error.
fn worst_piece(verdicts: &[Verdict]) -> usize {
    (0..verdicts.len())
        .max_by(|&a, &b| verdicts[a].error.total_cmp(&verdicts[b].error))
        .expect("a piece")
}

/// Whether splitting a piece cannot help: its error `error` is at the numerical resolution `res`
/// (within [`RESOLUTION_WIDTHS`] of it) and the two splits that made it did not cut the error of
/// the piece two splits up, `grandparent`, to [`SPLIT_GAIN`] of it (a piece split fewer than twice
/// is split again). Noise does not shrink with the piece; a fit error does, so `r` alone (a
/// systematic integrator error, common to neighbouring points) does not stop a refinement whose
/// splits still reduce the error. Two splits, not one: at a kink one halving can raise the error
/// (the kink moves from near a piece's end to near its middle), two halvings cut it.
fn at_noise(error: f64, grandparent: f64, res: f64) -> bool {
    error <= RESOLUTION_WIDTHS * res && error > SPLIT_GAIN * grandparent
}

/// Distinct validation points over the pieces (a point on a shared face counts once).
fn distinct_points(verdicts: &[Verdict]) -> usize {
    let mut all: Vec<&Vec<u64>> = verdicts.iter().flat_map(|v| &v.points).collect();
    all.sort_unstable();
    all.dedup();
    all.len()
}

fn union(verdicts: &[Verdict]) -> (f64, f64) {
    verdicts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v.lo), b.max(v.hi))
        })
}
