//! Brute force of the interval bounds of the four paper studies (`studies/paper-*.toml`).
//!
//! Each paper study has one uncertain parameter with several deviation rates: nested 1-D boxes
//! centred on the nominal. The study validates, refits or subdivides each rate's row with its own
//! evidence (`interval::enclosure`); this file checks every row independently of that machinery, on
//! a grid several times denser than the study's own:
//!
//! 1. each study is run through the real binary (`geartol run STUDY --quiet`, report folder and
//!    evaluation cache in temporary folders) and its `results.json` is read as plain JSON
//!    (`analyses.speeds[].natural_frequencies[]` and `.mean_values[]`), so the check does not depend on
//!    the Rust structs of the analysis;
//! 2. the true model (through the library's `Evaluator::evaluate`, the same contexts as `analysis::plan`)
//!    is evaluated on a uniform grid of [`GRID`] points per rate box, both ends included, and the
//!    grid's minimum and maximum are taken as the true range of every scalar output (f1…f5 and each
//!    mean-value metric) over that box;
//! 3. each (speed, output, rate) row is judged:
//!    - *inside*: the true range lies within `[outer_lower, outer_upper]` (1e-9 relative slack);
//!    - *verified* rows: max(|lower − true lo|, |upper − true hi|) ≤ 1 % of the true width;
//!    - non-verified rows: (outer_upper − outer_lower) ≤ 2 × the true width;
//!    - at most 10 % of the rows with a resolvable true width are not verified (over all studies);
//!    - the nominal value lies within `[lower, upper]`.
//!
//!    A row whose true width is 0 or below 1e-9 of |nominal| is *degenerate*: it is reported and its
//!    width ratios (the 1 % and the 2× criteria, and the 10 % count) are skipped.
//!
//! `outer_lower`, `outer_upper` and `status` ("verified", "inflated", "unverified",
//! "below_resolution") are per-rate arrays of each series; where a results.json has none of them the
//! outer bound is `[lower, upper]` and the status "verified".
//!
//! Cost (measured on 2 shared cores, release build): 4 × (7 rates × 121 + 1) = 3392 true-model
//! points, of which about 1500 are distinct and not already cached by the studies' own runs (grids of
//! rates in ratio 2 share points, which `Evaluator::evaluate` answers once); about 12 s of brute force
//! with an empty cache, about 2 s with the cache filled
//! (`$TMPDIR/geartol-bounds-brute-force-cache`, keyed like every geartol cache, so never stale).
//!
//! Both tests assert, so they are tests, not a bench; they are `#[ignore]`d only for their cost: the
//! four studies run once more through the binary, plus the brute force (about 20 s cold in release,
//! see above). Run them with
//! `cargo test --release --test it bounds_brute_force:: -- --ignored --nocapture`: both share one check
//! of every study, which prints one line per row and a summary per study; `brute_force_table`
//! asserts that every row has a finite true range, `bounds_meet_criteria` the criteria above.
//! Columns of a row: the study's `lower`/`upper` and outer bound, the true range, `err %` =
//! max(|lower − true lo|, |upper − true hi|) / true width, `outer/tw` = outer width / true width, and
//! the flags of the failed criteria (`OUTSIDE`, `ERR>1%`, `WIDE>2`, `NOMINAL`) or `degenerate`.

use geartol::interval::NoProgress;
use geartol::study::analysis::{plan, SpeedPlan};
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluate::{BatchStats, PointRecord};
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::spec::output::Output;
use geartol::study::Study;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const STUDIES: [&str; 4] = [
    "paper-fig4-pinion-mass.toml",
    "paper-fig5-6-backlash.toml",
    "paper-fig7-8-bearing-1000.toml",
    "paper-fig9-10-bearing-4000.toml",
];

/// Grid points per rate box, both ends included.
const GRID: usize = 121;
/// Relative slack of the containment checks, and the resolution below which a true width is 0.
const REL_TOL: f64 = 1e-9;
/// Largest error of a verified bound, as a fraction of the true width.
const MAX_VERIFIED_ERROR: f64 = 0.01;
/// Largest fraction of resolvable rows that may be left unverified.
const MAX_UNVERIFIED_FRACTION: f64 = 0.10;
/// Largest outer width of a non-verified row, as a multiple of the true width.
const MAX_OUTER_WIDTH_RATIO: f64 = 2.0;

