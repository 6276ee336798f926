//! # Tolerance allocation: minimum manufacturing cost subject to interval bounds
//!
//! Generic over the bound functions (a [`BoundModel`]); knows nothing of gears or of the interval
//! method that supplies the bounds.
//!
//! ## The problem
//!
//! For parameters `i` with fixed nominals `x̄_i` and half-widths `t_i` (the tolerance box
//! `x̄ ± t`), continuous ones priced by convex non-increasing cost models `C_i` (see [`CostModel`]) and
//! catalogue ones choosing a grade `γ_p` with price `c_p(γ_p)` (see [`Catalogue`]), and
//! process-selection ones choosing a process `q_r` that fixes their range and cost curve (see
//! [`Process`]; the curve of the chosen process stands in `C_i`):
//!
//! ```text
//!   minimise   Σ_i C_i(t_i) + Σ_p c_p(γ_p)
//!   subject to g_j(x̄, t) ≤ L_j  (upper)   or   g_j(x̄, t) ≥ L_j  (lower),     j = 1…m
//!              t_min,i ≤ t_i ≤ t_max,i,  γ_p ∈ G_p
//! ```
//!
//! where `g_j` is the interval bound of metric `j` over the box (upper bound for an upper constraint,
//! lower bound for a lower one). A reliability requirement (safe-volume share `R ≥ R₀`, or the index
//! `η = (ḡ + g̲)/(ḡ − g̲) ≥ η₀` of Guo, Lü & Feng) is just another `lower` constraint.
//!
//! ## The method
//!
//! * Continuous part: sequential convex programming (SCP, below) in scaled variables `s = t/t_max`.
//! * Catalogue and process part: exact enumeration of grade/process combinations with a cost bound
//!   ([`allocate`]); each combination leaves a continuous problem for the SCP.
//! * Infeasibility: if some constraint is violated with every tolerance at `t_min` (every grade
//!   combination), the status is [`Status::Infeasible`] naming the binding constraints. Interval
//!   bounds grow with the box, so `t = t_min` is the easiest design to make feasible.
//! * Shadow prices `∂C*/∂L_j = −σ_j z_j / scale_j` from the duals `z` of the final subproblem.
//! * [`pareto_front`]: cost against one limit, swept from tight to loose with warm starts, so each point
//!   starts feasible and (the merit being monotone) can only get cheaper; the monotonicity is checked.
//! * [`allocate_verified`]: re-check on the true model via a caller's verifier; tighten violated
//!   limits by the observed surrogate error plus a margin and re-solve.
//! * [`compare_methods`]: a derivative-free cross-check (argmin's Nelder–Mead on a penalised objective,
//!   several starts) reported beside the SCP (cost, evaluations, iterations).
//!
//! ## The SCP iteration
//!
//! With `h_j(s) = σ_j (g_j − L_j)/scale_j` (`σ = +1` upper, `−1` lower) and `a_j = ∇_s h_j(sᵏ)`, each
//! iteration solves the convex subproblem
//!
//! ```text
//!   minimise   Σ_i C_i(t_max,i s_i) + ½ dᵀB d + ρ Σ_j ξ_j,            d = s − sᵏ
//!   subject to h_j(sᵏ) + a_j·d ≤ ξ_j,  ξ_j ≥ 0
//!              max(s_min,i, sᵏ_i e^(−Δ)) ≤ s_i ≤ min(1, sᵏ_i e^Δ)     (multiplicative trust region)
//! ```
//!
//! with clarabel (Goulart & Chen, *Clarabel: an interior-point solver for conic programs with quadratic
//! objectives*, arXiv:2405.12762, 2024), in the variables `u = s/sᵏ` so every cone entry is `O(1)`.
//! The costs are exact: `v ≥ u^(−k)` as `(v, u, 1) ∈ K_pow(1/(1+k))` for `a + b t^(−k)` (and `a + b/t`),
//! `v ≥ e^(−β(u−1))` as `(−βu + β, 1, v) ∈ K_exp` for exponential costs, two exponential cones for
//! Michael–Siddall, one linear row per segment for tabulated curves (details in [`CostModel`]). `B` is a
//! damped-BFGS estimate of the bounds' curvature `Σ λ_j ∇²h_j` that the linearisation leaves out
//! (past 64 continuous half-widths a diagonal weak-secant estimate, so clarabel's `P` stays sparse;
//! see `curvature.rs`).
//! A bound with a kink (an arg-extreme switch: the gradient at a trial point jumps from the
//! iterate's by more than curvature over the step explains) is linearised by a bundle of its
//! branches' gradients, `h_j(sᵏ) + a_j·d ≤ ξ_j` and `c_p + a_j(p)·d ≤ ξ_j` for points `p` on the
//! other branch (see `bundle.rs`); such constraints are reported in
//! [`Allocation::nonsmooth_constraints`].
//!
//! The step is accepted when the ℓ₁ merit `φ = C + ρ Σ max(0, h_j)` (`ρ ≥ 2 max λ`; lowered at a
//! feasible iterate when over 10× what the current cost and multipliers call for) falls by at least
//! 10 % of the predicted reduction, with one second-order correction before a rejection; the trust
//! region doubles after a good step at its edge and shrinks after a poor or rejected one. When the
//! linearisation cannot be met inside the region, a feasibility phase (`min Σ ξ`) and a capped phase
//! (`min cost s.t. ξ ≤ ξ*`) replace a huge penalty (a trust-region Sℓ₁QP with exact convex objective:
//! Fletcher 1987, ch. 14; Nocedal & Wright 2006, §18.5; Byrd, Nocedal & Waltz 2008 for the penalty
//! steering). Convergence: the iterate is feasible, the trust region does not bind and the predicted
//! reduction (or the step) is below tolerance — the subproblem's solution is then the iterate itself and
//! its duals are the KKT multipliers. Clarabel statuses other than `Solved` are retried once at looser
//! tolerances, then in smaller trust regions, and otherwise reported as [`Status::NumericalFailure`],
//! never used as an answer.
//!
//! ## Units
//!
//! Half-widths, nominals and bound gradients use each parameter's own unit (a string carried for
//! reports); costs are in the user's cost unit; a shadow price is in cost per unit of the constraint's
//! metric. Internally constraints are normalised by `scale_j` (default `|L_j|`), and tolerances such as
//! [`AllocSettings::feasibility_tol`] are relative to it.
//!
//! ## Example
//!
//! ```
//! use geartol::allocate::*;
//! let spec: ProblemSpec = serde_json::from_str(r#"{
//!   "parameters": [
//!     {"name": "a", "unit": "mm", "nominal": 10.0, "t_min": 0.001, "t_max": 0.1,
//!      "cost": {"model": "reciprocal", "a": 1.0, "b": 0.02}},
//!     {"name": "b", "unit": "mm", "nominal": 5.0, "t_min": 0.001, "t_max": 0.1,
//!      "cost": {"model": "exponential", "a": 8.0, "b": 25.0}}
//!   ],
//!   "constraints": [{"name": "gap", "bound": "upper", "limit": 0.1}]
//! }"#).unwrap();
//! let problem = spec.validate().unwrap();
//! let stack = FnBounds::new(1, |_c: &[f64], t: &[f64], v: &mut [f64], g: &mut [Vec<f64>]| {
//!     v[0] = t[0] + t[1];
//!     g[0][0] = 1.0;
//!     g[0][1] = 1.0;
//!     Ok::<(), std::convert::Infallible>(())
//! });
//! let result = allocate(&problem, &stack, &AllocSettings::default()).unwrap();
//! assert_eq!(result.status, Status::Optimal);
//! assert!(result.constraints[0].active && result.constraints[0].shadow_price.unwrap() < 0.0);
//! let json = serde_json::to_string(&result).unwrap();
//! assert!(json.contains("\"status\":\"optimal\""));
//! ```

