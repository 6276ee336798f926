//! Typed errors of the report layer.
//!
//! Everything that can go wrong while drawing, encoding or writing a report is a
//! [`ReportError`]; nothing in `report` panics on bad data.

use std::path::PathBuf;

/// Errors raised by figure drawing, rendering, HTML/CSV building and the atomic writer.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A series holds NaN or ±∞ (checked before anything is drawn).
    #[error("series '{series}' has a non-finite value ({value}) at index {index}")]
    NonFinite {
        /// Name of the offending series (e.g. `upper`, or a band/reference label).
        series: String,
        /// Index of the first bad value.
        index: usize,
        /// The bad value itself.
        value: f64,
    },
    /// Two series that must be the same length are not.
    #[error("series '{series}' has {found} values, expected {expected} (to match '{reference}')")]
    LengthMismatch {
        /// The offending series.
        series: String,
        /// The series it has to match.
        reference: String,
        /// Required length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// Input that is structurally invalid for a figure (e.g. a size of zero).
    #[error("invalid figure data: {0}")]
    InvalidData(String),
    /// Fonts could not be registered with plotters.
    #[error("font registration failed: {0}")]
    Font(String),
    /// plotters failed while drawing.
    #[error("drawing failed: {0}")]
    Drawing(String),
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Png(String),
    /// A figure failed; wraps the cause with the figure's name.
    #[error("figure '{name}': {source}")]
    Figure {
        /// Figure file stem.
        name: String,
        /// What went wrong.
        #[source]
        source: Box<ReportError>,
    },
    /// A file name given for an output file is not a plain, safe name.
    #[error(
        "invalid output file name '{0}' (use letters, digits, '_', '-', '.'; no path separators)"
    )]
    InvalidName(String),
    /// Two output files would have the same name.
    #[error("duplicate output file name '{0}'")]
    DuplicateName(String),
    /// A file-system operation failed.
    #[error("{action} '{}': {source}", path.display())]
    Io {
        /// What was being done (e.g. "writing", "renaming").
        action: &'static str,
        /// The path concerned.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The report would replace something geartol did not write (or that was changed since):
    /// a folder with foreign or edited files, an empty or unmarked folder, a file, a symbolic
    /// link. Nothing was touched. `reason` follows the path, e.g. "holds files geartol did not
    /// write (notes.txt)".
    #[error(
        "refusing to write the report to '{}': it {reason}; geartol replaces only a report \
         folder it wrote and nobody has changed since: move it away or choose another output_dir",
        path.display()
    )]
    ForeignFolder {
        /// The target folder.
        path: PathBuf,
        /// Why it is not a replaceable geartol report.
        reason: String,
    },
    /// results.json could not be serialised.
    #[error("serialising results.json: {0}")]
    Json(#[from] serde_json::Error),
}

impl ReportError {
    /// Wrap an error with the name of the figure it happened in.
    pub fn in_figure(self, name: &str) -> Self {
        ReportError::Figure {
            name: name.to_string(),
            source: Box::new(self),
        }
    }

    pub(crate) fn io(
        action: &'static str,
        path: impl Into<PathBuf>,
        source: std::io::Error,
    ) -> Self {
        ReportError::Io {
            action,
            path: path.into(),
            source,
        }
    }
}

/// Convert any plotters drawing error into [`ReportError::Drawing`].
pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> ReportError {
    ReportError::Drawing(e.to_string())
}
