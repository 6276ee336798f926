//! The equalities of the KKT polish (module `polish`): its *pieces*, and their values and
//! gradients at a point, where a kinked bound is probed on each of its active branches.
//!
//! **Pieces.** A smooth active constraint `j` is one piece, `h_j(s) = −η`, valued by the bound
//! model at `s`. A kinked constraint `g_j = max_k g_jᵏ` (module `bundle`) whose optimum lies on
//! the kink has several active smooth branches; each is a piece `h_jᵏ(s) = −η` with its own
//! multiplier `λ_jᵏ`, and the constraint's multiplier is their sum (as the subproblem's cut duals
//! add up). The active branches are read from the SCP's last subproblem: the iterate's own
//! linearisation and every bundle cut with a dual above [`ACTIVE_SHARE`] of the constraint's and
//! a value `≥ −active_tol`; each carries an *anchor*, the branch's gradient last seen.
//!
//! **Probing a branch.** The bound model returns only the largest branch at `s`, with its
//! gradient. Branch `k` of a constraint with other active branches is valued at a probe point
//! `s + D`, `D_i = r s_i w_i`, `w = u ⊙ s/‖u ⊙ s‖_∞`, `u = a_k − mean_{l≠k} a_l` (the anchors):
//! along `D` the branch gains `r Σ u_i² s_i²/‖u ⊙ s‖_∞ > 0` on the others, so for `r` large enough
//! it is the largest there, which is checked (the returned gradient is the anchor's branch, no
//! jump above `bundle::KINK_MIN_JUMP`). `r` starts at [`PROBE_MIN`] and grows 8× up to
//! [`PROBE_MAX`]. Then `h_jᵏ(s) = h_j(s + D) − a_j(s + D)·D + O(r²)` and `∇h_jᵏ(s) = a_j(s + D) +
//! O(r)`: at the polished optimum the branches are equal, `r` = 10⁻⁹ suffices, and the gradient's
//! error (10⁻⁹ relative) is below the step test. A probe outside the box ends the polish.
//!
//! **Curvature base.** The differenced curvature of a branch (module `polish`) needs its gradient
//! at `y` and `y + δ_q e_q` on the same branch, so it is taken about `y = s + D` with `r ≥`
//! [`CURVATURE_PROBE`] (a kink within the difference step `δ_q = 10⁻⁶ s_q` would otherwise be read
//! as curvature); every difference point is checked to lie on the branch.

use super::bundle::{is_kink, CutRow};
use super::error::AllocError;
use super::iterate::Point;

/// A cut's (or the iterate's own branch's) dual must exceed this share of its constraint's for the
/// branch to count as active.
pub(crate) const ACTIVE_SHARE: f64 = 1e-6;
/// Smallest relative probe radius `r`.
pub(crate) const PROBE_MIN: f64 = 1e-9;
/// Largest relative probe radius `r`: beyond it the branch is not reached and the polish ends.
pub(crate) const PROBE_MAX: f64 = 1e-2;
/// Smallest relative probe radius of a branch's curvature base.
pub(crate) const CURVATURE_PROBE: f64 = 3e-5;

/// The bound model as the polish calls it: the point at scaled half-widths `s`.
pub(crate) type Eval<'e> = dyn Fn(&[f64]) -> Result<Point, AllocError> + 'e;

/// One equality of the polished KKT system.
#[derive(Debug, Clone)]
pub(crate) struct Piece {
    /// The constraint it belongs to.
    pub constraint: usize,
    /// Its branch's gradient at the SCP's optimum, for a constraint with other active branches
    /// (`None`: the bound model's own value).
    pub anchor: Option<Vec<f64>>,
    /// Its multiplier at the SCP's optimum (cost units).
    pub dual: f64,
}

