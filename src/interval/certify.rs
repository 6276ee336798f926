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
//! `ub ≤ incumbent + tol` are discarded. On a box of width `h` around a maximum the overestimate is
//! `O(h²)` (the linear terms either vanish or are exact at a face), so few splits are needed.
//!
//! The result brackets the polynomial's true maximum: `inner.hi ≤ max p ≤ outer.hi`, and
//! `converged` says whether `outer.hi − inner.hi ≤ tol` was reached within the box budget
//! (likewise for the minimum). This certifies the polynomial, not the model: the surrogate error
//! is reported by [`crate::interval::quality`].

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
    /// for a constant polynomial). Default `1e-6`.
    pub rel_tol: f64,
    /// Most boxes examined per extreme (default 200,000).
    pub max_boxes: usize,
    /// Scan that provides the starting incumbents.
    pub scan: ScanSettings,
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
    /// Guaranteed to contain the polynomial's range over the box.
    pub outer: Interval,
    /// Where `inner.lo` is taken (physical).
    pub argmin: Vec<f64>,
    /// Where `inner.hi` is taken (physical).
    pub argmax: Vec<f64>,
    /// Whether both gaps reached the tolerance.
    pub converged: bool,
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
        if !(settings.rel_tol.is_finite() && settings.rel_tol >= 0.0) {
            return Err(IntervalError::InvalidSetting {
                name: "rel_tol",
                value: settings.rel_tol,
                reason: "must be a finite fraction >= 0",
            });
        }
        if settings.max_boxes == 0 {
            return Err(IntervalError::InvalidSetting {
                name: "max_boxes",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        let mut ws = self.workspace();
        let mut ext = Extremes::new(self.dim());
        self.sub_box_extremes_into(output, lo, hi, &settings.scan, &mut ws, &mut ext)?;
        let c = self.coeffs_of(output).to_vec();
        let scale = {
            let w = ext.max - ext.min;
            if w > 0.0 {
                w
            } else {
                c[1..]
                    .iter()
                    .map(|v| v.abs())
                    .sum::<f64>()
                    .max(f64::MIN_POSITIVE)
            }
        };
        let tol = settings.rel_tol * scale;
        let ulo = ws.ulo.clone();
        let uhi = ws.uhi.clone();
        let mut x_max = vec![0.0; self.dim()];
        let mut x_min = vec![0.0; self.dim()];
        self.bx.to_unit_into(&ext.argmax, &mut x_max);
        self.bx.to_unit_into(&ext.argmin, &mut x_min);
        let (hi_outer, hi_inner, ok_hi, n_hi) = self.branch_and_bound(
            &c,
            &ulo,
            &uhi,
            ext.max,
            &mut x_max,
            tol,
            settings.max_boxes,
            &mut ws,
        );
        let neg: Vec<f64> = c.iter().map(|v| -v).collect();
        let (lo_outer, lo_inner, ok_lo, n_lo) = self.branch_and_bound(
            &neg,
            &ulo,
            &uhi,
            -ext.min,
            &mut x_min,
            tol,
            settings.max_boxes,
            &mut ws,
        );
        let to_phys = |x: &[f64]| -> Vec<f64> {
            let mut k = vec![0.0; x.len()];
            self.bx.to_physical_into(x, &mut k);
            for l in 0..k.len() {
                k[l] = k[l].clamp(lo[l], hi[l]);
            }
            k
        };
        Ok(CertifiedBounds {
            output,
            inner: Interval {
                lo: -lo_inner,
                hi: hi_inner,
            },
            outer: Interval {
                lo: -lo_outer,
                hi: hi_outer,
            },
            argmin: to_phys(&x_min),
            argmax: to_phys(&x_max),
            converged: ok_hi && ok_lo,
            boxes: n_hi + n_lo,
        })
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

    /// Maximises `p` (coefficients `c`) over the unit box; returns
    /// `(outer, incumbent, converged, boxes)` and updates `xbest`.
    #[allow(clippy::too_many_arguments)]
    fn branch_and_bound(
        &self,
        c: &[f64],
        ulo: &[f64],
        uhi: &[f64],
        start: f64,
        xbest: &mut [f64],
        tol: f64,
        max_boxes: usize,
        ws: &mut BoundsWorkspace,
    ) -> (f64, f64, bool, usize) {
        let m = self.dim();
        let mut best = start;
        let mut heap = BinaryHeap::new();
        let root = self.bound_node(c, ulo.to_vec(), uhi.to_vec(), ws);
        let mut boxes = 1;
        heap.push(root);
        let mut centre = vec![0.0; m];
        while let Some(node) = heap.pop() {
            if node.ub <= best + tol {
                return (node.ub.max(best), best, true, boxes);
            }
            if boxes >= max_boxes {
                return (node.ub.max(best), best, false, boxes);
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
                if child.ub > best + tol {
                    heap.push(child);
                }
            }
        }
        (best, best, true, boxes)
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
