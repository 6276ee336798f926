//! The self-contained HTML report: one page, inline CSS, figures inline as SVG, no external
//! assets, every piece of caller text HTML-escaped.
//!
//! Section order: title, flags (warnings box), study inputs, method & assumptions, result
//! tables, figures, comparison with the paper. Empty sections are left out.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::numfmt::format_sig;

/// Escape text for HTML element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// A table cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Cell {
    /// Integer, printed exactly.
    Integer(i64),
    /// Number, printed to the table's significant precision.
    Number(f64),
    /// Text, escaped.
    Text(String),
    /// Nothing.
    Empty,
}

impl From<f64> for Cell {
    fn from(v: f64) -> Self {
        Cell::Number(v)
    }
}
impl From<i64> for Cell {
    fn from(v: i64) -> Self {
        Cell::Integer(v)
    }
}
impl From<usize> for Cell {
    fn from(v: usize) -> Self {
        Cell::Integer(v as i64)
    }
}
impl From<&str> for Cell {
    fn from(v: &str) -> Self {
        Cell::Text(v.to_string())
    }
}
impl From<String> for Cell {
    fn from(v: String) -> Self {
        Cell::Text(v)
    }
}
impl<T: Into<Cell>> From<Option<T>> for Cell {
    fn from(v: Option<T>) -> Self {
        v.map_or(Cell::Empty, Into::into)
    }
}

impl Cell {
    /// Plain-text rendering (used by the CSV writer): numbers in full precision.
    pub fn to_plain(&self) -> String {
        match self {
            Cell::Integer(i) => i.to_string(),
            Cell::Number(x) => x.to_string(),
            Cell::Text(s) => s.clone(),
            Cell::Empty => String::new(),
        }
    }

    fn is_numeric(&self) -> bool {
        matches!(self, Cell::Integer(_) | Cell::Number(_))
    }

    fn to_html(&self, sig: usize) -> String {
        match self {
            Cell::Integer(i) => i.to_string(),
            Cell::Number(x) => number_html_short(*x, sig),
            Cell::Text(s) => escape(s),
            Cell::Empty => String::new(),
        }
    }
}

/// A number to `sig` significant digits as HTML, scientific notation as `1.50×10<sup>−7</sup>`.
pub fn number_html(x: f64, sig: usize) -> String {
    let s = format_sig(x, sig);
    match s.split_once('e') {
        Some((m, e)) if x.is_finite() => {
            let e = e.replace('-', "−");
            format!("{}×10<sup>{}</sup>", m.replace('-', "−"), e)
        }
        _ => s.replace('-', "−"),
    }
}

/// [`number_html`] without trailing zeros in fixed notation (`1000.00` → `1000`): table cells.
pub fn number_html_short(x: f64, sig: usize) -> String {
    let s = number_html(x, sig);
    if s.contains('×') || !s.contains('.') {
        return s;
    }
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Severity of a flag in the warnings box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    /// For information.
    Info,
    /// Worth a look (e.g. "fit poor for output X").
    #[default]
    Warning,
    /// A result that must not be used as is.
    Error,
}

/// One entry of the warnings box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Flag {
    /// Severity.
    #[serde(default)]
    pub severity: Severity,
    /// Message (plain text).
    pub message: String,
}

impl Flag {
    /// A warning.
    pub fn warning(message: impl Into<String>) -> Self {
        Flag {
            severity: Severity::Warning,
            message: message.into(),
        }
    }
}

/// A two-column key/value table (study inputs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeyValueTable {
    /// Caption, e.g. "Gear pair".
    pub caption: String,
    /// (key, value) rows; put the unit in the key or the value text.
    pub rows: Vec<(String, Cell)>,
    /// Significant digits for numeric values.
    #[serde(default = "default_precision")]
    pub precision: usize,
}

/// A headed section of paragraphs (method & assumptions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Section {
    /// Heading.
    pub heading: String,
    /// Paragraphs of plain text.
    pub paragraphs: Vec<String>,
}

