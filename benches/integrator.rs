//! Integrator benchmark: work–precision of our switched Runge–Kutta 5(4) pairs
//! (`src/simulate/switched_rk.rs`, used by `simulate`: Tsitouras 5(4), the default, and Dormand–Prince
//! 5(4)) against the maintained `ode_solvers::Dopri5` (`cargo bench --bench integrator`).
//!
//! Why: the project's rules allow our own integrator instead of the maintained crate only if a
//! benchmark shows a speed-up of at least 2× **at equal accuracy**. This is that benchmark.
//!
//! What is compared, per case (song2025 at 1000 and 4000 rpm, yi2019 at 1000 rpm; a window of one
//! revolution, the transient chosen so that 0.3 s are simulated in all, as in `benches/model.rs`):
//!
//! - **reference**: `simulate` at rtol 1e-10, atol 1e-9;
//! - **ours**: `simulate` with `SimSettings { rtol, atol, method, ..default }`, which holds the mesh
//!   mode fixed within a step and locates each mode switch on the dense output; `method` = `tsit5`
//!   (the default) and `dopri5` (the same pair as ode_solvers: this row isolates what locating the
//!   switches gains);
//! - **ode_solvers**: `Dopri5` (the same Hairer DOPRI5 method, PI control β = 0.04, safety 0.9, step
//!   ratio in [0.2, 10], the same RMS error norm) on the discontinuous right-hand side — the mesh mode is
//!   read from the state at every evaluation (`mode = None`) — with the same start (static equilibrium,
//!   zero relative velocities), the same scaled state (µm; velocities as v/ω_ref, ω_ref = 10⁴ rad/s)
//!   so that rtol/atol mean the same for both, the same largest step (0.1 mesh period), the same sample
//!   grid, time series and metrics. It integrates the transient with sparse output, then the window
//!   with dense output every Δt, slightly past the last sample (its final dense sample could otherwise
//!   be extrapolated). Its right-hand side reuses the time-only excitations of the last instant, as
//!   ours does, so that only the integrators differ.
//!
//! Both run the tolerance pairs (rtol, atol) = (1e-4, 1e-3) … (1e-8, 1e-7); (1e-5, 1e-4) is our default.
//! Accuracy of a run = the largest relative deviation over all metrics from the reference,
//! |x − x_ref| / max(|x_ref|, tiny) (metrics that are NaN in the reference, e.g. ball gaps of linear
//! supports, are skipped). As an independent check of the reference, ode_solvers at the reference
//! tolerances is compared with it too. Time = best of 5 repetitions after one warm-up of the whole
//! simulation (statics, integration, series, metrics); the repetitions go round-robin over all
//! configurations of a case, so that load from other processes does not fall on a few of them. The
//! rhs-evaluation counts are the load-independent part of the cost.
//!
//! The summary pairs each of our settings (for each of our two pairs) with the cheapest ode_solvers setting that is at least as
//! accurate and prints the time ratio ode_solvers / ours (and the ratio of rhs evaluations): the
//! speed-up at equal (or better) accuracy. The tolerance grid is a decade wide, so that setting is
//! often much more accurate than ours, which flatters ours; a second list therefore interpolates the
//! ode_solvers work–precision curve (log–log, between the two settings that bracket ours' error) at
//! exactly ours' error.

use geartol::model::dynamics::{Excitation, DOF};
use geartol::model::statics::equilibrium;
use geartol::model::{GearBearing, Preset};
use geartol::simulate::metrics::{self, Metrics};
use geartol::simulate::series::TimeSeries;
use geartol::simulate::switched_rk::Method;
use geartol::simulate::{simulate, SimSettings};
use ode_solvers::{Dopri5, OutputType, SVector, System};
use std::cell::{Cell, RefCell};
use std::time::Instant;

const N: usize = 2 * DOF;
type State = SVector<f64, N>;

/// (rtol, atol) pairs of both integrators; index 1 is our default.
const TOLERANCES: [(f64, f64); 5] = [
    (1e-4, 1e-3),
    (1e-5, 1e-4),
    (1e-6, 1e-5),
    (1e-7, 1e-6),
    (1e-8, 1e-7),
];
const REFERENCE: (f64, f64) = (1e-10, 1e-9);
const REPS: usize = 5;
const SIMULATED_S: f64 = 0.3;

