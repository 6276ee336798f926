//! Built-in grade tables: the ISO 5753-1 radial internal clearance groups of deep groove ball
//! bearings, read from `data/iso5753_deep_groove_radial_clearance.csv` (embedded in the binary,
//! parsed once).
//!
//! The radial internal clearance of a bearing is the total radial play of one ring against the other
//! before mounting \[µm\]. ISO 5753-1 divides it into groups C2 < CN < C3 < C4 < C5, each an interval
//! `[min, max]` that depends on the bore diameter `d` \[mm\]. A table row holds the bores
//! `d_over < d ≤ d_incl` ("over … incl."), so a 10 mm bore is in the 6–10 mm row and 10.001 mm in
//! the 10–18 mm row. A group is then a catalogue grade given as an interval (`lower = min`,
//! `upper = max`; see [`Grade::with_interval`]): choosing it sets both the centre and the width of
//! the clearance's tolerance box.
//!
//! The data file's header names the sources (public vendor reproductions of the standard) and how
//! their disagreements were resolved; docs/costs.md §2.3 prints the table. Only the clearances come
//! from the table: the prices are the user's.

use std::sync::OnceLock;

use super::catalogue::{Catalogue, Grade};
use super::error::SpecError;

/// Radial internal clearance groups of ISO 5753-1, smallest clearance first.
pub const ISO5753_GROUPS: [&str; 5] = ["C2", "CN", "C3", "C4", "C5"];

/// Heuristic relative prices of C2, CN, C3, C4, C5 (CN = C3 = 1; C2, C4 +10 %; C5 +20 %). Not from a
/// standard: replace with the supplier's prices.
pub const ISO5753_DEFAULT_PRICES: [f64; 5] = [1.10, 1.0, 1.0, 1.10, 1.20];

/// The embedded table (see the file's header for sources, units and conventions).
const ISO5753_CSV: &str = include_str!("../../data/iso5753_deep_groove_radial_clearance.csv");

/// One row of the ISO 5753-1 table: the bores `d_over_mm < d ≤ d_incl_mm` and, per group of
/// [`ISO5753_GROUPS`], its clearance `(min, max)` in µm, `None` where the table gives none.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceRow {
    /// The row's bores are above this diameter, in mm.
    pub d_over_mm: f64,
    /// The row's bores are at most this diameter, in mm.
    pub d_incl_mm: f64,
    /// Clearance `(min, max)` of each group C2, CN, C3, C4, C5, in µm (`None` where the table gives
    /// none).
    pub groups: [Option<(f64, f64)>; 5],
}

impl ClearanceRow {
    /// Whether the bore `d` \[mm\] is in this row (`d_over < d ≤ d_incl`).
    pub fn holds(&self, bore_mm: f64) -> bool {
        bore_mm > self.d_over_mm && bore_mm <= self.d_incl_mm
    }
}

/// The ISO 5753-1 deep groove ball bearing table, rows in ascending bore.
pub fn iso5753_table() -> &'static [ClearanceRow] {
    static TABLE: OnceLock<Vec<ClearanceRow>> = OnceLock::new();
    TABLE.get_or_init(|| {
        // The file is part of the source tree; the unit test
        // `the_embedded_table_parses_and_spans_2_5_to_100_mm` keeps it well-formed.
        parse_clearance_table(ISO5753_CSV)
            .unwrap_or_else(|e| panic!("data/iso5753_deep_groove_radial_clearance.csv: {e}"))
    })
}

/// The bores the table covers: `(d_min, d_max)` \[mm\], i.e. `d_min < d ≤ d_max`.
pub fn iso5753_bore_range_mm() -> (f64, f64) {
    let t = iso5753_table();
    (t[0].d_over_mm, t[t.len() - 1].d_incl_mm)
}

/// The row holding bore `bore_mm`, or an error naming the range the table covers.
pub fn iso5753_row(bore_mm: f64) -> Result<&'static ClearanceRow, SpecError> {
    let (lo, hi) = iso5753_bore_range_mm();
    iso5753_table()
        .iter()
        .find(|r| r.holds(bore_mm))
        .ok_or_else(|| SpecError::Invalid {
            field: "bore_mm".into(),
            reason: format!(
                "bore {bore_mm} mm is outside the ISO 5753-1 table held here, which covers \
                 {lo} < d ≤ {hi} mm"
            ),
        })
}