/// A generic table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Caption.
    pub caption: String,
    /// Column headers (with units).
    pub headers: Vec<String>,
    /// Rows of cells (short rows are padded with empty cells).
    pub rows: Vec<Vec<Cell>>,
    /// Significant digits for [`Cell::Number`].
    #[serde(default = "default_precision")]
    pub precision: usize,
    /// Optional note under the table.
    #[serde(default)]
    pub note: Option<String>,
}

fn default_precision() -> usize {
    4
}

impl Table {
    /// The largest magnitude of each column's numbers: the scale below which a value of the
    /// column is float noise ([`super::numfmt::clean_in_column`]).
    pub fn column_maxima(&self) -> Vec<f64> {
        let numbers: Vec<Vec<Option<f64>>> = self
            .rows
            .iter()
            .map(|r| {
                r.iter()
                    .map(|c| match c {
                        Cell::Number(x) => Some(*x),
                        _ => None,
                    })
                    .collect()
            })
            .collect();
        super::numfmt::column_maxima(numbers.iter().map(Vec::as_slice))
    }

    /// Row `i`'s cells with each number's float noise removed
    /// ([`super::numfmt::clean_in_column`] against `maxima` from [`Table::column_maxima`]).
    pub fn clean_row(&self, i: usize, maxima: &[f64]) -> Vec<Cell> {
        self.rows[i]
            .iter()
            .enumerate()
            .map(|(j, c)| match c {
                Cell::Number(x) => Cell::Number(super::numfmt::clean_in_column(
                    *x,
                    maxima.get(j).copied().unwrap_or(0.0),
                )),
                other => other.clone(),
            })
            .collect()
    }
}

/// Text for a table cell: escaped, with a line-break opportunity after each underscore of a key
/// (`min_backlash_4000rpm` breaks at its underscores, never inside a word).
fn breakable(s: &str) -> String {
    escape(s).replace('_', "_<wbr>")
}

/// A figure for the page: caption and SVG markup (from [`render`](crate::report::render())).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FigureEmbed {
    /// File stem, used as the anchor and to name the PNG/SVG files.
    pub name: String,
    /// Caption.
    pub caption: String,
    /// SVG document.
    pub svg: String,
}

/// One row of the comparison with the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComparisonRow {
    /// What is compared, e.g. "Upper bound of f1 at 5 %".
    pub quantity: String,
    /// Unit of `ours` and `theirs`.
    #[serde(default)]
    pub unit: String,
    /// Our value.
    pub ours: f64,
    /// The paper's value, if it gives one.
    pub theirs: Option<f64>,
    /// Why they differ (or "agree").
    #[serde(default)]
    pub why: String,
}

/// Comparison table with the paper: ours, theirs, difference (absolute and relative), why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Caption, e.g. "Comparison with Song et al. (2025), Table 4".
    pub caption: String,
    /// Rows.
    pub rows: Vec<ComparisonRow>,
    /// Significant digits.
    #[serde(default = "default_precision")]
    pub precision: usize,
}

/// Today's date (UTC) as `YYYY-MM-DD (UTC)`, or the date of `SOURCE_DATE_EPOCH` (seconds since 1970)
/// when that is set, for reproducible pages. A date, not a time: two runs of one study on one day
/// write the same page.
pub fn generated_at_text() -> String {
    let secs = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<i64>().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs() as i64)
        });
    let (y, m, d) = civil_from_days(secs.div_euclid(86_400));
    format!("{y:04}-{m:02}-{d:02} (UTC)")
}

/// Proleptic Gregorian date of a day count since 1970-01-01 (H. Hinnant, "chrono-compatible
/// low-level date algorithms", `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// The answer first: paragraphs and tables shown before the flags and the inputs.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Summary {
    /// Paragraphs of plain text.
    pub paragraphs: Vec<String>,
    /// Tables (call-outs, binding limits, headline bounds).
    pub tables: Vec<Table>,
}

