//! Explicit Runge–Kutta 5(4) pairs with dense output and located mode switches, for piecewise-smooth
//! systems.
//!
//! The gear mesh is smooth only piecewise: the mesh stiffness jumps where a tooth pair enters or
//! leaves contact, and the mesh force changes formula where the flanks separate or the back flanks
//! meet. An error-controlled Runge–Kutta step that straddles such a jump sees a first-order error;
//! the controller then rejects and shrinks steps until it has crept past the jump, which costs
//! about as much as the smooth motion itself (measured: 40 % of all right-hand-side evaluations for
//! `song2025` at 1000 rpm). This integrator avoids that by integrating a *switched system*:
//!
//! - the system has a discrete **mode** (here: mesh period, contact piece and flank contact); within
//!   a step the mode is held fixed and the right-hand side is smooth;
//! - each mode has **guard** functions g_j(t, y) ≥ 0 while it holds (Hairer, Nørsett & Wanner,
//!   *Solving ODEs I*, §II.6 "switching functions");
//! - after an accepted step, a guard that has become negative, or whose cubic Hermite interpolant
//!   (from its values and rates at both ends) dips below zero and is confirmed on the dense output, is
//!   traced back to its first root (Illinois regula falsi on the dense output); the step is cut there,
//!   the mode changes and the integration restarts from the dense-output state with a fresh first
//!   stage.
//!
//! Two 7-stage FSAL pairs with order-4 dense output ([`Method`]):
//! - **Tsitouras 5(4)** (Ch. Tsitouras, *Comput. Math. Appl.* 62 (2011) 770–775), the default: on the
//!   gear model it needs 8–12 % fewer evaluations than Dormand–Prince at the same tolerance, with
//!   errors against a tight reference within a factor 3 of Dormand–Prince's either way
//!   (`benches/integrator.rs`);
//! - **Dormand–Prince 5(4)** (HNW I, Table 5.2) with Shampine's continuous extension, as in Hairer's
//!   DOPRI5 code (and the `ode_solvers` crate's `Dopri5`).
//!
//! Both use the PI step control of DOPRI5 (HNW I §II.4: β = 0.04, safety 0.9, step ratio in
//! [0.2, 10]) and the error norm ‖e‖ = sqrt(1/N Σ (e_i / (atol_i + rtol max(|y_i|, |ŷ_i|)))²) with a
//! per-component absolute tolerance. The dense output is kept in the power basis,
//! y(t + θh) = y + Σ_{m=1..4} θ^m P_m with P_m = h Σ_i q_im k_i.

/// A system ẏ = f(t, y, mode) whose mode changes where a guard function crosses zero.
pub trait SwitchedSystem<const N: usize, const G: usize> {
    /// The discrete mode (fixed within a step, changed at guard crossings).
    type Mode: Copy + PartialEq + std::fmt::Debug;
    /// Error of the right-hand side, the guards or the observer.
    type Error;

    /// dy = f(t, y) in `mode` (smooth in t and y for a fixed mode).
    fn rhs(
        &self,
        t: f64,
        y: &[f64; N],
        mode: Self::Mode,
        dy: &mut [f64; N],
    ) -> Result<(), Self::Error>;

    /// Guards of `mode` at (t, y) as (value, time rate): every value ≥ 0 while the mode holds. The
    /// rates let the integrator notice a guard that dips below zero and recovers within one step.
    fn guards(
        &self,
        t: f64,
        y: &[f64; N],
        mode: Self::Mode,
    ) -> Result<[(f64, f64); G], Self::Error>;

    /// The value of guard `which` alone, `guards(t, y, mode)?[which].0` (what the root search of a
    /// switch evaluates); override when one guard costs less than all with their rates.
    #[inline(always)]
    fn guard(
        &self,
        t: f64,
        y: &[f64; N],
        mode: Self::Mode,
        which: usize,
    ) -> Result<f64, Self::Error> {
        Ok(self.guards(t, y, mode)?[which].0)
    }

    /// [`Self::rhs`] and [`Self::guards`] at the same point (the step's last stage); override when
    /// the two share work.
    fn rhs_and_guards(
        &self,
        t: f64,
        y: &[f64; N],
        mode: Self::Mode,
        dy: &mut [f64; N],
    ) -> Result<[(f64, f64); G], Self::Error> {
        self.rhs(t, y, mode, dy)?;
        self.guards(t, y, mode)
    }

