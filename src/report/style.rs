//! Visual style shared by all figures: palette, font sizes scaled to the canvas, legend placement.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::fonts::FAMILY;

/// Okabe–Ito colour-blind-safe palette (blue, vermillion, green, orange, purple, sky, black).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(230, 159, 0),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// Colour `i` of the palette (cycles).
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Dark grey used for text and axes.
pub const INK: RGBColor = RGBColor(34, 34, 34);
/// Light grey for grid lines.
pub const GRID: RGBColor = RGBColor(225, 225, 225);
/// Emphasis colour for a chosen design / violations.
pub const ACCENT: RGBColor = RGBColor(200, 30, 45);

/// Sizes in pixels, scaled from a 1200×800 reference canvas.
#[derive(Debug, Clone, Copy)]
pub struct Theme {
    /// Scale factor relative to 1200×800.
    pub scale: f64,
    /// Title font size.
    pub title: f64,
    /// Axis description font size.
    pub axis_desc: f64,
    /// Tick label font size.
    pub tick: f64,
    /// Legend font size.
    pub legend: f64,
    /// Line width of data series.
    pub line: u32,
    /// Marker radius.
    pub marker: u32,
    /// Outer margin.
    pub margin: u32,
}

impl Theme {
    /// Theme for a drawing area of `w`×`h` pixels.
    pub fn for_size(w: u32, h: u32) -> Self {
        let scale = (w as f64 / 1200.0).min(h as f64 / 800.0).clamp(0.35, 4.0);
        // Text shrinks less than the canvas so small figures stay readable.
        let text = if scale < 1.0 { scale.sqrt() } else { scale };
        Theme {
            scale,
            title: 34.0 * text,
            axis_desc: 25.0 * text,
            tick: 20.0 * text,
            legend: 20.0 * text,
            line: ((2.5 * scale).round() as u32).max(1),
            marker: ((4.5 * scale).round() as u32).max(2),
            margin: ((18.0 * scale).round() as u32).max(4),
        }
    }

    /// Scaled pixel length.
    pub fn px(&self, v: f64) -> u32 {
        ((v * self.scale).round() as u32).max(1)
    }

    /// Text style of the given size in the registered family.
    pub fn font(&self, size: f64) -> TextStyle<'static> {
        TextStyle::from((FAMILY, size).into_font()).color(&INK)
    }

    /// Bold text style.
    pub fn bold(&self, size: f64) -> TextStyle<'static> {
        TextStyle::from((FAMILY, size, FontStyle::Bold).into_font()).color(&INK)
    }

    /// Title style.
    pub fn title_style(&self) -> TextStyle<'static> {
        self.bold(self.title)
    }

    /// Centred-in-both-directions text style.
    pub fn centered(&self, size: f64) -> TextStyle<'static> {
        self.font(size).pos(Pos::new(HPos::Center, VPos::Center))
    }
}

/// Pick the corner of the plotting area least covered by data, for the legend.
///
/// `points` are data points already normalised to `[0,1]²` (x right, y up). Each corner
/// box covers 40 % × 35 % of the plot; ties go to upper-right, upper-left, lower-right,
/// lower-left in that order.
pub fn legend_corner(points: impl IntoIterator<Item = (f64, f64)>) -> SeriesLabelPosition {
    legend_corner_count(points).0
}

/// [`legend_corner`] and the number of data points in the chosen corner box.
pub fn legend_corner_count(
    points: impl IntoIterator<Item = (f64, f64)>,
) -> (SeriesLabelPosition, usize) {
    let mut counts = [0usize; 4]; // UR, UL, LR, LL
    for (x, y) in points {
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        let right = x >= 0.6;
        let left = x <= 0.4;
        let top = y >= 0.65;
        let bottom = y <= 0.35;
        if top && right {
            counts[0] += 1;
        }
        if top && left {
            counts[1] += 1;
        }
        if bottom && right {
            counts[2] += 1;
        }
        if bottom && left {
            counts[3] += 1;
        }
    }
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    let pos = match best {
        0 => SeriesLabelPosition::UpperRight,
        1 => SeriesLabelPosition::UpperLeft,
        2 => SeriesLabelPosition::LowerRight,
        _ => SeriesLabelPosition::LowerLeft,
    };
    (pos, counts[best])
}