/// The pieces at the SCP's optimum `start` with the constraints' `duals`, the last subproblem's
/// bundle `cuts` and their `cut_duals` (module docs); `active_tol` in normalised units.
pub(crate) fn active_pieces(
    start: &Point,
    duals: &[f64],
    cuts: &[CutRow],
    cut_duals: &[f64],
    active_tol: f64,
) -> Vec<Piece> {
    let mut pieces = Vec::new();
    for (j, &dual) in duals.iter().enumerate() {
        if dual <= 0.0 {
            continue;
        }
        let mut branches: Vec<Piece> = cuts
            .iter()
            .zip(cut_duals)
            .filter(|(c, &z)| {
                c.constraint == j && z > ACTIVE_SHARE * dual && c.value >= -active_tol
            })
            .map(|(c, &z)| Piece {
                constraint: j,
                anchor: Some(c.grad.clone()),
                dual: z,
            })
            .collect();
        let own = dual - branches.iter().map(|p| p.dual).sum::<f64>();
        if own > ACTIVE_SHARE * dual && start.h[j] >= -active_tol {
            let anchor = (!branches.is_empty()).then(|| start.a[j].clone());
            branches.insert(
                0,
                Piece {
                    constraint: j,
                    anchor,
                    dual: own,
                },
            );
        }
        pieces.append(&mut branches);
    }
    pieces
}

/// The pieces' values and gradients at one point.
#[derive(Debug, Clone)]
pub(crate) struct PieceValues {
    /// The bound model at the point itself.
    pub point: Point,
    /// `h` of each piece (normalised).
    pub h: Vec<f64>,
    /// `∇_s h` of each piece.
    pub a: Vec<Vec<f64>>,
    /// The probe radius each anchored piece needed (0 for the others).
    pub radius: Vec<f64>,
}

/// The bound model behind the polish, counting its evaluations.
pub(crate) struct Probe<'e> {
    pub eval: &'e Eval<'e>,
    /// Lower ends of the scaled ranges (the upper ends are 1).
    pub s_min: &'e [f64],
    pub evaluations: std::cell::Cell<usize>,
}

impl Probe<'_> {
    /// The bound model at `s`, counted.
    pub fn point(&self, s: &[f64]) -> Result<Point, String> {
        self.evaluations.set(self.evaluations.get() + 1);
        (self.eval)(s).map_err(|e| format!("bound evaluation failed: {e}"))
    }

    /// The pieces at the evaluated `point`; anchored pieces probed from radius `r_min` (module
    /// docs).
    pub fn pieces(
        &self,
        pieces: &[Piece],
        point: Point,
        r_min: f64,
    ) -> Result<PieceValues, String> {
        let n = point.s.len();
        let (mut h, mut a, mut radius) = (Vec::new(), Vec::new(), Vec::new());
        for (k, piece) in pieces.iter().enumerate() {
            let j = piece.constraint;
            let Some(anchor) = &piece.anchor else {
                h.push(point.h[j]);
                a.push(point.a[j].clone());
                radius.push(0.0);
                continue;
            };
            let b = self.branch(&point, j, anchor, &others(pieces, k), r_min)?;
            h.push(b.point.h[j] - (0..n).map(|i| b.point.a[j][i] * b.d[i]).sum::<f64>());
            a.push(b.point.a[j].clone());
            radius.push(b.radius);
        }
        Ok(PieceValues {
            point,
            h,
            a,
            radius,
        })
    }

    /// Branch `anchor` of constraint `j` at `at.s`, probed from radius `r_min` away from the
    /// `other` branches' anchors (from the returned branch where there are none): the probe point
    /// (`at` itself when it is on the branch already and no other branch is active).
    pub fn branch(
        &self,
        at: &Point,
        j: usize,
        anchor: &[f64],
        other: &[&[f64]],
        r_min: f64,
    ) -> Result<Branch, String> {
        let s = &at.s;
        let n = s.len();
        let own = [at.a[j].as_slice()];
        let other = if !other.is_empty() {
            other
        } else if is_kink(anchor, &at.a[j], 0.0) {
            &own[..]
        } else {
            let (point, d) = (at.clone(), vec![0.0; n]);
            return Ok(Branch {
                point,
                d,
                radius: 0.0,
            });
        };
        let u: Vec<f64> = (0..n)
            .map(|i| anchor[i] - other.iter().map(|a| a[i]).sum::<f64>() / other.len() as f64)
            .collect();
        let us = (0..n).map(|i| (u[i] * s[i]).abs()).fold(0.0, f64::max);
        if !(us > 0.0 && us.is_finite()) {
            return Err(format!("the branches of constraint {j} have one gradient"));
        }
        let mut r = r_min.max(PROBE_MIN);
        while r <= PROBE_MAX {
            let d: Vec<f64> = (0..n).map(|i| r * s[i] * u[i] * s[i] / us).collect();
            let y: Vec<f64> = (0..n).map(|i| s[i] + d[i]).collect();
            if (0..n).any(|i| y[i] <= self.s_min[i] || y[i] >= 1.0) {
                return Err(format!(
                    "a probe of constraint {j}'s branch left the ranges"
                ));
            }
            let point = self.point(&y)?;
            if !is_kink(anchor, &point.a[j], 0.0) {
                return Ok(Branch {
                    point,
                    d,
                    radius: r,
                });
            }
            r *= 8.0;
        }
        Err(format!(
            "a branch of constraint {j} was not reached by its probes"
        ))
    }
}

