//! `catalogue = …` of an `[[allocation.tolerances]]` entry, in one of three forms that all expand to
//! the same [`Catalogue`] of grades:
//!
//! ```toml
//! catalogue = { grades = [{ name = "CN", lower = 5, upper = 20, cost = 1.0 }, …] }   # explicit
//! catalogue = { iso5753 = { bore_mm = 20 }, costs = { C2 = 1.2, CN = 1.0, C3 = 1.0 } }
//! catalogue = { iso1328 = { classes = [6, 7] }, costs = { 6 = 3.0, 7 = 2.0 } }  # gear classes
//! catalogue = { table = "backlash-grades.csv" }                                      # user table
//! ```
//!
//! * `iso5753`: the ISO 5753-1 radial internal clearance groups of a deep groove ball bearing with
//!   that bore ([`crate::allocate::grade_tables`]); each group becomes an interval grade
//!   `lower = min`, `upper = max` \[µm\]. Only a bearing clearance key may use it. The clearances come
//!   from the table, the prices from `costs`: a group without a price is not offered.
//! * `iso1328`: the ISO 1328 flank tolerance classes of a gear's runout or flank TE share
//!   (`super::catalogue_iso1328`), priced by `costs`.
//! * `table`: a CSV file, its path relative to the study file's folder, with the header
//!   `name,lower_um,upper_um,cost` and one interval grade per row (`#` lines and blank lines are
//!   skipped; names cannot contain commas). For any parameter whose unit is µm, e.g. the backlash
//!   from a tooth-thickness allowance table (docs/costs.md §2.4).

use super::input_file::read_text;
use super::limits::MAX_STUDY_FILE_BYTES;
use super::source::{Source, StudyError};
use crate::allocate::grade_tables::{iso5753_deep_groove, iso5753_row, ISO5753_GROUPS};
use crate::allocate::{Catalogue, Grade};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Model keys that are a bearing's radial clearance \[µm\], the only ones `iso5753` applies to.
pub const BEARING_CLEARANCE_KEYS: [&str; 3] = [
    "bearing_clearance_um",
    "pinion_bearing_clearance_um",
    "gear_bearing_clearance_um",
];

/// Header of a user grade table.
pub const TABLE_HEADER: &str = "name,lower_um,upper_um,cost";

/// Wire form of `catalogue`: exactly one of `grades`, `iso5753` (with `costs`), `table`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CatalogueSpec {
    /// Explicit grades: name, interval and price each.
    #[serde(default)]
    pub grades: Option<Vec<Grade>>,
    /// An ISO 5753-1 radial clearance lookup (`bore_mm`), priced by `costs`.
    #[serde(default)]
    pub iso5753: Option<Spanned<Iso5753Spec>>,
    /// ISO 1328 classes of a gear's runout or flank TE share (`super::catalogue_iso1328`).
    #[serde(default)]
    pub iso1328: Option<Spanned<super::catalogue_iso1328::Iso1328Spec>>,
    /// Price per ISO 5753 group, e.g. `{ CN = 1.0, C3 = 1.0 }`.
    #[serde(default)]
    pub costs: Option<Spanned<BTreeMap<Spanned<String>, Spanned<f64>>>>,
    /// A user table of grades (a CSV file, relative to the study file).
    #[serde(default)]
    pub table: Option<Spanned<String>>,
}

/// `iso5753 = { bore_mm = 20 }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Iso5753Spec {
    /// Bearing bore diameter d \[mm\].
    pub bore_mm: Spanned<f64>,
}

/// Expands `catalogue` of the toleranced parameter `parameter` (unit `unit`, of the model `params`;
/// `linked` when its entry has `class_of`, whose `iso1328` may leave the prices to another entry)
/// into its grades; `key` is the catalogue's dotted path (`allocation.tolerances[i].catalogue`) for
/// messages.
pub fn expand(
    src: &Source,
    spec: &Spanned<CatalogueSpec>,
    parameter: &str,
    (unit, params, linked): (&str, &crate::model::ModelParams, bool),
    key: &str,
) -> Result<Catalogue, StudyError> {
    let s = spec.get_ref();
    let here = |k: &str| format!("{key}.{k}");
    let forms = [
        s.grades.is_some(),
        s.iso5753.is_some(),
        s.iso1328.is_some(),
        s.table.is_some(),
    ];
    if forms.iter().filter(|&&f| f).count() != 1 {
        return Err(src.error_at(
            &spec.span(),
            key,
            "give exactly one of `grades = [...]`, `iso5753 = { bore_mm = … }` (with `costs`), \
             `iso1328 = { classes = [...] }` (with `costs`) or `table = \"file.csv\"`",
        ));
    }
    if let (Some(costs), None, None) = (&s.costs, &s.iso5753, &s.iso1328) {
        return Err(src.error_at(
            &costs.span(),
            &here("costs"),
            "`costs` prices the groups of `iso5753` or the classes of `iso1328`; `grades` and `table` carry their own costs",
        ));
    }
    if let Some(grades) = &s.grades {
        return Ok(Catalogue::new(grades.clone()));
    }
    if let Some(iso) = &s.iso5753 {
        return iso5753(src, iso, s.costs.as_ref(), parameter, key);
    }
    if let Some(iso) = &s.iso1328 {
        let prices = match (&s.costs, linked) {
            (None, true) => super::catalogue_iso1328::Prices::Elsewhere,
            (costs, _) => super::catalogue_iso1328::Prices::Given(costs.as_ref()),
        };
        return super::catalogue_iso1328::expand(src, iso, prices, parameter, params, key);
    }
    let table = s.table.as_ref().expect("exactly one form is given");
    if unit != "µm" {
        return Err(src.error_at(
            &table.span(),
            &here("table"),
            format!("a grade table's columns are in µm, but {parameter} is in {unit}"),
        ));
    }
    read_table(src, table, &here("table"))
}