/// Everything the HTML page shows.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Report {
    /// Page title.
    pub title: String,
    /// Line under the title (study file, date, version).
    #[serde(default)]
    pub subtitle: Option<String>,
    /// When the page was generated (shown in the HTML only; the other files stay reproducible).
    #[serde(default)]
    pub generated_at: Option<String>,
    /// The answer first, before the flags.
    #[serde(default)]
    pub summary: Option<Summary>,
    /// Flags shown in a box at the top.
    #[serde(default)]
    pub flags: Vec<Flag>,
    /// Study inputs.
    #[serde(default)]
    pub inputs: Vec<KeyValueTable>,
    /// Method and assumptions.
    #[serde(default)]
    pub method: Vec<Section>,
    /// Result tables.
    #[serde(default)]
    pub tables: Vec<Table>,
    /// Figures.
    #[serde(default)]
    pub figures: Vec<FigureEmbed>,
    /// Comparison with the paper.
    #[serde(default)]
    pub comparison: Option<Comparison>,
    /// Footer text; `None` gives "Generated by geartol `<version>`".
    #[serde(default)]
    pub footer: Option<String>,
}

const CSS: &str = r#"
:root { --ink:#222; --muted:#666; --line:#d0d0d0; --zebra:#f6f7f9; --accent:#0072b2; }
* { box-sizing: border-box; }
body { font-family: "DejaVu Sans", "Segoe UI", Helvetica, Arial, sans-serif; color: var(--ink);
  max-width: 1320px; margin: 2rem auto; padding: 0 1.2rem; line-height: 1.45; font-size: 15px; }
main p, figcaption, .note { max-width: 75em; }
h1 { font-size: 1.7rem; margin: 0 0 .2rem; }
h2 { font-size: 1.25rem; margin: 2rem 0 .6rem; border-bottom: 2px solid var(--accent); padding-bottom: .2rem; }
h3 { font-size: 1.05rem; margin: 1.2rem 0 .4rem; }
.subtitle { color: var(--muted); margin: 0 0 1rem; }
nav { font-size: .9rem; margin: .5rem 0 1rem; }
nav a { color: var(--accent); text-decoration: none; margin-right: 1rem; }
nav.toc { columns: 2; font-size: .85rem; }
nav.toc ol { margin: .3rem 0; }
table { border-collapse: collapse; margin: .4rem 0 1rem; font-size: .92rem; }
caption { caption-side: top; text-align: left; font-weight: bold; padding: .3rem 0; }
th, td { border: 1px solid var(--line); padding: .25rem .6rem; vertical-align: top; overflow-wrap: break-word; hyphens: manual; }
th { background: #eceff3; text-align: left; min-width: 4.5em; }
table.wide { font-size: .82rem; }
table.wide th, table.wide td { padding: .2rem .35rem; }
tbody tr:nth-child(even) { background: var(--zebra); }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; overflow-wrap: normal; }
table.kv th { font-weight: normal; background: #f3f4f6; }
.note { color: var(--muted); font-size: .85rem; margin-top: -.6rem; }
.flags { border: 2px solid #c8a200; background: #fff8db; border-radius: 6px; padding: .6rem 1rem; margin: 1rem 0; }
.flags.has-error { border-color: #c81e2d; background: #fdecee; }
.flags ul { margin: .3rem 0; padding-left: 1.2rem; }
.flag-error { color: #a0101c; font-weight: bold; }
.flag-info { color: var(--muted); }
figure { margin: 1rem 0 1.6rem; }
figure svg { width: 100%; height: auto; border: 1px solid var(--line); }
figcaption { font-size: .9rem; color: var(--muted); margin-top: .3rem; }
.bad-figure { color: #a0101c; }
footer { margin-top: 2.5rem; color: var(--muted); font-size: .8rem; border-top: 1px solid var(--line); padding-top: .4rem; }
.table-wrap { overflow-x: auto; max-width: 100%; }
.summary { border-left: 4px solid var(--accent); padding-left: 1rem; }
@page { size: A4; margin: 14mm 12mm; }
@page landscape { size: A4 landscape; margin: 12mm 12mm; }
@media print {
  body { max-width: none; margin: 0; padding: 0; font-size: 9.5pt; line-height: 1.3; }
  nav { display: none; }
  nav.toc { display: block; columns: 2; font-size: 8pt; }
  h2 { font-size: 13pt; margin: 1rem 0 .4rem; page-break-after: avoid; break-after: avoid; }
  caption { page-break-after: avoid; break-after: avoid; }
  table { font-size: 7.5pt; width: 100%; }
  table.wide { font-size: 6.5pt; }
  th, td, table.wide th, table.wide td { padding: .1rem .2rem; }
  th { min-width: 0; }
  td.num { white-space: nowrap; overflow-wrap: normal; }
  footer { break-before: avoid; page-break-before: avoid; }
  .table-wrap { overflow: visible; }
  .print-landscape { page: landscape; }
  th, td { hyphens: manual; overflow-wrap: break-word; }
  tr, figure, .flags { page-break-inside: avoid; break-inside: avoid; }
  figure { margin: .4rem 0 .8rem; }
  figure svg { width: auto; max-width: 100%; max-height: 118mm; }
  figcaption, .note { font-size: 8pt; }
  .note { margin-top: -.4rem; }
}
"#;

/// An SVG is embedded only if it is an `<svg>` element whose tags hold no scripts, foreign
/// objects, event handlers or external references.
fn safe_svg(svg: &str) -> Option<&str> {
    let body = svg.trim_start();
    let body = if body.starts_with("<?xml") {
        body.split_once("?>").map(|(_, r)| r.trim_start())?
    } else {
        body
    };
    let lower = body.to_ascii_lowercase();
    if !lower.starts_with("<svg") {
        return None;
    }
    // Text content is escaped (`&lt;`), so every '<' starts a tag.
    for tag in lower.split('<').skip(1) {
        let tag = tag.split('>').next().unwrap_or("");
        let name: String = tag
            .trim_start_matches('/')
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == ':' || *c == '-')
            .collect();
        if matches!(
            name.as_str(),
            "script" | "foreignobject" | "iframe" | "image" | "use"
        ) {
            return None;
        }
        let attrs: Vec<&str> = tag
            .split(|c: char| c.is_ascii_whitespace())
            .skip(1)
            .collect();
        for a in attrs {
            let key = a.split('=').next().unwrap_or("");
            let value = a.split_once('=').map_or("", |(_, v)| v);
            if key.starts_with("on") || key.ends_with("href") || key == "src" {
                return None;
            }
            if value.contains("url(") && !value.contains("url(#") {
                return None;
            }
        }
    }
    Some(body)
}

fn anchor(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// Build the HTML page.
pub fn render_html(report: &Report) -> String {
    let mut h = String::with_capacity(
        64 * 1024 + report.figures.iter().map(|f| f.svg.len()).sum::<usize>(),
    );
    header_html(&mut h, report);
    h.push_str("</header>\n<main>\n");
    if let Some(sm) = &report.summary {
        summary_html(&mut h, sm);
    }
    if !report.flags.is_empty() {
        flags_html(&mut h, &report.flags);
    }
    if !report.inputs.is_empty() {
        inputs_html(&mut h, &report.inputs);
    }
    if !report.method.is_empty() {
        method_html(&mut h, &report.method);
    }
    if !report.tables.is_empty() {
        h.push_str("<section id=\"results\">\n<h2>Results</h2>\n");
        results_contents(&mut h, &report.tables);
        for (i, t) in report.tables.iter().enumerate() {
            let _ = writeln!(h, "<div id=\"table-{}\">", i + 1);
            table_html(&mut h, t);
            h.push_str("</div>\n");
        }
        h.push_str("</section>\n");
    }
    if !report.figures.is_empty() {
        figures_html(&mut h, &report.figures);
    }
    if let Some(c) = &report.comparison {
        h.push_str("<section id=\"comparison\">\n<h2>Comparison with the paper</h2>\n");
        comparison_html(&mut h, c);
        h.push_str("</section>\n");
    }
    let footer = report
        .footer
        .clone()
        .unwrap_or_else(|| format!("Generated by geartol {}", env!("CARGO_PKG_VERSION")));
    // Writing to a String cannot fail; here and below the fmt::Result of write! is ignored.
    let _ = write!(
        h,
        "</main>\n<footer>{}</footer>\n</body>\n</html>\n",
        escape(&footer)
    );
    h
}

/// The document head and the page header: title, subtitle, generation date and the contents
/// (a link per section present, if there are several).
fn header_html(h: &mut String, report: &Report) {
    let title = escape(&report.title);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{title}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<header>\n<h1>{title}</h1>\n"
    );
    if let Some(s) = &report.subtitle {
        let _ = writeln!(h, "<p class=\"subtitle\">{}</p>", escape(s));
    }
    if let Some(t) = &report.generated_at {
        let _ = writeln!(
            h,
            "<p class=\"subtitle\">Generated <time>{}</time></p>",
            escape(t)
        );
    }
    let nav = contents(report);
    if nav.len() > 1 {
        h.push_str("<nav>");
        for (id, label) in &nav {
            let _ = write!(h, "<a href=\"#{id}\">{}</a>", escape(label));
        }
        h.push_str("</nav>\n");
    }
}

/// The sections the page has, in order: (anchor, heading).
fn contents(report: &Report) -> Vec<(&'static str, &'static str)> {
    let present = [
        (report.summary.is_some(), "summary", "Summary"),
        (!report.flags.is_empty(), "flags", "Flags"),
        (!report.inputs.is_empty(), "inputs", "Study inputs"),
        (!report.method.is_empty(), "method", "Method & assumptions"),
        (!report.tables.is_empty(), "results", "Results"),
        (!report.figures.is_empty(), "figures", "Figures"),
        (
            report.comparison.is_some(),
            "comparison",
            "Comparison with the paper",
        ),
    ];
    present
        .into_iter()
        .filter(|p| p.0)
        .map(|(_, id, label)| (id, label))
        .collect()
}

fn summary_html(h: &mut String, sm: &Summary) {
    h.push_str("<section id=\"summary\" class=\"summary\">\n<h2>Summary</h2>\n");
    for p in &sm.paragraphs {
        let _ = writeln!(h, "<p>{}</p>", escape(p));
    }
    for t in &sm.tables {
        table_html(h, t);
    }
    h.push_str("</section>\n");
}

fn flags_html(h: &mut String, flags: &[Flag]) {
    let has_error = flags.iter().any(|f| f.severity == Severity::Error);
    let _ = writeln!(
        h,
        "<section id=\"flags\" class=\"flags{}\">\n<strong>Flags ({})</strong>\n<ul>",
        if has_error { " has-error" } else { "" },
        flags.len()
    );
    for f in flags {
        let (class, word) = match f.severity {
            Severity::Info => ("flag-info", "Note"),
            Severity::Warning => ("flag-warning", "Warning"),
            Severity::Error => ("flag-error", "Error"),
        };
        let _ = writeln!(
            h,
            "<li class=\"{class}\"><strong>{word}:</strong> {}</li>",
            escape(&f.message)
        );
    }
    h.push_str("</ul>\n</section>\n");
}

fn inputs_html(h: &mut String, inputs: &[KeyValueTable]) {
    h.push_str("<section id=\"inputs\">\n<h2>Study inputs</h2>\n");
    for t in inputs {
        h.push_str("<table class=\"kv\">\n");
        if !t.caption.is_empty() {
            let _ = writeln!(h, "<caption>{}</caption>", escape(&t.caption));
        }
        h.push_str("<tbody>\n");
        for (k, v) in &t.rows {
            let class = if v.is_numeric() { " class=\"num\"" } else { "" };
            let _ = writeln!(
                h,
                "<tr><th scope=\"row\">{}</th><td{class}>{}</td></tr>",
                breakable(k),
                v.to_html(t.precision)
            );
        }
        h.push_str("</tbody>\n</table>\n");
    }
    h.push_str("</section>\n");
}

fn method_html(h: &mut String, method: &[Section]) {
    h.push_str("<section id=\"method\">\n<h2>Method &amp; assumptions</h2>\n");
    for s in method {
        if !s.heading.is_empty() {
            let _ = writeln!(h, "<h3>{}</h3>", escape(&s.heading));
        }
        for p in &s.paragraphs {
            let _ = writeln!(h, "<p>{}</p>", escape(p));
        }
    }
    h.push_str("</section>\n");
}

/// The figures, numbered from 1, each inline if [`safe_svg`] passes it, else a note.
fn figures_html(h: &mut String, figures: &[FigureEmbed]) {
    h.push_str("<section id=\"figures\">\n<h2>Figures</h2>\n");
    for (i, f) in figures.iter().enumerate() {
        let _ = writeln!(h, "<figure id=\"fig-{}\">", anchor(&f.name));
        match safe_svg(&f.svg) {
            Some(svg) => {
                h.push_str(svg);
                h.push('\n');
            }
            None => {
                let _ = writeln!(
                    h,
                    "<p class=\"bad-figure\">Figure '{}' was not embedded: not a plain SVG document.</p>",
                    escape(&f.name)
                );
            }
        }
        let _ = writeln!(
            h,
            "<figcaption><strong>Figure {}.</strong> {}</figcaption>\n</figure>",
            i + 1,
            escape(&f.caption)
        );
    }
    h.push_str("</section>\n");
}

/// Tables before the results get a list of them (each caption up to its first `:`, linked).
const CONTENTS_ABOVE_TABLES: usize = 8;

/// The results' table of contents, when there are more than [`CONTENTS_ABOVE_TABLES`] tables.
fn results_contents(h: &mut String, tables: &[Table]) {
    if tables.len() <= CONTENTS_ABOVE_TABLES {
        return;
    }
    h.push_str("<nav class=\"toc\"><strong>Tables</strong>\n<ol>\n");
    for (i, t) in tables.iter().enumerate() {
        let head = t.caption.split(':').next().unwrap_or("");
        let _ = writeln!(
            h,
            "<li><a href=\"#table-{}\">{}</a></li>",
            i + 1,
            escape(head)
        );
    }
    h.push_str("</ol>\n</nav>\n");
}

/// Tables with more columns than this get the compact `wide` style (smaller type, tighter cells) so
/// that they fit 1400 px screens, and print on A4 landscape pages (the `landscape` named page): a
/// portrait page is too narrow for their words unbroken.
const WIDE_TABLE_COLUMNS: usize = 8;

fn table_html(h: &mut String, t: &Table) {
    let wide = t.headers.len() > WIDE_TABLE_COLUMNS;
    if wide {
        h.push_str("<div class=\"print-landscape\">\n");
    }
    let _ = writeln!(
        h,
        "<div class=\"table-wrap\"><table{}>",
        if wide { " class=\"wide\"" } else { "" }
    );
    if !t.caption.is_empty() {
        let _ = writeln!(h, "<caption>{}</caption>", escape(&t.caption));
    }
    if !t.headers.is_empty() {
        h.push_str("<thead><tr>");
        for c in &t.headers {
            let _ = write!(h, "<th scope=\"col\">{}</th>", breakable(c));
        }
        h.push_str("</tr></thead>\n");
    }
    h.push_str("<tbody>\n");
    let width = t
        .rows
        .iter()
        .map(Vec::len)
        .max()
        .unwrap_or(0)
        .max(t.headers.len());
    let maxima = t.column_maxima();
    for i in 0..t.rows.len() {
        let row = t.clean_row(i, &maxima);
        h.push_str("<tr>");
        for j in 0..width {
            match row.get(j) {
                Some(c) if c.is_numeric() => {
                    let _ = write!(h, "<td class=\"num\">{}</td>", c.to_html(t.precision));
                }
                Some(Cell::Text(s)) => {
                    let _ = write!(h, "<td>{}</td>", breakable(s));
                }
                Some(c) => {
                    let _ = write!(h, "<td>{}</td>", c.to_html(t.precision));
                }
                None => h.push_str("<td></td>"),
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody>\n</table></div>\n");
    if let Some(n) = &t.note {
        let _ = writeln!(h, "<p class=\"note\">{}</p>", escape(n));
    }
    if wide {
        h.push_str("</div>\n");
    }
}

fn comparison_html(h: &mut String, c: &Comparison) {
    let p = c.precision;
    h.push_str("<table class=\"comparison\">\n");
    if !c.caption.is_empty() {
        let _ = writeln!(h, "<caption>{}</caption>", escape(&c.caption));
    }
    h.push_str(
        "<thead><tr><th scope=\"col\">Quantity</th><th scope=\"col\">Unit</th>\
         <th scope=\"col\">Ours</th><th scope=\"col\">Paper</th>\
         <th scope=\"col\">Ours − paper</th><th scope=\"col\">Relative</th>\
         <th scope=\"col\">Why</th></tr></thead>\n<tbody>\n",
    );
    for r in &c.rows {
        let (theirs, diff, rel) = match r.theirs {
            Some(t) => {
                let d = r.ours - t;
                let rel = if t != 0.0 {
                    format!("{} %", number_html(100.0 * d / t.abs(), 3))
                } else {
                    "—".to_string()
                };
                (number_html(t, p), number_html(d, p), rel)
            }
            None => ("—".into(), "—".into(), "—".into()),
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{theirs}</td>\
             <td class=\"num\">{diff}</td><td class=\"num\">{rel}</td><td>{}</td></tr>",
            escape(&r.quantity),
            escape(&r.unit),
            number_html(r.ours, p),
            escape(&r.why)
        );
    }
    h.push_str("</tbody>\n</table>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_everything() {
        assert_eq!(
            escape("<script>alert('x') & \"y\"</script>"),
            "&lt;script&gt;alert(&#39;x&#39;) &amp; &quot;y&quot;&lt;/script&gt;"
        );
    }

    #[test]
    fn civil_dates() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(20_803), (2026, 12, 16));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
    }

    #[test]
    fn numbers() {
        assert_eq!(number_html(1.5e-7, 3), "1.50×10<sup>−7</sup>");
        assert_eq!(number_html(-12.345, 3), "−12.3");
        assert_eq!(number_html_short(1000.0, 6), "1000");
        assert_eq!(number_html_short(0.15, 4), "0.15");
        assert_eq!(number_html_short(1.5e-7, 3), "1.50×10<sup>−7</sup>");
    }

    #[test]
    fn unsafe_svg_is_refused() {
        assert!(safe_svg("<svg><script>x</script></svg>").is_none());
        assert!(safe_svg("<svg onload=\"x()\"></svg>").is_none());
        assert!(safe_svg("<div>not svg</div>").is_none());
        assert!(safe_svg("<?xml version=\"1.0\"?>\n<svg width=\"1\"></svg>").is_some());
        assert!(safe_svg("<svg xmlns=\"http://www.w3.org/2000/svg\"><text font-family=\"sans-serif\">x onset=3</text></svg>").is_some());
        assert!(safe_svg("<svg><a href=\"http://x\">x</a></svg>").is_none());
    }
}
