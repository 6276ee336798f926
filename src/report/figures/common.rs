//! Chart scaffolding shared by the figure functions: a titled Cartesian chart with unit-
//! carrying axis descriptions and clean tick labels, legends, category labels, "no data".

use std::ops::Range;

use plotters::chart::SeriesAnno;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::ComposedElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::report::error::{draw_err, ReportError};
use crate::report::numfmt::format_tick;
use crate::report::style::{Theme, GRID, INK};

/// The coordinate system of every figure: f64 × f64.
pub type Xy = Cartesian2d<RangedCoordf64, RangedCoordf64>;

/// Description of one Cartesian chart.
pub struct Axes<'s> {
    /// Title above the chart.
    pub title: &'s str,
    /// x-axis description (with unit).
    pub x_desc: &'s str,
    /// y-axis description (with unit).
    pub y_desc: &'s str,
    /// x range.
    pub x: Range<f64>,
    /// y range.
    pub y: Range<f64>,
    /// Extra left space for category names (horizontal bar charts); `None` for numeric y.
    pub category_width: Option<u32>,
}

/// Fill `area` white, draw the title, axes, grid and tick labels, and return the chart.
pub fn xy_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    theme: &Theme,
    axes: &Axes<'_>,
) -> Result<ChartContext<'a, DB, Xy>, ReportError> {
    check_range("x", &axes.x)?;
    let y_area = y_label_area(area, theme, axes)?;
    xy_chart_with_y_area(area, theme, axes, y_area)
}

/// Width of the y label area [`xy_chart`] gives `axes`: the widest tick label, a gap and the
/// rotated axis description (or the category names).
pub fn y_label_area<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    theme: &Theme,
    axes: &Axes<'_>,
) -> Result<u32, ReportError> {
    check_range("y", &axes.y)?;
    let y_span = axes.y.end - axes.y.start;
    let tick_style = theme.font(theme.tick);
    let desc_h = text_size(area, "Ag", &theme.font(theme.axis_desc))?.1;
    Ok(match axes.category_width {
        Some(w) => w + theme.px(16.0),
        None => {
            let mut widest = 0;
            for i in 0..=10 {
                let v = axes.y.start + y_span * i as f64 / 10.0;
                widest = widest.max(text_size(area, &format_tick(v, y_span), &tick_style)?.0);
            }
            widest + desc_h + theme.px(30.0)
        }
    })
}

/// [`xy_chart`] with a given y label area width (stacked panels that share the x axis give each
/// the widest, so their plots line up).
pub fn xy_chart_with_y_area<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    theme: &Theme,
    axes: &Axes<'_>,
    y_area: u32,
) -> Result<ChartContext<'a, DB, Xy>, ReportError> {
    check_range("x", &axes.x)?;
    check_range("y", &axes.y)?;
    area.fill(&WHITE).map_err(draw_err)?;
    let x_span = axes.x.end - axes.x.start;
    let y_span = axes.y.end - axes.y.start;
    let tick_style = theme.font(theme.tick);
    let desc_style = theme.font(theme.axis_desc);
    let desc_h = text_size(area, "Ag", &desc_style)?.1;
    let tick_h = text_size(area, "0", &tick_style)?.1;
    let x_area = tick_h + desc_h + theme.px(30.0);

    let x_labels = x_label_count(area, theme, axes, y_area)?;

    let mut builder = ChartBuilder::on(area);
    builder
        .margin(theme.margin)
        .margin_right(theme.px(36.0))
        .x_label_area_size(x_area)
        .y_label_area_size(y_area);
    if !axes.title.is_empty() {
        builder.caption(axes.title, theme.title_style());
    }
    let mut chart = builder
        .build_cartesian_2d(axes.x.clone(), axes.y.clone())
        .map_err(draw_err)?;

    let xf = move |v: &f64| format_tick(*v, x_span);
    let yf = move |v: &f64| format_tick(*v, y_span);
    let blank = |_: &f64| String::new();
    let mut mesh = chart.configure_mesh();
    mesh.bold_line_style(GRID)
        .light_line_style(GRID.mix(0.35))
        .max_light_lines(1)
        .axis_style(INK.stroke_width(theme.px(1.5)))
        .label_style(tick_style.clone())
        .axis_desc_style(desc_style.clone())
        .x_labels(x_labels)
        .x_label_formatter(&xf)
        .x_desc(axes.x_desc);
    if axes.category_width.is_some() {
        mesh.y_labels(0).y_label_formatter(&blank).disable_y_mesh();
    } else {
        mesh.y_labels(8).y_label_formatter(&yf).y_desc(axes.y_desc);
    }
    mesh.draw().map_err(draw_err)?;
    Ok(chart)
}

