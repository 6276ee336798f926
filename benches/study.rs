//! Study-runner benchmarks (`cargo bench --bench study`): plain timing harness printing a table.
//!
//! Cases (the study runner's speed, parallel scaling and memory targets, listed below):
//! 1. Single simulations at the study settings (0.2 s transient + one revolution): yi2019 at
//!    1000 rpm, song2025 at 1000 and 4000 rpm (best of 3).
//! 2. The surrogate of a paper study (Figs. 7–8: bearing clearance, order 6, 12 scalar outputs and
//!    five envelope channels) fitted to its true-model design, all bounds over the fit box, and one
//!    sub-box bound (scan + re-expanded inclusion) of one output.
//! 3. The paper study end to end in-process (`run_study`, report folder included) with a cold and a
//!    warm cache, and the same through the release binary under `/usr/bin/time` (wall, peak RSS).
//! 4. Parallel speed-up: one batch of true-model evaluations (no cache) in rayon pools of 1 and 2
//!    threads.
//! 5. Peak memory of this process (VmHWM).
//!
//! Targets: warm-cache study ≤ 5 s; speed-up ≥ 1.8× on 2 cores; peak memory ≤ 300 MB.

use geartol::interval::NoProgress;
use geartol::interval::{fit, Extremes, FitSettings, ScanSettings};
use geartol::model::{GearBearing, Preset};
use geartol::simulate::{simulate, SimSettings};
use geartol::study::analysis::plan;
use geartol::study::evaluation::cache::Cache;
use geartol::study::evaluation::evaluate::PointRecord;
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::run::run_study;
use geartol::study::Study;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

const PAPER_STUDY: &str = "studies/paper-fig7-8-bearing-1000.toml";

fn row(name: &str, seconds: f64, note: &str) {
    let (v, unit) = if seconds < 1e-3 {
        (seconds * 1e6, "µs")
    } else if seconds < 1.0 {
        (seconds * 1e3, "ms")
    } else {
        (seconds, "s ")
    };
    println!("| {name:<62} | {v:>9.2} {unit} | {note} |");
}

fn best_of<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        black_box(f());
        best = best.min(t.elapsed().as_secs_f64());
    }
    best
}

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("geartol-bench-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn vm_hwm_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb: f64 = s
        .lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()?;
    Some(kb / 1024.0)
}

fn single_simulations() {
    for (name, preset, rpm) in [
        ("simulation: yi2019, 1000 rpm", Preset::Yi2019, 1000.0),
        ("simulation: song2025, 1000 rpm", Preset::Song2025, 1000.0),
        ("simulation: song2025, 4000 rpm", Preset::Song2025, 4000.0),
    ] {
        let params = preset.params();
        let model = match GearBearing::new(&params, rpm) {
            Ok(m) => m,
            Err(e) => {
                println!("| {name:<62} | skipped: {e} |");
                continue;
            }
        };
        let settings = SimSettings::default();
        let mut note = String::new();
        let t = best_of(3, || match simulate(&model, &settings) {
            Ok(r) => {
                note = format!(
                    "{:.3} s simulated, {} steps",
                    r.stats.simulated_s, r.stats.accepted_steps
                );
            }
            Err(e) => note = format!("failed: {e}"),
        });
        row(name, t, &note);
    }
}

/// The analysis' output vector of a record: f1…f5, the metrics, then the envelope channels.
fn outputs(study: &Study, rec: &PointRecord) -> Vec<f64> {
    let mut v = rec.natural_frequencies_hz.clone();
    for m in &study.analyses.as_ref().unwrap().mean_value_metrics {
        v.push(rec.metric(*m).unwrap_or(f64::NAN));
    }
    for c in &study.analyses.as_ref().unwrap().envelope_channels {
        v.extend_from_slice(&rec.series[c.spec().name]);
    }
    v
}