/// The ISO 5753-1 radial clearance catalogue (µm) of a deep groove ball bearing with bore `bore_mm`,
/// with one price per group C2, CN, C3, C4, C5 (e.g. [`ISO5753_DEFAULT_PRICES`] times the bearing
/// price). Groups whose price is `None` are left out; a price for a group the table does not give at
/// this bore is an error.
pub fn iso5753_deep_groove(bore_mm: f64, prices: [Option<f64>; 5]) -> Result<Catalogue, SpecError> {
    let row = iso5753_row(bore_mm)?;
    let mut grades = Vec::new();
    for ((name, clearance), price) in ISO5753_GROUPS.iter().zip(&row.groups).zip(prices) {
        let Some(price) = price else { continue };
        let Some((min, max)) = clearance else {
            return Err(SpecError::Invalid {
                field: (*name).into(),
                reason: format!(
                    "ISO 5753-1 gives no {name} clearance for bores {} < d ≤ {} mm",
                    row.d_over_mm, row.d_incl_mm
                ),
            });
        };
        grades.push(Grade::with_interval(*name, *min, *max, price));
    }
    let cat = Catalogue::new(grades);
    cat.validate("iso5753")?;
    Ok(cat)
}

/// Column names of the clearance table, in order.
fn expected_header() -> String {
    let mut cols = vec!["d_over_mm".to_string(), "d_incl_mm".to_string()];
    for g in ISO5753_GROUPS {
        cols.push(format!("{g}_min"));
        cols.push(format!("{g}_max"));
    }
    cols.join(",")
}

/// Parses the clearance table: `#` comment lines and blank lines are skipped, the first other line is
/// the header, then one row per bore range (empty cells for groups not given). Checks that the rows
/// are contiguous and ascending and that every given group has `0 ≤ min < max`.
fn parse_clearance_table(text: &str) -> Result<Vec<ClearanceRow>, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let header = expected_header();
    match lines.next() {
        Some((_, h)) if h == header => {}
        Some((n, h)) => return Err(format!("line {n}: header '{h}', expected '{header}'")),
        None => return Err("no header".into()),
    }
    let mut rows: Vec<ClearanceRow> = Vec::new();
    for (n, line) in lines {
        let row = parse_clearance_row(n, line, rows.last())?;
        rows.push(row);
    }
    if rows.is_empty() {
        return Err("no rows".into());
    }
    Ok(rows)
}

/// Parses line `n` of the clearance table: a non-empty bore range starting where the row above
/// (`prev`) ends, then each group's `min < max` or two empty cells.
fn parse_clearance_row(
    n: usize,
    line: &str,
    prev: Option<&ClearanceRow>,
) -> Result<ClearanceRow, String> {
    let cells: Vec<&str> = line.split(',').map(str::trim).collect();
    if cells.len() != 12 {
        return Err(format!("line {n}: {} cells, expected 12", cells.len()));
    }
    let num = |c: usize| cell_number(&cells, c, n);
    let (Some(d_over_mm), Some(d_incl_mm)) = (num(0)?, num(1)?) else {
        return Err(format!("line {n}: the bore range needs both ends"));
    };
    if d_incl_mm <= d_over_mm {
        return Err(format!(
            "line {n}: bore range {d_over_mm}–{d_incl_mm} mm is empty"
        ));
    }
    if let Some(prev) = prev {
        if prev.d_incl_mm != d_over_mm {
            return Err(format!(
                "line {n}: starts at {d_over_mm} mm, the row above ends at {} mm",
                prev.d_incl_mm
            ));
        }
    }
    let mut groups = [None; 5];
    for (g, slot) in groups.iter_mut().enumerate() {
        *slot = match (num(2 + 2 * g)?, num(3 + 2 * g)?) {
            (Some(min), Some(max)) if min < max => Some((min, max)),
            (None, None) => None,
            _ => {
                return Err(format!(
                    "line {n}: {} needs min < max, or both cells empty",
                    ISO5753_GROUPS[g]
                ))
            }
        };
    }
    Ok(ClearanceRow {
        d_over_mm,
        d_incl_mm,
        groups,
    })
}

