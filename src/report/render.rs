//! Rendering a [`Figure`] to an SVG string and PNG bytes.

use std::io::Cursor;

use plotters::prelude::*;

use super::error::{draw_err, ReportError};
use super::figures::{draw_figure, Figure, FigureKind};

/// A figure rendered both ways.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedFigure {
    /// File stem.
    pub name: String,
    /// Caption for the report.
    pub caption: String,
    /// SVG document.
    pub svg: String,
    /// PNG-encoded image.
    pub png: Vec<u8>,
    /// Pixel size.
    pub size: (u32, u32),
}

fn check_size((w, h): (u32, u32)) -> Result<(), ReportError> {
    if w < 100 || h < 100 || w > 10_000 || h > 10_000 {
        return Err(ReportError::InvalidData(format!(
            "figure size {w}×{h} px is outside 100–10000 px"
        )));
    }
    Ok(())
}

/// Render figure data to an SVG document of `size` pixels.
pub fn render_svg(kind: &FigureKind, size: (u32, u32)) -> Result<String, ReportError> {
    check_size(size)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw_figure(&root, kind)?;
        root.present().map_err(draw_err)?;
    }
    Ok(svg)
}

/// Render figure data to PNG bytes of `size` pixels (RGB, 8 bit).
pub fn render_png(kind: &FigureKind, size: (u32, u32)) -> Result<Vec<u8>, ReportError> {
    check_size(size)?;
    let (w, h) = size;
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        draw_figure(&root, kind)?;
        root.present().map_err(draw_err)?;
    }
    let img = image::RgbImage::from_raw(w, h, buf)
        .ok_or_else(|| ReportError::Png("pixel buffer has the wrong size".into()))?;
    let mut out = Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageOutputFormat::Png)
        .map_err(|e| ReportError::Png(e.to_string()))?;
    Ok(out.into_inner())
}

/// Render a figure to SVG and PNG; errors are wrapped with the figure's name.
pub fn render(figure: &Figure) -> Result<RenderedFigure, ReportError> {
    let wrap = |e: ReportError| e.in_figure(&figure.name);
    figure.kind.validate().map_err(wrap)?;
    let svg = render_svg(&figure.kind, figure.size).map_err(wrap)?;
    let png = render_png(&figure.kind, figure.size).map_err(wrap)?;
    Ok(RenderedFigure {
        name: figure.name.clone(),
        caption: figure.caption.clone(),
        svg,
        png,
        size: figure.size,
    })
}

impl From<&RenderedFigure> for super::html::FigureEmbed {
    fn from(r: &RenderedFigure) -> Self {
        super::html::FigureEmbed {
            name: r.name.clone(),
            caption: r.caption.clone(),
            svg: r.svg.clone(),
        }
    }
}
