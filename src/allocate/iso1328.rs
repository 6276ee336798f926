//! ISO 1328 flank tolerance classes of cylindrical gears: from the module, reference diameter (and
//! face width for the helix) and a class Q, the tolerances of single pitch, total cumulative pitch,
//! total profile, total helix and radial runout \[µm\].
//!
//! **Edition.** The formulas are those of ISO 1328-1:1995 §6 (flank deviations; reproduced
//! identically as GB/T 10095.1-2001, "idt ISO 1328-1") and, for the radial runout, ISO 1328-2:1997
//! Annex B (GB/T 10095.2-2001). ISO 1328-1:2013 changed the formulas (it uses the actual diameter and
//! module instead of range means and adds a linear term in d); it is **not** implemented here.
//! docs/gear-accuracy.md lists the sources and the printed rows the tests check.
//!
//! ```text
//! class-5 values (m, d, b the geometric means of the range holding the gear, mm):
//!   f_pt = 0.3 (m + 0.4 √d) + 4                 single pitch deviation (±)
//!   F_p  = 0.3 m + 1.25 √d + 7                   total cumulative pitch deviation
//!   F_α  = 3.2 √m + 0.22 √d + 0.7               total profile deviation
//!   F_β  = 0.1 √d + 0.63 √b + 4.2               total helix deviation
//!   F_r  = 0.8 F_p = 0.24 m + 1.0 √d + 5.6       radial runout (ISO 1328-2 Annex B)
//! class Q:  T_Q = T_5 · 2^{(Q−5)/2}   (the unrounded class-5 value times the √2 step), Q = 0 … 12
//! rounding: T > 10 µm to the integer µm; 5 ≤ T ≤ 10 µm to 0.5 µm; T < 5 µm to 0.1 µm
//! ranges (over … incl., the first closed):
//!   d: 5, 20, 50, 125, 280, 560, 1000, 1600, 2500, 4000, 6000, 8000, 10000 mm
//!   m: 0.5, 2, 3.5, 6, 10, 16, 25, 40, 70 mm
//!   b: 4, 10, 20, 40, 80, 160, 250, 400, 650, 1000 mm
//! ```

use thiserror::Error;

/// The classes ISO 1328-1 defines, finest first.
pub const ISO1328_CLASSES: std::ops::RangeInclusive<u32> = 0..=12;

/// Reference-diameter range limits of ISO 1328-1:1995 \[mm\].
const DIAMETER_LIMITS_MM: [f64; 13] = [
    5.0, 20.0, 50.0, 125.0, 280.0, 560.0, 1000.0, 1600.0, 2500.0, 4000.0, 6000.0, 8000.0, 10000.0,
];
/// Module range limits \[mm\].
const MODULE_LIMITS_MM: [f64; 9] = [0.5, 2.0, 3.5, 6.0, 10.0, 16.0, 25.0, 40.0, 70.0];
/// Face-width range limits \[mm\].
const FACE_WIDTH_LIMITS_MM: [f64; 10] = [
    4.0, 10.0, 20.0, 40.0, 80.0, 160.0, 250.0, 400.0, 650.0, 1000.0,
];

/// A gear outside the standard's ranges or a class it does not define.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Iso1328Error {
    /// A class outside 0 … 12 (the class given).
    #[error("ISO 1328-1 defines classes 0 to 12, not {0}")]
    Class(u32),
    /// A gear dimension outside the ranges the standard tabulates.
    #[error(
        "{quantity} {value} mm is outside the ISO 1328-1 ranges, which cover {lo} ≤ {quantity} ≤ {hi} mm"
    )]
    OutOfRange {
        /// Which dimension: `module`, `reference diameter` or `face width`.
        quantity: &'static str,
        /// The gear's value, in mm.
        value: f64,
        /// Lower end of the standard's ranges, in mm.
        lo: f64,
        /// Upper end of the standard's ranges, in mm.
        hi: f64,
    },
}

