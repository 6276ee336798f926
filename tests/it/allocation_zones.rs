//! One-sided and asymmetric tolerance zones (`side = "plus" | "minus"`, `deviation = [lower, upper]`):
//! a backlash with only a minus tolerance is allocated where the symmetric one cannot be, its box is
//! [nominal − t, nominal], the true model is sampled only there, the bounds' gradients through the
//! zone agree with finite differences, and bad zones are refused with the key named.

use geartol::allocate::Status;
use geartol::interval::NoProgress;
use geartol::study::allocation::run_allocation;
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::Study;
use std::path::{Path, PathBuf};

const MINUS: &str = r#"schema_version = 1
name = "minus-backlash"
title = "A backlash with only a minus tolerance"

[model]
preset = "yi2019"

[operating]
speeds_rpm = [1000]

[surrogate]
order = 3

[allocation]
verification_points = 10
compare_methods = false
grid_points = 0

[[allocation.tolerances]]
parameter = "half_backlash_um"
side = "minus"
t_min = 1.0
t_max = 12.0
cost = { model = "reciprocal", a = 1.0, b = 10.0 }

[[allocation.constraints]]
name = "min_backlash"
output = "half_backlash_min_um"
bound = "lower"
limit = 50.0

[[allocation.constraints]]
name = "max_backlash"
output = "half_backlash_max_um"
bound = "upper"
limit = 72.0
"#;

fn dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("allocation_zones");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn load(name: &str, text: &str) -> Result<Study, String> {
    let file = dir().join(name);
    std::fs::write(&file, text).unwrap();
    Study::load(&file).map_err(|e| e.to_string())
}

fn cache() -> Cache {
    Cache::new(dir().join("cache"))
}

#[test]
fn a_minus_only_backlash_is_allocated_inside_its_zone() {
    let s = load("minus.toml", MINUS).unwrap_or_else(|e| panic!("{e}"));
    let a = s.allocation.clone().unwrap();
    let nominal = a.tolerances[0].nominal;
    // the surrogate's box is the widest zone [nominal − t_max, nominal]
    assert_eq!(
        (a.tolerances[0].box_lo, a.tolerances[0].box_hi),
        (nominal - 12.0, nominal)
    );
    let o = run_allocation(&s, &a, &Evaluator::new(Some(&cache()), &NoProgress))
        .unwrap_or_else(|e| panic!("{e}"));
    let r = &o.verified.allocation;
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    assert!(o.verified.feasible, "{}", o.verified.verification.message);
    let t = r.tolerances[0].half_width;
    // every true-model sample lies in [nominal − t, nominal], and both ends are sampled
    let xs: Vec<f64> = o.samples.iter().map(|x| x.point[0]).collect();
    let reported: Vec<f64> = o
        .samples
        .iter()
        .filter(|x| x.round == o.verified.verification.reported_round)
        .map(|x| x.point[0])
        .collect();
    assert!(xs.iter().all(|&x| x <= nominal + 1e-9), "{xs:?}");
    assert!(
        reported.iter().all(|&x| x >= nominal - t - 1e-9),
        "{reported:?}"
    );
    assert!(reported.iter().any(|&x| (x - nominal).abs() < 1e-9));
    assert!(reported.iter().any(|&x| (x - (nominal - t)).abs() < 1e-9));
    // the minimum backlash binds at the lower end of the zone; the upper end stays at the nominal
    let min = r.constraint("min_backlash").unwrap();
    assert!(min.active);
    let v = o
        .verified
        .verification
        .constraints
        .iter()
        .find(|c| c.name == "min_backlash")
        .unwrap();
    assert!(
        (v.true_value - 50.0).abs() < 1e-3,
        "true worst {}",
        v.true_value
    );
    // the bounds' gradients through the zone agree with central differences
    for (at, g) in &o.gradient_checks {
        let w = g.worst_smooth.as_ref().expect("a smooth entry");
        assert!(w.relative_error < 1e-5, "{at}: {w:?}");
    }
    // the call-out is a one-sided tolerance
    let review = geartol::study::presentation::allocation_review::review(&a, &o);
    let callout = &review.tolerances[0].callout;
    assert!(callout.contains("0/−"), "{callout}");
}