/// One (study, speed, output, rate): the study's bounds and the brute-force range.
#[derive(Debug, Clone)]
struct Row {
    study: String,
    speed_rpm: f64,
    output: String,
    rate: f64,
    status: String,
    nominal: f64,
    lower: f64,
    upper: f64,
    outer_lower: f64,
    outer_upper: f64,
    true_lo: f64,
    true_hi: f64,
}

/// A criterion a row can fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Failure {
    /// The true range is not within the outer bound.
    Outside,
    /// Verified, but off by more than 1 % of the true width.
    VerifiedError,
    /// Not verified, and the outer bound is more than twice the true width.
    OuterTooWide,
    /// The nominal value is not within [lower, upper].
    NominalOutside,
}

impl Failure {
    const ALL: [Failure; 4] = [
        Failure::Outside,
        Failure::VerifiedError,
        Failure::OuterTooWide,
        Failure::NominalOutside,
    ];

    fn label(self) -> &'static str {
        match self {
            Failure::Outside => "true range outside the outer bound",
            Failure::VerifiedError => "verified with error > 1 % of the true width",
            Failure::OuterTooWide => "not verified with outer width > 2 × true width",
            Failure::NominalOutside => "nominal outside [lower, upper]",
        }
    }

    fn tag(self) -> &'static str {
        match self {
            Failure::Outside => "OUTSIDE",
            Failure::VerifiedError => "ERR>1%",
            Failure::OuterTooWide => "WIDE>2",
            Failure::NominalOutside => "NOMINAL",
        }
    }
}

impl Row {
    fn true_width(&self) -> f64 {
        self.true_hi - self.true_lo
    }

    /// The true width is 0 or below the resolution: no width ratio is meaningful.
    fn degenerate(&self) -> bool {
        self.true_width() <= REL_TOL * self.nominal.abs()
    }

    fn verified(&self) -> bool {
        self.status == "verified"
    }

    /// Slack of the containment checks: 1e-9 of the row's magnitude.
    fn slack(&self) -> f64 {
        REL_TOL
            * [self.nominal, self.true_lo, self.true_hi]
                .iter()
                .fold(0.0_f64, |m, v| m.max(v.abs()))
    }

    /// max(|lower − true lo|, |upper − true hi|) / true width.
    fn error(&self) -> Option<f64> {
        (!self.degenerate()).then(|| {
            (self.lower - self.true_lo)
                .abs()
                .max((self.upper - self.true_hi).abs())
                / self.true_width()
        })
    }

    /// Outer width / true width.
    fn outer_ratio(&self) -> Option<f64> {
        (!self.degenerate()).then(|| (self.outer_upper - self.outer_lower) / self.true_width())
    }

    fn failures(&self) -> Vec<Failure> {
        let s = self.slack();
        let mut f = Vec::new();
        // Written so that a NaN bound fails.
        if !(self.true_lo >= self.outer_lower - s && self.true_hi <= self.outer_upper + s) {
            f.push(Failure::Outside);
        }
        if self.verified()
            && self
                .error()
                .is_some_and(|e| e.is_nan() || e > MAX_VERIFIED_ERROR)
        {
            f.push(Failure::VerifiedError);
        }
        if !self.verified()
            && self
                .outer_ratio()
                .is_some_and(|r| r.is_nan() || r > MAX_OUTER_WIDTH_RATIO)
        {
            f.push(Failure::OuterTooWide);
        }
        if !(self.nominal >= self.lower - s && self.nominal <= self.upper + s) {
            f.push(Failure::NominalOutside);
        }
        f
    }

