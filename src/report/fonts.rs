//! Font registration for plotters' `ab_glyph` text renderer.
//!
//! geartol builds plotters without its `ttf` feature, so there is no system font lookup
//! (no `font-kit`, no fontconfig): every family a chart asks for must be registered from
//! embedded bytes first. We register DejaVu Sans (regular, bold, oblique) under the single
//! family name [`FAMILY`] and every chart uses only that name. Without this even the SVG
//! backend fails, because plotters lays out text (anchoring, label areas) with the font.
//!
//! Verify the absence of system fonts with `cargo tree -i font-kit` (it must find nothing).

use std::sync::OnceLock;

use plotters::style::FontStyle;

use super::error::ReportError;

/// The one font family name used by every figure.
pub const FAMILY: &str = "sans-serif";

static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();

/// Register the embedded DejaVu fonts once per process (thread-safe, idempotent).
///
/// Called by every drawing function, so callers never need to; it is public for callers that
/// draw their own plotters charts with [`FAMILY`].
pub fn ensure_fonts() -> Result<(), ReportError> {
    REGISTERED
        .get_or_init(|| {
            let faces: [(FontStyle, &str, &'static [u8]); 3] = [
                (FontStyle::Normal, "regular", dejavu::sans::regular()),
                (FontStyle::Bold, "bold", dejavu::sans::bold()),
                (FontStyle::Oblique, "oblique", dejavu::sans::oblique()),
            ];
            for (style, what, bytes) in faces {
                plotters::style::register_font(FAMILY, style, bytes)
                    .map_err(|_| format!("DejaVu Sans {what} is not a valid font"))?;
            }
            Ok(())
        })
        .clone()
        .map_err(ReportError::Font)
}
