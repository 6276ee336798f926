//! Random convex problems (6 parameters, 3 nonlinear constraints, mixed cost models): the allocator
//! must converge, satisfy the KKT conditions with its reported shadow prices, and reach the same cost
//! from the loosest and the tightest start (a convex problem has one optimal cost).

// index loops mirror the formulas being checked
#![allow(clippy::needless_range_loop)]

use std::convert::Infallible;

use geartol::allocate::*;
use proptest::prelude::*;

const N: usize = 6;
const M: usize = 3;

#[derive(Debug, Clone)]
struct Case {
    /// +1: convex bounds; −1: concave (still increasing in t on the box)
    sign: f64,
    costs: Vec<CostModel>,
    lin: Vec<[f64; N]>,
    quad: Vec<[f64; N]>,
    frac: Vec<f64>,
}

fn cost_strategy() -> impl Strategy<Value = CostModel> {
    prop_oneof![
        (0.0..2.0f64, 1e-3..0.1f64).prop_map(|(a, b)| CostModel::Reciprocal { a, b }),
        (0.0..2.0f64, 1e-4..0.05f64, 0.5..2.5f64).prop_map(|(a, b, k)| CostModel::Power {
            a,
            b,
            k
        }),
        (1.0..10.0f64, 5.0..40.0f64).prop_map(|(a, b)| CostModel::Exponential {
            a,
            b,
            offset: 0.0
        }),
        (0.01..1.0f64, 0.2..1.5f64, 0.0..10.0f64).prop_map(|(a, k, b)| CostModel::MichaelSiddall {
            a,
            k,
            b
        }),
    ]
}

fn case_strategy() -> impl Strategy<Value = Case> {
    (
        prop::collection::vec(cost_strategy(), N),
        prop::collection::vec(prop::array::uniform6(0.0..2.0f64), M),
        prop::collection::vec(prop::array::uniform6(0.0..3.0f64), M),
        prop::collection::vec(0.15..0.8f64, M),
    )
        .prop_map(|(costs, lin, quad, frac)| Case {
            sign: 1.0,
            costs,
            lin,
            quad,
            frac,
        })
}

/// Concave bounds `Σ a t − (Σ b t)²` with `a ≥ 0.7`, `b ≤ 0.5`, so `∂g/∂t_i ≥ 0.7 − 2·0.6·0.5 > 0`.
fn concave_strategy() -> impl Strategy<Value = Case> {
    (
        prop::collection::vec(cost_strategy(), N),
        prop::collection::vec(prop::array::uniform6(0.7..2.0f64), M),
        prop::collection::vec(prop::array::uniform6(0.0..0.5f64), M),
        prop::collection::vec(0.15..0.8f64, M),
    )
        .prop_map(|(costs, lin, quad, frac)| Case {
            sign: -1.0,
            costs,
            lin,
            quad,
            frac,
        })
}

/// g_j(t) = Σ a_ji t_i + (Σ b_ji t_i)²: convex and increasing in t.
fn g(case: &Case, j: usize, t: &[f64]) -> (f64, [f64; N]) {
    let l: f64 = (0..N).map(|i| case.lin[j][i] * t[i]).sum();
    let q: f64 = (0..N).map(|i| case.quad[j][i] * t[i]).sum();
    let mut grad = [0.0; N];
    for i in 0..N {
        grad[i] = case.lin[j][i] + case.sign * 2.0 * q * case.quad[j][i];
    }
    (l + case.sign * q * q, grad)
}

const T_MIN: f64 = 1e-3;
const T_MAX: f64 = 0.2;

fn build(case: &Case) -> Problem {
    let params = case
        .costs
        .iter()
        .enumerate()
        .map(|(i, c)| Parameter::continuous(format!("p{i}"), "mm", 0.0, T_MIN, T_MAX, c.clone()))
        .collect();
    // limits between the values at t_min and t_max, so the problem is feasible and constrained
    let cons = (0..M)
        .map(|j| {
            let lo = g(case, j, &[T_MIN; N]).0;
            let hi = g(case, j, &[T_MAX; N]).0;
            Constraint::upper(format!("g{j}"), lo + case.frac[j] * (hi - lo))
        })
        .collect();
    Problem::new(params, cons).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_convex_problems_satisfy_kkt(case in case_strategy()) {
        check(&case, true)?;
    }

    #[test]
    fn random_concave_problems_satisfy_kkt(case in concave_strategy()) {
        // non-convex: a KKT point, not necessarily the same from every start
        check(&case, false)?;
    }
}