/// Scale factors scaled = physical × scale, as `scales()` in src/simulate/mod.rs: translations and arc
/// lengths r_b ϑ in µm, velocities as v/ω_ref in µm.
fn scales(model: &GearBearing, velocity_ref_rad_s: f64) -> [f64; N] {
    let (rp, rg) = (model.pair.r_bp, model.pair.r_bg);
    let pos = [1e6, 1e6, 1e6 * rp, 1e6, 1e6, 1e6 * rg];
    let mut s = [0.0; N];
    for i in 0..DOF {
        s[i] = pos[i];
        s[DOF + i] = pos[i] / velocity_ref_rad_s;
    }
    s
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// The gear model on the scaled state for `ode_solvers`; the mesh mode is read from the state.
struct ScaledGear<'a> {
    model: &'a GearBearing,
    scale: [f64; N],
    /// The last instant's time-only excitations (stages 6 and 7 share t + h), as in simulate.
    excitation: Cell<(f64, Excitation)>,
    /// The first failure of the right-hand side (an impossible geometry); the derivative is then NaN.
    failure: RefCell<Option<String>>,
}

impl ScaledGear<'_> {
    fn excitation(&self, t: f64) -> Excitation {
        let (t_last, ex) = self.excitation.get();
        if t_last == t {
            return ex;
        }
        let ex = self.model.excitation(t);
        self.excitation.set((t, ex));
        ex
    }
}

impl System<f64, State> for &ScaledGear<'_> {
    fn system(&self, t: f64, y: &State, dy: &mut State) {
        let phys: [f64; N] = std::array::from_fn(|i| y[i] / self.scale[i]);
        let mut d = [0.0; N];
        // Equivalent to `model.rhs(t, &phys, None, &mut d)`, with the cached excitations.
        match self
            .model
            .rhs_with(t, &phys, None, &self.excitation(t), &mut d)
        {
            Ok(()) => {
                for i in 0..N {
                    dy[i] = d[i] * self.scale[i];
                }
            }
            Err(e) => {
                self.failure
                    .borrow_mut()
                    .get_or_insert_with(|| format!("t = {t:.6} s: {e}"));
                dy.fill(f64::NAN);
            }
        }
    }
}

struct Run {
    metrics: Metrics,
    rhs_evaluations: u32,
}