    /// Announces the times of the next six right-hand sides, stages 2–7 of a step (the last two
    /// both at the step's end), before the first of them, so that a system can evaluate whatever
    /// depends on time alone for all of them at once. The default does nothing.
    #[inline(always)]
    fn stage_times(&self, _times: &[f64; 6]) {}

    /// [`Self::rhs`] at announced stage `stage` (0–5: the index into the last [`Self::stage_times`],
    /// whose entry `t` is), so that a system need not search its batch for `t`. The default calls
    /// [`Self::rhs`].
    #[inline(always)]
    fn stage_rhs(
        &self,
        stage: usize,
        t: f64,
        y: &[f64; N],
        mode: Self::Mode,
        dy: &mut [f64; N],
    ) -> Result<(), Self::Error> {
        let _ = stage;
        self.rhs(t, y, mode, dy)
    }

    /// [`Self::rhs_and_guards`] at the last announced stage (index 5 of [`Self::stage_times`],
    /// time `t`). The default calls [`Self::rhs_and_guards`].
    #[inline(always)]
    fn last_stage_rhs_and_guards(
        &self,
        t: f64,
        y: &[f64; N],
        mode: Self::Mode,
        dy: &mut [f64; N],
    ) -> Result<[(f64, f64); G], Self::Error> {
        self.rhs_and_guards(t, y, mode, dy)
    }

    /// The mode that follows `mode` when guard `which` has crossed zero at (t, y).
    fn next_mode(
        &self,
        t: f64,
        y: &[f64; N],
        mode: Self::Mode,
        which: usize,
    ) -> Result<Self::Mode, Self::Error>;
}

/// Tolerances and step limits.
#[derive(Debug, Clone, Copy)]
pub struct Tolerances<const N: usize> {
    /// Relative tolerance of every component.
    pub rtol: f64,
    /// Absolute tolerance of each component (in its own unit).
    pub atol: [f64; N],
    /// Largest step [time unit].
    pub h_max: f64,
    /// Budget of attempted steps (accepted + rejected) and mode switches.
    pub max_steps: u32,
}

/// Counts of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// Right-hand side evaluations.
    pub rhs_evaluations: u32,
    /// Accepted steps.
    pub accepted_steps: u32,
    /// Rejected steps (error estimate above tolerance).
    pub rejected_steps: u32,
    /// Located mode switches.
    pub switches: u32,
}

/// Where an integration ended: state, mode and counts.
#[derive(Debug, Clone, Copy)]
pub struct End<const N: usize, M> {
    /// State at the end time.
    pub y: [f64; N],
    /// Mode at the end time.
    pub mode: M,
    /// Counts of the integration.
    pub counts: Counts,
}

/// Why an integration stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure<E> {
    /// The right-hand side, a guard or the observer failed.
    System(E),
    /// More than `max_steps` steps were attempted.
    StepBudget {
        /// Time reached, in the system's time unit.
        t: f64,
    },
    /// The step fell below round-off of t.
    StepTooSmall {
        /// Time at which the step fell below round-off.
        t: f64,
    },
    /// The mode kept switching at one instant (a guard that does not leave zero).
    Chattering {
        /// Time at which the mode chattered.
        t: f64,
    },
}

impl<E> From<E> for Failure<E> {
    fn from(e: E) -> Self {
        Failure::System(e)
    }
}

/// One accepted step, possibly cut at a mode switch, with its dense output.
pub struct DenseStep<'a, const N: usize> {
    t_start: f64,
    h: f64,
    t_end: f64,
    cont: &'a DenseOutput<'a, N>,
    y_end: &'a [f64; N],
}

/// The dense-output coefficients P0 … P4 of one step, formed on first use: most steps are never
/// sampled nor searched for a switch (all of a discarded transient but the few near a switch).
struct DenseOutput<'a, const N: usize> {
    y: &'a [f64; N],
    k: &'a [[f64; N]; 7],
    q: &'a [[f64; 4]; 7],
    h: f64,
    p: std::cell::OnceCell<[[f64; N]; 5]>,
}

impl<'a, const N: usize> DenseOutput<'a, N> {
    /// The dense output of the step of size `h` from `y` with stages `k` (coefficients not yet formed).
    #[inline(always)]
    fn new(y: &'a [f64; N], k: &'a [[f64; N]; 7], q: &'a [[f64; 4]; 7], h: f64) -> Self {
        DenseOutput {
            y,
            k,
            q,
            h,
            p: std::cell::OnceCell::new(),
        }
    }

