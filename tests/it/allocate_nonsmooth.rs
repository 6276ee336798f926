//! Non-smooth bounds: a constraint `g = max(g₁, g₂)` of two smooth branches whose optimum lies on
//! the kink `g₁ = g₂`. The linearisation of `g` at a point sees one branch only, so a plain SCP
//! zig-zags across the kink (and was seen to stop "optimal" 10 % above the optimum from the
//! tightest start); the safeguard (a bundle of both branches' gradients) must reach the true
//! optimum from every start and name the constraint as non-smooth, and the KKT polish on the kink's
//! two branches must bring cost and half-widths to 1e-7 of the optimum. Smooth problems report none.

use crate::allocate_support::*;
use geartol::allocate::*;

const W: f64 = 10.0;
const LIMIT: f64 = 0.1;
const B: f64 = 1e-3;

/// Branch shape `q(t) = t + k t²` (smooth, increasing, convex).
#[derive(Clone, Copy)]
struct Shape {
    k: f64,
}

impl Shape {
    fn q(self, t: f64) -> f64 {
        t + self.k * t * t
    }
    fn dq(self, t: f64) -> f64 {
        1.0 + 2.0 * self.k * t
    }
    /// The inverse of `q` on `t ≥ 0`.
    fn q_inv(self, v: f64) -> f64 {
        if self.k == 0.0 {
            v
        } else {
            ((1.0 + 4.0 * self.k * v).sqrt() - 1.0) / (2.0 * self.k)
        }
    }
}

/// `g = max(q(t₁) + W q(t₂), W q(t₁) + q(t₂)) + q(t₃)` with the gradient of the larger branch (the
/// first on a tie), as an interval bound whose arg-max switches gives it.
fn kinked(f: Shape) -> impl BoundModel<Error = std::convert::Infallible> {
    FnBounds::new(
        1,
        move |_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]| {
            let g1 = f.q(t[0]) + W * f.q(t[1]);
            let g2 = W * f.q(t[0]) + f.q(t[1]);
            let (w0, w1) = if g1 >= g2 { (1.0, W) } else { (W, 1.0) };
            v[0] = g1.max(g2) + f.q(t[2]);
            g[0][0] = w0 * f.dq(t[0]);
            g[0][1] = w1 * f.dq(t[1]);
            g[0][2] = f.dq(t[2]);
            Ok(())
        },
    )
}

fn problem() -> Problem {
    let costs = vec![CostModel::Reciprocal { a: 0.0, b: B }; 3];
    Problem::new(
        params(&costs, 1e-4, 0.1),
        vec![Constraint::upper("kinked", LIMIT)],
    )
    .unwrap()
}

/// The optimum `(τ, σ, C*)` with `t₁ = t₂ = τ` (on the kink) and `t₃ = σ`. `g ≤ L` is the convex set
/// `g₁ + q(t₃) ≤ L ∧ g₂ + q(t₃) ≤ L`, the cost is convex and symmetric in `t₁ ↔ t₂`, and so is the
/// set: the optimum is symmetric, `t₁ = t₂`, where both branches are active with equal multipliers
/// `λ/2`. Stationarity: `b/τ² = (λ/2)(1 + W) q'(τ)` (for `t₁` and `t₂` alike) and
/// `b/σ² = λ q'(σ)`, with `(1 + W) q(τ) + q(σ) = L`. Eliminating `λ`:
/// `F(τ) = 2b/(τ²(1 + W)q'(τ)) − b/(σ(τ)² q'(σ(τ))) = 0`, `σ(τ) = q⁻¹(L − (1 + W)q(τ))`, `F`
/// decreasing; for `k = 0` the root is `τ = L/((1 + W) + √((1 + W)/2))`.
fn optimum(f: Shape) -> (f64, f64, f64) {
    let sigma = |tau: f64| f.q_inv(LIMIT - (1.0 + W) * f.q(tau));
    let big_f = |tau: f64| {
        let s = sigma(tau);
        2.0 * B / (tau * tau * (1.0 + W) * f.dq(tau)) - B / (s * s * f.dq(s))
    };
    let tau_max = f.q_inv(LIMIT / (1.0 + W));
    let (mut lo, mut hi) = (1e-6 * tau_max, tau_max * (1.0 - 1e-12));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if big_f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let tau = 0.5 * (lo + hi);
    if f.k == 0.0 {
        let closed = LIMIT / ((1.0 + W) + ((1.0 + W) / 2.0).sqrt());
        assert_rel("closed-form τ", tau, closed, 1e-12);
    }
    let s = sigma(tau);
    (tau, s, 2.0 * B / tau + B / s)
}

fn check_from_every_start(f: Shape) {
    let (tau, sigma, c_star) = optimum(f);
    for start in [Start::Tightest, Start::Loosest, Start::Geometric(0.5)] {
        let settings = AllocSettings {
            start: start.clone(),
            ..AllocSettings::default()
        };
        let a = allocate(&problem(), &kinked(f), &settings).unwrap();
        let what = format!("k = {}, {start:?}", f.k);
        assert_eq!(a.status, Status::Optimal, "{what}: {}", a.message);
        // the KKT polish on both branches of the kink (src/allocate/kkt_pieces.rs) puts the
        // half-widths, not only the cost, at the optimum, from every start: where the SCP's last
        // subproblem holds one branch only (planes from the tightest start), the other is found
        // by probing along the half-widths
        let tol = 1e-7;
        assert_rel(&format!("{what}: cost"), a.total_cost.unwrap(), c_star, tol);
        assert!(
            a.message.contains("KKT Newton steps"),
            "{what}: {}",
            a.message
        );
        let t = a.half_widths();
        for (i, want) in [tau, tau, sigma].into_iter().enumerate() {
            assert_rel(&format!("{what}: t{i}"), t[i], want, tol);
        }
        assert_eq!(
            a.nonsmooth_constraints,
            vec!["kinked".to_string()],
            "{what}"
        );
    }
}

#[test]
fn the_optimum_on_a_kink_of_planes_is_reached_from_every_start() {
    check_from_every_start(Shape { k: 0.0 });
}

#[test]
fn the_optimum_on_a_kink_of_curved_branches_is_reached_from_every_start() {
    check_from_every_start(Shape { k: 20.0 });
}

#[test]
fn a_smooth_problem_reports_no_kink() {
    let costs = vec![CostModel::Reciprocal { a: 0.0, b: B }; 3];
    let p = Problem::new(
        params(&costs, 1e-4, 0.1),
        vec![Constraint::upper("rss", LIMIT)],
    )
    .unwrap();
    for start in [Start::Tightest, Start::Loosest, Start::Geometric(0.5)] {
        let settings = AllocSettings {
            start,
            ..AllocSettings::default()
        };
        let a = allocate(&p, &rss_stack(vec![1.0, 3.0, 10.0]), &settings).unwrap();
        assert_eq!(a.status, Status::Optimal);
        assert!(
            a.nonsmooth_constraints.is_empty(),
            "{:?}",
            a.nonsmooth_constraints
        );
    }
}