fn iso5753(
    src: &Source,
    iso: &Spanned<Iso5753Spec>,
    costs: Option<&Spanned<BTreeMap<Spanned<String>, Spanned<f64>>>>,
    parameter: &str,
    key: &str,
) -> Result<Catalogue, StudyError> {
    let here = |k: &str| format!("{key}.{k}");
    if !BEARING_CLEARANCE_KEYS.contains(&parameter) {
        return Err(src.error_at(
            &iso.span(),
            &here("iso5753"),
            format!(
                "the ISO 5753-1 table gives bearing radial clearances; it applies to {}, not {parameter}",
                BEARING_CLEARANCE_KEYS.join(", ")
            ),
        ));
    }
    let bore = &iso.get_ref().bore_mm;
    iso5753_row(*bore.get_ref())
        .map_err(|e| src.error_at(&bore.span(), &here("iso5753.bore_mm"), reason(e)))?;
    let Some(costs) = costs.filter(|c| !c.get_ref().is_empty()) else {
        return Err(src.error_at(
            &iso.span(),
            &here("costs"),
            format!(
                "give the price of each group to offer, e.g. costs = {{ CN = 1.0, C3 = 1.0 }} \
                 (groups {})",
                ISO5753_GROUPS.join(", ")
            ),
        ));
    };
    let mut prices = [None; 5];
    for (name, cost) in costs.get_ref() {
        let ck = here(&format!("costs.{}", name.get_ref()));
        let Some(g) = ISO5753_GROUPS.iter().position(|&n| n == name.get_ref()) else {
            return Err(src.error_at(
                &name.span(),
                &ck,
                format!(
                    "unknown clearance group '{}'; the ISO 5753-1 groups are {}",
                    name.get_ref(),
                    ISO5753_GROUPS.join(", ")
                ),
            ));
        };
        let c = *cost.get_ref();
        if !(c.is_finite() && c >= 0.0) {
            return Err(src.error_at(
                &cost.span(),
                &ck,
                format!("a price must be finite and ≥ 0, got {c}"),
            ));
        }
        prices[g] = Some(c);
    }
    iso5753_deep_groove(*bore.get_ref(), prices)
        .map_err(|e| src.error_at(&costs.span(), &here("costs"), reason(e)))
}

/// A table error's text without its field path (the study key replaces it).
fn reason(e: crate::allocate::SpecError) -> String {
    match e {
        crate::allocate::SpecError::Invalid { reason, .. } => reason,
        other => other.to_string(),
    }
}

/// Reads a user grade table (path relative to the study file's folder).
fn read_table(src: &Source, table: &Spanned<String>, key: &str) -> Result<Catalogue, StudyError> {
    let path = src
        .path
        .parent()
        .unwrap_or(Path::new(""))
        .join(table.get_ref());
    let cannot = |why: String| {
        src.error_at(
            &table.span(),
            key,
            format!("cannot read {}: {why}", path.display()),
        )
    };
    let text =
        read_text(&path, MAX_STUDY_FILE_BYTES, "a grade table").map_err(|e| cannot(e.reason()))?;
    parse_table(&path, &text, key)
}

