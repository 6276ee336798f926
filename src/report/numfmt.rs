//! Number formatting shared by tables, tick labels and value annotations.

/// Format `x` to `sig` significant digits (at least 1).
///
/// Fixed notation for magnitudes in `[1e-4, 10^max(sig,6))`, scientific (`1.23e-5`)
/// otherwise. Zero is `0`, NaN is `NaN`, infinities are `inf` / `-inf`. Trailing zeros are
/// kept: they carry the stated precision (`format_sig(2.0, 3) == "2.00"`).
pub fn format_sig(x: f64, sig: usize) -> String {
    let sig = sig.clamp(1, 17);
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    // Round in scientific notation first so the exponent reflects the rounded value
    // (9.9996 to 3 digits is 10.0, exponent 1).
    let sci = format!("{:.*e}", sig - 1, x);
    let exp: i32 = sci
        .rsplit_once('e')
        .and_then(|(_, e)| e.parse().ok())
        .unwrap_or(0);
    let upper = (sig as i32).max(6);
    if (-4..upper).contains(&exp) {
        let decimals = (sig as i32 - 1 - exp).max(0) as usize;
        format!("{:.*}", decimals, x)
    } else {
        sci
    }
}

/// [`format_sig`] without trailing zeros after the decimal point (`1000.00` → `1000`,
/// `0.1500` → `0.15`); scientific notation keeps its mantissa as is.
pub fn format_short(x: f64, sig: usize) -> String {
    let s = format_sig(x, sig);
    if s.contains('e') || !s.contains('.') {
        return s;
    }
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Format an axis tick value given the span of the axis: enough decimals to tell ticks apart,
/// no floating-point noise (`0.30000000000000004` → `0.3`).
pub fn format_tick(v: f64, span: f64) -> String {
    if !v.is_finite() {
        return format_sig(v, 3);
    }
    let span = span.abs();
    let mag = v.abs().max(span);
    if mag == 0.0 || !span.is_finite() || span == 0.0 {
        return format_sig(v, 3);
    }
    if !(1e-3..1e6).contains(&mag) {
        // Very large or very small: scientific with enough digits to separate ticks.
        let digits = ((mag / span).log10().ceil() as i32 + 2).clamp(2, 8) as usize;
        return format_sig(v, digits);
    }
    // Ticks are about span/10 apart; show one digit below that.
    let decimals = (1 - (span / 10.0).log10().floor() as i32).clamp(0, 10) as usize;
    let s = format!("{:.*}", decimals, v);
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Below this share of a table column's largest magnitude a value is the rounding residue of a
/// difference of nearly equal numbers (`2560 − 2560 = 4.5e-13` Hz beside changes of 16 Hz; f64
/// carries about 16 digits, and a bound or share is a few operations deep), not a result: tables
/// show it as 0 ([`clean_in_column`]).
pub const COLUMN_NOISE_SHARE: f64 = 1e-11;

/// A run of this many nines or zeros inside a number's shortest decimal, after its first
/// significant digit, marks the digits from the run on as noise: they change the value by less
/// than 10⁻⁷ of it (`0.2999999999935009` kg, a half-width the optimiser returned at its bound
/// `t_max = 0.3` to 2·10⁻¹¹; `50.00000000000001`, the last bit of a sum). No result of the tool is
/// known to 10⁻⁷ relative (verification tolerances, quadrature and integrator errors are larger),
/// so [`clean_in_column`] rounds such a number before the run ([`round_before_noise_run`]).
pub const NOISE_RUN: usize = 8;

/// `x` with its float noise removed, for a table (HTML or its CSV): 0 when `|x|` is below
/// [`COLUMN_NOISE_SHARE`] of its column's largest magnitude `column_max`; else the decimal of at
/// most 15 significant digits when that is within the last few bits of `x` and has at most 12
/// digits (`50.00000000000001` → 50, `0.30000000000000004` → 0.3); else, when its decimal carries
/// a run of [`NOISE_RUN`] nines or zeros, `x` rounded before the run (`0.2999999999935009` → 0.3);
/// else `x` as it is (`0.17653003297363698` keeps all 17 digits: full precision).
pub fn clean_in_column(x: f64, column_max: f64) -> f64 {
    if !x.is_finite() {
        return x;
    }
    if x.abs() < COLUMN_NOISE_SHARE * column_max {
        return 0.0;
    }
    let rounded: f64 = format!("{x:.14e}").parse().unwrap_or(x);
    let digits = significant_digits(rounded);
    let close = (rounded - x).abs() <= 8.0 * f64::EPSILON * x.abs();
    round_before_noise_run(if close && digits <= 12 { rounded } else { x })
}

/// `x` rounded to the significant digits before the first run of [`NOISE_RUN`] nines or zeros in
/// its shortest decimal (`0.2999999999935009` → 0.3, `123.000000004` → 123); `x` itself when it has
/// no such run or is an integer (an integer below 2⁵³ is exact: a count, never noise).
pub fn round_before_noise_run(x: f64) -> f64 {
    if !x.is_finite() || x.fract() == 0.0 {
        return x;
    }
    let digits = mantissa_digits(x);
    let runs = ["0", "9"].map(|d| digits.find(&d.repeat(NOISE_RUN)));
    let Some(at) = runs.into_iter().flatten().min() else {
        return x;
    };
    let keep = at.max(1);
    format!("{:.*e}", keep - 1, x).parse().unwrap_or(x)
}

/// The digits of `x`'s shortest round-trip decimal mantissa (`0.25` → `25`).
fn mantissa_digits(x: f64) -> String {
    let s = format!("{:e}", x.abs());
    let mantissa = s.split('e').next().unwrap_or("");
    mantissa.chars().filter(char::is_ascii_digit).collect()
}

/// Significant digits of `x`'s shortest round-trip decimal.
fn significant_digits(x: f64) -> usize {
    mantissa_digits(x).len()
}

/// The largest finite magnitude of each column of numbers (0 for a column without any).
pub fn column_maxima<'a>(rows: impl IntoIterator<Item = &'a [Option<f64>]>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for row in rows {
        if out.len() < row.len() {
            out.resize(row.len(), 0.0);
        }
        for (m, v) in out.iter_mut().zip(row) {
            if let Some(v) = v.filter(|v| v.is_finite()) {
                *m = m.max(v.abs());
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(format_sig(0.0, 3), "0");
        assert_eq!(format_sig(1234.5678, 3), "1235");
        assert_eq!(format_sig(12.345, 3), "12.3");
        assert_eq!(format_sig(2.0, 3), "2.00");
        assert_eq!(format_sig(9.9996, 3), "10.0");
        assert_eq!(format_sig(-0.012345, 2), "-0.012");
        assert_eq!(format_sig(1.5e-7, 3), "1.50e-7");
        assert_eq!(format_sig(6.02e23, 3), "6.02e23");
        assert_eq!(format_sig(f64::NAN, 3), "NaN");
        assert_eq!(format_sig(f64::NEG_INFINITY, 3), "-inf");
    }

    #[test]
    fn ticks() {
        assert_eq!(format_tick(0.30000000000000004, 1.0), "0.3");
        assert_eq!(format_tick(250.0, 1000.0), "250");
        assert_eq!(format_tick(-0.0, 1.0), "0");
        assert_eq!(format_tick(1.25, 0.5), "1.25");
        assert_eq!(format_tick(2.5e-6, 1e-5), "2.5e-6");
    }

    #[test]
    fn float_noise_is_cleaned_and_full_precision_kept() {
        assert_eq!(clean_in_column(50.00000000000001, 50.0), 50.0);
        assert_eq!(clean_in_column(30.000000000000004, 30.0), 30.0);
        assert_eq!(clean_in_column(0.1 + 0.2, 1.0), 0.3);
        assert_eq!(clean_in_column(4.547473508864641e-13, 16.5), 0.0);
        // a real value keeps every digit, and a small value in a column of small values stays
        assert_eq!(
            clean_in_column(0.17653003297363698, 1.0),
            0.17653003297363698
        );
        assert_eq!(clean_in_column(4.5e-13, 1e-12), 4.5e-13);
        assert_eq!(clean_in_column(-2.073e-8, 1e-5), -2.073e-8);
        // an optimiser's answer at its bound, and a run of zeros: rounded before the run
        assert_eq!(clean_in_column(0.2999999999935009, 12.0), 0.3);
        assert_eq!(clean_in_column(-0.2999999999935009, 12.0), -0.3);
        assert_eq!(round_before_noise_run(123.000000004), 123.0);
        assert_eq!(round_before_noise_run(0.9999999991), 1.0);
        assert_eq!(round_before_noise_run(1.29999999991), 1.3);
        // seven nines are not a run; integers (counts) stay
        assert_eq!(round_before_noise_run(0.2999999912), 0.2999999912);
        assert_eq!(round_before_noise_run(1000000001.0), 1000000001.0);
        assert_eq!(round_before_noise_run(26.66666666681109), 26.66666666681109);
        let rows = [vec![Some(1.0), None], vec![Some(-3.0), Some(2.0)]];
        assert_eq!(column_maxima(rows.iter().map(|r| &r[..])), vec![3.0, 2.0]);
    }
}