    fn line(&self) -> String {
        let pct = |v: Option<f64>| {
            v.map_or("-".to_string(), |e| match 100.0 * e {
                p if p.abs() >= 0.01 || p == 0.0 => format!("{p:.3}"),
                p => format!("{p:.2e}"),
            })
        };
        let ratio = |v: Option<f64>| v.map_or("-".to_string(), |r| format!("{r:.3}"));
        let mut flags: Vec<&str> = self.failures().into_iter().map(Failure::tag).collect();
        if self.degenerate() {
            flags.push("degenerate");
        }
        format!(
            "{:<32} {:>6} {:<36} {:>5.3} {:<16} {:>20.12e} {:>20.12e} {:>20.12e} {:>20.12e} {:>20.12e} {:>20.12e} {:>10} {:>8}  {}",
            self.study,
            self.speed_rpm,
            self.output,
            self.rate,
            self.status,
            self.lower,
            self.upper,
            self.outer_lower,
            self.outer_upper,
            self.true_lo,
            self.true_hi,
            pct(self.error()),
            ratio(self.outer_ratio()),
            flags.join(" ")
        )
    }
}

/// The brute force of one study.
#[derive(Debug)]
struct StudyCheck {
    name: String,
    rows: Vec<Row>,
    /// Per speed, the brute-force batch.
    batches: Vec<BatchStats>,
    run_time: Duration,
    brute_force_time: Duration,
}

fn study_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("studies")
        .join(file)
}

/// The cache shared by the binary's runs and the brute force (keyed by model source and version).
fn cache_dir() -> PathBuf {
    std::env::temp_dir().join("geartol-bounds-brute-force-cache")
}

/// A fresh folder for the report folders of this process.
fn work_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("geartol-bounds-brute-force-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create the work folder");
    d
}