/// As many x labels as fit side by side in the plot (9 at most, 2 at least; plotters picks "nice"
/// values up to this count), with a y label area `y_area` pixels wide.
fn x_label_count<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    theme: &Theme,
    axes: &Axes<'_>,
    y_area: u32,
) -> Result<usize, ReportError> {
    let tick_style = theme.font(theme.tick);
    let x_span = axes.x.end - axes.x.start;
    let plot_w = area
        .dim_in_pixel()
        .0
        .saturating_sub(y_area + theme.margin + theme.px(36.0));
    let mut x_labels = 9;
    while x_labels > 2 {
        let step = x_span / x_labels as f64;
        let mut widest = 0;
        for i in 0..=x_labels {
            let v = axes.x.start + step * i as f64;
            widest = widest.max(text_size(area, &format_tick(v, x_span), &tick_style)?.0);
        }
        if (widest + theme.px(24.0)) * x_labels as u32 <= plot_w {
            break;
        }
        x_labels -= 1;
    }
    Ok(x_labels)
}

/// Largest magnitude an axis may reach; beyond it plotters' tick search does not terminate
/// (spans overflow to infinity). Far outside any engineering quantity in SI units.
pub const MAX_AXIS_MAGNITUDE: f64 = 1e200;

/// Reject axis ranges plotters cannot draw: non-finite, empty, or beyond
/// [`MAX_AXIS_MAGNITUDE`].
pub fn check_range(axis: &str, r: &Range<f64>) -> Result<(), ReportError> {
    let ok = r.start.is_finite()
        && r.end.is_finite()
        && r.end > r.start
        && (r.end - r.start).is_finite()
        && r.start.abs().max(r.end.abs()) <= MAX_AXIS_MAGNITUDE;
    if ok {
        Ok(())
    } else {
        Err(ReportError::InvalidData(format!(
            "{axis} axis range {}..{} cannot be drawn (values beyond ±{MAX_AXIS_MAGNITUDE:e}?)",
            r.start, r.end
        )))
    }
}

/// Size of `text` in `style` on `area`.
pub fn text_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle<'_>,
) -> Result<(u32, u32), ReportError> {
    area.estimate_text_size(text, style).map_err(draw_err)
}

/// Shorten `text` with an ellipsis until it fits in `max_w` pixels.
pub fn fit_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle<'_>,
    max_w: u32,
) -> Result<String, ReportError> {
    if text_size(area, text, style)?.0 <= max_w {
        return Ok(text.to_string());
    }
    let chars: Vec<char> = text.chars().collect();
    let mut n = chars.len();
    while n > 1 {
        n -= 1;
        let s: String = chars[..n].iter().collect::<String>() + "…";
        if text_size(area, &s, style)?.0 <= max_w {
            return Ok(s);
        }
    }
    Ok("…".into())
}

/// Rows × columns of the panel grid of a multi-panel figure with `k` panels.
pub fn panel_grid(k: usize) -> (usize, usize) {
    match k {
        0 | 1 => (1, 1),
        2 => (1, 2),
        3 | 4 => (2, 2),
        5 | 6 => (2, 3),
        _ => {
            let cols = (k as f64).sqrt().ceil() as usize;
            (k.div_ceil(cols), cols)
        }
    }
}

/// A figure without panels: one empty chart with the given axis descriptions and "No data".
pub fn draw_empty_panels<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    theme: &Theme,
    x_desc: &str,
    y_desc: &str,
) -> Result<(), ReportError> {
    let chart = xy_chart(
        cell,
        theme,
        &Axes {
            title: "",
            x_desc,
            y_desc,
            x: 0.0..1.0,
            y: 0.0..1.0,
            category_width: None,
        },
    )?;
    draw_no_data(&chart, theme)
}