impl Probe<'_> {
    /// Another branch of kinked constraint `j` at `at`, for a constraint whose last subproblem
    /// holds no cut of one: its gradient at the first probe `s ± r s_i e_i` along a free
    /// half-width `i` whose gradient is a kink away from `at`'s own (`r` from [`PROBE_MIN`],
    /// growing 8× up to [`PROBE_MAX`]; probes outside the ranges are skipped). At most
    /// `2 |free|` evaluations per radius.
    pub fn other_branch(&self, at: &Point, j: usize, free: &[usize]) -> Result<Vec<f64>, String> {
        let mut r = PROBE_MIN;
        while r <= PROBE_MAX {
            for &i in free {
                for sign in [1.0, -1.0] {
                    let mut y = at.s.clone();
                    y[i] *= 1.0 + sign * r;
                    if y[i] <= self.s_min[i] || y[i] >= 1.0 {
                        continue;
                    }
                    let p = self.point(&y)?;
                    if is_kink(&at.a[j], &p.a[j], 0.0) {
                        return Ok(p.a[j].clone());
                    }
                }
            }
            r *= 8.0;
        }
        Err(format!(
            "constraint {j} showed a kink, the last subproblem has no cut of another branch of it \
             and no probe up to {PROBE_MAX} relative reached one"
        ))
    }
}

/// `pieces` with constraint `j`'s one piece split into two anchored ones: its branch at `at` and
/// the `found` branch, each with half its multiplier (Newton's first step puts the multipliers
/// right: the system is linear in them).
pub(crate) fn with_branch(pieces: Vec<Piece>, at: &Point, j: usize, found: Vec<f64>) -> Vec<Piece> {
    let mut out = Vec::with_capacity(pieces.len() + 1);
    for p in pieces {
        if p.constraint != j {
            out.push(p);
            continue;
        }
        let dual = 0.5 * p.dual;
        out.push(Piece {
            constraint: j,
            anchor: Some(at.a[j].clone()),
            dual,
        });
        out.push(Piece {
            constraint: j,
            anchor: Some(found.clone()),
            dual,
        });
    }
    out
}

/// A probe that reached its branch.
pub(crate) struct Branch {
    /// The bound model at the probe point `s + D`.
    pub point: Point,
    /// `D`.
    pub d: Vec<f64>,
    /// The relative radius `r` of `D`.
    pub radius: f64,
}

impl PieceValues {
    /// The pieces with their anchors moved to the gradients seen here (a curved branch's gradient
    /// turns as the polish moves).
    pub fn reanchored(&self, pieces: &[Piece]) -> Vec<Piece> {
        pieces
            .iter()
            .zip(&self.a)
            .map(|(p, a)| Piece {
                anchor: p.anchor.as_ref().map(|_| a.clone()),
                ..p.clone()
            })
            .collect()
    }
}

/// The anchors of the pieces of piece `k`'s constraint other than `k`.
pub(crate) fn others(pieces: &[Piece], k: usize) -> Vec<&[f64]> {
    let j = pieces[k].constraint;
    pieces
        .iter()
        .enumerate()
        .filter(|&(l, p)| l != k && p.constraint == j)
        .filter_map(|(_, p)| p.anchor.as_deref())
        .collect()
}