/// Cell `c` of line `n`: `None` when empty, else a finite number ≥ 0.
fn cell_number(cells: &[&str], c: usize, n: usize) -> Result<Option<f64>, String> {
    if cells[c].is_empty() {
        return Ok(None);
    }
    cells[c]
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v >= 0.0)
        .map(Some)
        .ok_or_else(|| {
            format!(
                "line {n}, cell {}: '{}' is not a number ≥ 0",
                c + 1,
                cells[c]
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clearance(bore_mm: f64, group: &str) -> Option<(f64, f64)> {
        let g = ISO5753_GROUPS.iter().position(|&n| n == group).unwrap();
        iso5753_row(bore_mm).unwrap().groups[g]
    }

    #[test]
    fn the_embedded_table_parses_and_spans_2_5_to_100_mm() {
        assert_eq!(iso5753_bore_range_mm(), (2.5, 100.0));
        // Each group's limits grow (weakly) with the bore, and each group starts above the previous
        // group's minimum: a typo in the file (e.g. the 55–60 µm C5 of one source) breaks one of them.
        let t = iso5753_table();
        for w in t.windows(2) {
            for ((name, a), b) in ISO5753_GROUPS.iter().zip(w[0].groups).zip(w[1].groups) {
                if let (Some(a), Some(b)) = (a, b) {
                    assert!(b.0 >= a.0 && b.1 >= a.1, "{name} at {} mm", w[1].d_over_mm);
                }
            }
        }
        for r in t {
            let given: Vec<(f64, f64)> = r.groups.iter().flatten().copied().collect();
            for w in given.windows(2) {
                assert!(
                    w[1].0 > w[0].0 && w[1].1 > w[0].1,
                    "row over {} mm",
                    r.d_over_mm
                );
            }
        }
    }

    #[test]
    fn printed_values_of_three_rows() {
        // 18–24 mm (docs/costs.md §2.3; sources [a], [d], [e] of the data file).
        assert_eq!(clearance(20.0, "C2"), Some((0.0, 10.0)));
        assert_eq!(clearance(20.0, "CN"), Some((5.0, 20.0)));
        assert_eq!(clearance(20.0, "C3"), Some((13.0, 28.0)));
        assert_eq!(clearance(20.0, "C4"), Some((20.0, 36.0)));
        assert_eq!(clearance(20.0, "C5"), Some((28.0, 48.0)));
        // 40–50 mm, printed alike by [a] and [b].
        assert_eq!(clearance(45.0, "CN"), Some((6.0, 23.0)));
        assert_eq!(clearance(45.0, "C4"), Some((30.0, 51.0)));
        // 65–80 mm, printed alike by [a] and [b].
        assert_eq!(clearance(70.0, "C3"), Some((25.0, 51.0)));
        assert_eq!(clearance(70.0, "C5"), Some((65.0, 105.0)));
    }

    #[test]
    fn rows_are_over_incl() {
        // 10 mm is the last bore of 6–10 (C2 0–7), just above it the 10–18 row (C2 0–9).
        assert_eq!(clearance(10.0, "C2"), Some((0.0, 7.0)));
        assert_eq!(clearance(10.000_001, "C2"), Some((0.0, 9.0)));
        assert_eq!(clearance(24.0, "C4"), Some((20.0, 36.0)));
        assert_eq!(clearance(24.5, "C4"), Some((23.0, 41.0)));
        assert_eq!(clearance(100.0, "CN"), Some((12.0, 36.0)));
        // Below 6 mm the table has no C4, C5.
        assert_eq!(clearance(4.0, "C4"), None);
        for outside in [2.5, 1.0, 100.5, f64::NAN] {
            let e = iso5753_row(outside).unwrap_err().to_string();
            assert!(e.contains("2.5 < d ≤ 100 mm"), "{e}");
        }
    }

    #[test]
    fn catalogue_keeps_only_priced_groups_and_refuses_a_missing_group() {
        let cat =
            iso5753_deep_groove(20.0, [None, Some(1.0), Some(1.0), Some(1.15), None]).unwrap();
        assert_eq!(
            cat.grades,
            vec![
                Grade::with_interval("CN", 5.0, 20.0, 1.0),
                Grade::with_interval("C3", 13.0, 28.0, 1.0),
                Grade::with_interval("C4", 20.0, 36.0, 1.15),
            ]
        );
        let e = iso5753_deep_groove(4.0, [None, None, None, Some(1.0), None]).unwrap_err();
        assert!(
            e.to_string()
                .contains("no C4 clearance for bores 2.5 < d ≤ 6 mm"),
            "{e}"
        );
    }

    #[test]
    fn malformed_tables_are_refused_with_their_line() {
        let h = expected_header();
        let cases = [
            (format!("{h}\n"), "no rows"),
            ("d,D\n1,2\n".to_string(), "line 1: header"),
            (format!("{h}\n2.5,6,0,7\n"), "line 2: 4 cells"),
            (format!("{h}\n2.5,6,0,x,,,,,,,,\n"), "line 2, cell 4"),
            (format!("{h}\n2.5,6,7,0,,,,,,,,\n"), "C2 needs min < max"),
            (
                format!("{h}\n2.5,6,0,7,,,,,,,,\n# c\n7,10,0,7,,,,,,,,\n"),
                "line 4: starts at 7",
            ),
        ];
        for (text, needle) in cases {
            let e = parse_clearance_table(&text).unwrap_err();
            assert!(e.contains(needle), "'{e}' lacks '{needle}'");
        }
    }
}