/// Fill `area` white, draw the figure `title` (if any) and split the rest into the cells of
/// [`panel_grid`] for `k` panels. Returns the cells (at least one) and the panel theme: scaled
/// to a cell, never larger than the figure's, with panel titles at axis-description size.
pub fn panel_cells<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    k: usize,
) -> Result<(Vec<DrawingArea<DB, Shift>>, Theme), ReportError> {
    let (w, h) = area.dim_in_pixel();
    let theme = Theme::for_size(w, h);
    area.fill(&WHITE).map_err(draw_err)?;
    let top = area.margin(theme.margin, 0, 0, 0);
    let body = if title.is_empty() {
        top
    } else {
        top.titled(title, theme.title_style()).map_err(draw_err)?
    };
    let cells = body.split_evenly(panel_grid(k));
    let (pw, ph) = cells[0].dim_in_pixel();
    let mut pt = Theme::for_size((pw as f64 * 1.5) as u32, (ph as f64 * 1.5) as u32);
    if pt.scale > theme.scale {
        pt = theme;
    }
    pt.title = pt.axis_desc;
    Ok((cells, pt))
}

/// Two title lines over a panel: the bold `name`, then `detail` in tick size (left out when
/// empty), each shortened to the panel width. Returns the area under the titles.
pub fn titled_panel<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    theme: &Theme,
    name: &str,
    detail: &str,
) -> Result<DrawingArea<DB, Shift>, ReportError> {
    let (cw, _) = cell.dim_in_pixel();
    let max_w = cw.saturating_sub(theme.px(20.0));
    let name_style = theme.bold(theme.axis_desc);
    let detail_style = theme.font(theme.tick);
    let name = fit_text(cell, name, &name_style, max_w)?;
    let mut body = cell.titled(&name, name_style).map_err(draw_err)?;
    if !detail.is_empty() {
        let line = fit_text(&body, detail, &detail_style, max_w)?;
        body = body.titled(&line, detail_style).map_err(draw_err)?;
    }
    Ok(body)
}

/// "desc \[unit\]", or just `desc` without a unit.
pub fn with_unit(desc: &str, unit: &str) -> String {
    if unit.is_empty() {
        desc.to_string()
    } else {
        format!("{desc} [{unit}]")
    }
}

/// Width to reserve for category names: the widest name, capped at 35 % of the area.
/// Returns the reserved width and the (possibly shortened) names.
pub fn category_labels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    theme: &Theme,
    names: &[String],
) -> Result<(u32, Vec<String>), ReportError> {
    let style = theme.font(theme.tick);
    let cap = (area.dim_in_pixel().0 as f64 * 0.35) as u32;
    let mut out = Vec::with_capacity(names.len());
    let mut widest = theme.px(40.0);
    for n in names {
        let s = fit_text(area, n, &style, cap)?;
        widest = widest.max(text_size(area, &s, &style)?.0);
        out.push(s);
    }
    Ok((widest.min(cap), out))
}

/// Draw category names right-aligned left of the plot at the given y positions.
pub fn draw_category_names<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &ChartContext<'_, DB, Xy>,
    theme: &Theme,
    names: &[(String, f64)],
) -> Result<(), ReportError> {
    let style = theme
        .font(theme.tick)
        .pos(Pos::new(HPos::Right, VPos::Center));
    let x0 = chart.x_range().start;
    let (ox, oy) = area.get_base_pixel();
    for (name, y) in names {
        let (px, py) = chart.backend_coord(&(x0, *y));
        let dy = center_nudge::<DB>(theme.tick);
        area.draw_text(
            name,
            &style,
            (px - ox - theme.px(10.0) as i32, py - oy + dy),
        )
        .map_err(draw_err)?;
    }
    Ok(())
}

/// Draw the legend of labelled series at `pos`.
pub fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Xy>,
    theme: &Theme,
    pos: SeriesLabelPosition,
) -> Result<(), ReportError> {
    chart
        .configure_series_labels()
        .position(pos)
        .margin(theme.px(12.0))
        .legend_area_size(theme.px(34.0))
        .label_font(theme.font(theme.legend))
        .background_style(WHITE.mix(0.88))
        .border_style(INK.mix(0.5))
        .draw()
        .map_err(draw_err)
}

