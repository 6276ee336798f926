//! What a row's status claims (`interval::enclosure`, `interval::evidence`): `verified` only with at
//! least `MIN_VERIFIED_POINTS` successful true-model points, never from zero; a narrow bump that
//! no structured point hits is either enclosed or honestly reported (a `verified` row that misses
//! it must be one whose rule-of-three statement allows a miss of that size); the refinement budget
//! counts what its doc says and is never overrun.

use crate::proptest_support;
use geartol::interval::enclosure::{Batch, FitRule};
use geartol::interval::*;
use proptest::prelude::*;
use std::convert::Infallible;
use std::rc::Rc;

/// Collocation of `order` on `order + 2` Gauss–Chebyshev nodes (the studies' rule).
fn rule(order: usize) -> impl Fn(&ParamBox) -> Result<(Basis, Design, FitSettings), IntervalError> {
    move |bx| {
        Ok((
            Basis::new(BasisKind::Tensor, bx.dim(), order)?,
            Design::gauss_chebyshev(bx, order + 2)?,
            FitSettings {
                method: FitMethod::Quadrature,
                ..FitSettings::default()
            },
        ))
    }
}

/// The fit of `f` over `[lo, hi]` by [`rule`].
fn wide_fit(f: &dyn Fn(&[f64]) -> f64, lo: &[f64], hi: &[f64], order: usize) -> Rc<Surrogate> {
    let names = ["x", "y", "z", "w"];
    let bx = ParamBox::new((0..lo.len()).map(|l| (names[l], lo[l], hi[l]))).unwrap();
    let (basis, design, settings) = rule(order)(&bx).unwrap();
    let values: Vec<Vec<f64>> = design
        .physical_points()
        .iter()
        .map(|p| vec![f(p)])
        .collect();
    Rc::new(fit(&design, &basis, &values, &settings).unwrap())
}

