//! Certified bounds of the polynomial: branch and bound on the exact re-expansion.
//!
//! The scan (see [`crate::interval::bounds`]) returns values the polynomial *takes*, so it can only
//! under-estimate the range; the inclusion bound (eqs. 24–25) over-estimates it. Branch and bound
//! closes the gap to a tolerance: every box `B` of a partition of the (sub-)box carries the
//! inclusion bound of the polynomial re-expanded exactly on `B`,
//!
//! ```text
//! ub(B) = c_0(B) + Σ_{i≠0} |c_i(B)|      (c(B): Chebyshev coefficients on B, x = α + βu)
//! ```
//!
//! The box with the largest `ub` is split in two along the parameter with the largest coefficient
//! content `Σ_{i_l>0} |c_i(B)|`; each child's centre value updates the incumbent; boxes with
//! `ub + ρ − incumbent ≤ tol` are discarded (they cannot raise the maximum by more than the
//! tolerance), but the largest `ub` of every discarded box is kept. On a box of width `h` around a
//! maximum the overestimate is `O(h²)` (the linear terms either vanish or are exact at a face), so
//! few splits are needed.
//!
//! # What is certified
//!
//! The *polynomial's* range over the requested (sub-)box, not the model's: the distance from the
//! polynomial to the model is the fit error, estimated by [`crate::interval::quality`] and checked
//! against the true model by the studies' validation, never bounded here.
//!
//! * `outer` always contains the range: `outer.hi` is the largest of the incumbent and the `ub` of
//!   every box of the final partition — discarded boxes, and the boxes still queued when the box
//!   budget runs out — plus the rounding allowance `ρ` (likewise for the minimum). This holds for
//!   any tolerance, any budget and any starting scan; a weak scan or a loose tolerance only makes
//!   `outer` wider, never smaller than the range.
//! * `inner` is the pair of values the polynomial takes at `argmin`/`argmax` (the scan's, improved
//!   by the box centres), so (up to the rounding of one evaluation)
//!   `outer.lo ≤ min p ≤ inner.lo ≤ inner.hi ≤ max p ≤ outer.hi`.
//! * `converged` is exactly `outer.hi − inner.hi ≤ tol && inner.lo − outer.lo ≤ tol` for the
//!   returned numbers (`tol` and `rounding` are reported in [`CertifiedBounds`]); it is `false` only
//!   when the box budget ran out first (the bounds are then still enclosures, just wider).
//! * `tol = max(rel_tol · w, 2ρ)`, `w` the scan range `max − min` (or `Σ_{i≠0}|c_i|` when the scan
//!   range is zero): a gap below the rounding allowance cannot be certified.
//!
//! **Rounding.** The bounds are computed in ordinary floating point (no directed rounding). The
//! allowance `ρ = 8 · m · (k+1)² · ε · Σ_i |c_i|` (ε the machine epsilon, `m` parameters, order
//! `k`, `c` the coefficients of the output) is added to both outer bounds to cover the rounding of
//! the re-expansion (the affine matrices grow their error like `k²` near the faces) and of the
//! point evaluations; it is a sized allowance, not an interval-arithmetic proof. It is about
//! `4·10⁻¹³ Σ|c_i|` for `m = 3`, `k = 8`.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use serde::{Deserialize, Serialize};

use super::basis::affine_matrix;
use super::bounds::{BoundsWorkspace, Extremes, Interval, ScanSettings};
use super::error::{IntervalError, Result};
use super::fit::Surrogate;

/// Settings of [`Surrogate::certified_bounds`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CertifySettings {
    /// Target gap `outer − inner`, relative to the scan range `max − min` (or to `Σ|c_i|`, `i ≠ 0`,
    /// when the scan range is zero), never below twice the rounding allowance. Default `1e-6`. Any
    /// value `≥ 0` gives a valid enclosure; a loose one only makes `outer` wider.
    pub rel_tol: f64,
    /// Most boxes examined per extreme (default 200,000).
    pub max_boxes: usize,
    /// Scan that provides the starting incumbents.
    pub scan: ScanSettings,
}

