//! Typed errors of the interval engine.
//!
//! Every variant carries the numbers that caused it and names the parameter (by name and index) or the
//! design point (by index and physical coordinates) involved, so that a caller can report the problem
//! without re-deriving it.

use thiserror::Error;

/// Boxed source error of a failing model evaluation.
pub type ModelError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Everything that can go wrong in `geartol::interval`.
#[derive(Debug, Error)]
pub enum IntervalError {
    /// A box was built with no parameters.
    #[error("the parameter box is empty: at least one parameter is needed")]
    EmptyBox,

    /// A parameter has an empty name.
    #[error("parameter #{index} has an empty name")]
    EmptyName {
        /// Zero-based index of the parameter in the box.
        index: usize,
    },

    /// Two parameters share a name.
    #[error("parameter name `{name}` is used twice (#{first} and #{second})")]
    DuplicateName {
        /// Name of the offending parameter.
        name: String,
        /// Index of the first parameter with this name.
        first: usize,
        /// Index of the second parameter with this name.
        second: usize,
    },

    /// A bound, nominal value, rate or half-width is NaN or infinite.
    #[error("parameter `{param}` (#{index}): {what} is not finite ({value})")]
    NonFiniteParameter {
        /// Name of the parameter.
        param: String,
        /// Zero-based index of the parameter in the box.
        index: usize,
        /// Which quantity is not finite (bound, nominal, rate or half-width).
        what: &'static str,
        /// The non-finite value.
        value: f64,
    },

    /// Lower bound above upper bound.
    #[error("parameter `{param}` (#{index}): interval is inverted, lower {lo} > upper {hi}")]
    InvertedInterval {
        /// Name of the parameter.
        param: String,
        /// Zero-based index of the parameter in the box.
        index: usize,
        /// Lower bound of the interval, in the parameter's unit.
        lo: f64,
        /// Upper bound of the interval, in the parameter's unit.
        hi: f64,
    },