/// Write "No data" in the middle of the plotting area.
pub fn draw_no_data<DB: DrawingBackend>(
    chart: &ChartContext<'_, DB, Xy>,
    theme: &Theme,
) -> Result<(), ReportError> {
    let x = chart.x_range();
    let y = chart.y_range();
    let mid = (0.5 * (x.start + x.end), 0.5 * (y.start + y.end));
    let grey = INK.mix(0.6);
    let style = theme.centered(theme.axis_desc).color(&grey);
    chart
        .plotting_area()
        .draw(&Text::new("No data", mid, style))
        .map_err(draw_err)
}

/// Normalise a point to the unit square of the chart's ranges (for legend placement).
pub fn normalise(x: &Range<f64>, y: &Range<f64>, p: (f64, f64)) -> (f64, f64) {
    (
        (p.0 - x.start) / (x.end - x.start),
        (p.1 - y.start) / (y.end - y.start),
    )
}

/// Legend entry as a filled square.
pub fn legend_box(
    color: RGBColor,
    alpha: f64,
    theme: &Theme,
) -> impl Fn((i32, i32)) -> Rectangle<(i32, i32)> {
    let h = theme.px(7.0) as i32;
    let w = theme.px(24.0) as i32;
    move |(x, y)| Rectangle::new([(x, y - h), (x + w, y + h)], color.mix(alpha).filled())
}

/// Legend entry as a line segment.
pub fn legend_line(
    color: RGBColor,
    width: u32,
    theme: &Theme,
) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    let w = theme.px(24.0) as i32;
    move |(x, y)| PathElement::new(vec![(x, y), (x + w, y)], color.stroke_width(width))
}

/// Two dashes in pixel coordinates relative to a legend swatch's position.
pub type DashedSwatch<DB> =
    ComposedElement<(i32, i32), DB, PathElement<(i32, i32)>, PathElement<(i32, i32)>>;

/// Legend entry as a dashed line segment (two dashes, as [`Swatch::Dashed`]).
pub fn legend_dashed<DB: DrawingBackend>(
    color: RGBColor,
    width: u32,
    theme: &Theme,
) -> impl Fn((i32, i32)) -> DashedSwatch<DB> {
    let w = theme.px(24.0) as i32;
    move |pos| {
        let dash =
            |a: i32, b: i32| PathElement::new(vec![(a, 0), (b, 0)], color.stroke_width(width));
        EmptyElement::at(pos) + dash(0, w * 2 / 5) + dash(w * 3 / 5, w)
    }
}

/// Legend entry as a marker.
pub fn legend_marker(
    color: RGBColor,
    r: u32,
    theme: &Theme,
) -> impl Fn((i32, i32)) -> Circle<(i32, i32), u32> {
    let w = theme.px(12.0) as i32;
    move |(x, y)| Circle::new((x + w, y), r, color.filled())
}

/// How a legend entry's swatch is drawn in a [`header`] legend row.
#[derive(Debug, Clone, Copy)]
pub enum Swatch {
    /// Filled box of a colour with an opacity.
    Box(RGBColor, f64),
    /// Outlined box.
    Outline(RGBColor),
    /// Horizontal line.
    Line(RGBColor),
    /// Dashed horizontal line.
    Dashed(RGBColor),
}