/// Parses the text of a user grade table; errors name the table file, the line and the column.
pub fn parse_table(path: &Path, text: &str, key: &str) -> Result<Catalogue, StudyError> {
    let at = |line: usize, column: &str, message: String| StudyError {
        file: PathBuf::from(path),
        line: Some(line),
        key: column.to_string(),
        message: format!("{message} (grade table of {key})"),
    };
    let whole = |column: &str, message: &str| StudyError {
        file: PathBuf::from(path),
        line: None,
        key: column.to_string(),
        message: format!("{message} (grade table of {key})"),
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    match lines.next() {
        Some((_, h)) if h.split(',').map(str::trim).eq(TABLE_HEADER.split(',')) => {}
        Some((n, h)) => {
            return Err(at(
                n,
                "header",
                format!("the header is '{h}', expected '{TABLE_HEADER}'"),
            ))
        }
        None => {
            return Err(whole(
                "header",
                &format!(
                "the table is empty; expected the header '{TABLE_HEADER}' and one row per grade"
            ),
            ))
        }
    }
    let mut grades: Vec<(usize, Grade)> = Vec::new();
    for (n, line) in lines {
        let grade = table_row(&at, n, line, &grades)?;
        grades.push((n, grade));
    }
    if grades.is_empty() {
        return Err(whole("row", "the table has a header but no grades"));
    }
    Ok(Catalogue::new(grades.into_iter().map(|(_, g)| g).collect()))
}

/// Line `n` of a grade table: a named grade (not on an earlier line, `seen`) with finite
/// `lower < upper` and a price ≥ 0; `at` makes the error at a line and column.
fn table_row(
    at: &dyn Fn(usize, &str, String) -> StudyError,
    n: usize,
    line: &str,
    seen: &[(usize, Grade)],
) -> Result<Grade, StudyError> {
    let columns: Vec<&str> = TABLE_HEADER.split(',').collect();
    let cells: Vec<&str> = line.split(',').map(str::trim).collect();
    if cells.len() != columns.len() {
        return Err(at(
            n,
            "row",
            format!(
                "{} cells, expected {} ({TABLE_HEADER})",
                cells.len(),
                columns.len()
            ),
        ));
    }
    let num = |c: usize| -> Result<f64, StudyError> {
        cells[c]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                at(
                    n,
                    columns[c],
                    format!("'{}' is not a finite number", cells[c]),
                )
            })
    };
    let (name, lower, upper, cost) = (cells[0], num(1)?, num(2)?, num(3)?);
    if name.is_empty() {
        return Err(at(n, columns[0], "the grade name is empty".into()));
    }
    if let Some((first, _)) = seen.iter().find(|(_, g)| g.name == name) {
        return Err(at(
            n,
            columns[0],
            format!("grade '{name}' is already on line {first}"),
        ));
    }
    if upper <= lower {
        return Err(at(
            n,
            columns[2],
            format!("upper {upper} must be greater than lower {lower}"),
        ));
    }
    if cost < 0.0 {
        return Err(at(
            n,
            columns[3],
            format!("a price must be ≥ 0, got {cost}"),
        ));
    }
    Ok(Grade::with_interval(name, lower, upper, cost))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::ParamSpec;

    #[test]
    fn the_bearing_clearance_keys_exist_in_micrometres() {
        for k in BEARING_CLEARANCE_KEYS {
            assert_eq!(ParamSpec::find(k).unwrap().unit, "µm", "{k}");
        }
    }

    #[test]
    fn a_table_with_comments_parses_into_interval_grades() {
        let text = "# backlash grades\n\nname, lower_um, upper_um, cost\nfine,40,60,2.5\n# x\ncoarse,30,90,1\n";
        let cat = parse_table(Path::new("g.csv"), text, "k").unwrap();
        assert_eq!(
            cat.grades,
            vec![
                Grade::with_interval("fine", 40.0, 60.0, 2.5),
                Grade::with_interval("coarse", 30.0, 90.0, 1.0),
            ]
        );
    }

    #[test]
    fn bad_tables_name_line_and_column() {
        let h = TABLE_HEADER;
        let cases = [
            (
                format!("{h}\na,1,x,1\n"),
                Some(2),
                "upper_um",
                "'x' is not a finite number",
            ),
            (
                format!("# c\n{h}\na,1,2\n"),
                Some(3),
                "row",
                "3 cells, expected 4",
            ),
            (
                format!("{h}\na,1,2,1\na,3,4,1\n"),
                Some(3),
                "name",
                "already on line 2",
            ),
            (
                format!("{h}\na,5,2,1\n"),
                Some(2),
                "upper_um",
                "greater than lower",
            ),
            (format!("{h}\na,1,2,-1\n"), Some(2), "cost", "≥ 0"),
            (format!("{h}\n,1,2,1\n"), Some(2), "name", "empty"),
            (
                format!("{h}\na,1,2,inf\n"),
                Some(2),
                "cost",
                "not a finite number",
            ),
            (
                "name,lo,hi,cost\n".to_string(),
                Some(1),
                "header",
                "expected 'name,lower_um",
            ),
            (format!("{h}\n"), None, "row", "no grades"),
            ("# only a comment\n".to_string(), None, "header", "empty"),
        ];
        for (text, line, column, needle) in cases {
            let e = parse_table(
                Path::new("dir/g.csv"),
                &text,
                "allocation.tolerances[0].catalogue.table",
            )
            .unwrap_err();
            assert_eq!((e.line, e.key.as_str()), (line, column), "{e}");
            let shown = e.to_string();
            assert!(shown.starts_with("dir/g.csv"), "{shown}");
            assert!(shown.contains(needle), "'{shown}' lacks '{needle}'");
            assert!(
                shown.contains("allocation.tolerances[0].catalogue.table"),
                "{shown}"
            );
        }
    }
}