    /// Lower bound equal to upper bound: the affine map to [-1, 1] (eq. 19) is singular.
    #[error(
        "parameter `{param}` (#{index}): zero-width interval [{lo}, {hi}]; a fit box needs a \
         positive radius (leave a fixed parameter out of the box instead)"
    )]
    ZeroWidth {
        /// Name of the parameter.
        param: String,
        /// Zero-based index of the parameter in the box.
        index: usize,
        /// Lower bound of the interval, in the parameter's unit.
        lo: f64,
        /// Upper bound of the interval, in the parameter's unit.
        hi: f64,
    },

    /// A negative deviation rate or half-width.
    #[error("parameter `{param}` (#{index}): {what} must be >= 0, got {value}")]
    NegativeDeviation {
        /// Name of the parameter.
        param: String,
        /// Zero-based index of the parameter in the box.
        index: usize,
        /// Which quantity is negative (rate or half-width).
        what: &'static str,
        /// The offending value.
        value: f64,
    },

    /// Two slices that must have the same length do not.
    #[error("{what}: expected length {expected}, got {got}")]
    LengthMismatch {
        /// What the lengths or dimensions belong to.
        what: &'static str,
        /// Expected length or count.
        expected: usize,
        /// Length or count actually given.
        got: usize,
    },

    /// Polynomial order 0 (a constant cannot bound anything) or above the supported maximum.
    #[error("order {order} is not supported: it must be between 1 and {max}")]
    InvalidOrder {
        /// Polynomial order asked for.
        order: usize,
        /// Largest supported polynomial order.
        max: usize,
    },

    /// The basis would have too many terms.
    #[error(
        "the {kind} basis with {dim} parameters and order {order} has {terms} terms, above the \
         limit of {limit}; use the total-degree basis or a lower order"
    )]
    TooManyTerms {
        /// Basis kind (`"tensor"` or `"total-degree"`).
        kind: &'static str,
        /// Number of parameters in the box.
        dim: usize,
        /// Polynomial order asked for.
        order: usize,
        /// Number of basis terms.
        terms: u128,
        /// Largest count allowed.
        limit: usize,
    },

    /// A design with no points.
    #[error("a design needs at least one point")]
    EmptyDesign,

    /// A design with too many points.
    #[error("the design would have {points} points, above the limit of {limit}")]
    TooManyPoints {
        /// Number of points the design would have.
        points: u128,
        /// Largest count allowed.
        limit: usize,
    },

    /// Fewer Gauss–Chebyshev nodes per dimension than order + 1 (quadrature is then not exact).
    #[error(
        "quadrature fit of order {order} needs at least {} nodes per dimension, the design has {nodes}",
        order + 1
    )]
    TooFewNodes {
        /// Gauss–Chebyshev nodes per dimension in the design.
        nodes: usize,
        /// Polynomial order asked for.
        order: usize,
    },

    /// Fewer design points than basis terms (least squares is under-determined).
    #[error(
        "least squares with {terms} basis terms needs at least {terms} points (1.5x oversampling \
         recommended: {recommended}), the design has {points}"
    )]
    TooFewPoints {
        /// Number of points in the design.
        points: usize,
        /// Number of basis terms.
        terms: usize,
        /// Point count for the recommended 1.5x oversampling.
        recommended: usize,
    },

    /// A quadrature fit was asked for on a design that is not a Gauss–Chebyshev tensor grid.
    #[error(
        "the quadrature fit (eq. 18) needs a Gauss–Chebyshev tensor design, this one is `{design}`"
    )]
    QuadratureNeedsGaussChebyshev {
        /// Name of the design kind that was given.
        design: &'static str,
    },

    /// Dimension of two objects disagree.
    #[error("dimension mismatch: {what} has {got} parameters, expected {expected}")]
    DimensionMismatch {
        /// What the lengths or dimensions belong to.
        what: &'static str,
        /// Expected length or count.
        expected: usize,
        /// Length or count actually given.
        got: usize,
    },

    /// A design point lies outside the box.
    #[error(
        "point #{index} is outside the box: parameter `{param}` = {value} not in [{lo}, {hi}] \
         (point {point:?})"
    )]
    PointOutsideBox {
        /// Zero-based index of the design point.
        index: usize,
        /// Name of the parameter.
        param: String,
        /// The parameter's value at that point, in the parameter's unit.
        value: f64,
        /// Lower bound of the interval, in the parameter's unit.
        lo: f64,
        /// Upper bound of the interval, in the parameter's unit.
        hi: f64,
        /// Physical coordinates of the design point, one per parameter, in the parameters' units.
        point: Vec<f64>,
    },

    /// A point given to the surrogate lies outside its box (no extrapolation).
    #[error(
        "parameter `{param}` (#{index}) = {value} is outside the surrogate's box [{lo}, {hi}]"
    )]
    OutsideBox {
        /// Name of the parameter.
        param: String,
        /// Zero-based index of the parameter in the box.
        index: usize,
        /// The value given, in the parameter's unit.
        value: f64,
        /// Lower bound of the interval, in the parameter's unit.
        lo: f64,
        /// Upper bound of the interval, in the parameter's unit.
        hi: f64,
    },

    /// The number of value vectors differs from the number of design points.
    #[error("got {got} value vectors for a design of {expected} points")]
    ValueCountMismatch {
        /// Expected length or count.
        expected: usize,
        /// Length or count actually given.
        got: usize,
    },

    /// Zero outputs.
    #[error("the model returned no outputs at point #{index} ({point:?})")]
    NoOutputs {
        /// Zero-based index of the design point.
        index: usize,
        /// Physical coordinates of the design point, one per parameter, in the parameters' units.
        point: Vec<f64>,
    },

    /// The output vectors do not all have the same length.
    #[error("point #{index} ({point:?}) has {got} outputs, point #0 has {expected}")]
    OutputLengthMismatch {
        /// Zero-based index of the design point.
        index: usize,
        /// Physical coordinates of the design point, one per parameter, in the parameters' units.
        point: Vec<f64>,
        /// Number of outputs at point #0.
        expected: usize,
        /// Number of outputs at this point.
        got: usize,
    },

    /// A model value (or a supplied value) is NaN or infinite.
    #[error("non-finite value {value} of output {output} at point #{index} ({point:?})")]
    NonFiniteValue {
        /// Zero-based index of the design point.
        index: usize,
        /// Physical coordinates of the design point, one per parameter, in the parameters' units.
        point: Vec<f64>,
        /// Zero-based index of the output.
        output: usize,
        /// The non-finite value.
        value: f64,
    },

    /// The model returned an error at a design point.
    #[error("the model failed at point #{index} ({point:?}); {failures} point(s) failed in total: {source}")]
    ModelFailed {
        /// Zero-based index of the first design point at which the model failed.
        index: usize,
        /// Physical coordinates of the design point, one per parameter, in the parameters' units.
        point: Vec<f64>,
        /// Number of design points at which the model failed.
        failures: usize,
        /// The model's own error at the first failing point.
        #[source]
        source: ModelError,
    },

    /// The least-squares matrix is (numerically) rank deficient: the points do not determine the basis.
    #[error(
        "least-squares matrix is rank deficient: |R_jj| = {r_min:e} at column {column} vs max \
         {r_max:e}; the design points do not determine the basis (use more or better spread points)"
    )]
    RankDeficient {
        /// Column of R (basis term) with the smallest pivot.
        column: usize,
        /// Smallest diagonal magnitude of the QR factor R.
        r_min: f64,
        /// Largest diagonal magnitude of the QR factor R.
        r_max: f64,
    },

    /// An output index past the end.
    #[error("output {output} does not exist: the surrogate has {outputs} outputs")]
    NoSuchOutput {
        /// Zero-based index of the output.
        output: usize,
        /// Number of outputs the surrogate has.
        outputs: usize,
    },

    /// A sub-box leaves the fit box (the surrogate must not be extrapolated).
    #[error(
        "sub-box parameter `{param}` (#{index}): [{lo}, {hi}] is not inside the fit interval \
         [{fit_lo}, {fit_hi}]"
    )]
    SubBoxOutside {
        /// Name of the parameter.
        param: String,
        /// Zero-based index of the parameter in the box.
        index: usize,
        /// Lower bound of the interval, in the parameter's unit.
        lo: f64,
        /// Upper bound of the interval, in the parameter's unit.
        hi: f64,
        /// Lower bound of the surrogate's fit interval for this parameter.
        fit_lo: f64,
        /// Upper bound of the surrogate's fit interval for this parameter.
        fit_hi: f64,
    },

    /// A coefficient vector with a NaN or infinite entry.
    #[error("coefficient {term} of output {output} is not finite ({value})")]
    NonFiniteCoefficient {
        /// Zero-based index of the output.
        output: usize,
        /// Zero-based index of the basis term.
        term: usize,
        /// The offending value.
        value: f64,
    },

    /// A setting out of its range.
    #[error("setting `{name}` = {value} is invalid: {reason}")]
    InvalidSetting {
        /// Name of the offending parameter.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// Why the value is rejected.
        reason: &'static str,
    },
}

/// Result alias of the interval engine.
pub type Result<T, E = IntervalError> = std::result::Result<T, E>;
