//! The allocation stage's tunables in one place, each with its default and why: the fallback of an
//! output a surrogate cannot fit, the local refit's trust region, the automatic Pareto fronts, the
//! gradient checks, the second-opinion refit and the yield samples, the search's step budget. The run reads [`SETTINGS`];
//! the report's Method text and notes read the same values, so that no number is written twice.
//!
//! The allocator's own settings (SCP, clarabel, verification rounds) are
//! [`crate::allocate::AllocSettings`] and [`crate::allocate::VerifySettings`].

/// The allocation stage's tunables ([`SETTINGS`]: the values every run uses).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllocationSettings {
    /// An output's estimated surrogate error, as a share of its range over a grade cell, above which
    /// the allocation treats it as unfittable there and falls back to a conservative bound
    /// (default 0.2).
    pub unfittable_relative_error: f64,
    /// How many estimated errors a conservative bound adds to the scan bound, towards the unsafe
    /// side (default 2, as the analyses' outer bounds do: docs/interval-method.md §10).
    pub fallback_factor: f64,
    /// The local refit's trust-box ratio `ρ`: half-widths from `t*/ρ` to `ρ t*` about the last
    /// design (default 1.5; docs/allocation-method.md §8).
    pub trust_factor: f64,
    /// Most local refit steps, each one surrogate design and its verification rounds per speed
    /// (default 3).
    pub max_local_steps: usize,
    /// Most trust-region steps of the search from true-feasible designs over all grade cells, each
    /// one surrogate design per speed and its verification rounds (default 8;
    /// [`crate::study::allocation::search`]).
    pub max_search_steps: usize,
    /// A half-width within this relative distance of a trust bound is on it (default 1e-6).
    pub on_trust_bound: f64,
    /// Points of each automatic Pareto front of an active limit (default 7).
    pub front_points: usize,
    /// Half-span of the automatic fronts, as a fraction of the limit's magnitude (default 0.05:
    /// the limit ± 5 %).
    pub front_span: f64,
    /// Step of the central differences that check the surrogate bounds' gradients (default 1e-4,
    /// in the half-widths' unit); the start point sits two steps inside `t_max` so that the
    /// differences stay in the surrogate's box.
    pub gradient_step: f64,
    /// Highest total degree of the surrogate refitted on the final verification samples (default 4;
    /// the study's own order when that is lower).
    pub refit_max_order: u32,
    /// The refit's warning threshold of its relative error (default 0.01).
    pub refit_warn_relative_error: f64,
    /// How much stricter a binding limit is made to price it, as a share of its magnitude (default
    /// 0.01: 1 %; [`crate::study::allocation::prices`]).
    pub stricter_share: f64,
    /// Batches of a full verification set's Sobol points: a batch that shows a violation ends the
    /// round, so a failing design costs a fraction of its set (default 4: on two cores a batch of
    /// 50 points per speed keeps both busy).
    pub verification_batches: usize,
    /// The verification's screening includes the box's 2^m vertices when they number at most this
    /// share of `verification_points` (default 0.25); otherwise (many tolerances: 1024 vertices for
    /// ten) it is the surrogate's extremes only, and the vertices join the full set.
    pub screening_vertices_share: f64,
    /// Points per batch of a check that stops at its first violating point (the easiest design's
    /// "unreachable" check of a stricter limit, [`crate::study::allocation::prices`]): default 2,
    /// one point per core on two cores. A fixed number, not the thread count, so that the points
    /// evaluated (and the results) do not depend on the machine.
    pub first_violation_batch: usize,
    /// Surrogate samples per design of the yields and of the worst-case constraints' output
    /// histograms (default 4096).
    pub yield_samples: usize,
    /// Whether a study with a probability limit solves and verifies its worst-case design beside
    /// the statistical one when its `allocation.worst_case_companion` key is absent (default true:
    /// the comparison is what the statistics buy; [`crate::study::allocation::worst_case_companion`]).
    pub worst_case_companion: bool,
}

/// The values every allocation run uses.
pub const SETTINGS: AllocationSettings = AllocationSettings {
    unfittable_relative_error: 0.2,
    fallback_factor: 2.0,
    trust_factor: 1.5,
    max_local_steps: 3,
    max_search_steps: 8,
    on_trust_bound: 1e-6,
    front_points: 7,
    front_span: 0.05,
    gradient_step: 1e-4,
    refit_max_order: 4,
    refit_warn_relative_error: 0.01,
    stricter_share: 0.01,
    verification_batches: 4,
    screening_vertices_share: 0.25,
    first_violation_batch: 2,
    yield_samples: 4096,
    worst_case_companion: true,
};

impl Default for AllocationSettings {
    fn default() -> Self {
        SETTINGS
    }
}
