//! Typed errors of the allocator.
//!
//! Two families: [`SpecError`] for a problem description that cannot be solved as written (it names the
//! offending field with a path such as `parameters[2].cost.b`), and [`AllocError`] for everything that stops
//! a solve (a bad spec, bad settings, a failing bound model or verifier). Solver outcomes such as
//! infeasibility or an iteration limit are *not* errors: they are [`crate::allocate::Status`] values.

use thiserror::Error;

/// Boxed error from a caller-supplied bound model or verifier.
pub type BoxedError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// A problem description (parameters, cost models, catalogues, constraints) that fails validation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SpecError {
    /// A number is outside its admissible range (negative coefficient, non-finite value, ...).
    #[error("{field}: {reason} (got {value})")]
    InvalidValue {
        /// Path of the field, e.g. `parameters[1].cost.b`.
        field: String,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// The half-width range is empty or reversed.
    #[error("{field}: t_min = {t_min} must be smaller than t_max = {t_max}")]
    BadRange {
        /// Path of the parameter.
        field: String,
        /// Lower end of the half-width range.
        t_min: f64,
        /// Upper end of the half-width range.
        t_max: f64,
    },
    /// Tabulated half-widths are not strictly increasing.
    #[error(
        "{field}: half-widths must increase strictly; point {index} has {t_after} after {t_before}"
    )]
    NotSorted {
        /// Path of the tabulated curve.
        field: String,
        /// Index of the second point of the offending pair.
        index: usize,
        /// Half-width of the earlier point.
        t_before: f64,
        /// Half-width of the later point.
        t_after: f64,
    },
    /// A tabulated cost rises with the half-width (a looser tolerance must never cost more).
    #[error("{field}: cost rises from {cost_before} to {cost_after} between points {} and {index}", index - 1)]
    NotDecreasing {
        /// Path of the tabulated curve.
        field: String,
        /// Index of the second point of the offending pair.
        index: usize,
        /// Cost at the earlier point.
        cost_before: f64,
        /// Cost at the later point.
        cost_after: f64,
    },
    /// A tabulated cost curve is not convex (its slopes must not decrease).
    #[error(
        "{field}: not convex at point {index}: slope {slope_before} is followed by {slope_after}; a continuous tolerance needs a convex cost curve — for prices of discrete process steps, give them as a catalogue of grades instead (catalogue = {{ grades = [{{ name, half_width, cost }}, …] }})"
    )]
    NotConvex {
        /// Path of the tabulated curve.
        field: String,
        /// Index of the knot where the slope drops.
        index: usize,
        /// Slope of the segment ending at the knot.
        slope_before: f64,
        /// Slope of the segment starting at the knot.
        slope_after: f64,
    },
    /// A list has fewer entries than required.
    #[error("{field}: needs at least {min} entries, got {got}")]
    TooFew {
        /// Path of the list.
        field: String,
        /// Minimum number of entries.
        min: usize,
        /// Number given.
        got: usize,
    },
    /// Two lists that must have equal length do not.
    #[error("{field}: length {got} differs from {expected}")]
    LengthMismatch {
        /// Path of the list.
        field: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A discrete catalogue has no grades.
    #[error("{field}: catalogue has no grades")]
    EmptyCatalogue {
        /// Path of the catalogue.
        field: String,
    },
    /// A tabulated curve does not cover the parameter's half-width range.
    #[error("{field}: table covers [{table_min}, {table_max}] but the half-width range is [{t_min}, {t_max}]")]
    TableRange {
        /// Path of the tabulated curve.
        field: String,
        /// First tabulated half-width.
        table_min: f64,
        /// Last tabulated half-width.
        table_max: f64,
        /// Parameter's t_min.
        t_min: f64,
        /// Parameter's t_max.
        t_max: f64,
    },
    /// Two entries share a name that must be unique.
    #[error("{field}: duplicate name '{name}'")]
    Duplicate {
        /// Path of the list.
        field: String,
        /// The repeated name.
        name: String,
    },
    /// A structural problem (missing or conflicting keys).
    #[error("{field}: {reason}")]
    Invalid {
        /// Path of the field.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A constraint name that the problem does not contain.
    #[error("no constraint named '{name}'")]
    UnknownConstraint {
        /// The name looked up.
        name: String,
    },
}

/// Everything that stops an allocation before it can report a [`crate::allocate::Status`].
#[derive(Debug, Error)]
pub enum AllocError {
    /// The problem description is invalid.
    #[error("invalid problem: {0}")]
    Spec(#[from] SpecError),
    /// A settings value is out of range.
    #[error("invalid settings: {field}: {reason} (got {value})")]
    Settings {
        /// Settings field name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// The bound model returned an error.
    #[error("bound model failed at evaluation {evaluation}: {source}")]
    Model {
        /// 1-based number of the failing evaluation.
        evaluation: usize,
        /// The model's error.
        #[source]
        source: BoxedError,
    },
    /// The bound model's constraint count differs from the problem's.
    #[error("bound model has {got} constraints but the problem lists {expected}")]
    ConstraintCount {
        /// Number of constraints in the problem.
        expected: usize,
        /// Number reported by the model.
        got: usize,
    },
    /// The bound model returned NaN or an infinite value.
    #[error(
        "bound model returned {value} for constraint '{constraint}' at evaluation {evaluation}"
    )]
    NonFiniteValue {
        /// Constraint name.
        constraint: String,
        /// The value returned.
        value: f64,
        /// 1-based evaluation number.
        evaluation: usize,
    },
    /// The bound model returned a NaN or infinite gradient entry.
    #[error(
        "bound model returned d({constraint})/d({parameter}) = {value} at evaluation {evaluation}"
    )]
    NonFiniteGradient {
        /// Constraint name.
        constraint: String,
        /// Parameter name.
        parameter: String,
        /// The value returned.
        value: f64,
        /// 1-based evaluation number.
        evaluation: usize,
    },
    /// The Cartesian product of catalogue grades is larger than the enumeration limit.
    #[error("{combinations} catalogue grade combinations exceed the enumeration limit {limit}")]
    TooManyCombinations {
        /// Size of the product.
        combinations: u128,
        /// `AllocSettings::max_combinations`.
        limit: usize,
    },
    /// The verifier returned an error.
    #[error("verifier failed in round {round}: {source}")]
    Verifier {
        /// 1-based verification round.
        round: usize,
        /// The verifier's error.
        #[source]
        source: BoxedError,
    },
    /// The verifier returned the wrong number of values.
    #[error("verifier returned {got} values, expected one per constraint ({expected})")]
    VerifierCount {
        /// Number of constraints.
        expected: usize,
        /// Number returned.
        got: usize,
    },
    /// The verifier returned NaN or an infinite value.
    #[error("verifier returned {value} for constraint '{constraint}' in round {round}")]
    VerifierNonFinite {
        /// Constraint name.
        constraint: String,
        /// The value returned.
        value: f64,
        /// 1-based round.
        round: usize,
    },
    /// A Pareto sweep was asked with too few or bad limits.
    #[error("Pareto sweep: {reason}")]
    Pareto {
        /// What is wrong.
        reason: String,
    },
    /// The argmin comparison run failed.
    #[error("Nelder–Mead comparison failed: {message}")]
    Argmin {
        /// argmin's error text.
        message: String,
    },
}