impl CertifySettings {
    /// Checks `rel_tol` and `max_boxes`, naming the bad field (the scan settings are checked by
    /// the scan).
    fn validate(&self) -> Result<()> {
        if !(self.rel_tol.is_finite() && self.rel_tol >= 0.0) {
            return Err(IntervalError::InvalidSetting {
                name: "rel_tol",
                value: self.rel_tol,
                reason: "must be a finite fraction >= 0",
            });
        }
        if self.max_boxes == 0 {
            return Err(IntervalError::InvalidSetting {
                name: "max_boxes",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        Ok(())
    }
}

impl Default for CertifySettings {
    fn default() -> Self {
        Self {
            rel_tol: 1e-6,
            max_boxes: 200_000,
            scan: ScanSettings::default(),
        }
    }
}

/// Inner and outer bounds of one output over a (sub-)box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CertifiedBounds {
    /// Output index.
    pub output: usize,
    /// Range of values the polynomial takes at `argmin`/`argmax` (inside the true range).
    pub inner: Interval,
    /// Contains the polynomial's range over the box, whatever the tolerance, budget and scan (up
    /// to floating-point rounding, for which [`CertifiedBounds::rounding`] is included). This is
    /// the polynomial's range, not the model's (see the [module docs](self)).
    pub outer: Interval,
    /// Where `inner.lo` is taken (physical).
    pub argmin: Vec<f64>,
    /// Where `inner.hi` is taken (physical).
    pub argmax: Vec<f64>,
    /// Exactly `outer.hi − inner.hi ≤ tol && inner.lo − outer.lo ≤ tol` for the returned numbers;
    /// `false` only when the box budget ran out first.
    pub converged: bool,
    /// Absolute tolerance on each gap: `max(rel_tol · w, 2 · rounding)` (see
    /// [`CertifySettings::rel_tol`]).
    pub tol: f64,
    /// Rounding allowance added to both outer bounds: `8 · m · (k+1)² · ε · Σ_i |c_i|`.
    pub rounding: f64,
    /// Boxes examined (both extremes).
    pub boxes: usize,
}

struct Node {
    ub: f64,
    lo: Vec<f64>,
    hi: Vec<f64>,
    split: usize,
}
impl PartialEq for Node {
    fn eq(&self, other: &Self) -> bool {
        self.ub.total_cmp(&other.ub) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Node {
    fn cmp(&self, other: &Self) -> Ordering {
        self.ub.total_cmp(&other.ub)
    }
}

/// The inner and outer intervals from the two searches' `(outer, incumbent)` results: `max`
/// from the search for the maximum, `neg_min` from the search for the maximum of the negated
/// output (so its numbers are negated back).
fn inner_and_outer(max: (f64, f64), neg_min: (f64, f64)) -> (Interval, Interval) {
    let (hi_outer, hi_inner) = max;
    let (lo_outer, lo_inner) = neg_min;
    let inner = Interval {
        lo: -lo_inner,
        hi: hi_inner,
    };
    let outer = Interval {
        lo: -lo_outer,
        hi: hi_outer,
    };
    (inner, outer)
}

impl Surrogate {
    /// Certified bounds of one output over the sub-box `[lo, hi]` (physical; the fit box when
    /// `lo`/`hi` are its bounds): scan for the inner bound, then branch and bound on the exact
    /// re-expansion for the outer bound.
    pub fn certified_bounds(
        &self,
        output: usize,
        lo: &[f64],
        hi: &[f64],
        settings: &CertifySettings,
    ) -> Result<CertifiedBounds> {
        settings.validate()?;
        let mut ws = self.workspace();
        let mut ext = Extremes::new(self.dim());
        self.sub_box_extremes_into(output, lo, hi, &settings.scan, &mut ws, &mut ext)?;
        let c = self.coeffs_of(output).to_vec();
        let (tol, rounding) = self.gap_tolerance(&c, &ext, settings.rel_tol);
        let ulo = ws.ulo.clone();
        let uhi = ws.uhi.clone();
        let mut x_max = self.unit_of(&ext.argmax);
        let mut x_min = self.unit_of(&ext.argmin);
        let (hi_outer, hi_inner, n_hi) = self.branch_and_bound(
            &c,
            &ulo,
            &uhi,
            ext.max,
            &mut x_max,
            tol,
            rounding,
            settings.max_boxes,
            &mut ws,
        );
        let neg: Vec<f64> = c.iter().map(|v| -v).collect();
        let (lo_outer, lo_inner, n_lo) = self.branch_and_bound(
            &neg,
            &ulo,
            &uhi,
            -ext.min,
            &mut x_min,
            tol,
            rounding,
            settings.max_boxes,
            &mut ws,
        );
        let (inner, outer) = inner_and_outer((hi_outer, hi_inner), (lo_outer, lo_inner));
        // judged on the returned numbers, not on the search's own bookkeeping
        let converged = outer.hi - inner.hi <= tol && inner.lo - outer.lo <= tol;
        Ok(CertifiedBounds {
            output,
            inner,
            outer,
            argmin: self.physical_in(&x_min, lo, hi),
            argmax: self.physical_in(&x_max, lo, hi),
            converged,
            tol,
            rounding,
            boxes: n_hi + n_lo,
        })
    }

    /// The absolute gap tolerance `max(rel_tol · w, 2ρ)` and the rounding allowance
    /// `ρ = 8 · m · (k+1)² · ε · Σ_i |c_i|`, with `w` the scan range, or `Σ_{i≠0} |c_i|` when that
    /// is zero.
    fn gap_tolerance(&self, c: &[f64], ext: &Extremes, rel_tol: f64) -> (f64, f64) {
        let w = ext.max - ext.min;
        let scale = if w > 0.0 {
            w
        } else {
            c[1..]
                .iter()
                .map(|v| v.abs())
                .sum::<f64>()
                .max(f64::MIN_POSITIVE)
        };
        let k = self.basis.order();
        let l1: f64 = c.iter().map(|v| v.abs()).sum();
        let rounding = 8.0 * (self.dim() * (k + 1) * (k + 1)) as f64 * f64::EPSILON * l1;
        ((rel_tol * scale).max(2.0 * rounding), rounding)
    }

    /// The physical point `k` in unit coordinates of the fit box.
    fn unit_of(&self, k: &[f64]) -> Vec<f64> {
        let mut x = vec![0.0; self.dim()];
        self.bx.to_unit_into(k, &mut x);
        x
    }

    /// The unit point `x` in physical coordinates, clamped to `[lo, hi]`.
    fn physical_in(&self, x: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
        let mut k = vec![0.0; x.len()];
        self.bx.to_physical_into(x, &mut k);
        for l in 0..k.len() {
            k[l] = k[l].clamp(lo[l], hi[l]);
        }
        k
    }

    /// [`Surrogate::certified_bounds`] of every output over `[lo, hi]`, in parallel over outputs
    /// (rayon), in output order.
    pub fn certified_bounds_all(
        &self,
        lo: &[f64],
        hi: &[f64],
        settings: &CertifySettings,
    ) -> Result<Vec<CertifiedBounds>> {
        use rayon::prelude::*;
        (0..self.outputs)
            .into_par_iter()
            .map(|o| self.certified_bounds(o, lo, hi, settings))
            .collect()
    }

    /// Maximises `p` (coefficients `c`) over the unit box `[ulo, uhi]`; returns
    /// `(outer, incumbent, boxes)` and updates `xbest`.
    ///
    /// `outer` is the largest of the incumbent and `ub + rounding` over every box of the final
    /// partition: the boxes discarded on the way (tracked in `pruned`) and, when the budget runs
    /// out, those still queued (the heap's top is their largest `ub`). A box is discarded when
    /// `ub + rounding − incumbent ≤ tol`; since the incumbent only grows, every discarded box still
    /// meets that test at the end, so `outer − incumbent ≤ tol` whenever the queue empties or its
    /// top meets the test.
    #[allow(clippy::too_many_arguments)]
    fn branch_and_bound(
        &self,
        c: &[f64],
        ulo: &[f64],
        uhi: &[f64],
        start: f64,
        xbest: &mut [f64],
        tol: f64,
        rounding: f64,
        max_boxes: usize,
        ws: &mut BoundsWorkspace,
    ) -> (f64, f64, usize) {
        let m = self.dim();
        let mut best = start;
        // largest ub among the discarded boxes
        let mut pruned = f64::NEG_INFINITY;
        let mut heap = BinaryHeap::new();
        let root = self.bound_node(c, ulo.to_vec(), uhi.to_vec(), ws);
        let mut boxes = 1;
        heap.push(root);
        let mut centre = vec![0.0; m];
        let outer = |top: f64, pruned: f64, best: f64| (top.max(pruned) + rounding).max(best);
        while let Some(node) = heap.pop() {
            // the popped box has the largest ub of the queue: the rest are no worse
            if node.ub + rounding - best <= tol || boxes >= max_boxes {
                return (outer(node.ub, pruned, best), best, boxes);
            }
            let l = node.split;
            let mid = 0.5 * (node.lo[l] + node.hi[l]);
            for half in 0..2 {
                let mut lo = node.lo.clone();
                let mut hi = node.hi.clone();
                if half == 0 {
                    hi[l] = mid;
                } else {
                    lo[l] = mid;
                }
                for q in 0..m {
                    centre[q] = 0.5 * (lo[q] + hi[q]);
                }
                let v = self.basis.eval(c, &centre, &mut ws.s);
                if v > best {
                    best = v;
                    xbest.copy_from_slice(&centre);
                }
                let child = self.bound_node(c, lo, hi, ws);
                boxes += 1;
                if child.ub + rounding - best <= tol {
                    pruned = pruned.max(child.ub);
                } else {
                    heap.push(child);
                }
            }
        }
        (outer(f64::NEG_INFINITY, pruned, best), best, boxes)
    }

    /// Re-expands `c` on the unit box `[lo, hi]`: its inclusion upper bound and split direction.
    fn bound_node(&self, c: &[f64], lo: Vec<f64>, hi: Vec<f64>, ws: &mut BoundsWorkspace) -> Node {
        let m = self.dim();
        let k = self.basis.order();
        let k1 = k + 1;
        for l in 0..m {
            let alpha = 0.5 * (lo[l] + hi[l]);
            let beta = 0.5 * (hi[l] - lo[l]);
            affine_matrix(alpha, beta, k, &mut ws.mats[l * k1 * k1..(l + 1) * k1 * k1]);
        }
        self.basis.transform(c, &ws.mats, &mut ws.tc, &mut ws.tt);
        let ub = ws.tc[0] + ws.tc[1..].iter().map(|v| v.abs()).sum::<f64>();
        // a NaN (overflow inside the re-expansion) must not be dropped by `max`: bound it by +∞
        let ub = if ub.is_nan() { f64::INFINITY } else { ub };
        // split along the parameter carrying the most coefficient mass (widest as a tie-break)
        let mut content = vec![0.0f64; m];
        for t in 1..self.basis.len() {
            let idx = self.basis.multi_index(t);
            for l in 0..m {
                if idx[l] > 0 {
                    content[l] += ws.tc[t].abs();
                }
            }
        }
        let mut split = (0..m).find(|&l| hi[l] > lo[l]).unwrap_or(0);
        for l in 0..m {
            let better = content[l] > content[split]
                || (content[l] == content[split] && hi[l] - lo[l] > hi[split] - lo[split]);
            if better && hi[l] > lo[l] {
                split = l;
            }
        }
        Node { ub, lo, hi, split }
    }
}