/// The shrunk case of a CI failure (also in `allocate_random.proptest-regressions`): from the
/// tightest start the cost is ≈ 6·10⁴ × the optimum (a `t^(−2.5)` power cost at `t_min`), and the
/// merit penalty, fixed at 10 × that cost, made the curvature violation of every trial point on the
/// curved active bound `g2` outweigh its predicted cost decrease: 200 iterations creeping along the
/// bound. `g0 ≡ 0 ≤ 0` does not depend on `t`; its dual used to be half the slack price (an
/// interior-point split between two copies of `ξ ≥ 0`), reported as a shadow price and pinning ρ.
fn regression_case() -> Case {
    use CostModel::*;
    Case {
        sign: 1.0,
        costs: vec![
            MichaelSiddall {
                a: 0.01,
                k: 0.43817429984178774,
                b: 0.0,
            },
            Power {
                a: 0.0,
                b: 0.006437736687009103,
                k: 2.4980623450238575,
            },
            Reciprocal {
                a: 0.0,
                b: 0.005245552194188094,
            },
            Reciprocal {
                a: 1.7205932959183299,
                b: 0.040730364224693505,
            },
            Reciprocal { a: 0.0, b: 0.001 },
            Exponential {
                a: 1.0,
                b: 5.0,
                offset: 0.0,
            },
        ],
        lin: vec![
            [0.0; N],
            [0.0; N],
            [
                0.0,
                0.0,
                0.1192021974140172,
                0.0,
                1.3210718565606756,
                1.4150485840984934,
            ],
        ],
        quad: vec![
            [0.0; N],
            [
                1.870038066864762,
                0.9920573871001356,
                0.0,
                1.6801774527796143,
                0.8296707397063818,
                1.6369857699231365,
            ],
            [2.002488319440457, 0.0, 0.0, 0.0, 0.0, 0.37708639440124675],
        ],
        frac: vec![0.15, 0.42739495532025, 0.15],
    }
}

#[test]
fn expensive_tightest_start_and_constant_bound_converge() {
    let case = regression_case();
    check(&case, true).unwrap();
    let p = build(&case);
    let c2 = case.clone();
    let model = FnBounds::new(
        M,
        move |_c: &[f64], t: &[f64], v: &mut [f64], gr: &mut [Vec<f64>]| {
            for j in 0..M {
                let (val, grad) = g(&c2, j, t);
                v[j] = val;
                gr[j].copy_from_slice(&grad);
            }
            Ok::<(), Infallible>(())
        },
    );
    let mut prices = Vec::new();
    for start in [Start::Loosest, Start::Tightest, Start::Geometric(0.5)] {
        let s = AllocSettings {
            start: start.clone(),
            ..AllocSettings::default()
        };
        let a = allocate(&p, &model, &s).unwrap();
        assert_eq!(a.status, Status::Optimal, "{start:?}: {}", a.message);
        assert!(a.iterations <= 30, "{start:?}: {} iterations", a.iterations);
        // g0 does not depend on t: loosening its limit changes nothing
        assert_eq!(a.constraints[0].shadow_price, Some(0.0), "{start:?}");
        prices.push(a.constraints[2].shadow_price.unwrap());
    }
    for p in &prices {
        assert!(
            (p - prices[0]).abs() <= 1e-4 * prices[0].abs(),
            "{prices:?}"
        );
    }
}

fn check(case: &Case, same_from_every_start: bool) -> Result<(), TestCaseError> {
    {
        let case = case.clone();
        let p = build(&case);
        let c2 = case.clone();
        let model = FnBounds::new(
            M,
            move |_c: &[f64], t: &[f64], v: &mut [f64], gr: &mut [Vec<f64>]| {
                for j in 0..M {
                    let (val, grad) = g(&c2, j, t);
                    v[j] = val;
                    gr[j].copy_from_slice(&grad);
                }
                Ok::<(), Infallible>(())
            },
        );
        let a = allocate(&p, &model, &AllocSettings::default()).unwrap();
        prop_assert_eq!(a.status, Status::Optimal, "{}", a.message);
        let t = a.half_widths();
        // primal feasibility
        for c in &a.constraints {
            prop_assert!(
                c.margin >= -1e-7 * c.limit,
                "{} violated by {}",
                c.name,
                -c.margin
            );
        }
        // stationarity: C_i'(t_i) − Σ_j shadow_j ∂g_j/∂t_i = 0 inside the box, sign conditions at it
        let grads: Vec<[f64; N]> = (0..M).map(|j| g(&case, j, &t).1).collect();
        let scale: f64 = a
            .tolerances
            .iter()
            .map(|x| x.cost_derivative.unwrap().abs())
            .fold(0.0, f64::max);
        for i in 0..N {
            let dc = a.tolerances[i].cost_derivative.unwrap();
            let r: f64 = dc
                - (0..M)
                    .map(|j| a.constraints[j].shadow_price.unwrap() * grads[j][i])
                    .sum::<f64>();
            let tol = 1e-4 * scale;
            if t[i] <= T_MIN * (1.0 + 1e-6) {
                prop_assert!(r >= -tol, "p{i} at t_min with residual {r}");
            } else if t[i] >= T_MAX * (1.0 - 1e-6) {
                prop_assert!(r <= tol, "p{i} at t_max with residual {r}");
            } else {
                prop_assert!(
                    r.abs() <= tol,
                    "p{i} interior with residual {r} (scale {scale})"
                );
            }
        }
        // complementary slackness: inactive constraints have (near) zero price
        for c in &a.constraints {
            if !c.active {
                prop_assert!(
                    c.shadow_price.unwrap().abs() * c.limit <= 1e-6 * a.total_cost.unwrap()
                );
            }
        }
        if !same_from_every_start {
            return Ok(());
        }
        // same optimal cost from the tightest start
        let s = AllocSettings {
            start: Start::Tightest,
            ..AllocSettings::default()
        };
        let b = allocate(&p, &model, &s).unwrap();
        prop_assert_eq!(b.status, Status::Optimal, "{}", b.message);
        let (ca, cb) = (a.total_cost.unwrap(), b.total_cost.unwrap());
        prop_assert!(
            (ca - cb).abs() <= 1e-6 * ca,
            "loosest start {ca}, tightest start {cb}"
        );
    }
    Ok(())
}
