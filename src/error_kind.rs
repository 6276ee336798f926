//! How a failure is classed for whoever runs geartol: the input is wrong, no design meets the
//! limits, or the numerics failed. The command line turns the class into its exit code.

/// The class of a failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// A file, key, value, unit or geometry is wrong (or an output path cannot be written).
    BadInput,
    /// No tolerance design meets the limits.
    Infeasible,
    /// A simulation diverged, a solver or fit failed.
    Numerical,
}

impl ErrorKind {
    /// The process exit code: 2 bad input, 3 infeasible, 4 numerical (0 is success).
    pub fn exit_code(self) -> i32 {
        match self {
            ErrorKind::BadInput => 2,
            ErrorKind::Infeasible => 3,
            ErrorKind::Numerical => 4,
        }
    }
}
