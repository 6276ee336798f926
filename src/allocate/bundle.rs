//! Safeguard of the SCP at non-smooth bounds: a bundle of gradients for a constraint whose bound has
//! a kink.
//!
//! An interval bound `g_j` is often the larger of several smooth branches (an arg-extreme that
//! switches with the box), `g_j = max(g_j¹, g_j²)`. Its linearisation at `sᵏ` sees the branch active
//! there only, so a step towards an optimum on the kink `g_j¹ = g_j²` overshoots onto the other
//! branch, is rejected, and the iterate zig-zags; the BFGS update then reads the gradient jump as a
//! huge curvature and the step stalls short of the optimum (observed: "optimal" 10 % above it).
//!
//! **Detection.** Between two evaluated points `s` and `s'` at log-step `δ = ‖ln(s'/s)‖_∞`, constraint
//! `j` has a *kink* when its normalised gradient jumps by more than a smooth bound can explain:
//!
//! ```text
//!   ‖a_j(s') − a_j(s)‖₂ > max(J_min, κ δ) · max(‖a_j(s)‖₂, ‖a_j(s')‖₂)
//! ```
//!
//! with `J_min =` [`KINK_MIN_JUMP`] and `κ =` [`KINK_CURVATURE`] (a smooth bound's gradient changes by
//! `O(δ)` relative over a log-step `δ`; a power `s^p` by `|p − 1|δ`, so κ = 20 leaves room for powers
//! up to ≈ 20), and where the model at `s` (with the bundle's cuts) falls short of `h_j(s')`. It is
//! tested on every trial point against the iterate.
//!
//! **Bundle.** For a kinked constraint the subproblem imposes, besides its linearisation at `sᵏ`,
//! those at up to [`BUNDLE_SIZE`] other points `p` where the gradient was different (cutting planes,
//! Kelley 1960; Lemaréchal 1978's bundle), one per branch (a newer cut replaces one whose gradient is
//! within [`KINK_MIN_JUMP`] of its own), and none of the branch the iterate is on:
//!
//! ```text
//!   c_p + a_j(p)·(s − sᵏ) ≤ ξ_j,      c_p = min(h_j(p) + a_j(p)·(sᵏ − p), h_j(sᵏ))
//! ```
//!
//! sharing the slack `ξ_j`, so the subproblem sees `max` of the branches' linearisations. The
//! constant is *down-shifted* to at most `h_j(sᵏ)` (a cut of a non-convex branch must not claim more
//! than the bound at the iterate; Schramm & Zowe 1992). The point `p` is the rejected trial point (the
//! other branch), or the previous iterate after an accepted step across the kink. The constraint's
//! multiplier is the sum of its rows' duals (every row moves with `L_j` alike), so shadow prices and
//! the merit penalty `ρ ≥ 2 max λ` keep their meaning. The BFGS update leaves out the gradient change
//! of a constraint across a kink (it is not curvature). A problem whose bounds show no kink never
//! builds a cut and is solved exactly as without the safeguard.

use super::iterate::Point;

/// Smallest relative gradient jump counted as a kink.
pub(crate) const KINK_MIN_JUMP: f64 = 0.1;
/// Relative gradient change per unit log-step that a smooth bound may show.
pub(crate) const KINK_CURVATURE: f64 = 20.0;
/// Linearisations kept per kinked constraint besides the one at the iterate.
pub(crate) const BUNDLE_SIZE: usize = 4;

/// A linearisation of constraint `j` at another point.
#[derive(Debug, Clone)]
struct Cut {
    s: Vec<f64>,
    h: f64,
    a: Vec<f64>,
}

/// A cut as the subproblem sees it at the iterate: `value + grad·(s − sᵏ) ≤ ξ_constraint`.
#[derive(Debug, Clone)]
pub(crate) struct CutRow {
    pub constraint: usize,
    pub value: f64,
    pub grad: Vec<f64>,
}

/// The cuts of every constraint, and which constraints showed a kink.
#[derive(Debug, Clone)]
pub(crate) struct Bundle {
    cuts: Vec<Vec<Cut>>,
}