/// The tolerances of one gear in one class \[µm\], rounded as the standard prints them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlankTolerances {
    /// The class Q.
    pub class: u32,
    /// Single pitch deviation limit f_pt (the tolerance is ± f_pt).
    pub single_pitch_um: f64,
    /// Total cumulative pitch deviation F_p.
    pub total_pitch_um: f64,
    /// Total profile deviation F_α.
    pub total_profile_um: f64,
    /// Total helix deviation F_β.
    pub total_helix_um: f64,
    /// Radial runout F_r (total indicated runout of the teeth, ISO 1328-2 Annex B).
    pub runout_um: f64,
}

/// The geometric mean of the range `(lo, hi]` holding `value` (the first range closed).
fn range_mean(value: f64, limits: &[f64], quantity: &'static str) -> Result<f64, Iso1328Error> {
    let (lo, hi) = (limits[0], limits[limits.len() - 1]);
    if !(value >= lo && value <= hi) {
        return Err(Iso1328Error::OutOfRange {
            quantity,
            value,
            lo,
            hi,
        });
    }
    let k = limits[1..]
        .iter()
        .position(|&upper| value <= upper)
        .unwrap_or(limits.len() - 2);
    Ok((limits[k] * limits[k + 1]).sqrt())
}

/// The √2 step from class 5 to class Q: 2^{(Q−5)/2}.
pub fn class_factor(class: u32) -> f64 {
    2f64.powf(0.5 * (class as f64 - 5.0))
}

/// The standard's rounding of a computed tolerance \[µm\].
pub fn round_tolerance(t_um: f64) -> f64 {
    let step = if t_um > 10.0 {
        1.0
    } else if t_um >= 5.0 {
        0.5
    } else {
        0.1
    };
    (t_um / step).round() * step
}

/// The ISO 1328 tolerances of a gear with module `module_mm`, reference diameter `diameter_mm` and
/// face width `face_width_mm` in class `class`.
pub fn tolerances(
    module_mm: f64,
    diameter_mm: f64,
    face_width_mm: f64,
    class: u32,
) -> Result<FlankTolerances, Iso1328Error> {
    if !ISO1328_CLASSES.contains(&class) {
        return Err(Iso1328Error::Class(class));
    }
    let m = range_mean(module_mm, &MODULE_LIMITS_MM, "module")?;
    let sd = range_mean(diameter_mm, &DIAMETER_LIMITS_MM, "reference diameter")?.sqrt();
    let sb = range_mean(face_width_mm, &FACE_WIDTH_LIMITS_MM, "face width")?.sqrt();
    let q = class_factor(class);
    let t = |class5: f64| round_tolerance(class5 * q);
    Ok(FlankTolerances {
        class,
        single_pitch_um: t(0.3 * (m + 0.4 * sd) + 4.0),
        total_pitch_um: t(0.3 * m + 1.25 * sd + 7.0),
        total_profile_um: t(3.2 * m.sqrt() + 0.22 * sd + 0.7),
        total_helix_um: t(0.1 * sd + 0.63 * sb + 4.2),
        runout_um: t(0.24 * m + sd + 5.6),
    })
}

impl FlankTolerances {
    /// The gear's share of the static transmission error amplitude e_a \[µm\] (docs/gear-accuracy.md §3):
    /// half the peak-to-peak error its flanks can put on the line of action, a base pitch deviation
    /// f_pt cos α0 plus the total profile deviation F_α, `½ (f_pt cos α0 + F_α)`.
    pub fn te_amplitude_um(&self, pressure_angle_rad: f64) -> f64 {
        0.5 * (self.single_pitch_um * pressure_angle_rad.cos() + self.total_profile_um)
    }