    /// P0 = y, P_m = h Σ_i q_im k_i.
    fn coefficients(&self) -> &[[f64; N]; 5] {
        self.p.get_or_init(|| {
            let mut cont = [[0.0; N]; 5];
            for i in 0..N {
                cont[0][i] = self.y[i];
                for m in 0..4 {
                    let mut acc = 0.0;
                    for (qj, kj) in self.q.iter().zip(self.k) {
                        acc += qj[m] * kj[i];
                    }
                    cont[m + 1][i] = self.h * acc;
                }
            }
            cont
        })
    }

    /// y(t + θh).
    fn at(&self, theta: f64) -> [f64; N] {
        dense(self.coefficients(), theta)
    }
}

impl<const N: usize> DenseStep<'_, N> {
    /// Start and end of the valid interval (the end is the switch time when the step was cut).
    pub fn start(&self) -> f64 {
        self.t_start
    }
    /// End of the valid interval (the switch time when the step was cut).
    pub fn end(&self) -> f64 {
        self.t_end
    }
    /// State at the end of the interval.
    pub fn y_end(&self) -> &[f64; N] {
        self.y_end
    }
    /// Order-4 dense output at t ∈ [start, end].
    pub fn at(&self, t: f64) -> [f64; N] {
        self.cont.at((t - self.t_start) / self.h)
    }
}

/// y(θ) = P0 + θ(P1 + θ(P2 + θ(P3 + θ P4))).
#[inline]
fn dense<const N: usize>(p: &[[f64; N]; 5], theta: f64) -> [f64; N] {
    std::array::from_fn(|i| {
        p[0][i] + theta * (p[1][i] + theta * (p[2][i] + theta * (p[3][i] + theta * p[4][i])))
    })
}

pub use tableau::Method;
use tableau::{Dopri5Pair, Pair, Tsit5Pair};

mod tableau;

// Step control of DOPRI5.
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;
const SAFETY: f64 = 0.9;
/// 1 / (smallest step ratio 0.2) and 1 / (largest step ratio 10).
const FACC1: f64 = 5.0;
const FACC2: f64 = 0.1;
/// The smallest error the Lund stabilisation remembers (DOPRI5's `facold = max(err, 1e-4)`).
const ERR_FLOOR: f64 = 1e-4;

/// First root of guard `j` on θ ∈ (0, θ_b] of `step`, given g(0) ≥ 0 > g(θ_b): the bracket is
/// first narrowed to the earliest sign change among three interior points (a guard may cross more
/// than once in a step), then Illinois regula falsi on the dense output. Returns θ on the crossed
/// side (g(θ) < 0), within `theta_tol` of the root.
fn locate<S, const N: usize, const G: usize>(
    sys: &S,
    mode: S::Mode,
    j: usize,
    step: &DenseStep<N>,
    g_a: f64,
    (theta_b, g_b): (f64, f64),
    theta_tol: f64,
) -> Result<f64, S::Error>
where
    S: SwitchedSystem<N, G>,
{
    let (t, h, cont) = (step.t_start, step.h, step.cont);
    let guard = |theta: f64| -> Result<f64, S::Error> {
        sys.guard(t + theta * h, &cont.at(theta), mode, j)
    };
    let (mut a, mut b) = (0.0_f64, theta_b);
    let (mut ga, mut gb) = (g_a, g_b);
    for k in 1..4 {
        let theta = theta_b * k as f64 / 4.0;
        let g = guard(theta)?;
        if g < 0.0 {
            (b, gb) = (theta, g);
            break;
        }
        (a, ga) = (theta, g);
    }
    let mut side = 0i8;
    for _ in 0..100 {
        if b - a <= theta_tol {
            break;
        }
        let mut theta = (a * gb - b * ga) / (gb - ga);
        if !(theta > a && theta < b) {
            theta = 0.5 * (a + b);
        }
        let g = guard(theta)?;
        if g >= 0.0 {
            a = theta;
            ga = g;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        } else {
            b = theta;
            gb = g;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        }
    }
    Ok(b)
}