#[test]
fn the_symmetric_tolerance_cannot_meet_both_limits() {
    // ± t raises the maximum backlash above its limit for every t ≥ t_min: infeasible, named
    let s = load(
        "both.toml",
        &MINUS.replace("side = \"minus\"", "side = \"both\""),
    )
    .unwrap();
    let a = s.allocation.clone().unwrap();
    let o = run_allocation(&s, &a, &Evaluator::new(Some(&cache()), &NoProgress))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(o.verified.allocation.status, Status::Infeasible);
    let j = o.easiest_design.as_ref().expect("a true-model verdict");
    assert_eq!(j.ruling_limit.as_deref(), Some("max_backlash"));
}

#[test]
fn a_zero_nominal_eccentricity_takes_a_plus_tolerance() {
    let text = MINUS
        .replace(
            "parameter = \"half_backlash_um\"",
            "parameter = \"pinion_eccentricity_um\"",
        )
        .replace("side = \"minus\"", "side = \"plus\"");
    let s = load("plus.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    let t = &s.allocation.as_ref().unwrap().tolerances[0];
    assert_eq!((t.box_lo, t.box_hi), (0.0, 12.0));
    // symmetric, its box would leave the allowed range (eccentricity ≥ 0)
    let err = load(
        "plus-both.toml",
        &text.replace("side = \"plus\"", "side = \"both\""),
    )
    .unwrap_err();
    assert!(err.contains("leaves the allowed range"), "{err}");
}

#[test]
fn bad_zones_are_refused_with_the_key_named() {
    let cases = [
        ("side = \"up\"", "side", "unknown side"),
        ("deviation = [0.5, 1.0]", "deviation", "lower ≤ 0"),
        ("deviation = [-1.0, -0.5]", "deviation", "≤ upper"),
        ("deviation = [-1.0]", "deviation", "[lower, upper]"),
        (
            "side = \"plus\"\ndeviation = [-1.0, 0.0]",
            "side",
            "not both",
        ),
    ];
    for (k, (zone, key, needle)) in cases.iter().enumerate() {
        let text = MINUS.replace("side = \"minus\"", zone);
        let err = match load(&format!("bad{k}.toml"), &text) {
            Ok(_) => panic!("case {k} ({zone}) was accepted"),
            Err(e) => e,
        };
        assert!(err.contains(&format!("bad{k}.toml")), "{err}");
        assert!(err.contains(key) && err.contains(needle), "case {k}: {err}");
    }
}

#[test]
fn a_minus_zone_with_normal_parts_and_a_probability_limit() {
    let text = MINUS
        .replace(
            "side = \"minus\"",
            "side = \"minus\"\ndistribution = \"normal\"",
        )
        .replace("limit = 50.0", "limit = 50.0\nprobability = 0.99");
    let s = load("minus-normal.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    let a = s.allocation.clone().unwrap();
    let o = run_allocation(&s, &a, &Evaluator::new(Some(&cache()), &NoProgress))
        .unwrap_or_else(|e| panic!("{e}"));
    let r = &o.verified.allocation;
    assert_eq!(r.status, Status::Optimal, "{}", r.message);
    assert!(o.verified.feasible, "{}", o.verified.verification.message);
    // the parts scatter about the zone's middle (σ = t/6): the 1 % quantile lies near
    // nominal − t/2 − 2.33 t/6 ≈ nominal − 0.89 t, so t opens up from the worst case's 8.19 µm
    // towards 8.19/0.89 ≈ 9.2 µm
    let t = r.tolerances[0].half_width;
    assert!(t > 8.8 && t < 9.6, "t = {t}");
    for (at, g) in &o.gradient_checks {
        let w = g.worst_smooth.as_ref().expect("a smooth entry");
        assert!(w.relative_error < 1e-4, "{at}: {w:?}");
    }
    let p = o.surrogate_probabilities[0]
        .as_ref()
        .expect("a probability");
    assert!(
        (p.value - 0.99).abs() < 3.0 * p.standard_error.unwrap(),
        "{p:?}"
    );
}