/// Runs `study` through the binary with `dir` as working directory (so the report folder lands in
/// `dir/reports/NAME`) and returns its results.json.
fn run_binary(study: &Study, dir: &Path) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_geartol"))
        .current_dir(dir)
        .arg("run")
        .arg(&study.source.source_path)
        .arg("--quiet")
        .arg("--cache-dir")
        .arg(cache_dir())
        .output()
        .expect("run geartol");
    assert!(
        out.status.success(),
        "geartol run {}: {}\n{}",
        study.source.source_path.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let path = dir.join(&study.output_dir).join("results.json");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `GRID` points from `lo` to `hi`, both ends exact.
fn grid(lo: f64, hi: f64) -> Vec<f64> {
    (0..GRID)
        .map(|k| {
            if k == GRID - 1 {
                hi
            } else {
                lo + (hi - lo) * k as f64 / (GRID - 1) as f64
            }
        })
        .collect()
}

/// The value of output `name` in a record.
fn output_value(rec: &PointRecord, name: &str) -> f64 {
    Output::parse(name)
        .and_then(|o| rec.output(o))
        .unwrap_or_else(|| panic!("output {name} not defined"))
}

/// `series[key][i]` as a number (NaN for `null`), or `None` when the series has no such key.
fn number_at(series: &Value, key: &str, i: usize) -> Option<f64> {
    series.get(key).map(|a| a[i].as_f64().unwrap_or(f64::NAN))
}

/// The true-model records of one speed: the nominal point, then the grid of each rate box.
fn evaluate_grids(study: &Study, sp: &SpeedPlan, cache: &Cache) -> (Vec<PointRecord>, BatchStats) {
    let u = &study.analyses.as_ref().unwrap().uncertain[0];
    let mut points = vec![sp.nominal.clone()];
    for &(lo, hi) in &u.boxes {
        points.extend(grid(lo, hi).into_iter().map(|x| vec![x]));
    }
    let (recs, stats) = Evaluator::new(Some(cache), &NoProgress).evaluate(&sp.ctx, &points, "");
    let recs = recs
        .into_iter()
        .map(|r| r.unwrap_or_else(|e| panic!("{}: {e}", study.source.name)))
        .collect();
    (recs, stats)
}

/// The rows of one series (one output at one speed) against the records of [`evaluate_grids`].
fn series_rows(study: &Study, speed_rpm: f64, series: &Value, recs: &[PointRecord]) -> Vec<Row> {
    let name = series["name"].as_str().expect("series name").to_string();
    let nominal = series["nominal"].as_f64().expect("series nominal");
    let ours = output_value(&recs[0], &name);
    assert!(
        (ours - nominal).abs() <= REL_TOL * nominal.abs().max(1e-300),
        "{} {name}: the harness's nominal {ours} differs from results.json's {nominal}: not the same model",
        study.source.name
    );
    let rates = &study.analyses.as_ref().unwrap().uncertain[0].rates;
    (0..rates.len())
        .map(|i| {
            let values: Vec<f64> = recs[1 + i * GRID..1 + (i + 1) * GRID]
                .iter()
                .map(|r| output_value(r, &name))
                .collect();
            let lower = number_at(series, "lower", i).expect("lower");
            let upper = number_at(series, "upper", i).expect("upper");
            Row {
                study: study.source.name.clone(),
                speed_rpm,
                output: name.clone(),
                rate: rates[i],
                status: series
                    .get("status")
                    .map_or("verified", |s| s[i].as_str().unwrap_or("?"))
                    .to_string(),
                nominal,
                lower,
                upper,
                outer_lower: number_at(series, "outer_lower", i).unwrap_or(lower),
                outer_upper: number_at(series, "outer_upper", i).unwrap_or(upper),
                true_lo: values.iter().copied().fold(f64::INFINITY, f64::min),
                true_hi: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            }
        })
        .collect()
}

/// Runs one study through the binary and brute-forces every speed, output and rate.
fn check_study(file: &str, dir: &Path, cache: &Cache) -> StudyCheck {
    let study = Study::load(&study_path(file)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        study.analyses.as_ref().unwrap().uncertain.len(),
        1,
        "{file}: one uncertain parameter"
    );
    let t0 = Instant::now();
    let results = run_binary(&study, dir);
    let run_time = t0.elapsed();
    let analyses = &results["analyses"];
    let json_rates: Vec<f64> = analyses["rates"]
        .as_array()
        .expect("analyses.rates")
        .iter()
        .map(|r| r.as_f64().expect("rate"))
        .collect();
    assert_eq!(
        json_rates,
        study.analyses.as_ref().unwrap().uncertain[0].rates,
        "{file}: rates"
    );
    let study_plan = plan(&study).unwrap_or_else(|e| panic!("{file}: {e}"));

    let t1 = Instant::now();
    let mut rows = Vec::new();
    let mut batches = Vec::new();
    for speed in analyses["speeds"].as_array().expect("analyses.speeds") {
        let speed_rpm = speed["speed_rpm"].as_f64().expect("speed_rpm");
        let sp = study_plan
            .speeds
            .iter()
            .find(|sp| sp.ctx.speed_rpm == speed_rpm)
            .unwrap_or_else(|| panic!("{file}: no plan for {speed_rpm} rpm"));
        let (recs, stats) = evaluate_grids(&study, sp, cache);
        batches.push(stats);
        for key in ["natural_frequencies", "mean_values"] {
            for series in speed[key].as_array().into_iter().flatten() {
                rows.extend(series_rows(&study, speed_rpm, series, &recs));
            }
        }
    }
    StudyCheck {
        name: study.source.name.clone(),
        rows,
        batches,
        run_time,
        brute_force_time: t1.elapsed(),
    }
}

/// Counts over a set of rows.
fn summary(label: &str, rows: &[&Row], batches: &[BatchStats], time: Duration) -> String {
    let resolvable: Vec<&&Row> = rows.iter().filter(|r| !r.degenerate()).collect();
    let unverified = resolvable.iter().filter(|r| !r.verified()).count();
    let mut s = format!(
        "{label}: {} rows ({} degenerate), {} of {} resolvable rows not verified ({:.1} %); \
         {} evaluations ({} computed, {} from the cache, {} duplicates), {:.1} s",
        rows.len(),
        rows.len() - resolvable.len(),
        unverified,
        resolvable.len(),
        100.0 * unverified as f64 / resolvable.len().max(1) as f64,
        batches.iter().map(|b| b.points).sum::<usize>(),
        batches.iter().map(|b| b.computed).sum::<usize>(),
        batches.iter().map(|b| b.cache_hits).sum::<usize>(),
        batches.iter().map(|b| b.duplicates).sum::<usize>(),
        time.as_secs_f64()
    );
    for f in Failure::ALL {
        let n = rows.iter().filter(|r| r.failures().contains(&f)).count();
        s += &format!("\n    {:<48} {n}", f.label());
    }
    let worst = |key: fn(&Row) -> Option<f64>| {
        rows.iter()
            .filter_map(|r| key(r).map(|v| (v, *r)))
            .max_by(|a, b| a.0.total_cmp(&b.0))
    };
    if let Some((e, r)) = worst(Row::error) {
        s += &format!(
            "\n    worst error: {:.3} % of the true width ({} {} rpm, rate {})",
            100.0 * e,
            r.output,
            r.speed_rpm,
            r.rate
        );
    }
    if let Some((q, r)) = worst(Row::outer_ratio) {
        s += &format!(
            "\n    widest outer bound: {q:.3} × the true width ({} {} rpm, rate {})",
            r.output, r.speed_rpm, r.rate
        );
    }
    s
}

fn print_report(checks: &[StudyCheck], total: Duration) {
    println!(
        "{:<32} {:>6} {:<36} {:>5} {:<16} {:>20} {:>20} {:>20} {:>20} {:>20} {:>20} {:>10} {:>8}  flags",
        "study",
        "rpm",
        "output",
        "rate",
        "status",
        "lower",
        "upper",
        "outer lower",
        "outer upper",
        "true lo",
        "true hi",
        "err %",
        "outer/tw"
    );
    for c in checks {
        for r in &c.rows {
            println!("{}", r.line());
        }
    }
    println!();
    for c in checks {
        let rows: Vec<&Row> = c.rows.iter().collect();
        println!(
            "{} (study run {:.1} s)",
            summary(&c.name, &rows, &c.batches, c.brute_force_time),
            c.run_time.as_secs_f64()
        );
    }
    let rows: Vec<&Row> = checks.iter().flat_map(|c| &c.rows).collect();
    let batches: Vec<BatchStats> = checks.iter().flat_map(|c| c.batches.clone()).collect();
    println!("{}", summary("all studies", &rows, &batches, total));
}

/// Every study checked once per test binary (and the table printed once), shared by both tests.
fn checks() -> &'static [StudyCheck] {
    static CHECKS: OnceLock<Vec<StudyCheck>> = OnceLock::new();
    CHECKS.get_or_init(|| {
        let t0 = Instant::now();
        let dir = work_dir();
        let cache = Cache::new(cache_dir());
        let checks: Vec<StudyCheck> = STUDIES
            .iter()
            .map(|f| check_study(f, &dir, &cache))
            .collect();
        print_report(&checks, t0.elapsed());
        let _ = std::fs::remove_dir_all(&dir);
        checks
    })
}

