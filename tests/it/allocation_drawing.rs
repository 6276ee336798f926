//! The allocated design in drawing terms on a shipped study (studies/current-drawing.toml: the
//! default study with `label`, `round_to` and `current`): the call-outs are rounded to the tighter
//! side on the drawing grid and re-verified on the true model, the rounded cost is the study's cost
//! models at the drawn half-widths, and the current drawing reports its cost, its verdict on the
//! true model (the limits it breaks, by how much) and the saving.

use geartol::allocate::BoundSide;
use geartol::interval::NoProgress;
use geartol::study::allocation::drawing::checked_designs;
use geartol::study::allocation::{run_allocation, AllocationOutcome};
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::spec::allocation::ToleranceKind;
use geartol::study::spec::drawing::Current;
use geartol::study::Study;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The study and its allocation, run once per test binary with a cold cache of its own.
fn outcome() -> &'static (Study, AllocationOutcome) {
    static O: OnceLock<(Study, AllocationOutcome)> = OnceLock::new();
    O.get_or_init(|| {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("studies/current-drawing.toml");
        let s = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("allocation_drawing-cache");
        let _ = std::fs::remove_dir_all(&dir);
        let a = s.allocation.clone().unwrap();
        let o = run_allocation(&s, &a, &Evaluator::new(Some(&Cache::new(dir)), &NoProgress))
            .unwrap_or_else(|e| panic!("{e}"));
        (s, o)
    })
}

/// Cost of tolerance `p` at half-width `t` from the study's own cost model (continuous only).
fn cost_at(kind: &ToleranceKind, t: f64) -> f64 {
    match kind {
        ToleranceKind::Continuous { cost, .. } => cost.value(t),
        _ => panic!("the study's tolerances are continuous"),
    }
}

#[test]
fn rounded_callouts_lie_on_the_drawing_grid_tighter_side_and_are_re_verified() {
    let (s, o) = outcome();
    let alloc = s.allocation.as_ref().unwrap();
    assert!(o.verified.feasible, "{}", o.verified.allocation.message);
    let d = &o.drawing;
    assert_eq!(d.callouts.len(), alloc.tolerances.len());
    let mut cost = o.verified.allocation.design_cost;
    for ((c, p), r) in d
        .callouts
        .iter()
        .zip(&alloc.tolerances)
        .zip(&o.verified.allocation.tolerances)
    {
        let step = p.drawing.round_to.expect("the study gives round_to");
        assert_eq!(c.step, Some(step));
        let k = c.half_width / step;
        assert!(
            (k - k.round()).abs() < 1e-9,
            "{}: {} not a multiple of {step}",
            p.key,
            c.half_width
        );
        assert!(c.half_width <= r.half_width, "{}: rounded looser", p.key);
        assert!(
            r.half_width - c.half_width < step,
            "{}: rounded more than one step",
            p.key
        );
        let label = p.drawing.label.as_deref().unwrap();
        assert!(c.callout.starts_with(label), "{}", c.callout);
        assert!(c.callout.contains('±'), "{}", c.callout);
        let drawn = geartol::report::format_short(c.half_width, 4);
        assert!(c.callout.contains(&format!("± {drawn} ")), "{}", c.callout);
        assert_eq!(c.cost, cost_at(&p.kind, c.half_width));
        cost += c.cost - r.cost;
    }
    assert!(d.rounding_changed);
    let rounded = d.rounded_cost.unwrap();
    assert!((rounded - cost).abs() < 1e-9 * cost);
    // tighter tolerances cost more: rounding is never free here (every half-width moved down)
    assert!(d.cost_of_rounding.unwrap() > 0.0);
    let check = d
        .rounded_check
        .as_ref()
        .expect("rounding moved, so it is re-verified");
    assert!(check.holds, "{:?}", check.limits);
    for (l, c) in check.limits.iter().zip(&alloc.constraints) {
        let w = l.true_worst.expect("every limit sampled");
        let ok = match c.bound {
            BoundSide::Upper => w <= c.limit,
            BoundSide::Lower => w >= c.limit,
        };
        assert!(ok, "{}: {w} vs {}", c.name, c.limit);
    }
}