/// The response of `simulate`, computed with `ode_solvers::Dopri5` instead of our integrator.
fn simulate_ode_solvers(model: &GearBearing, s: &SimSettings) -> Result<Run, String> {
    let eq = equilibrium(model).map_err(|e| e.to_string())?;
    // Sample grid and window exactly as simulate.
    let zp = model.pair.z_p.round() as u64;
    let zg = model.pair.z_g.round() as u64;
    let rev_p = std::f64::consts::TAU / model.omega_p;
    let mesh_period = rev_p / zp as f64;
    let both_whole = rev_p * (zg / gcd(zp, zg)) as f64;
    let dt = mesh_period / s.samples_per_mesh_period as f64;
    let n_transient = (s.transient_s / dt).ceil() as usize;
    let n_window = (s.window_revolutions as f64 * both_whole / dt).round() as usize;
    let t0 = n_transient as f64 * dt;
    let t_last = (n_transient + n_window - 1) as f64 * dt;
    let h_max = s.max_step_mesh_periods * mesh_period;

    let sys = ScaledGear {
        model,
        scale: scales(model, s.velocity_ref_rad_s),
        excitation: Cell::new((f64::NAN, model.excitation(0.0))),
        failure: RefCell::new(None),
    };
    let mut y0 = State::zeros();
    for i in 0..DOF {
        y0[i] = eq.q[i] * sys.scale[i];
    }
    let solver = |t_start: f64, t_end: f64, y: State, out: OutputType| {
        Dopri5::from_param(
            &sys,
            t_start,
            t_end,
            dt,
            y,
            s.rtol,
            s.atol,
            0.9,
            0.04,
            0.2,
            10.0,
            h_max,
            0.0,
            s.max_steps,
            u32::MAX,
            out,
        )
    };
    let failed = |e: &dyn std::fmt::Display| match sys.failure.borrow().as_ref() {
        Some(f) => format!("{e} ({f})"),
        None => e.to_string(),
    };
    // Transient without samples, then the window sampled every Δt from t0.
    let mut transient = solver(0.0, t0, y0, OutputType::Sparse);
    let st1 = transient.integrate().map_err(|e| failed(&e))?;
    let y_t0 = *transient
        .y_out()
        .last()
        .expect("the transient has an end state");
    let mut window = solver(t0, t_last + 0.5 * dt, y_t0, OutputType::Dense);
    let st2 = window.integrate().map_err(|e| failed(&e))?;
    if let Some(f) = sys.failure.borrow().as_ref() {
        return Err(f.clone());
    }
    let (ts, ys) = (window.x_out(), window.y_out());
    if ys.len() < n_window {
        return Err(format!("{} of {} samples", ys.len(), n_window));
    }
    let mut series = TimeSeries::with_capacity(n_window);
    for i in 0..n_window {
        let t = (n_transient + i) as f64 * dt;
        assert!(
            (ts[i] - t).abs() < 1e-6 * dt,
            "sample {i} at {} ≠ {t}",
            ts[i]
        );
        let q: [f64; DOF] = std::array::from_fn(|k| ys[i][k] / sys.scale[k]);
        let v: [f64; DOF] = std::array::from_fn(|k| ys[i][DOF + k] / sys.scale[DOF + k]);
        if q.iter().chain(&v).any(|x| !x.is_finite()) {
            return Err(format!("non-finite state at t = {t:.6} s"));
        }
        series
            .push(model, t, &q, &v)
            .map_err(|e| format!("t = {t:.6} s: {e}"))?;
    }
    Ok(Run {
        metrics: metrics::compute(&series, model.pair.centre_distance0_m * 1e3),
        rhs_evaluations: st1.num_eval + st2.num_eval,
    })
}

fn simulate_ours_with(model: &GearBearing, s: &SimSettings, method: Method) -> Result<Run, String> {
    let s = SimSettings {
        method,
        ..s.clone()
    };
    let r = simulate(model, &s).map_err(|e| e.to_string())?;
    Ok(Run {
        metrics: r.metrics,
        rhs_evaluations: r.stats.rhs_evaluations,
    })
}

fn simulate_ours_tsit5(model: &GearBearing, s: &SimSettings) -> Result<Run, String> {
    simulate_ours_with(model, s, Method::Tsit5)
}

fn simulate_ours_dopri5(model: &GearBearing, s: &SimSettings) -> Result<Run, String> {
    simulate_ours_with(model, s, Method::Dopri5)
}

/// Largest relative deviation over all metrics that are defined in the reference, and its metric.
fn max_rel_error(m: &Metrics, reference: &Metrics) -> (f64, &'static str) {
    let mut worst = (0.0, "-");
    for (metric, x_ref) in reference.iter() {
        if x_ref.is_nan() {
            continue;
        }
        let (name, x) = (metric.name(), m[metric]);
        let e = (x - x_ref).abs() / x_ref.abs().max(f64::MIN_POSITIVE);
        let e = if e.is_nan() { f64::INFINITY } else { e };
        if e > worst.0 || worst.1 == "-" {
            worst = (e, name);
        }
    }
    worst
}

#[derive(Clone, Copy)]
struct Row {
    rtol: f64,
    atol: f64,
    ms: f64,
    rhs: u32,
    err: f64,
    worst: &'static str,
}

type Simulator = fn(&GearBearing, &SimSettings) -> Result<Run, String>;