    /// The geometric eccentricity of the pitch circle implied by the runout: e = F_r / 2 \[µm\].
    pub fn eccentricity_um(&self) -> f64 {
        0.5 * self.runout_um
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Printed rows of ISO 1328-1:1995 Tables 1 (f_pt), 2 (F_p), 3 (F_α) and ISO 1328-2:1997
    /// Table B.1 (F_r), as reproduced in GB/T 10095.1-2001 / GB/T 10095.2-2001 (see
    /// docs/gear-accuracy.md §2 for how they were obtained): (m, d, class) → (f_pt, F_p, F_α, F_r).
    const PRINTED: [(f64, f64, u32, [f64; 4]); 8] = [
        // 2 < m ≤ 3.5, 20 < d ≤ 50
        (3.0, 40.0, 5, [5.5, 15.0, 7.0, 12.0]),
        (3.0, 40.0, 6, [7.5, 21.0, 10.0, 17.0]),
        (3.0, 40.0, 7, [11.0, 30.0, 14.0, 24.0]),
        (3.0, 40.0, 8, [15.0, 42.0, 20.0, 34.0]),
        // 2 < m ≤ 3.5, 50 < d ≤ 125
        (3.0, 100.0, 5, [6.0, 19.0, 8.0, 15.0]),
        (3.0, 100.0, 6, [8.5, 27.0, 11.0, 21.0]),
        (3.0, 100.0, 7, [12.0, 38.0, 16.0, 30.0]),
        (3.0, 100.0, 8, [17.0, 53.0, 22.0, 43.0]),
    ];

    #[test]
    fn the_formulas_reproduce_the_printed_rows() {
        for (m, d, q, want) in PRINTED {
            let t = tolerances(m, d, 20.0, q).unwrap();
            let got = [
                t.single_pitch_um,
                t.total_pitch_um,
                t.total_profile_um,
                t.runout_um,
            ];
            assert_eq!(got, want, "m = {m} mm, d = {d} mm, class {q}");
        }
    }

    #[test]
    fn a_range_is_over_lower_including_upper() {
        // d = 50 belongs to 20 < d ≤ 50, d = 50.001 to 50 < d ≤ 125.
        let a = tolerances(3.0, 50.0, 20.0, 6).unwrap();
        let b = tolerances(3.0, 50.001, 20.0, 6).unwrap();
        assert_eq!(a.single_pitch_um, 7.5);
        assert_eq!(b.single_pitch_um, 8.5);
        // The first range is closed: d = 5 and m = 0.5 are in the standard.
        assert!(tolerances(0.5, 5.0, 4.0, 5).is_ok());
    }

    #[test]
    fn classes_step_by_root_two_before_rounding() {
        for q in 1..=12 {
            assert!((class_factor(q) / class_factor(q - 1) - 2f64.sqrt()).abs() < 1e-12);
        }
        assert_eq!(round_tolerance(10.6), 11.0);
        assert_eq!(round_tolerance(7.73), 7.5);
        assert_eq!(round_tolerance(4.87), 4.9);
    }

    #[test]
    fn outside_the_ranges_is_an_error_naming_the_quantity() {
        let e = tolerances(80.0, 100.0, 20.0, 6).unwrap_err().to_string();
        assert!(e.contains("module 80 mm"), "{e}");
        let e = tolerances(3.0, 4.0, 20.0, 6).unwrap_err().to_string();
        assert!(e.contains("reference diameter 4 mm"), "{e}");
        assert_eq!(
            tolerances(3.0, 100.0, 20.0, 13).unwrap_err(),
            Iso1328Error::Class(13)
        );
    }

    #[test]
    fn the_te_share_combines_base_pitch_and_profile() {
        let t = tolerances(3.0, 100.0, 20.0, 6).unwrap();
        let a = 20f64.to_radians();
        assert!((t.te_amplitude_um(a) - 0.5 * (8.5 * a.cos() + 11.0)).abs() < 1e-12);
        assert_eq!(t.eccentricity_um(), 10.5);
    }
}
