//! CSV writers: interval envelopes (`t_s,lower_<unit>,nominal_<unit>,upper_<unit>`) and
//! generic [`Table`]s. Numbers are written with Rust's shortest round-trip formatting.

use super::data::{check_finite, check_len};
use super::error::ReportError;
use super::figures::TimeHistoryData;
use super::html::Table;

/// Make a unit safe for a CSV column name: `µm` → `um`, `m/s^2` → `m_per_s2`, `N·m` → `N_m`.
pub fn unit_token(unit: &str) -> String {
    let mut out = String::new();
    for c in unit.trim().chars() {
        match c {
            'µ' | 'μ' => out.push('u'),
            '/' => out.push_str("_per_"),
            '²' => out.push('2'),
            '³' => out.push('3'),
            '%' => out.push_str("pct"),
            '^' | '[' | ']' | '(' | ')' => {}
            c if c.is_ascii_alphanumeric() => out.push(c),
            _ => {
                if !out.ends_with('_') {
                    out.push('_');
                }
            }
        }
    }
    let out = out.trim_matches('_').to_string();
    if out.is_empty() {
        "1".into()
    } else {
        out
    }
}

/// CSV of an envelope: header `t_s,lower_<unit>,nominal_<unit>,upper_<unit>`, one row per
/// time step. `nominal` may be empty (the column is then left blank). Non-finite values and
/// length mismatches are errors naming the series.
pub fn envelope_csv(
    unit: &str,
    t_s: &[f64],
    lower: &[f64],
    nominal: &[f64],
    upper: &[f64],
) -> Result<String, ReportError> {
    let n = t_s.len();
    check_len("lower", lower, "t_s", n)?;
    check_len("upper", upper, "t_s", n)?;
    if !nominal.is_empty() {
        check_len("nominal", nominal, "t_s", n)?;
    }
    for (name, v) in [
        ("t_s", t_s),
        ("lower", lower),
        ("nominal", nominal),
        ("upper", upper),
    ] {
        check_finite(name, v)?;
    }
    let u = unit_token(unit);
    let mut s = String::with_capacity(40 * (n + 1));
    s.push_str(&format!("t_s,lower_{u},nominal_{u},upper_{u}\n"));
    for i in 0..n {
        let nom = nominal.get(i).map_or(String::new(), |v| v.to_string());
        s.push_str(&format!("{},{},{},{}\n", t_s[i], lower[i], nom, upper[i]));
    }
    Ok(s)
}

/// Envelope CSV of a time-history figure's data.
pub fn time_history_csv(data: &TimeHistoryData, unit: &str) -> Result<String, ReportError> {
    envelope_csv(unit, &data.t, &data.lower, &data.nominal, &data.upper)
}

fn quote(field: &str) -> String {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_string()
    }
}

/// CSV of a table: header row, then rows; numbers in full precision without float noise
/// ([`super::numfmt::clean_in_column`]: `50.00000000000001` → 50, a difference's `4.5e-13` beside
/// values of 16 → 0), text quoted as needed.
pub fn table_csv(table: &Table) -> String {
    let mut s = String::new();
    let line = |cells: Vec<String>| cells.join(",") + "\n";
    if !table.headers.is_empty() {
        s.push_str(&line(table.headers.iter().map(|h| quote(h)).collect()));
    }
    let maxima = table.column_maxima();
    for i in 0..table.rows.len() {
        let row = table.clean_row(i, &maxima);
        s.push_str(&line(row.iter().map(|c| quote(&c.to_plain())).collect()));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_tokens() {
        assert_eq!(unit_token("µm"), "um");
        assert_eq!(unit_token("m/s^2"), "m_per_s2");
        assert_eq!(unit_token("[N]"), "N");
        assert_eq!(unit_token(""), "1");
    }

    #[test]
    fn envelope() {
        let s = envelope_csv("N", &[0.0, 0.5], &[1.0, 2.0], &[1.5, 2.5], &[2.0, 3.0]).unwrap();
        assert_eq!(s, "t_s,lower_N,nominal_N,upper_N\n0,1,1.5,2\n0.5,2,2.5,3\n");
        let e = envelope_csv("N", &[0.0], &[1.0], &[], &[f64::NAN]).unwrap_err();
        assert!(e.to_string().contains("'upper'"));
        assert!(envelope_csv("N", &[0.0], &[1.0, 2.0], &[], &[1.0]).is_err());
    }
}