/// Draw the title and a centred, wrapping legend row at the top of `area`; return the area
/// left for the chart. Used by the bar charts, where an in-plot legend would hide bars.
pub fn header<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    theme: &Theme,
    title: &str,
    entries: &[(String, Swatch)],
) -> Result<DrawingArea<DB, Shift>, ReportError> {
    area.fill(&WHITE).map_err(draw_err)?;
    let mut body = area.margin(theme.margin, 0, 0, 0);
    if !title.is_empty() {
        body = body.titled(title, theme.title_style()).map_err(draw_err)?;
    }
    if entries.is_empty() {
        return Ok(body);
    }
    let style = theme.font(theme.legend);
    let (w, _) = body.dim_in_pixel();
    let sw = theme.px(26.0) as i32;
    let gap = theme.px(8.0) as i32;
    let spacing = theme.px(34.0) as i32;
    let line_h = (text_size(&body, "Ag", &style)?.1 as i32).max(sw / 2) + theme.px(10.0) as i32;
    // Lay entries out in lines no wider than 90 % of the area.
    let mut widths = Vec::with_capacity(entries.len());
    for (label, _) in entries {
        widths.push(sw + gap + text_size(&body, label, &style)?.0 as i32);
    }
    let lines = legend_lines(&widths, spacing, (w as f64 * 0.9) as i32);
    let text_style = style.pos(Pos::new(HPos::Left, VPos::Center));
    for (li, line) in lines.iter().enumerate() {
        let total: i32 =
            line.iter().map(|(_, ew)| ew).sum::<i32>() + spacing * (line.len() as i32 - 1);
        let mut x = (w as i32 - total) / 2;
        let y = line_h * li as i32 + line_h / 2;
        for &(i, ew) in line {
            let (label, swatch) = &entries[i];
            draw_swatch(&body, theme, *swatch, (x, y), sw)?;
            let dy = center_nudge::<DB>(theme.legend);
            body.draw_text(label, &text_style, (x + sw + gap, y + dy))
                .map_err(draw_err)?;
            x += ew + spacing;
        }
    }
    let used = line_h * lines.len() as i32 + theme.px(6.0) as i32;
    Ok(body.margin(used, 0, 0, 0))
}

/// Break legend entries of pixel widths `widths` into lines no wider than `max_w` with
/// `spacing` between entries (an entry wider than `max_w` gets a line of its own). Each line
/// holds (entry index, width); there is always at least one line.
fn legend_lines(widths: &[i32], spacing: i32, max_w: i32) -> Vec<Vec<(usize, i32)>> {
    let mut lines: Vec<Vec<(usize, i32)>> = vec![Vec::new()];
    let mut cur = 0;
    for (i, &ew) in widths.iter().enumerate() {
        let last = lines.last_mut().expect("lines is never empty");
        if !last.is_empty() && cur + spacing + ew > max_w {
            lines.push(vec![(i, ew)]);
            cur = ew;
        } else {
            cur += if last.is_empty() { ew } else { spacing + ew };
            last.push((i, ew));
        }
    }
    lines
}

/// Draw a [`header`] legend swatch `sw` pixels wide with its left end at `(x, y)`.
fn draw_swatch<DB: DrawingBackend>(
    body: &DrawingArea<DB, Shift>,
    theme: &Theme,
    swatch: Swatch,
    (x, y): (i32, i32),
    sw: i32,
) -> Result<(), ReportError> {
    let h = theme.px(7.0) as i32;
    let r = [(x, y - h), (x + sw, y + h)];
    let line = |a: i32, b: i32, c: RGBColor| {
        body.draw(&PathElement::new(
            vec![(a, y), (b, y)],
            c.stroke_width(theme.px(2.5)),
        ))
    };
    match swatch {
        Swatch::Box(c, a) => body.draw(&Rectangle::new(r, c.mix(a).filled())),
        Swatch::Outline(c) => body.draw(&Rectangle::new(r, c.stroke_width(theme.px(2.5)))),
        Swatch::Line(c) => line(x, x + sw, c),
        Swatch::Dashed(c) => {
            line(x, x + sw * 2 / 5, c).and_then(|_| line(x + sw * 3 / 5, x + sw, c))
        }
    }
    .map_err(draw_err)
}