mod allocator;
mod bounds;
mod bundle;
mod catalogue;
mod choice;
mod compare;
mod conic;
mod cost;
mod curvature;
mod degeneracy;
mod error;
pub mod grade_tables;
pub mod gradient_check;
pub mod iso1328;
mod iterate;
mod kkt_pieces;
mod pareto;
mod polish;
mod problem;
mod process;
mod result;
mod scp;
mod scp_context;
mod settings;
mod subproblem;
mod verify;

pub use allocator::{allocate, allocate_from};
pub use bounds::{BoundModel, FnBounds};
pub use catalogue::{Catalogue, Grade};
pub use compare::{compare_methods, MethodComparison, MethodReport, NelderMeadSettings};
pub use cost::CostModel;
pub use error::{AllocError, BoxedError, SpecError};
pub use grade_tables::{iso5753_deep_groove, ISO5753_DEFAULT_PRICES, ISO5753_GROUPS};
pub use gradient_check::{gradient_check, GradientCheck, GradientEntry, GRADIENT_TOLERANCE};
pub use pareto::{pareto_front, pareto_front_moving, sweep_limits, MonotoneViolation, ParetoFront};
pub use problem::{
    BoundSide, Constraint, Parameter, ParameterKind, ParameterSpec, Problem, ProblemSpec,
};
pub use process::{validate_processes, Process};
pub use result::{
    Allocation, ConstraintResult, IterationRecord, OneSidedShadowPrice, ParetoPoint, Status,
    ToleranceResult,
};
pub use settings::{AllocSettings, Start};
pub use verify::{
    allocate_staged, allocate_verified, Depth, Probe, TrueWorst, Verification, VerificationRound,
    VerifiedAllocation, VerifiedConstraint, VerifySettings,
};