/// Where the cubic Hermite interpolant of a guard over a step (values g0, g1 and rates ġ0, ġ1 times
/// h at θ = 0, 1) has an interior minimum below zero: that θ, else `None`. A guard positive at both
/// ends can still dip below zero in between (a brief loss of contact); this finds the candidates
/// without evaluating the guard inside every step.
#[inline]
fn hermite_dip((g0, r0): (f64, f64), (g1, r1): (f64, f64), h: f64) -> Option<f64> {
    let (d0, d1) = (r0 * h, r1 * h);
    // p(θ) = (1−θ) g0 + θ g1 + θ(1−θ)[(1−θ)(d0 − Δ) − θ(d1 − Δ)], Δ = g1 − g0, so
    // p ≥ min(g0, g1) − max(|d0 − Δ|, |d1 − Δ|)/4: most steps are cleared here.
    let delta = g1 - g0;
    if g0.min(g1) > 0.25 * (d0 - delta).abs().max((d1 - delta).abs()) {
        return None;
    }
    // p(θ) = g0 + d0 θ + c2 θ² + c3 θ³
    let c2 = 3.0 * (g1 - g0) - 2.0 * d0 - d1;
    let c3 = 2.0 * (g0 - g1) + d0 + d1;
    let p = |th: f64| g0 + th * (d0 + th * (c2 + th * c3));
    // p'(θ) = d0 + 2 c2 θ + 3 c3 θ² = 0
    let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, d0);
    let mut best: Option<f64> = None;
    let mut consider = |th: f64| {
        if th > 0.0 && th < 1.0 && p(th) < 0.0 && best.is_none_or(|b| p(th) < p(b)) {
            best = Some(th);
        }
    };
    if qa.abs() < 1e-300 {
        if qb != 0.0 {
            consider(-qc / qb);
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let sq = disc.sqrt();
            consider((-qb - sq) / (2.0 * qa));
            consider((-qb + sq) / (2.0 * qa));
        }
    }
    best
}

/// Integrates `sys` with `method` from (t0, y0) in `mode0` to `t_end`, calling `observe` with every
/// accepted (or switch-cut) step. Returns the final state, mode and counts.
#[allow(clippy::too_many_arguments)]
pub fn integrate<S, const N: usize, const G: usize>(
    sys: &S,
    method: Method,
    t0: f64,
    y0: [f64; N],
    mode0: S::Mode,
    t_end: f64,
    tol: &Tolerances<N>,
    observe: impl FnMut(&DenseStep<N>, S::Mode) -> Result<(), S::Error>,
) -> Result<End<N, S::Mode>, Failure<S::Error>>
where
    S: SwitchedSystem<N, G>,
{
    match method {
        Method::Tsit5 => {
            integrate_with::<Tsit5Pair, S, N, G>(sys, t0, y0, mode0, t_end, tol, observe)
        }
        Method::Dopri5 => {
            integrate_with::<Dopri5Pair, S, N, G>(sys, t0, y0, mode0, t_end, tol, observe)
        }
    }
}

fn integrate_with<P: Pair, S, const N: usize, const G: usize>(
    sys: &S,
    t0: f64,
    y0: [f64; N],
    mode0: S::Mode,
    t_end: f64,
    tol: &Tolerances<N>,
    mut observe: impl FnMut(&DenseStep<N>, S::Mode) -> Result<(), S::Error>,
) -> Result<End<N, S::Mode>, Failure<S::Error>>
where
    S: SwitchedSystem<N, G>,
{
    let mut counts = Counts::default();
    let mut t = t0;
    let mut y = y0;
    let mut mode = mode0;

    // Settle the initial mode: a guard already below zero switches at once.
    let mut g_old = settle(sys, t, &y, &mut mode, &mut counts)?;
    let tab = &P::TAB;
    // k[0] is the first stage (FSAL: the previous step's last), k[6] the last.
    let mut k = [[0.0; N]; 7];
    sys.rhs(t, &y, mode, &mut k[0])?;
    counts.rhs_evaluations += 1;
    let mut h = initial_step(sys, t, &y, mode, &k[0], tol, &mut counts)?;
    let mut control = StepControl::new();
    let mut y1 = [0.0; N];

    while t < t_end {
        let t_new;
        (h, t_new) = next_step(&counts, tol, t, h, t_end)?;
        let g_new = stages::<P, S, N, G>(sys, t, h, t_new, &y, mode, &mut k, &mut y1)?;
        counts.rhs_evaluations += 6;
        let err = error_norm::<P, N>(h, &k, &y, &y1, tol);
        let h_new = match control.judge(err, h, tol.h_max) {
            Judged::Rejected(h_retry) => {
                counts.rejected_steps += 1;
                h = h_retry;
                continue;
            }
            Judged::Accepted(h_new) => h_new,
        };
        counts.accepted_steps += 1;
        let cont = DenseOutput::new(&y, &k, &tab.q, h);
        let step = DenseStep {
            t_start: t,
            h,
            t_end: t_new,
            cont: &cont,
            y_end: &y1,
        };
        match first_switch(sys, mode, &step, &g_old, &g_new)? {
            None => {
                observe(&step, mode)?;
                t = t_new;
                y = y1;
                k[0] = k[6];
                g_old = g_new;
                h = h_new;
            }
            Some((theta, j)) => {
                (t, y) = observe_cut(&step, theta, mode, &mut observe)?;
                g_old = restart(sys, t, &y, &mut mode, j, &mut k[0], &mut counts)?;
                // The step that reached the switch was accurate; keep its size for the next one.
                h = h.min(h_new);
            }
        }
    }
    Ok(End { y, mode, counts })
}

