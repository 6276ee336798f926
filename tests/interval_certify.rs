//! Certified (branch-and-bound) bounds of the polynomial bracket its true range.

use geartol::interval::*;
use proptest::prelude::*;

mod proptest_support;

#[test]
fn cubic_certified_to_tolerance() {
    let exact = 4.0 / 3.0 * (2.0f64 / 3.0).sqrt();
    let bx = ParamBox::new([("x", -1.5, 1.5)]).unwrap();
    let d = Design::gauss_chebyshev(&bx, 5).unwrap();
    let v = evaluate_fn(
        &d,
        |p| vec![p[0].powi(3) - 2.0 * p[0]],
        &EvalOptions::default(),
    )
    .unwrap();
    let s = fit(
        &d,
        &Basis::new(BasisKind::Tensor, 1, 3).unwrap(),
        &v,
        &FitSettings::default(),
    )
    .unwrap();
    let c = s
        .certified_bounds(0, &[-1.5], &[1.5], &CertifySettings::default())
        .unwrap();
    assert!(c.converged, "{c:?}");
    let tol = 1e-6 * 2.0 * exact;
    assert!(
        c.outer.hi >= exact - 1e-12 && c.outer.hi <= exact + tol,
        "{c:?}"
    );
    assert!(
        c.outer.lo <= -exact + 1e-12 && c.outer.lo >= -exact - tol,
        "{c:?}"
    );
    assert!((c.inner.hi - exact).abs() < 1e-12 && (c.inner.lo + exact).abs() < 1e-12);
    // far tighter than the inclusion bound ±1.3125
    assert!(c.outer.hi < 1.0887 && c.boxes < 500, "{c:?}");
    // a tiny budget is reported as not converged, and the outer bound stays valid
    let tight = CertifySettings {
        rel_tol: 1e-14,
        max_boxes: 3,
        ..CertifySettings::default()
    };
    let c = s.certified_bounds(0, &[-1.5], &[1.5], &tight).unwrap();
    assert!(!c.converged);
    assert!(c.outer.hi >= exact && c.outer.lo <= -exact);
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

proptest! {
    #![proptest_config(proptest_support::config(24))]

    /// Outer bounds contain every sampled value and the inner bounds; they lie inside the
    /// inclusion bound; a converged gap meets the tolerance.
    #[test]
    fn outer_contains_samples(m in 1usize..=3, k in 1usize..=4, total in any::<bool>(), seed in any::<u64>()) {
        let mut rng = Rng(seed);
        let bx = ParamBox::new((0..m).map(|l| (format!("p{l}"), -1.0 - rng.next(), 1.0 + rng.next()))).unwrap();
        let kind = if total { BasisKind::TotalDegree } else { BasisKind::Tensor };
        let basis = Basis::new(kind, m, k).unwrap();
        let c: Vec<f64> = (0..basis.len()).map(|t| (2.0 * rng.next() - 1.0) / (1.0 + basis.degree(t) as f64)).collect();
        let s = Surrogate::from_coefficients(&bx, &basis, std::slice::from_ref(&c)).unwrap();
        let settings = CertifySettings { rel_tol: 1e-4, max_boxes: 20_000, ..CertifySettings::default() };
        let r = s.certified_bounds(0, &bx.lower(), &bx.upper(), &settings).unwrap();
        let l1: f64 = c.iter().map(|v| v.abs()).sum();
        let eps = 1e-12 * l1;
        prop_assert!(r.outer.lo <= r.inner.lo + eps && r.inner.hi <= r.outer.hi + eps);
        let inc = s.inclusion(0).unwrap();
        prop_assert!(inc.lo <= r.outer.lo + eps && r.outer.hi <= inc.hi + eps);
        if r.converged {
            let w = (r.inner.hi - r.inner.lo).max(f64::MIN_POSITIVE);
            prop_assert!(r.outer.hi - r.inner.hi <= 1e-4 * w + eps);
            prop_assert!(r.inner.lo - r.outer.lo <= 1e-4 * w + eps);
        }
        prop_assert!((s.value(0, &r.argmax).unwrap() - r.inner.hi).abs() <= eps);
        let (lo, hi) = (bx.lower(), bx.upper());
        for _ in 0..300 {
            let p: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| a + (b - a) * rng.next()).collect();
            let v = s.value(0, &p).unwrap();
            prop_assert!(v >= r.outer.lo - eps && v <= r.outer.hi + eps);
        }
    }
}