fn norm(v: impl Iterator<Item = f64>) -> f64 {
    v.map(|x| x * x).sum::<f64>().sqrt()
}

/// Whether the gradient jump of one constraint between two points a log-step `step` apart is a kink
/// (module docs).
pub(crate) fn is_kink(a_from: &[f64], a_to: &[f64], step: f64) -> bool {
    let jump = norm(a_from.iter().zip(a_to).map(|(x, y)| y - x));
    let size = norm(a_from.iter().copied()).max(norm(a_to.iter().copied()));
    size > 0.0 && jump > KINK_MIN_JUMP.max(KINK_CURVATURE * step) * size
}

impl Bundle {
    pub fn new(m: usize) -> Self {
        Bundle {
            cuts: vec![Vec::new(); m],
        }
    }

    /// Constraints that showed a kink (have cuts).
    pub fn kinked(&self) -> Vec<usize> {
        (0..self.cuts.len())
            .filter(|&j| !self.cuts[j].is_empty())
            .collect()
    }

    /// Constraints whose gradient jumps between `from` and `to` (a log-step `step` apart) by a kink,
    /// where the model at `from` (`lin_h`, the bundle's) falls short of `h(to)`.
    pub fn kinks(from: &Point, to: &Point, lin_h: &[f64], step: f64) -> Vec<usize> {
        (0..from.h.len())
            .filter(|&j| to.h[j] > lin_h[j] && is_kink(&from.a[j], &to.a[j], step))
            .collect()
    }

    /// Adds the linearisation of each constraint in `which` at `p`. It replaces the cuts of the same
    /// branch (gradients within [`KINK_MIN_JUMP`] of its own: the newer linearisation is the closer
    /// one), and the oldest beyond [`BUNDLE_SIZE`].
    pub fn add(&mut self, which: &[usize], p: &Point) {
        for &j in which {
            let cuts = &mut self.cuts[j];
            cuts.retain(|c| is_kink(&c.a, &p.a[j], 0.0));
            if cuts.len() == BUNDLE_SIZE {
                cuts.remove(0);
            }
            cuts.push(Cut {
                s: p.s.clone(),
                h: p.h[j],
                a: p.a[j].clone(),
            });
        }
    }

    /// The cuts as rows of the subproblem at the iterate `at` (down-shifted constants), leaving out
    /// those of the branch the iterate is on (its own linearisation is the closer one).
    pub fn rows(&self, at: &Point) -> Vec<CutRow> {
        let mut rows = Vec::new();
        for (j, cuts) in self.cuts.iter().enumerate() {
            for cut in cuts.iter().filter(|c| is_kink(&c.a, &at.a[j], 0.0)) {
                let at_iterate = cut.h
                    + (0..at.s.len())
                        .map(|c| cut.a[c] * (at.s[c] - cut.s[c]))
                        .sum::<f64>();
                rows.push(CutRow {
                    constraint: j,
                    value: at_iterate.min(at.h[j]),
                    grad: cut.a.clone(),
                });
            }
        }
        rows
    }
}

/// Raises the linearised values `lin_h` (at `s_new`, from the iterate `s`) to the cuts' where those
/// are larger: the bundle's model `max(h + a·d, c_p + a_p·d)` of each constraint.
pub(crate) fn raise_to_cuts(rows: &[CutRow], s: &[f64], s_new: &[f64], lin_h: &mut [f64]) {
    for r in rows {
        let v = r.value
            + (0..s.len())
                .map(|c| r.grad[c] * (s_new[c] - s[c]))
                .sum::<f64>();
        let j = r.constraint;
        lin_h[j] = lin_h[j].max(v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_jump_is_a_kink_only_when_the_step_cannot_explain_it() {
        let (a, b) = ([1.0, 10.0], [10.0, 1.0]);
        assert!(is_kink(&a, &b, 1e-3));
        // the same change over a long step is what a curved bound may do
        assert!(!is_kink(&a, &b, 1.0));
        // a 5 % change is never a kink
        assert!(!is_kink(&[1.0, 1.0], &[1.05, 1.0], 1e-6));
        assert!(!is_kink(&[0.0, 0.0], &[0.0, 0.0], 1e-6));
    }
}
