//! Validation and preparation of figure data: finiteness and length checks, padded axis
//! ranges for degenerate data, and envelope-preserving decimation of long series.

use std::ops::Range;

use super::error::ReportError;

/// Fail with [`ReportError::NonFinite`] naming `series` if any value is NaN or infinite.
pub fn check_finite(series: &str, values: &[f64]) -> Result<(), ReportError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(ReportError::NonFinite {
            series: series.to_string(),
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// Fail if any coordinate of any point is non-finite.
pub fn check_finite_points(series: &str, points: &[(f64, f64)]) -> Result<(), ReportError> {
    match points
        .iter()
        .position(|(x, y)| !x.is_finite() || !y.is_finite())
    {
        Some(index) => {
            let (x, y) = points[index];
            Err(ReportError::NonFinite {
                series: series.to_string(),
                index,
                value: if x.is_finite() { y } else { x },
            })
        }
        None => Ok(()),
    }
}

/// Fail with [`ReportError::LengthMismatch`] unless `values.len() == expected`.
pub fn check_len(
    series: &str,
    values: &[f64],
    reference: &str,
    expected: usize,
) -> Result<(), ReportError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(ReportError::LengthMismatch {
            series: series.to_string(),
            reference: reference.to_string(),
            expected,
            found: values.len(),
        })
    }
}

/// Axis range covering `values` with a 5 % margin each side.
///
/// Empty input gives `0..1`; all-equal values (or a span negligible against the magnitude)
/// are padded by 10 % of the magnitude, or ±1 around zero, so the axis is never empty.
/// Non-finite values are ignored (callers reject them before drawing).
pub fn padded_range(values: impl IntoIterator<Item = f64>) -> Range<f64> {
    padded_range_with(values, 0.05)
}

/// Like [`padded_range`] with a chosen relative margin.
pub fn padded_range_with(values: impl IntoIterator<Item = f64>, margin: f64) -> Range<f64> {
    let (lo, hi) = min_max(values);
    if lo > hi {
        return 0.0..1.0;
    }
    let mag = lo.abs().max(hi.abs());
    let span = hi - lo;
    if span <= mag * 1e-9 || span == 0.0 {
        let mid = 0.5 * (lo + hi);
        let pad = if mid != 0.0 { mid.abs() * 0.1 } else { 1.0 };
        return (mid - pad)..(mid + pad);
    }
    (lo - span * margin)..(hi + span * margin)
}

/// Minimum and maximum of the finite values (`(inf, -inf)` if there are none).
pub fn min_max(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// Widen `r` so that it contains `v`.
pub fn include(r: Range<f64>, v: f64) -> Range<f64> {
    r.start.min(v)..r.end.max(v)
}

/// Index buckets for decimating a series of `n` points to about `2 * buckets` points.
/// Returns `None` when no decimation is needed.
fn buckets(n: usize, buckets: usize) -> Option<Vec<Range<usize>>> {
    if buckets == 0 || n <= 2 * buckets {
        return None;
    }
    Some(
        (0..buckets)
            .map(|b| (b * n / buckets)..((b + 1) * n / buckets))
            .filter(|r| !r.is_empty())
            .collect(),
    )
}

/// Conservative decimation of a band for plotting: per bucket, the band is drawn from the
/// bucket's minimum `lower` to its maximum `upper`, so the shaded envelope never shrinks.
/// Returns `(t, lower, upper)`; unchanged when `t.len() <= 2 * max_buckets`.
pub fn decimate_band(
    t: &[f64],
    lower: &[f64],
    upper: &[f64],
    max_buckets: usize,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let Some(bs) = buckets(t.len(), max_buckets) else {
        return (t.to_vec(), lower.to_vec(), upper.to_vec());
    };
    let mut tt = Vec::with_capacity(2 * bs.len());
    let mut lo = Vec::with_capacity(2 * bs.len());
    let mut hi = Vec::with_capacity(2 * bs.len());
    for r in bs {
        let l = lower[r.clone()]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let u = upper[r.clone()]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        // Hold the bucket's extremes across its whole time span.
        for &ti in [t[r.start], t[r.end - 1]].iter() {
            tt.push(ti);
            lo.push(l);
            hi.push(u);
        }
    }
    (tt, lo, hi)
}

/// Min/max decimation of a line: per bucket keep the minimum and maximum in time order, so
/// peaks survive. Returns the points unchanged when short enough.
pub fn decimate_line(t: &[f64], y: &[f64], max_buckets: usize) -> Vec<(f64, f64)> {
    let Some(bs) = buckets(t.len(), max_buckets) else {
        return t.iter().copied().zip(y.iter().copied()).collect();
    };
    let mut out = Vec::with_capacity(2 * bs.len());
    for r in bs {
        let (mut imin, mut imax) = (r.start, r.start);
        for i in r.clone() {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((t[a], y[a]));
        if b != a {
            out.push((t[b], y[b]));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_never_empty() {
        assert_eq!(padded_range(std::iter::empty()), 0.0..1.0);
        let r = padded_range([5.0, 5.0]);
        assert!(r.start < 5.0 && r.end > 5.0);
        let r = padded_range([0.0, 0.0]);
        assert_eq!(r, -1.0..1.0);
        let r = padded_range([1.0, 3.0]);
        assert!((r.start - 0.9).abs() < 1e-12 && (r.end - 3.1).abs() < 1e-12);
        let r = padded_range([1.0, f64::NAN, 3.0]);
        assert!(r.end > 3.0);
    }

    #[test]
    fn nan_is_named() {
        let e = check_finite("upper", &[1.0, f64::NAN]).unwrap_err();
        assert!(e.to_string().contains("'upper'"), "{e}");
        assert!(e.to_string().contains("index 1"), "{e}");
    }

    #[test]
    fn band_decimation_is_conservative() {
        let n = 10_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let lower: Vec<f64> = t.iter().map(|x| (x * 0.37).sin() - 1.0).collect();
        let upper: Vec<f64> = t.iter().map(|x| (x * 0.37).sin() + 1.0).collect();
        let (tt, lo, hi) = decimate_band(&t, &lower, &upper, 500);
        assert!(tt.len() <= 1000);
        let (gmin, _) = min_max(lower.iter().copied());
        let (_, gmax) = min_max(upper.iter().copied());
        assert_eq!(min_max(lo.iter().copied()).0, gmin);
        assert_eq!(min_max(hi.iter().copied()).1, gmax);
        let line = decimate_line(&t, &upper, 500);
        assert!(line.len() <= 1000);
        assert_eq!(min_max(line.iter().map(|p| p.1)).1, gmax);
    }
}
