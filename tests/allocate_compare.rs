//! SCP against argmin's Nelder–Mead on the same problems.
// index loops mirror the formulas being checked
#![allow(clippy::needless_range_loop)]

#[path = "allocate_common.rs"]
mod common;

use common::*;
use geartol::allocate::*;

#[test]
fn scp_is_at_least_as_good_as_nelder_mead_with_fewer_evaluations() {
    let chase: Vec<CostModel> = [(0.02, 1.0), (0.03, 1.0), (0.015, 1.5), (0.04, 0.8)]
        .iter()
        .map(|&(b, k)| CostModel::Power { a: 1.0, b, k })
        .collect();
    let p = Problem::new(
        params(&chase, 1e-4, 0.1),
        vec![Constraint::upper("rss", 0.1)],
    )
    .unwrap();
    let cmp = compare_methods(
        &p,
        &rss_stack(vec![1.0, 1.0, 2.0, 0.5]),
        &AllocSettings::default(),
        &NelderMeadSettings::default(),
    )
    .unwrap();
    let (scp, nm) = (&cmp.methods[0], &cmp.methods[1]);
    assert_eq!(
        (scp.method.as_str(), nm.method.as_str()),
        ("scp", "nelder_mead")
    );
    assert_eq!(scp.status, "optimal");
    // the exact-penalty minimum found by NM is feasible up to its own accuracy and not cheaper
    assert!(
        nm.max_violation <= 1e-5,
        "NM violation {}",
        nm.max_violation
    );
    assert!(
        cmp.relative_cost_gap > -1e-6,
        "NM cheaper than the SCP optimum: gap {}",
        cmp.relative_cost_gap
    );
    // and close to it (a derivative-free check of the SCP optimum)
    assert!(
        cmp.relative_cost_gap < 1e-2,
        "gap {}",
        cmp.relative_cost_gap
    );
    assert!(
        scp.bound_evaluations * 10 < nm.bound_evaluations,
        "{} vs {}",
        scp.bound_evaluations,
        nm.bound_evaluations
    );
    assert!(nm.iterations > 0 && scp.iterations > 0);
    let json = serde_json::to_value(&cmp).unwrap();
    assert_eq!(json["methods"][1]["method"], "nelder_mead");
}

#[test]
fn nelder_mead_lands_feasible_with_costs_that_are_tiny_at_the_loosest_design() {
    // b/t² and exponential costs are nearly free at t_max: a penalty scaled by that cost let
    // Nelder–Mead end infeasible. Scaled by the cost range and the multipliers, it must not.
    let cases: Vec<(&str, Vec<CostModel>)> = vec![
        (
            "reciprocal squared",
            (0..4)
                .map(|i| CostModel::Power {
                    a: 0.0,
                    b: 1e-4 * (1.0 + i as f64),
                    k: 2.0,
                })
                .collect(),
        ),
        (
            "exponential",
            (0..4)
                .map(|i| CostModel::Exponential {
                    a: 10.0 + i as f64,
                    b: 80.0,
                    offset: 0.0,
                })
                .collect(),
        ),
    ];
    for (name, costs) in cases {
        let p = Problem::new(
            params(&costs, 1e-4, 0.1),
            vec![Constraint::upper("stack", 0.1)],
        )
        .unwrap();
        let cmp = compare_methods(
            &p,
            &wc_stack(vec![1.0, 1.0, 2.0, 0.5]),
            &AllocSettings::default(),
            &NelderMeadSettings::default(),
        )
        .unwrap();
        let nm = &cmp.methods[1];
        assert_eq!(
            nm.status, "optimal",
            "{name}: NM violation {}",
            nm.max_violation
        );
        assert!(
            cmp.relative_cost_gap.is_finite() && cmp.relative_cost_gap > -1e-6,
            "{name}: gap {}",
            cmp.relative_cost_gap
        );
    }
}