fn names(m: usize) -> Vec<String> {
    ["x", "y", "z", "w"][..m]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// A model as a batch closure that never fails.
fn batch(f: impl Fn(&[f64]) -> f64) -> impl FnMut(&[Vec<f64>]) -> Result<Batch, Infallible> {
    move |pts| Ok(pts.iter().map(|p| Some(vec![f(p)])).collect())
}

#[test]
fn a_row_whose_validation_evaluations_all_fail_is_unverified() {
    let f = |p: &[f64]| (p[0] - 0.3).abs() + 0.2 * p[0];
    let wide = wide_fit(&f, &[-1.0], &[1.0], 6);
    let r = rule(6);
    let settings = EnclosureSettings::default();
    let failing = |pts: &[Vec<f64>]| -> Result<Batch, Infallible> { Ok(vec![None; pts.len()]) };
    let mut enc = Encloser::new(names(1), 1, vec![0.0], failing, &r, &settings);
    let e = enc.row(&wide, &[-0.5], &[0.5]).unwrap().outputs[0].clone();
    assert_eq!(e.points, 0, "{e:?}");
    assert_eq!(e.status, BoundStatus::Unverified, "{e:?}");
    assert_eq!(e.evidence, None);
}

#[test]
fn fewer_points_than_the_minimum_do_not_verify_and_enough_say_what_they_show() {
    let f = |p: &[f64]| (-p[0]).exp() * (3.0 * p[0]).sin() + p[0];
    let wide = wide_fit(&f, &[0.8], &[1.2], 10);
    let r = rule(10);
    let run = |grid_points: usize| {
        let settings = EnclosureSettings {
            grid_points,
            ..EnclosureSettings::default()
        };
        let mut enc = Encloser::new(names(1), 1, vec![0.0], batch(f), &r, &settings);
        enc.row(&wide, &[0.9], &[1.1]).unwrap().outputs[0].clone()
    };
    // 2 grid points + 10 Latin-hypercube points + 2 arg-extremes: 14 < 15, although the error is tiny
    let few = run(2);
    assert_eq!(few.stop, StopReason::Tolerance, "{few:?}");
    assert!(few.points < MIN_VERIFIED_POINTS, "{few:?}");
    assert_eq!(few.status, BoundStatus::Unverified, "{few:?}");
    let enough = run(9);
    assert_eq!(enough.status, BoundStatus::Verified, "{enough:?}");
    let ev = enough.evidence.expect("a verified row states its evidence");
    assert!(ev.points >= MIN_VERIFIED_POINTS && ev.points <= enough.points);
    assert_eq!(ev.share_bound, 3.0 / ev.points as f64);
    assert!(
        ev.statement.starts_with(&format!(
            "no error above 1 % of the width at {} true-model points",
            ev.points
        )),
        "{}",
        ev.statement
    );
}

/// A smooth plane with a narrow raised bump of height 0.2 and width `sigma` at (0.37, −0.29), off
/// every structured point of the rows below: the kind of small region an attractor switch makes.
fn bump(sigma: f64) -> impl Fn(&[f64]) -> f64 + Copy {
    move |p: &[f64]| {
        let r2 = (p[0] - 0.37).powi(2) + (p[1] + 0.29).powi(2);
        0.3 + 0.1 * p[0] + 0.05 * p[1] + 0.2 * (-r2 / (2.0 * sigma * sigma)).exp()
    }
}

#[test]
fn a_narrow_bump_is_enclosed_or_the_verified_claim_allows_missing_it() {
    let (enclosed, _) = bump_rows(0.05);
    assert!(
        enclosed >= 1,
        "the bump of width 0.05 is found in some rows"
    );
    // A bump of width 0.02 covers ~0.1 % of the widest box: it may be missed, but only by rows
    // whose stated evidence allows a miss of that size (checked inside).
    bump_rows(0.02);
}

/// Fifteen nested rows over the bump of width `sigma`, order 6; every row either encloses the
/// bump's maximum, or is not `verified`, or is `verified` with a rule-of-three share above the
/// share of its box where the error certainly exceeds the tolerance. Returns (enclosed, verified
/// but missed).
fn bump_rows(sigma: f64) -> (usize, usize) {
    let order = 6;
    let bump = bump(sigma);
    let f: &dyn Fn(&[f64]) -> f64 = &bump;
    let wide = wide_fit(f, &[-1.0, -1.0], &[1.0, 1.0], order);
    let r = rule(order);
    let rule: &FitRule = &r;
    let settings = EnclosureSettings::default();
    let mut enc = Encloser::new(names(2), 1, vec![0.0], batch(bump), rule, &settings);
    enc.add_known(&[0.0, 0.0], Some(&[bump(&[0.0, 0.0])]));
    let (mut enclosed, mut verified_missed) = (0, 0);
    for i in 1..=15 {
        let h = i as f64 / 15.0;
        let e = enc.row(&wide, &[-h, -h], &[h, h]).unwrap().outputs[0].clone();
        // dense-grid truth, and the share of the box where the error is certainly above the
        // tolerance: f above the estimate's upper bound (≥ the fit) by more than tolerance × width
        let n = 301;
        let margin = settings.tolerance * (e.upper - e.lower);
        let (mut max, mut above) = (f64::NEG_INFINITY, 0usize);
        for a in 0..n {
            for b in 0..n {
                let p = [
                    -h + 2.0 * h * a as f64 / (n - 1) as f64,
                    -h + 2.0 * h * b as f64 / (n - 1) as f64,
                ];
                let v = bump(&p);
                max = max.max(v);
                above += usize::from(v > e.upper + margin);
            }
        }
        let share = above as f64 / (n * n) as f64;
        if e.outer_upper >= max - 1e-12 {
            enclosed += 1;
            continue;
        }
        if e.status == BoundStatus::Verified {
            verified_missed += 1;
            let ev = e
                .evidence
                .as_ref()
                .expect("verified rows state their evidence");
            assert!(
                share < ev.share_bound,
                "±{h}: verified from {} points, outer upper {} below the bump's {max}, on {:.1} % \
                 of the box, but the statement claims below {:.1} % (width {sigma})",
                ev.points,
                e.outer_upper,
                100.0 * share,
                100.0 * ev.share_bound
            );
        }
    }
    eprintln!("bump of width {sigma}: {enclosed} of 15 rows enclose it; {verified_missed} verified rows miss it within their stated evidence");
    (enclosed, verified_missed)
}

/// A 2-D response with a kink and a jump: every row needs refits and splits.
fn rough(p: &[f64]) -> f64 {
    (p[0] - 0.21).abs() + 0.3 * p[1] * p[1] + if p[1] > 0.13 { 0.2 } else { 0.0 }
}

/// The enclosures of three nested rows of [`rough`] under `budget`: the evaluations counted and
/// whether any row refitted.
fn rough_rows(budget: usize, grid_points: usize) -> (usize, bool) {
    let f: &dyn Fn(&[f64]) -> f64 = &rough;
    let wide = wide_fit(f, &[-1.0, -1.0], &[1.0, 1.0], 4);
    let r = rule(4);
    let settings = EnclosureSettings {
        max_simulations: budget,
        grid_points,
        ..EnclosureSettings::default()
    };
    let mut enc = Encloser::new(names(2), 1, vec![0.0], batch(rough), &r, &settings);
    let mut refitted = false;
    for h in [0.3, 0.6, 1.0] {
        let e = enc.row(&wide, &[-h, -h], &[h, h]).unwrap().outputs[0].clone();
        refitted |= e.refitted;
    }
    (enc.simulations(), refitted)
}

proptest! {
    #![proptest_config(proptest_support::config(48))]
    #[test]
    fn the_refinement_budget_is_never_overrun(budget in 0usize..2000) {
        let (used, _) = rough_rows(budget, 9);
        prop_assert!(used <= budget, "budget {budget}, used {used}");
    }
}

#[test]
fn the_budget_does_not_count_the_inherited_fits_validation() {
    // one refit of a 2-D piece at order 4: 36 design points, 29 validation points, 2 arg-extremes
    let (used, refitted) = rough_rows(67, 9);
    assert!(refitted, "a budget of one refit refits ({used} used)");
    assert!(used <= 67);
    let (used, refitted) = rough_rows(0, 9);
    assert!(!refitted && used == 0);
}

/// The enclosure of `f` over the row `[-1, 1]` (the wide box itself), order 4, with the numerical
/// resolution `r`.
fn row_at_resolution(f: impl Fn(&[f64]) -> f64 + Copy, r: f64) -> OutputEnclosure {
    let wide = wide_fit(&f, &[-1.0], &[1.0], 4);
    let rule = rule(4);
    let settings = EnclosureSettings::default();
    let mut enc = Encloser::new(names(1), 1, vec![r], batch(f), &rule, &settings);
    enc.row(&wide, &[-1.0], &[1.0]).unwrap().outputs[0].clone()
}

#[test]
fn a_fit_error_at_the_resolution_that_splitting_reduces_is_refined_to_the_tolerance() {
    // a kink: the refit's error (a few % of the width 1.13) is below 2 r = 0.2, but it is a fit
    // error, not noise: each split halves it, so the row is refined until it verifies
    let kink = |p: &[f64]| (p[0] - 0.13).abs();
    let e = row_at_resolution(kink, 0.1);
    assert_eq!(e.stop, StopReason::Tolerance, "{e:?}");
    assert_eq!(e.status, BoundStatus::Verified, "{e:?}");
    assert!(e.pieces > 2, "{e:?}");
    assert!(e.max_abs_error <= 0.01 * (e.upper - e.lower), "{e:?}");
}

#[test]
fn noise_at_the_resolution_stops_the_refinement_before_the_pieces_run_out() {
    // the same kink plus deterministic noise of amplitude 0.06: splitting cannot remove it, so
    // the refinement stops once two splits have not cut the error to SPLIT_GAIN of it
    let noisy = |p: &[f64]| {
        let h = p[0].to_bits().wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
        (p[0] - 0.13).abs() + 0.12 * (h as f64 / (1u64 << 53) as f64 - 0.5)
    };
    let e = row_at_resolution(noisy, 0.1);
    assert_eq!(e.stop, StopReason::Resolution, "{e:?}");
    assert_eq!(e.status, BoundStatus::Inflated, "{e:?}");
    // stopped by the noise test, not by running out of pieces
    assert!(e.pieces < EnclosureSettings::default().max_pieces, "{e:?}");
    assert!(
        e.outer_lower <= e.true_lower && e.outer_upper >= e.true_upper,
        "{e:?}"
    );
}