fn paper_study(repo: &Path) {
    let study = match Study::load(&repo.join(PAPER_STUDY)) {
        Ok(s) => s,
        Err(e) => {
            println!("| paper study | skipped: {e} |");
            return;
        }
    };
    let dir = temp("paper");
    let mut study = study;
    study.output_dir = dir.join("report");
    let cache = Cache::new(dir.join("cache"));

    let t = Instant::now();
    let cold = run_study(&study, &Evaluator::new(Some(&cache), &NoProgress));
    let cold_s = t.elapsed().as_secs_f64();
    match &cold {
        Ok(s) => row(
            "paper study Figs. 7–8, in-process run_study, cold cache",
            cold_s,
            &format!(
                "{} evaluations, {} files written",
                cache.len(),
                s.written.files.len()
            ),
        ),
        Err(e) => {
            println!("| paper study | failed: {e} |");
            return;
        }
    }
    let warm = best_of(3, || {
        run_study(&study, &Evaluator::new(Some(&cache), &NoProgress)).map(|_| ())
    });
    row(
        "paper study Figs. 7–8, in-process run_study, warm cache",
        warm,
        "target ≤ 5 s; fit, bounds, validation, figures, report",
    );

    // The surrogate on the study's own design (records from the warm cache).
    let p = plan(&study).expect("plan");
    let sp = &p.speeds[0];
    let (recs, _) = Evaluator::new(Some(&cache), &NoProgress).evaluate(&sp.ctx, &sp.design, "");
    let values: Vec<Vec<f64>> = recs
        .into_iter()
        .map(|r| outputs(&study, &r.expect("cached record")))
        .collect();
    let n_out = values[0].len();
    let settings = FitSettings {
        method: p.method,
        warn_relative_error: study.surrogate.warn_relative_error,
    };
    let t_fit = best_of(5, || {
        fit(&p.design, &p.basis, &values, &settings).expect("fit")
    });
    row(
        "surrogate fit (paper study: order 6, 8 nodes)",
        t_fit,
        &format!("{n_out} outputs (12 scalars + 5 envelope channels)"),
    );
    let sur = fit(&p.design, &p.basis, &values, &settings).expect("fit");
    let scan = ScanSettings::default();
    let t_bounds = best_of(5, || sur.bounds_all(&scan).expect("bounds"));
    row(
        "bounds of every output over the fit box (inclusion + scan)",
        t_bounds,
        &format!("{n_out} outputs"),
    );
    let u = &study.analyses.as_ref().unwrap().uncertain[0];
    let (lo, hi) = u.boxes[u.boxes.len() / 2];
    let mut ws = sur.workspace();
    let mut ext = Extremes::new(1);
    let o = 5; // the first mean-value metric
    let reps = 2000;
    let t = Instant::now();
    for _ in 0..reps {
        sur.sub_box_extremes_into(o, &[lo], &[hi], &scan, &mut ws, &mut ext)
            .expect("scan");
        black_box(
            sur.sub_box_inclusion(o, &[lo], &[hi], &mut ws)
                .expect("inclusion"),
        );
    }
    row(
        "sub-box bound of one output (scan + re-expanded inclusion)",
        t.elapsed().as_secs_f64() / reps as f64,
        &format!(
            "mean of {reps}; box ±{:.0} %",
            u.rates[u.rates.len() / 2] * 100.0
        ),
    );

    // The release binary, as a user runs it.
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_geartol"));
    let bin_cache = dir.join("bin-cache");
    for label in ["cold", "warm"] {
        let out = std::process::Command::new("/usr/bin/time")
            .args(["-f", "%e %M"])
            .arg(&bin)
            .arg("run")
            .arg(repo.join(PAPER_STUDY))
            .args(["--quiet", "--cache-dir"])
            .arg(&bin_cache)
            .current_dir(&dir)
            .output();
        match out {
            Ok(o) if o.status.success() => {
                let err = String::from_utf8_lossy(&o.stderr);
                let last = err.lines().last().unwrap_or("");
                let mut it = last.split_whitespace();
                let wall: f64 = it.next().and_then(|s| s.parse().ok()).unwrap_or(f64::NAN);
                let kb: f64 = it.next().and_then(|s| s.parse().ok()).unwrap_or(f64::NAN);
                row(
                    &format!("geartol run {PAPER_STUDY}, {label} cache"),
                    wall,
                    &format!("peak RSS {:.0} MB (/usr/bin/time %M)", kb / 1024.0),
                );
            }
            Ok(o) => println!(
                "| geartol run ({label}) | failed: {} |",
                String::from_utf8_lossy(&o.stderr).trim()
            ),
            Err(e) => println!("| geartol run ({label}) | not run: {e} |"),
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn speed_up(repo: &Path) {
    // yi2019: two parameters, a 6×6 design (the shard test's study shape), no cache.
    let text = r#"schema_version = 1
name = "bench-threads"
[model]
preset = "yi2019"
[operating]
speeds_rpm = [1000]
[[uncertain]]
parameter = "half_backlash_um"
deviation_rates = [0.2]
[[uncertain]]
parameter = "pinion_support_stiffness_n_per_m"
deviation_rates = [0.2]
[surrogate]
order = 4
[analyses.mean_value_intervals]
metrics = ["half_backlash_mean_um"]
"#;
    let cases = [
        (
            "yi2019, 36 points".to_string(),
            Study::from_text(Path::new("bench.toml"), text),
        ),
        (
            "song2025 paper study design, 8 points".to_string(),
            Study::load(&repo.join(PAPER_STUDY)),
        ),
    ];
    for (name, study) in cases {
        let Ok(study) = study else {
            println!("| speed-up {name} | skipped |");
            continue;
        };
        let p = plan(&study).expect("plan");
        let sp = &p.speeds[0];
        let mut times = Vec::new();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            let t = best_of(2, || {
                pool.install(|| Evaluator::new(None, &NoProgress).evaluate(&sp.ctx, &sp.design, ""))
            });
            times.push(t);
            row(
                &format!("batch {name}, {threads} thread(s), no cache"),
                t,
                "",
            );
        }
        println!(
            "| {:<62} | {:>10.2}× | target ≥ 1.8× on 2 cores ({} cores here) |",
            format!("speed-up 1 → 2 threads ({name})"),
            times[0] / times[1],
            std::thread::available_parallelism().map_or(0, |n| n.get())
        );
    }
}

fn main() {
    // cargo bench passes `--bench`; ignore arguments.
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    // Other work on the machine spoils the speed-up figure: show the load alongside.
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "?".into());
    println!(
        "Study runner benchmarks (rayon threads: {}; 1-min load average at start: {load}); best wall time unless noted\n",
        rayon::current_num_threads()
    );
    println!("| case | time | note |");
    println!("|---|---:|---|");
    single_simulations();
    paper_study(repo);
    speed_up(repo);
    if let Some(mb) = vm_hwm_mb() {
        println!("\nPeak memory of this benchmark process (VmHWM): {mb:.0} MB (target ≤ 300 MB)");
    }
}
