//! The generic verification loop: optimistic surrogates are corrected by tightening; exact ones pass
//! at once; hopeless ones are reported as not feasible; verifier errors are typed.
// index loops mirror the formulas being checked
#![allow(clippy::needless_range_loop)]

#[path = "allocate_common.rs"]
mod common;

use common::*;
use geartol::allocate::*;

fn chase() -> Vec<CostModel> {
    [(0.02, 1.0), (0.03, 1.0), (0.015, 1.5), (0.04, 0.8)]
        .iter()
        .map(|&(b, k)| CostModel::Power { a: 1.0, b, k })
        .collect()
}

const S: [f64; 4] = [1.0, 1.0, 2.0, 0.5];

fn rss(t: &[f64]) -> f64 {
    (0..4).map(|i| (S[i] * t[i]).powi(2)).sum::<f64>().sqrt()
}

fn problem() -> Problem {
    Problem::new(
        params(&chase(), 1e-4, 0.1),
        vec![
            Constraint::upper("rss", 0.1),
            // a lower constraint the surrogate gets right
            Constraint::lower("margin", 0.05),
        ],
    )
    .unwrap()
}

fn surrogate() -> impl BoundModel<Error = std::convert::Infallible> {
    FnBounds::new(
        2,
        |_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]| {
            let r = rss(t);
            v[0] = r;
            for i in 0..4 {
                g[0][i] = S[i] * S[i] * t[i] / r;
            }
            v[1] = 0.2 - t.iter().sum::<f64>();
            g[1].iter_mut().for_each(|x| *x = -1.0);
            Ok(())
        },
    )
}

#[test]
fn optimistic_surrogate_is_corrected_by_tightening() {
    // the true model is 4 % worse plus an offset: the surrogate's optimum violates it
    let truth = |_c: &[f64], t: &[f64]| -> Result<Vec<f64>, std::convert::Infallible> {
        Ok(vec![1.04 * rss(t) + 5e-4, 0.2 - t.iter().sum::<f64>()])
    };
    let vs = VerifySettings::default();
    let v = allocate_verified(
        &problem(),
        &surrogate(),
        truth,
        &AllocSettings::default(),
        &vs,
    )
    .unwrap();
    assert!(v.feasible, "{}", v.verification.message);
    let ver = &v.verification;
    assert!(ver.passed && ver.rounds >= 2 && ver.rounds <= vs.max_rounds);
    assert!(ver.max_violation.unwrap() <= 0.0);
    // the first round violated, the last holds
    assert!(ver.history[0].max_violation.unwrap() > 0.0);
    let rss_c = &ver.constraints[0];
    assert!(rss_c.holds && rss_c.true_margin >= 0.0);
    assert!(
        rss_c.surrogate_limit < rss_c.limit,
        "the limit was tightened"
    );
    assert!(rss_c.surrogate_error > 0.0);
    // not over-conservative: the true margin is within a few margins of zero
    assert!(
        rss_c.true_margin <= 0.1 * 5.0 * vs.margin,
        "margin {}",
        rss_c.true_margin
    );
    // an untouched constraint keeps its limit
    assert_eq!(ver.constraints[1].surrogate_limit, 0.05);
    let json = serde_json::to_value(&v).unwrap();
    assert!(json["verification"]["max_violation"].as_f64().unwrap() <= 0.0);
}

#[test]
fn exact_surrogate_passes_quickly() {
    let truth = |_c: &[f64], t: &[f64]| -> Result<Vec<f64>, std::convert::Infallible> {
        Ok(vec![rss(t), 0.2 - t.iter().sum::<f64>()])
    };
    let v = allocate_verified(
        &problem(),
        &surrogate(),
        truth,
        &AllocSettings::default(),
        &VerifySettings::default(),
    )
    .unwrap();
    assert!(v.feasible);
    // the surrogate optimum may sit on the limit within the feasibility tolerance; one tightening by
    // the margin at most
    assert!(
        v.verification.rounds <= 2,
        "{} rounds",
        v.verification.rounds
    );
}

#[test]
fn hopeless_surrogate_is_not_called_feasible() {
    // the truth violates by far more than any tightening can fix within the box
    let truth = |_c: &[f64], t: &[f64]| -> Result<Vec<f64>, std::convert::Infallible> {
        Ok(vec![rss(t) + 1.0, 0.2 - t.iter().sum::<f64>()])
    };
    let v = allocate_verified(
        &problem(),
        &surrogate(),
        truth,
        &AllocSettings::default(),
        &VerifySettings::default(),
    )
    .unwrap();
    assert!(!v.feasible);
    assert!(!v.verification.passed);
    assert!(!v.verification.message.is_empty());
    // tightening by 1.0 makes the surrogate problem unreachable at t_min
    assert_eq!(v.allocation.status, Status::Infeasible);
}

#[test]
fn verifier_errors_are_typed() {
    #[derive(Debug, thiserror::Error)]
    #[error("simulation diverged")]
    struct Diverged;
    let failing = |_c: &[f64], _t: &[f64]| -> Result<Vec<f64>, Diverged> { Err(Diverged) };
    assert!(matches!(
        allocate_verified(
            &problem(),
            &surrogate(),
            failing,
            &AllocSettings::default(),
            &VerifySettings::default()
        ),
        Err(AllocError::Verifier { round: 1, .. })
    ));
    let short =
        |_c: &[f64], _t: &[f64]| -> Result<Vec<f64>, std::convert::Infallible> { Ok(vec![0.0]) };
    assert!(matches!(
        allocate_verified(
            &problem(),
            &surrogate(),
            short,
            &AllocSettings::default(),
            &VerifySettings::default()
        ),
        Err(AllocError::VerifierCount {
            expected: 2,
            got: 1
        })
    ));
    let nan = |_c: &[f64], _t: &[f64]| -> Result<Vec<f64>, std::convert::Infallible> {
        Ok(vec![f64::NAN, 0.0])
    };
    assert!(matches!(
        allocate_verified(
            &problem(),
            &surrogate(),
            nan,
            &AllocSettings::default(),
            &VerifySettings::default()
        ),
        Err(AllocError::VerifierNonFinite { .. })
    ));
}