/// The size and end of the next step from `t` (the last one is cut to end at `t_end`), unless the
/// step budget is spent or the step has fallen below round-off of `t`.
#[inline(always)]
fn next_step<E, const N: usize>(
    counts: &Counts,
    tol: &Tolerances<N>,
    t: f64,
    mut h: f64,
    t_end: f64,
) -> Result<(f64, f64), Failure<E>> {
    if counts.accepted_steps + counts.rejected_steps + counts.switches >= tol.max_steps {
        return Err(Failure::StepBudget { t });
    }
    if 0.1 * h.abs() <= f64::EPSILON * t.abs() {
        return Err(Failure::StepTooSmall { t });
    }
    let last = t + 1.01 * h >= t_end;
    if last {
        h = t_end - t;
    }
    let t_new = if last { t_end } else { t + h };
    Ok((h, t_new))
}

/// Observes `step` cut at θ (a mode switch) and returns the switch time and state.
#[inline(always)]
fn observe_cut<M, E, const N: usize>(
    step: &DenseStep<N>,
    theta: f64,
    mode: M,
    observe: &mut impl FnMut(&DenseStep<N>, M) -> Result<(), E>,
) -> Result<(f64, [f64; N]), E> {
    let (t, h) = (step.t_start, step.h);
    let t_switch = t + theta * h;
    let y_switch = step.cont.at(theta);
    observe(
        &DenseStep {
            t_start: t,
            h,
            t_end: t_switch,
            cont: step.cont,
            y_end: &y_switch,
        },
        mode,
    )?;
    Ok((t_switch, y_switch))
}

/// Stages 2–7 of a step of size `h` from (t, y) with `k[0]` set; leaves the new point in `y1` and
/// returns the guards there.
///
/// Each stage is written out as a fixed-length loop over constants (the compiler unrolls it and
/// folds the zero coefficients). Stage 7 is at the new point y1 (row 7 of a is the weights, FSAL);
/// its guards come with it (used if the step is accepted).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn stages<P: Pair, S, const N: usize, const G: usize>(
    sys: &S,
    t: f64,
    h: f64,
    t_new: f64,
    y: &[f64; N],
    mode: S::Mode,
    k: &mut [[f64; N]; 7],
    y1: &mut [f64; N],
) -> Result<[(f64, f64); G], S::Error>
where
    S: SwitchedSystem<N, G>,
{
    let tab = &P::TAB;
    macro_rules! stage {
        ($st:literal: $($j:literal)+) => {
            for i in 0..N {
                y1[i] = y[i] + h * (0.0 $(+ tab.a[$st][$j] * k[$j][i])+);
            }
        };
    }
    let t_stage = |st: usize| t + tab.c[st] * h;
    // c6 = c7 = 1 in both pairs.
    let times = [t_stage(1), t_stage(2), t_stage(3), t_stage(4), t_new, t_new];
    sys.stage_times(&times);
    stage!(1: 0);
    sys.stage_rhs(0, times[0], y1, mode, &mut k[1])?;
    stage!(2: 0 1);
    sys.stage_rhs(1, times[1], y1, mode, &mut k[2])?;
    stage!(3: 0 1 2);
    sys.stage_rhs(2, times[2], y1, mode, &mut k[3])?;
    stage!(4: 0 1 2 3);
    sys.stage_rhs(3, times[3], y1, mode, &mut k[4])?;
    stage!(5: 0 1 2 3 4);
    sys.stage_rhs(4, t_new, y1, mode, &mut k[5])?;
    stage!(6: 0 1 2 3 4 5);
    sys.last_stage_rhs_and_guards(t_new, y1, mode, &mut k[6])
}