#[test]
#[ignore = "slow: runs the four paper studies and about 1500 more true-model points (~20 s release, cold cache); run with --ignored"]
fn brute_force_table() {
    for c in checks() {
        assert!(!c.rows.is_empty(), "{}: no rows", c.name);
        for r in &c.rows {
            assert!(
                r.true_lo.is_finite() && r.true_hi.is_finite(),
                "{}: non-finite true range",
                r.line()
            );
        }
    }
}

#[test]
#[ignore = "slow: runs the four paper studies and about 1500 more true-model points (~20 s release, cold cache); run with --ignored"]
fn bounds_meet_criteria() {
    let rows: Vec<&Row> = checks().iter().flat_map(|c| &c.rows).collect();
    let mut problems = Vec::new();
    for f in Failure::ALL {
        let failing: Vec<&&Row> = rows.iter().filter(|r| r.failures().contains(&f)).collect();
        if !failing.is_empty() {
            problems.push(format!("{} rows: {}", failing.len(), f.label()));
            problems.extend(failing.iter().map(|r| format!("  {}", r.line())));
        }
    }
    let resolvable = rows.iter().filter(|r| !r.degenerate()).count();
    let unverified = rows
        .iter()
        .filter(|r| !r.degenerate() && !r.verified())
        .count();
    if unverified as f64 > MAX_UNVERIFIED_FRACTION * resolvable as f64 {
        problems.push(format!(
            "{unverified} of {resolvable} resolvable rows are not verified: more than {} %",
            100.0 * MAX_UNVERIFIED_FRACTION
        ));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
