//! The surrogates as the allocator's [`BoundModel`]: per constraint, the scan extreme of its
//! surrogate over the design's box (worst case) or the smoothed quantile over the parts
//! (probability constraint, [`super::probability`]), with the gradient with respect to the
//! half-widths `t`.
//!
//! A tolerance zone that is not symmetric about the nominal (shift `m`, radius `r`: the box of `t`
//! is centre `c + m t`, half-width `r t`, [`boxes`]) enters by the chain rule
//! `d/dt = r ∂/∂(half-width) + m ∂/∂(centre)`, the centre derivative taken at the arg-extreme
//! (envelope theorem). An unfittable output's conservative bound is a constant shift of its value
//! ([`super::surrogates::SpeedSurrogate::fallback_margin`]).

use super::probability::{
    level as probability_level, quantile_with_gradient, surrogate_parts, QuantileScratch,
    SmoothQuantile,
};
use super::surrogates::AllocationSurrogates;
use crate::allocate::{BoundModel, BoundSide};
use crate::interval::{BoundsWorkspace, CentredBounds, IntervalError, ScanSettings, Surrogate};
use crate::study::spec::allocation::{boxes, AllocationStudy, ToleranceKind};
use std::cell::RefCell;

/// The surrogates as the allocator's [`BoundModel`]: the scan extreme over the box of a worst-case
/// constraint, the smoothed quantile over the parts of a probability constraint
/// ([`super::probability`]).
pub struct SurrogateBounds<'a> {
    surrogates: &'a AllocationSurrogates,
    /// Per constraint: (surrogate index, output index, side).
    map: Vec<(usize, usize, BoundSide)>,
    /// Per constraint: the quantile estimator of a probability constraint.
    quantiles: Vec<Option<SmoothQuantile>>,
    /// The standardised parts of the probability constraints (empty without any).
    parts: Vec<Vec<f64>>,
    /// Per parameter, the zone's (shift m, radius r): the box of `t` is centre `c + m t`, half-width
    /// `r t` ([`boxes`]); `None` when every zone is symmetric.
    zones: Option<Vec<(f64, f64)>>,
    scan: ScanSettings,
    work: RefCell<ZoneWork>,
}

/// Reused buffers of [`SurrogateBounds::eval`].
struct ZoneWork {
    ws: Vec<BoundsWorkspace>,
    cb: CentredBounds,
    qs: QuantileScratch,
    /// The box of the current design, and the gradients with respect to its centre.
    centre: Vec<f64>,
    half_width: Vec<f64>,
    grad_centre: Vec<f64>,
}

impl<'a> SurrogateBounds<'a> {
    /// The bound model of `alloc`'s constraints over `surrogates`; errors when the surrogate parts
    /// of the probability constraints cannot be drawn.
    pub fn new(
        alloc: &AllocationStudy,
        surrogates: &'a AllocationSurrogates,
    ) -> Result<Self, IntervalError> {
        let map = alloc
            .constraints
            .iter()
            .enumerate()
            .map(|(j, c)| {
                let (si, oi) = surrogates.site(j);
                (si, oi, c.bound)
            })
            .collect();
        let parts = surrogate_parts(alloc)?.unwrap_or_default();
        let quantiles = alloc
            .constraints
            .iter()
            .map(|c| {
                c.probability
                    .map(|p| SmoothQuantile::new(probability_level(c.bound, p), parts.len()))
            })
            .collect();
        let dim = alloc.tolerances.len();
        let zones = alloc
            .tolerances
            .iter()
            .any(|t| !t.zone.is_symmetric() && !matches!(t.kind, ToleranceKind::Catalogue(_)))
            .then(|| {
                alloc
                    .tolerances
                    .iter()
                    .map(|t| match t.kind {
                        ToleranceKind::Catalogue(_) => (0.0, 1.0),
                        _ => (t.zone.shift(), t.zone.radius()),
                    })
                    .collect()
            });
        Ok(Self {
            surrogates,
            map,
            quantiles,
            parts,
            zones,
            scan: ScanSettings::fast(),
            work: RefCell::new(ZoneWork {
                ws: surrogates
                    .speeds
                    .iter()
                    .map(|s| s.cells[0].workspace())
                    .collect(),
                cb: CentredBounds::new(dim),
                qs: QuantileScratch::default(),
                centre: vec![0.0; dim],
                half_width: vec![0.0; dim],
                grad_centre: vec![0.0; dim],
            }),
        })
    }
}