#[test]
fn the_current_drawing_reports_its_cost_verdict_and_saving() {
    let (s, o) = outcome();
    let alloc = s.allocation.as_ref().unwrap();
    let cur = o.drawing.current.as_ref().expect("the study has `current`");
    let mut cost = o.verified.allocation.design_cost;
    for ((t, p), r) in cur
        .tolerances
        .iter()
        .zip(&alloc.tolerances)
        .zip(&o.verified.allocation.tolerances)
    {
        let Some(Current::HalfWidth(h)) = p.drawing.current else {
            panic!("{}: a current half-width", p.key)
        };
        assert!(t.from_drawing);
        assert_eq!(t.half_width, h);
        assert_eq!(t.cost, cost_at(&p.kind, h));
        cost += t.cost - r.cost;
    }
    assert!((cur.cost - cost).abs() < 1e-9 * cost);
    // ±8 µm on the half backlash (looser than the allocated ±6.6 µm, which the minimum backlash
    // binds) lets the dynamic minimum backlash fall below its 68 µm limit on the true model.
    assert!(!cur.check.holds);
    for (l, c) in cur.check.limits.iter().zip(&alloc.constraints) {
        let w = l.true_worst.unwrap();
        let past = match c.bound {
            BoundSide::Upper => w - c.limit,
            BoundSide::Lower => c.limit - w,
        };
        assert_eq!(l.holds, past <= 0.0, "{}", c.name);
        assert_eq!(l.excess, past.max(0.0), "{}", c.name);
        if c.name.starts_with("min_backlash") {
            assert!(!l.holds, "{}: {w}", c.name);
        }
    }
    let saving = cur.saving.expect("the drawn design holds");
    assert!((saving - (cur.cost - o.drawing.rounded_cost.unwrap())).abs() < 1e-9);
    assert!(saving > 0.0);

    let text = geartol::study::presentation::drawing_report::paragraphs(o).join(" ");
    assert!(text.contains("Pinion mass 6.57 ± 0.17 kg"), "{text}");
    assert!(text.contains("breaks min_backlash_1000rpm"), "{text}");
    assert!(text.contains("re-verified on the true model"), "{text}");
    // issue 26: the current design's check stops at its first batch with a violation, so its
    // excesses are lower bounds, and the words say so
    if cur.check.complete {
        assert!(!text.contains("past by at least"), "{text}");
    } else {
        assert!(text.contains("past by at least"), "{text}");
    }
}

#[test]
fn the_drawn_design_reuses_the_verified_sets_points_inside_its_box() {
    // The drawn box lies inside the verified one: its full set takes the verified box's Sobol points
    // that fall inside it and evaluates only the rest (verify::nested_sobol), and still counts the
    // whole set (vertices, surrogate extremes, `verification_points` Sobol points per speed).
    let (s, o) = outcome();
    let alloc = s.allocation.as_ref().unwrap();
    let check = o.drawing.rounded_check.as_ref().expect("rounding moved");
    assert!(check.complete && check.holds);
    let speeds = o.speed_outputs.len();
    let per_speed = (1 << alloc.tolerances.len()) + alloc.verification_points as usize;
    assert!(check.samples >= speeds * per_speed, "{}", check.samples);
    let fresh_sobol: usize = o
        .evaluations
        .iter()
        .filter(|(l, _)| l.contains("drawing: rounded design: Sobol"))
        .map(|(_, b)| b.points)
        .sum();
    assert!(
        fresh_sobol * 4 < speeds * alloc.verification_points as usize,
        "{fresh_sobol} fresh Sobol points"
    );
}

#[test]
fn the_drawing_checks_count_what_they_evaluate_and_land_in_results_json() {
    let (s, o) = outcome();
    let alloc = s.allocation.as_ref().unwrap();
    // one check per design and speed, each in batches (screening points, then the Sobol points in
    // batches that stop at a violation): "<speed>: drawing: <design>: <batch>"
    let checks: std::collections::BTreeSet<String> = o
        .evaluations
        .iter()
        .filter(|(l, _)| l.contains("drawing: "))
        .map(|(l, _)| {
            l.rsplit_once(": ")
                .map_or(l.clone(), |(head, _)| head.to_string())
        })
        .collect();
    let speeds = o.speed_outputs.len() as u128;
    assert_eq!(
        checks.len() as u128,
        checked_designs(alloc) * speeds,
        "{checks:?}"
    );
    let v = serde_json::to_value(geartol::study::presentation::drawing_report::json(
        &o.drawing,
    ))
    .unwrap();
    assert_eq!(v["callouts"].as_array().unwrap().len(), 3);
    assert_eq!(v["rounded_verified"], true);
    assert_eq!(v["current"]["check"]["holds"], false);
    assert!(v["current"]["saving"].as_f64().unwrap() > 0.0);
}

/// README's "What the default study finds" quotes the drawn design and the current drawing of
/// studies/current-drawing.toml (the default study with `current`): the figures are this run's.
#[test]
fn the_readme_quotes_this_drawing() {
    let (_, o) = outcome();
    let d = &o.drawing;
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    let current = d.current.as_ref().expect("a current drawing");
    let check = d.rounded_check.as_ref().expect("rounding moved");
    for text in [
        format!(
            "at {:.3} (rounding costs {:.3}), re-verified on {} true-model samples",
            d.rounded_cost.unwrap(),
            d.cost_of_rounding.unwrap(),
            check.samples
        ),
        format!("it costs {:.3}", current.cost),
        format!("the drawn design saves {:.2}", current.saving.unwrap()),
    ] {
        assert!(flat.contains(&text), "README lacks '{text}'");
    }
}