/// The error norm ‖e‖ = sqrt(1/N Σ (h (Σ_j e_j k_j)_i / (atol_i + rtol max(|y_i|, |y1_i|)))²) of a
/// step from y to y1.
#[inline(always)]
fn error_norm<P: Pair, const N: usize>(
    h: f64,
    k: &[[f64; N]; 7],
    y: &[f64; N],
    y1: &[f64; N],
    tol: &Tolerances<N>,
) -> f64 {
    let tab = &P::TAB;
    let mut err = 0.0;
    for i in 0..N {
        let mut e = 0.0;
        for (ej, kj) in tab.e.iter().zip(k) {
            e += ej * kj[i];
        }
        let sk = tol.atol[i] + tol.rtol * y[i].abs().max(y1[i].abs());
        let r = h * e / sk;
        err += r * r;
    }
    (err / N as f64).sqrt()
}

/// The PI step control of DOPRI5 (HNW I §II.4), with what it carries from step to step.
struct StepControl {
    /// ln of the previous accepted error (Lund stabilisation), kept as a logarithm: exp/ln are
    /// cheaper than two `powf` per step.
    ln_fac_old: f64,
    /// ln [`ERR_FLOOR`] (computed once).
    ln_err_floor: f64,
    /// Whether the last attempt was rejected (the next accepted step may then not grow).
    reject: bool,
}

/// What the step control decided about a step.
enum Judged {
    /// Retry with this step size.
    Rejected(f64),
    /// Accepted; the next step size.
    Accepted(f64),
}

impl StepControl {
    fn new() -> Self {
        StepControl {
            ln_fac_old: ERR_FLOOR.ln(),
            ln_err_floor: ERR_FLOOR.ln(),
            reject: false,
        }
    }

    /// Accepts or rejects a step of size `h` with error norm `err`, and gives the next size.
    #[inline(always)]
    fn judge(&mut self, err: f64, h: f64, h_max: f64) -> Judged {
        if !err.is_finite() {
            // A stage left the domain or overflowed: shrink hard and retry.
            self.reject = true;
            return Judged::Rejected(h * 0.2);
        }
        let ln_err = err.ln();
        if err > 1.0 {
            let fac11 = (EXPO1 * ln_err).exp();
            self.reject = true;
            return Judged::Rejected(h / FACC1.min(fac11 / SAFETY));
        }
        let fac = ((EXPO1 * ln_err - BETA * self.ln_fac_old).exp() / SAFETY).clamp(FACC2, FACC1);
        let mut h_new = (h / fac).min(h_max);
        if self.reject {
            h_new = h_new.min(h);
        }
        self.reject = false;
        // ln max(err, 1e-4), reusing ln err (the same call on the same argument).
        self.ln_fac_old = if err >= ERR_FLOOR {
            ln_err
        } else {
            self.ln_err_floor
        };
        Judged::Accepted(h_new)
    }
}

/// The first mode switch inside an accepted `step` as (θ, guard): a guard that ends below zero, or
/// one whose Hermite interpolant dips below zero and is confirmed on the dense output, located by
/// [`locate`]; `None` if no guard crosses.
#[inline(always)]
fn first_switch<S, const N: usize, const G: usize>(
    sys: &S,
    mode: S::Mode,
    step: &DenseStep<N>,
    g_old: &[(f64, f64); G],
    g_new: &[(f64, f64); G],
) -> Result<Option<(f64, usize)>, S::Error>
where
    S: SwitchedSystem<N, G>,
{
    let (t, h, cont) = (step.t_start, step.h, step.cont);
    let mut first: Option<(f64, usize)> = None;
    for j in 0..G {
        if g_old[j].0 < 0.0 {
            continue;
        }
        let crossed = if g_new[j].0 < 0.0 {
            Some((1.0, g_new[j].0))
        } else if let Some(th) = hermite_dip(g_old[j], g_new[j], h) {
            let g = sys.guard(t + th * h, &cont.at(th), mode, j)?;
            (g < 0.0).then_some((th, g))
        } else {
            None
        };
        if let Some(end) = crossed {
            let theta = locate(sys, mode, j, step, g_old[j].0, end, 1e-12)?;
            if first.is_none_or(|(th, _)| theta < th) {
                first = Some((theta, j));
            }
        }
    }
    Ok(first)
}

/// Switches `mode` at (t, y) where guard `j` crossed, settles it and evaluates the fresh first
/// stage `k0`; returns the guards of the new mode.
fn restart<S, const N: usize, const G: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    mode: &mut S::Mode,
    j: usize,
    k0: &mut [f64; N],
    counts: &mut Counts,
) -> Result<[(f64, f64); G], Failure<S::Error>>
where
    S: SwitchedSystem<N, G>,
{
    *mode = sys.next_mode(t, y, *mode, j)?;
    counts.switches += 1;
    let g = settle(sys, t, y, mode, counts)?;
    sys.rhs(t, y, *mode, k0)?;
    counts.rhs_evaluations += 1;
    Ok(g)
}