impl SurrogateBounds<'_> {
    /// The surrogate (of grade cell `cell`) and output index that bound constraint `j`.
    pub fn surrogate_of(&self, j: usize, cell: usize) -> (&Surrogate, usize) {
        let (si, oi, _) = self.map[j];
        (self.surrogates.speeds[si].surrogate(cell), oi)
    }

    /// The grade cell of the box `centre ± half_width` ([`super::grade_cells::GradeCells::cell_of`]).
    pub fn cell_of(&self, centre: &[f64], half_width: &[f64]) -> usize {
        self.surrogates.cells.cell_of(centre, half_width)
    }

    /// The standardised parts of the probability constraints (empty without any).
    pub fn parts(&self) -> &[Vec<f64>] {
        &self.parts
    }

    /// The point of the box `centre ± half_width` (already through the zones: [`boxes`]) where the
    /// surrogate of worst-case constraint `j` (grade cell `cell`) takes its scan extreme on the
    /// constraint's unsafe side.
    pub fn arg_extreme(
        &self,
        j: usize,
        cell: usize,
        centre: &[f64],
        half_width: &[f64],
    ) -> Result<Vec<f64>, IntervalError> {
        let (si, oi, side) = self.map[j];
        let s = self.surrogates.speeds[si].surrogate(cell);
        let mut guard = self.work.borrow_mut();
        let w = &mut *guard;
        s.centred_bounds_into(oi, centre, half_width, &self.scan, &mut w.ws[si], &mut w.cb)?;
        Ok(match side {
            BoundSide::Upper => w.cb.extremes.argmax.clone(),
            BoundSide::Lower => w.cb.extremes.argmin.clone(),
        })
    }

    /// Every constraint's bound at the design `centre ± t` (without the gradients).
    pub fn values(&self, centre: &[f64], t: &[f64]) -> Result<Vec<f64>, IntervalError> {
        let n = self.n_constraints();
        let mut v = vec![0.0; n];
        let mut g = vec![vec![0.0; t.len()]; n];
        self.eval(centre, t, &mut v, &mut g)?;
        Ok(v)
    }
}

impl SurrogateBounds<'_> {
    /// The scan extreme of output `oi` of `s` (surrogate `si`) on `side` over the current box in
    /// `w`, its gradient with respect to the half-widths into `grad`, and with zones the gradient
    /// with respect to the centre into `w.grad_centre` (envelope theorem: moving the centre moves
    /// the arg-extreme with it).
    fn scan_bound(
        &self,
        s: &Surrogate,
        (si, oi, side): (usize, usize, BoundSide),
        w: &mut ZoneWork,
        grad: &mut [f64],
    ) -> Result<f64, IntervalError> {
        s.centred_bounds_into(
            oi,
            &w.centre,
            &w.half_width,
            &self.scan,
            &mut w.ws[si],
            &mut w.cb,
        )?;
        let (v, g, at) = match side {
            BoundSide::Upper => (w.cb.extremes.max, &w.cb.dmax_dt, &w.cb.extremes.argmax),
            BoundSide::Lower => (w.cb.extremes.min, &w.cb.dmin_dt, &w.cb.extremes.argmin),
        };
        grad.copy_from_slice(g);
        if self.zones.is_some() {
            s.gradient_with(oi, at, &mut w.ws[si], &mut w.grad_centre)?;
        }
        Ok(v)
    }
}

impl BoundModel for SurrogateBounds<'_> {
    type Error = IntervalError;

    fn n_constraints(&self) -> usize {
        self.map.len()
    }

    fn eval(
        &self,
        centre: &[f64],
        half_width: &[f64],
        values: &mut [f64],
        grad: &mut [Vec<f64>],
    ) -> Result<(), IntervalError> {
        let mut guard = self.work.borrow_mut();
        let w = &mut *guard;
        // the boxes of the design: `t` spans each parameter's zone
        for l in 0..centre.len() {
            let (m, r) = self.zones.as_ref().map_or((0.0, 1.0), |z| z[l]);
            w.centre[l] = centre[l] + m * half_width[l];
            w.half_width[l] = r * half_width[l];
        }
        let cell = self.surrogates.cells.cell_of(&w.centre, &w.half_width);
        for (j, &(si, oi, side)) in self.map.iter().enumerate() {
            let s = self.surrogates.speeds[si].surrogate(cell);
            if let Some(q) = &self.quantiles[j] {
                values[j] = quantile_with_gradient(
                    s,
                    oi,
                    &w.centre,
                    &w.half_width,
                    &self.parts,
                    q,
                    &mut w.ws[si],
                    &mut w.qs,
                    &mut grad[j],
                    self.zones.is_some().then_some(&mut w.grad_centre[..]),
                )?;
            } else {
                values[j] = self.scan_bound(s, (si, oi, side), w, &mut grad[j])?;
            }
            // an unfittable output's conservative bound (a constant shift: the gradient stays)
            values[j] += side.sign() * self.surrogates.speeds[si].fallback_margin(cell, oi);
            // chain rule through the zone: d/dt = r ∂/∂(half-width) + m ∂/∂(centre)
            if let Some(z) = &self.zones {
                for (l, &(m, r)) in z.iter().enumerate() {
                    grad[j][l] = r * grad[j][l] + m * w.grad_centre[l];
                }
            }
        }
        Ok(())
    }
}

/// The boxes (centre, half-width) of an allocation's design ([`boxes`]: each tolerance's zone).
pub fn design_boxes(
    alloc: &AllocationStudy,
    a: &crate::allocate::Allocation,
) -> (Vec<f64>, Vec<f64>) {
    let centre: Vec<f64> = a.tolerances.iter().map(|t| t.nominal).collect();
    boxes(alloc, &centre, &a.half_widths())
}