/// Runs every (integrator, tolerance) configuration once as a warm-up (which also gives its metrics and
/// rhs evaluations), then `REPS` rounds over all configurations in turn, keeping each one's best wall
/// time. Round-robin rather than back-to-back repetitions, so that load from other processes on the
/// machine is spread over all configurations instead of falling on a few.
fn measure_all(
    sims: &[(&'static str, Simulator)],
    model: &GearBearing,
    base: &SimSettings,
    reference: &Metrics,
) -> Vec<Vec<Result<Row, String>>> {
    let settings = |(rtol, atol): (f64, f64)| SimSettings {
        rtol,
        atol,
        ..base.clone()
    };
    let mut rows: Vec<Vec<Result<Row, String>>> = sims
        .iter()
        .map(|&(_, sim)| {
            TOLERANCES
                .iter()
                .map(|&tol| {
                    let run = sim(model, &settings(tol))?;
                    let (err, worst) = max_rel_error(&run.metrics, reference);
                    Ok(Row {
                        rtol: tol.0,
                        atol: tol.1,
                        ms: f64::INFINITY,
                        rhs: run.rhs_evaluations,
                        err,
                        worst,
                    })
                })
                .collect()
        })
        .collect();
    for _ in 0..REPS {
        for (k, &(_, sim)) in sims.iter().enumerate() {
            for (i, &tol) in TOLERANCES.iter().enumerate() {
                let Ok(row) = &mut rows[k][i] else { continue };
                let s = settings(tol);
                let t = Instant::now();
                let run = std::hint::black_box(sim(model, &s));
                let elapsed = t.elapsed().as_secs_f64();
                match run {
                    Ok(_) => row.ms = row.ms.min(elapsed * 1e3),
                    Err(e) => rows[k][i] = Err(e),
                }
            }
        }
    }
    rows
}

fn print_row(integrator: &str, r: &Row) {
    println!(
        "  {integrator:<12} {:>7.0e} {:>7.0e} {:>10.2} {:>10} {:>12.3e}  {}",
        r.rtol, r.atol, r.ms, r.rhs, r.err, r.worst
    );
}

fn case(name: &str, preset: Preset, rpm: f64) {
    println!("\n{name}");
    let params = preset.params();
    let model = match GearBearing::new(&params, rpm) {
        Ok(m) => m,
        Err(e) => {
            println!("  skipped: {e}");
            return;
        }
    };
    let base = SimSettings {
        transient_s: (SIMULATED_S - 60.0 / rpm).max(0.0),
        ..SimSettings::default()
    };
    let ref_settings = SimSettings {
        rtol: REFERENCE.0,
        atol: REFERENCE.1,
        ..base.clone()
    };
    let reference = match simulate(&model, &ref_settings) {
        Ok(r) => {
            println!(
                "  reference: ours at rtol {:.0e}, atol {:.0e}: {} rhs evals, {:.4} s simulated",
                REFERENCE.0, REFERENCE.1, r.stats.rhs_evaluations, r.stats.simulated_s
            );
            r.metrics
        }
        Err(e) => {
            println!("  reference failed: {e}");
            return;
        }
    };
    println!(
        "  {:<12} {:>7} {:>7} {:>10} {:>10} {:>12}  worst metric",
        "integrator", "rtol", "atol", "wall ms", "rhs evals", "max rel.err"
    );
    let sims: [(&str, Simulator); 3] = [
        ("ours tsit5", simulate_ours_tsit5),
        ("ours dopri5", simulate_ours_dopri5),
        ("ode_solvers", simulate_ode_solvers),
    ];
    let measured = measure_all(&sims, &model, &base, &reference);
    let mut rows: [Vec<Option<Row>>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for (k, ((label, _), results)) in sims.iter().zip(measured).enumerate() {
        for (tol, r) in TOLERANCES.iter().zip(results) {
            match r {
                Ok(r) => {
                    print_row(label, &r);
                    rows[k].push(Some(r));
                }
                Err(e) => {
                    println!("  {label:<12} {:>7.0e} {:>7.0e} failed: {e}", tol.0, tol.1);
                    rows[k].push(None);
                }
            }
        }
    }
    // Independent check of the reference: ode_solvers at the reference tolerances.
    let ref_check = SimSettings {
        rtol: REFERENCE.0,
        atol: REFERENCE.1,
        ..base.clone()
    };
    match simulate_ode_solvers(&model, &ref_check) {
        Ok(r) => {
            let (e, m) = max_rel_error(&r.metrics, &reference);
            println!(
                "  reference check: ode_solvers at ({:.0e}, {:.0e}) deviates {e:.2e} from it ({m}; {} rhs evals)",
                REFERENCE.0, REFERENCE.1, r.rhs_evaluations
            );
        }
        Err(e) => {
            println!("  reference check: ode_solvers at the reference tolerances failed: {e}")
        }
    }
    summary("ours tsit5", &rows[0], &rows[2]);
    summary("ours dopri5", &rows[1], &rows[2]);
}

/// Speed-up of `ours` over ode_solvers at equal (or better) accuracy, on the grid and interpolated.
fn summary(label: &str, ours_rows: &[Option<Row>], ode_rows: &[Option<Row>]) {
    // Speed-up at equal (or better) accuracy.
    println!(
        "  {label}: speed-up at equal accuracy (cheapest ode_solvers setting with max rel.err ≤ ours):"
    );
    for (i, ours) in ours_rows.iter().enumerate() {
        let Some(ours) = ours else { continue };
        let cheapest = ode_rows
            .iter()
            .flatten()
            .filter(|o| o.err <= ours.err)
            .min_by(|a, b| a.ms.total_cmp(&b.ms));
        let tag = if i == 1 { "  <- our default" } else { "" };
        match cheapest {
            Some(o) => println!(
                "    ours ({:.0e}, {:.0e}) err {:.2e}, {:.2} ms  vs  ode_solvers ({:.0e}, {:.0e}) err {:.2e}, {:.2} ms: \
                 ratio {:.2}× (rhs evals {:.2}×){tag}",
                ours.rtol,
                ours.atol,
                ours.err,
                ours.ms,
                o.rtol,
                o.atol,
                o.err,
                o.ms,
                o.ms / ours.ms,
                o.rhs as f64 / ours.rhs as f64
            ),
            None => println!(
                "    ours ({:.0e}, {:.0e}) err {:.2e}, {:.2} ms: no ode_solvers setting reaches this accuracy{tag}",
                ours.rtol, ours.atol, ours.err, ours.ms
            ),
        }
    }
    // The tolerance grid is a decade wide, so the setting above is often much more accurate than
    // ours; interpolating the ode_solvers curve at exactly ours' error is the tighter comparison.
    println!(
        "  {label}: estimate at exactly equal accuracy (ode_solvers ms log–log interpolated at ours' error):"
    );
    for ours in ours_rows.iter().flatten() {
        match interpolate_ms(ode_rows, ours.err) {
            Some(ms) => println!(
                "    ours ({:.0e}, {:.0e}) err {:.2e}, {:.2} ms  vs  ode_solvers ≈ {ms:.2} ms: ratio ≈ {:.2}×",
                ours.rtol, ours.atol, ours.err, ours.ms, ms / ours.ms
            ),
            None => println!(
                "    ours ({:.0e}, {:.0e}) err {:.2e}: outside the ode_solvers curve",
                ours.rtol, ours.atol, ours.err
            ),
        }
    }
}

/// Wall time of ode_solvers at max rel. error `err`, log–log interpolated between the first two
/// consecutive tolerance settings whose errors bracket it.
fn interpolate_ms(rows: &[Option<Row>], err: f64) -> Option<f64> {
    rows.windows(2).find_map(|w| {
        let (a, b) = (w[0]?, w[1]?);
        if !(a.err >= err && err >= b.err && a.err > b.err) {
            return None;
        }
        let f = (a.err.ln() - err.ln()) / (a.err.ln() - b.err.ln());
        Some((a.ms.ln() + f * (b.ms.ln() - a.ms.ln())).exp())
    })
}

fn main() {
    println!(
        "Integrator work–precision: ours (switched RK 5(4), src/simulate/switched_rk.rs) vs ode_solvers::Dopri5; \
         {SIMULATED_S} s simulated, wall = best of {REPS}"
    );
    case("song2025 1000 rpm", Preset::Song2025, 1000.0);
    case("song2025 4000 rpm", Preset::Song2025, 4000.0);
    case("yi2019 1000 rpm", Preset::Yi2019, 1000.0);
}