/// Applies immediate switches while a guard of the current mode is below zero; returns the guards.
fn settle<S, const N: usize, const G: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    mode: &mut S::Mode,
    counts: &mut Counts,
) -> Result<[(f64, f64); G], Failure<S::Error>>
where
    S: SwitchedSystem<N, G>,
{
    for _ in 0..=2 * G + 2 {
        let g = sys.guards(t, y, *mode)?;
        match (0..G).find(|&j| g[j].0 < 0.0) {
            None => return Ok(g),
            Some(j) => {
                *mode = sys.next_mode(t, y, *mode, j)?;
                counts.switches += 1;
            }
        }
    }
    Err(Failure::Chattering { t })
}

/// Hairer's starting step (DOPRI5 `HINIT`, order 5).
fn initial_step<S, const N: usize, const G: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    mode: S::Mode,
    f0: &[f64; N],
    tol: &Tolerances<N>,
    counts: &mut Counts,
) -> Result<f64, S::Error>
where
    S: SwitchedSystem<N, G>,
{
    let mut dnf = 0.0;
    let mut dny = 0.0;
    for i in 0..N {
        let sk = tol.atol[i] + tol.rtol * y[i].abs();
        dnf += (f0[i] / sk).powi(2);
        dny += (y[i] / sk).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(tol.h_max);
    let y1: [f64; N] = std::array::from_fn(|i| y[i] + h * f0[i]);
    let mut f1 = [0.0; N];
    sys.rhs(t + h, &y1, mode, &mut f1)?;
    counts.rhs_evaluations += 1;
    let mut der2 = 0.0;
    for i in 0..N {
        let sk = tol.atol[i] + tol.rtol * y[i].abs();
        der2 += ((f1[i] - f0[i]) / sk).powi(2);
    }
    let der2 = der2.sqrt() / h;
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h.abs() * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(0.2)
    };
    Ok((100.0 * h).min(h1).min(tol.h_max))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator ẍ = −ω² x, one mode, no guards.
    struct Oscillator(f64);
    impl SwitchedSystem<2, 0> for Oscillator {
        type Mode = ();
        type Error = ();
        fn rhs(&self, _t: f64, y: &[f64; 2], _m: (), dy: &mut [f64; 2]) -> Result<(), ()> {
            dy[0] = y[1];
            dy[1] = -self.0 * self.0 * y[0];
            Ok(())
        }
        fn guards(&self, _t: f64, _y: &[f64; 2], _m: ()) -> Result<[(f64, f64); 0], ()> {
            Ok([])
        }
        fn next_mode(&self, _t: f64, _y: &[f64; 2], _m: (), _w: usize) -> Result<(), ()> {
            Ok(())
        }
    }

    fn tol<const N: usize>(rtol: f64, atol: f64) -> Tolerances<N> {
        Tolerances {
            rtol,
            atol: [atol; N],
            h_max: 1.0,
            max_steps: 1_000_000,
        }
    }

    const METHODS: [Method; 2] = [Method::Tsit5, Method::Dopri5];

    #[test]
    fn the_tableaus_satisfy_the_order_conditions() {
        // Σb = 1, Σb c = 1/2, Σb c² = 1/3, Σb c³ = 1/4, Σb c⁴ = 1/5, Σ_j a_ij = c_i, Σe = 0, and the
        // dense output reproduces the step end (Σ_m q_im = b_i) with y'(0) = k1 (q_i1 = δ_i1).
        for m in METHODS {
            let t = m.tableau();
            let b = t.a[6];
            for p in 0..5 {
                let s: f64 = (0..7).map(|i| b[i] * t.c[i].powi(p)).sum();
                assert!(
                    (s - 1.0 / (p + 1) as f64).abs() < 1e-14,
                    "{m:?} order {p}: {s}"
                );
            }
            for (i, &bi) in b.iter().enumerate() {
                let row: f64 = t.a[i].iter().sum();
                assert!((row - t.c[i]).abs() < 1e-14, "{m:?} row {i}");
                let qs: f64 = t.q[i].iter().sum();
                assert!(
                    (qs - bi).abs() < 1e-13,
                    "{m:?} dense weight {i}: {qs} vs {bi}"
                );
                assert!(
                    (t.q[i][0] - f64::from(u8::from(i == 0))).abs() < 1e-14,
                    "{m:?} q{i}1"
                );
            }
            assert!(t.e.iter().sum::<f64>().abs() < 1e-14, "{m:?} Σe");
        }
    }

    #[test]
    fn oscillator_error_falls_with_the_tolerance_at_fifth_order() {
        let w = 2.0 * std::f64::consts::PI;
        for method in METHODS {
            let errs: Vec<f64> = [1e-6, 1e-8, 1e-10]
                .iter()
                .map(|&r| {
                    let y = integrate(
                        &Oscillator(w),
                        method,
                        0.0,
                        [1.0, 0.0],
                        (),
                        10.0,
                        &tol(r, r),
                        |_, _| Ok(()),
                    )
                    .unwrap()
                    .y;
                    ((y[0] - (w * 10.0).cos()).powi(2) + (y[1] / w + (w * 10.0).sin()).powi(2))
                        .sqrt()
                })
                .collect();
            // Global error proportional to the tolerance (tolerance proportionality).
            assert!(errs[0] < 1e-4 && errs[2] < 1e-8, "{method:?} {errs:?}");
            assert!(
                errs[0] / errs[1] > 30.0 && errs[1] / errs[2] > 30.0,
                "{method:?} {errs:?}"
            );
        }
    }

    #[test]
    fn dense_output_is_fourth_order_between_steps() {
        let w = 2.0 * std::f64::consts::PI;
        for method in METHODS {
            let mut worst: f64 = 0.0;
            integrate(
                &Oscillator(w),
                method,
                0.0,
                [1.0, 0.0],
                (),
                2.0,
                &tol(1e-9, 1e-9),
                |s, _| {
                    for k in 0..=10 {
                        let t = s.start() + (s.end() - s.start()) * k as f64 / 10.0;
                        worst = worst.max((s.at(t)[0] - (w * t).cos()).abs());
                    }
                    Ok(())
                },
            )
            .unwrap();
            assert!(worst < 1e-7, "{method:?} {worst}");
        }
    }

    /// Falling body ÿ = −g with one guard: "above the floor" (y ≥ 0) in mode 0, "below" (−y ≥ 0)
    /// in mode 1; the switch must sit where y(t) = 1 − g t²/2 reaches zero.
    struct Falling;
    impl SwitchedSystem<2, 1> for Falling {
        type Mode = u32;
        type Error = ();
        fn rhs(&self, _t: f64, y: &[f64; 2], _m: u32, dy: &mut [f64; 2]) -> Result<(), ()> {
            dy[0] = y[1];
            dy[1] = -9.81;
            Ok(())
        }
        fn guards(&self, _t: f64, y: &[f64; 2], m: u32) -> Result<[(f64, f64); 1], ()> {
            Ok([if m == 0 { (y[0], y[1]) } else { (-y[0], -y[1]) }])
        }
        fn next_mode(&self, _t: f64, _y: &[f64; 2], m: u32, _w: usize) -> Result<u32, ()> {
            Ok(m + 1)
        }
    }

    #[test]
    fn a_guard_crossing_is_located_on_the_dense_output() {
        for method in METHODS {
            let mut switch_t = None;
            let End { mode, counts, .. } = integrate(
                &Falling,
                method,
                0.0,
                [1.0, 0.0],
                0,
                0.6,
                &tol(1e-8, 1e-10),
                |s, m| {
                    if m == 0 {
                        switch_t = Some(s.end());
                    }
                    Ok(())
                },
            )
            .unwrap();
            assert_eq!((mode, counts.switches), (1, 1));
            let exact = (2.0 / 9.81_f64).sqrt();
            assert!(
                (switch_t.unwrap() - exact).abs() < 1e-9,
                "{method:?} {switch_t:?} vs {exact}"
            );
        }
    }

    #[test]
    fn the_step_budget_is_an_error_with_the_time_reached() {
        let t = Tolerances {
            max_steps: 50,
            ..tol(1e-12, 1e-12)
        };
        let r = integrate(
            &Oscillator(100.0),
            Method::default(),
            0.0,
            [1.0, 0.0],
            (),
            10.0,
            &t,
            |_, _| Ok(()),
        );
        match r {
            Err(Failure::StepBudget { t }) => assert!(t > 0.0 && t < 10.0),
            other => panic!("{:?}", other.map(|r| r.counts)),
        }
    }
}