/// Choose where the in-plot legend goes and, if it would cover data in every corner, raise
/// the top of the y range so that the legend sits above the data instead of on it.
///
/// `points` are raw data coordinates (densify lines with [`densify`] first), `labels` the
/// legend labels. The legend box size is estimated as plotters lays it out.
pub fn legend_room<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    theme: &Theme,
    x: &Range<f64>,
    y: Range<f64>,
    points: impl IntoIterator<Item = (f64, f64)>,
    labels: &[&str],
) -> Result<(Range<f64>, SeriesLabelPosition), ReportError> {
    let (w, h) = area.dim_in_pixel();
    let style = theme.font(theme.legend);
    let mut text_w = 0;
    for l in labels {
        text_w = text_w.max(text_size(area, l, &style)?.0);
    }
    let line_h = text_size(area, "Ag", &style)?.1 as f64 * 1.25;
    let legend_w = text_w as f64 + 58.0 * theme.scale;
    let legend_h = labels.len() as f64 * line_h + 34.0 * theme.scale;
    let plot_w = (w as f64 - 140.0 * theme.scale).max(50.0);
    let plot_h = (h as f64 - 150.0 * theme.scale).max(50.0);
    let wf = (legend_w / plot_w).min(1.0);
    let hf = (legend_h / plot_h).clamp(0.05, 0.6);

    let mut counts = [0usize; 4]; // UR, UL, LR, LL
    for p in points {
        let (u, v) = normalise(x, &y, p);
        let (right, left) = (u >= 1.0 - wf, u <= wf);
        let (top, bottom) = (v >= 1.0 - hf, v <= hf);
        counts[0] += usize::from(top && right);
        counts[1] += usize::from(top && left);
        counts[2] += usize::from(bottom && right);
        counts[3] += usize::from(bottom && left);
    }
    let corner = |i: usize| match i {
        0 => SeriesLabelPosition::UpperRight,
        1 => SeriesLabelPosition::UpperLeft,
        2 => SeriesLabelPosition::LowerRight,
        _ => SeriesLabelPosition::LowerLeft,
    };
    if let Some(i) = (0..4).find(|&i| counts[i] == 0) {
        return Ok((y, corner(i)));
    }
    let end = y.start + (y.end - y.start) / (1.0 - hf);
    Ok((y.start..end, SeriesLabelPosition::UpperRight))
}

/// Points along a polyline, `per_segment` per segment, for legend-overlap tests.
pub fn densify(points: &[(f64, f64)], per_segment: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(points.len() * per_segment.max(1));
    for w in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        for k in 0..per_segment.max(1) {
            let f = k as f64 / per_segment.max(1) as f64;
            out.push((x0 + f * (x1 - x0), y0 + f * (y1 - y0)));
        }
    }
    out.extend(points.last().copied());
    out
}

/// Vertical correction for text drawn with `VPos::Center` on a bitmap backend.
///
/// plotters' `ab_glyph` rasteriser places centred text about a quarter of the font size too
/// high (the SVG backend lets the viewer centre it, correctly), so text we position ourselves
/// next to a swatch or bar is nudged down on bitmap backends only.
pub fn center_nudge<DB: DrawingBackend>(size: f64) -> i32 {
    if std::any::type_name::<DB>().contains("BitMapBackend") {
        (size * 0.22).round() as i32
    } else {
        0
    }
}

/// Whether `DB` is plotters' bitmap backend (whose wide-line rasteriser needs help).
fn is_bitmap<DB: DrawingBackend>() -> bool {
    std::any::type_name::<DB>().contains("BitMapBackend")
}

/// Draw a polyline in chart coordinates; returns the series annotation for legends.
///
/// On the SVG backend this is one `<polyline>`. plotters' bitmap rasteriser turns a wide
/// polyline into one polygon with mitred joins whose inner side is not capped, so a zig-zag
/// (a dense or decimated signal) throws spikes across the figure, and two consecutive points
/// on the same pixel give NaN vertices. On bitmaps we therefore draw each segment on its own
/// (a segment's polygon is a plain rectangle), skip zero-length ones, and round the joins
/// with small discs.
pub fn draw_polyline<'a, 'c, DB: DrawingBackend + 'a>(
    chart: &'c mut ChartContext<'a, DB, Xy>,
    points: &[(f64, f64)],
    color: RGBColor,
    width: u32,
) -> Result<&'c mut SeriesAnno<'a, DB>, ReportError> {
    if width <= 1 || !is_bitmap::<DB>() {
        return chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                color.stroke_width(width),
            ))
            .map_err(draw_err);
    }
    let px: Vec<(i32, i32)> = points.iter().map(|p| chart.backend_coord(p)).collect();
    let mut segments = Vec::with_capacity(points.len());
    let mut joints = Vec::with_capacity(points.len());
    let mut last = 0;
    for i in 1..points.len() {
        if px[i] != px[last] {
            segments.push(PathElement::new(
                vec![points[last], points[i]],
                color.stroke_width(width),
            ));
            if width >= 3 {
                joints.push(Circle::new(points[i], width / 2, color.filled()));
            }
            last = i;
        }
    }
    chart.draw_series(joints).map_err(draw_err)?;
    chart.draw_series(segments).map_err(draw_err)
}
