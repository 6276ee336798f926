//! Model benchmarks: wall time of single simulations (`cargo bench --bench model`).
//!
//! Prints a table against the model's speed targets: yi2019 at 1000 rpm, 0.3 s simulated ≤ 17 ms wall
//! (1000× the Python ROSS package's 16.9 s on this machine kind); song2025 ≤ 15 ms CPU per
//! simulated second at 1000 and 4000 rpm (issue 30; not reached, see docs/benchmarks.md).
//!
//! Each case is the best of [`REPS`] runs after a warm-up, in wall time and in the thread's CPU time
//! (`CLOCK_THREAD_CPUTIME_ID`): on a machine shared with other jobs the CPU time is the steadier figure,
//! as preemption does not count in it. The step and right-hand-side counts are load independent.
//! "per sim. s" divides the whole simulation by its simulated time; "CPU rate" is the cost of one more
//! simulated second (0.1 s against 0.3 s simulated, the same window) and "CPU fixed" the rest (statics,
//! the window's samples, checks and metrics).
//!
//! **Before/after in one run.** With `GEARTOL_BENCH_BASELINE=<binary>` the bench first runs that
//! binary (this bench built from an earlier commit in its own target directory, see docs/model.md
//! §10) and prints its table, then this build's, so both figures come from the same machine within
//! seconds of each other; the step and right-hand-side counts of the two tables must agree.

use geartol::model::{GearBearing, Preset};
use geartol::simulate::{simulate, SimError, SimSettings, SimStats};
use std::time::Instant;

/// Timed runs per case (after one warm-up); the best counts.
const REPS: usize = 9;

/// Simulated time of the shorter run of each case [s] (see [`time_case`]).
const SHORT_S: f64 = 0.1;

/// CPU time of the calling thread [s].
fn thread_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant the kernel knows.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Best wall and CPU time of [`REPS`] simulations (after a warm-up) and the statistics.
fn best_of(model: &GearBearing, settings: &SimSettings) -> Result<(f64, f64, SimStats), SimError> {
    simulate(model, settings)?; // warm-up
    let mut best = f64::INFINITY;
    let mut best_cpu = f64::INFINITY;
    let mut stats = SimStats::default();
    for _ in 0..REPS {
        let (t, cpu) = (Instant::now(), thread_cpu_s());
        stats = simulate(model, settings)?.stats;
        best_cpu = best_cpu.min(thread_cpu_s() - cpu);
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok((best, best_cpu, stats))
}

/// A window of one revolution after a transient chosen so that `simulated_s` are simulated in all,
/// and again with [`SHORT_S`] in all: the difference gives the CPU cost of one more simulated second
/// (the rate) and what a simulation costs besides (statics, the window's samples and checks).
fn time_case(name: &str, preset: Preset, rpm: f64, simulated_s: f64) {
    let params = preset.params();
    let model = match GearBearing::new(&params, rpm) {
        Ok(m) => m,
        Err(e) => {
            println!("{name:<28} skipped: {e}");
            return;
        }
    };
    let rev = 60.0 / rpm;
    let settings = |total_s: f64| SimSettings {
        transient_s: (total_s - rev).max(0.0),
        ..SimSettings::default()
    };
    let runs = best_of(&model, &settings(simulated_s))
        .and_then(|long| Ok((long, best_of(&model, &settings(SHORT_S))?)));
    let ((best, best_cpu, s), (_, short_cpu, short)) = match runs {
        Ok(r) => r,
        Err(e) => {
            println!("{name:<28} failed: {e}");
            return;
        }
    };
    let rate = (best_cpu - short_cpu) / (s.simulated_s - short.simulated_s);
    let fixed = short_cpu - rate * short.simulated_s;
    println!(
        "{name:<28} {:>9.3} s {:>10.2} ms {:>12.2} ms/s {:>12.2} ms/s {:>10.2} ms/s {:>8.2} ms {:>10} {:>10}",
        s.simulated_s,
        best * 1e3,
        best * 1e3 / s.simulated_s,
        best_cpu * 1e3 / s.simulated_s,
        rate * 1e3,
        fixed * 1e3,
        s.accepted_steps,
        s.rhs_evaluations
    );
}

/// Runs the baseline bench binary named by `GEARTOL_BENCH_BASELINE`, if set, and prints its table.
fn run_baseline() {
    let Some(path) = std::env::var_os("GEARTOL_BENCH_BASELINE") else {
        return;
    };
    println!("baseline: {}", path.to_string_lossy());
    match std::process::Command::new(&path)
        .env_remove("GEARTOL_BENCH_BASELINE")
        .status()
    {
        Ok(status) if status.success() => {}
        Ok(status) => println!("baseline failed: {status}"),
        Err(e) => println!("baseline could not be run: {e}"),
    }
    println!("this build:");
}

fn main() {
    run_baseline();
    println!(
        "{:<28} {:>11} {:>13} {:>15} {:>15} {:>15} {:>11} {:>10} {:>10}",
        "case",
        "simulated",
        "wall (best)",
        "per sim. s",
        "CPU per sim. s",
        "CPU rate",
        "CPU fixed",
        "steps",
        "rhs evals"
    );
    time_case("yi2019 1000 rpm", Preset::Yi2019, 1000.0, 0.3);
    time_case("song2025 1000 rpm", Preset::Song2025, 1000.0, 0.3);
    time_case("song2025 4000 rpm", Preset::Song2025, 4000.0, 0.3);
}
