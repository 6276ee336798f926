//! Time-varying mesh stiffness k_m(φ, L) of a spur gear pair: the potential energy method (PEM), coupled to
//! the instantaneous centre distance L, plus the square-wave (Yi 2019 / ROSS) and constant alternatives
//! (docs/mesh-stiffness.md; docs/model.md §4 and §9).
//!
//! # Symbols and units
//! E Young's modulus \[Pa\], ν Poisson's ratio [–], B face width \[m\], z tooth count, m module \[m\],
//! α0 standard pressure angle \[rad\], r_b, r_f base and root radius \[m\], r_bore bore radius \[m\],
//! s position of a contact on the line of action measured from the pinion tangent point T1 \[m\],
//! L centre distance \[m\], φ mesh phase (pinion angle modulo θ_m = 2π/z_p) \[rad\]. Stiffnesses in N/m.
//!
//! # Tooth compliances (Yang & Lin 1987; Tian 2004)
//! Per gear, α2 = π/(2z) + inv α0 (half tooth angle on the base circle, independent of L) and, with the
//! integration angle α and S(α) = sin α + (α2 − α) cos α (half tooth thickness / r_b):
//! ```text
//! 1/k_b = ∫_{−α1}^{α2} 3{1 + cos α1[(α2 − α) sin α − cos α]}² (α2 − α) cos α / (2 E B S³) dα
//! 1/k_s = ∫_{−α1}^{α2} 1.2(1 + ν)(α2 − α) cos α cos² α1 / (E B S) dα
//! 1/k_a = ∫_{−α1}^{α2} (α2 − α) cos α sin² α1 / (2 E B S) dα
//! 1/k_h = 4(1 − ν²) / (π E B)                                   (Hertz, load independent)
//! ```
//! The integrals use a fixed n-point Gauss–Legendre rule (`PemSettings::quadrature_points`, default 32;
//! doubling it changes every compliance by ~1e-15 relative, see the tests). The integrand is analytic on the
//! interval; the nearest singularity (S = 0 beyond the tip) is far enough for geometric convergence.
//!
//! # Root circle below the base circle (r_f < r_b, z < 42 for standard teeth)
//! A straight segment of half thickness r_b sin α2 joins the root circle to the base circle:
//! ```text
//! α3 = asin(r_b sin α2 / r_f),   d1 = r_b cos α2 − r_f cos α3
//! Δ(1/k_b) = [(1 − (r_f/r_b) cos α1 cos α3)³ − (1 − cos α1 cos α2)³] / (2 E B cos α1 sin³ α2)
//! Δ(1/k_s) = 1.2(1 + ν) cos² α1 (d1/r_b) / (E B sin α2)
//! Δ(1/k_a) = sin² α1 (d1/r_b) / (2 E B sin α2)
//! ```
//! These follow from U = ∫ M²/(2EI) + 1.2 F_s²/(2GA) + F_a²/(2EA) dx over the segment with
//! M = F(r_b − x cos α1). The project's original design notes printed the shear and axial terms with
//! d1 in metres instead of d1/r_b; that form is dimensionally inconsistent (it changes when the module
//! is scaled), but it is what produced the notes' magnitudes (k_s ≈ 3.9e9, k_a ≈ 1.6e11, mesh
//! 2.2–4.5e8 N/m; see docs/mesh-stiffness.md §3 and §8). It is available as
//! [`RootSegmentForm::NotesScript`]; the default is [`RootSegmentForm::Consistent`].
//!
//! # Fillet foundation (Sainsot, Velex & Duverger, J. Mech. Des. 126 (2004) 748)
//! ```text
//! 1/k_f = cos² α1 / (E B) · { L* (u_f/S_f)² + M* (u_f/S_f) + P* (1 + Q* tan² α1) }
//! X*(h_f, θ_f) = A/θ_f² + B h_f² + C h_f/θ_f + D/θ_f + E h_f + F,   h_f = r_f / r_bore
//! u_f = r_b / cos α1 − r_f cos θ_f,   S_f = 2 r_f θ_f
//! ```
//! valid for 1.4 ≤ h_f ≤ 7: outside, h_f is clamped and a [`PemWarning`] recorded. θ_f (half tooth angle at
//! the root) is either α3 (the simplified tooth's own root, default) or Ma et al. (2014)'s cutter-based
//! θ_f = (1/z)(π/2 + 2 tan α0 (h_a* − ρ*) + 2ρ*/cos α0), ρ* = c*/(1 − sin α0), h_a* = 1, c* = 0.25.
//!
//! # Pair and mesh stiffness, contact kinematics
//! ```text
//! 1/k_pair = 1/k_h + Σ_{p,g} (1/k_b + 1/k_s + 1/k_a + 1/k_f)
//! α1,p = s/r_bp − α2,p,   α1,g = (T1T2(L) − s)/r_bg − α2,g,   T1T2 = sqrt(L² − R²), R = r_bp + r_bg
//! s_A(L) = T1T2 − sqrt(r_ag² − r_bg²),  s_E = sqrt(r_ap² − r_bp²),  p_b = 2π r_bp/z_p,  ε = (s_E − s_A)/p_b
//! s_j = s_A(L) + r_bp φ + j p_b  (j = 0, 1, …),  pair j active iff s_A ≤ s_j ≤ s_E
//! k_m(φ, L) = Σ_active k_pair(s_j, L)
//! ```
//! φ = 0 is the instant a new pair enters at s_A. With n = ⌊ε⌋ there are n + 1 pairs for
//! φ ∈ [0, (ε − n)θ_m] and n pairs for the rest (for 1 < ε < 2: double contact for the first (ε − 1) of each
//! mesh period). The period mean is exact: k̄(L) = (1/p_b) ∫_{s_A}^{s_E} k_pair(s, L) ds.
//!
//! # Table
//! [`MeshStiffnessTable`] samples k_m on a uniform grid in L and, per L node, separately on the (n+1)-pair
//! and the n-pair piece of the period in a normalised coordinate (end samples are one-sided limits). The
//! switch u_s(L) = ε(L) − n and the piece widths are evaluated at lookup from per-cell quadratics through the
//! exact geometry (error ~1e-10 of a period), so bilinear interpolation never smears the contact-switch jump.
//! Defaults (256 phase points, 13 L nodes over L0 − 100 µm … L0 + 500 µm): max relative error against direct
//! evaluation 3.4e-6 everywhere, including next to the jumps; a lookup costs ~11 ns and allocates nothing.
//!
//! # Square wave (Yi et al., MSSP 132 (2019) 18–34, as reproduced in the ROSS package)
//! ```text
//! K = ε0 B E / 18,  ε0 = ε(L0);   double contact (first (ε − 1) of the period): K(1 + 2a(2 − ε))
//! single contact: K(1 − 2a(ε − 1));  ε = ε(L(t)) moves only the duty cycle; the period mean is exactly K
//! ```
//! with amplitude ratio a (default 0.275, i.e. ROSS's 0.55 = 2a).
//!
//! # References
//! Yang & Lin, J. Mech. Trans. Autom. Des. 109 (1987) 189; Tian, MSc thesis, U. Alberta (2004);
//! Sainsot, Velex & Duverger, J. Mech. Des. 126 (2004) 748; Ma et al., Eng. Fail. Anal. (2014), mesh stiffness of
//! cracked spur gears (θ_f, root segment); Yi, Huang, Xiong, Sang, MSSP 132 (2019) 18–34; petrobras/ross (square wave).

mod square_wave;
mod table;
mod tooth;

pub use square_wave::SquareWave;
pub use table::MeshStiffnessTable;
pub use tooth::{PairComponents, ToothComponents};

use crate::model::geometry::{GearPair, GeometryError};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors of the mesh-stiffness models. Each names the field and carries the numbers.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MeshStiffnessError {
    /// A material, tooth or model input out of range.
    #[error("{name} = {value} is out of range ({allowed})")]
    OutOfRange {
        /// The input's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range as text.
        allowed: &'static str,
    },
    /// A count setting out of range.
    #[error("{name} = {value} is out of range ({allowed})")]
    CountOutOfRange {
        /// The input's name.
        name: &'static str,
        /// The value given.
        value: usize,
        /// The allowed range as text.
        allowed: &'static str,
    },
    /// The bore must lie inside the root circle.
    #[error("{name} = {bore_radius_m} m is not smaller than the root radius {root_radius_m} m")]
    BoreNotInsideRoot {
        /// The input's name.
        name: &'static str,
        /// Bore radius, in m.
        bore_radius_m: f64,
        /// Root radius of the wheel, in m.
        root_radius_m: f64,
    },
    /// Tooth tip is pointed or undercut (S ≤ 0 at the tip contact): the PEM integrals diverge.
    #[error("{wheel} tooth is pointed: half-thickness ratio S = {half_thickness_ratio} ≤ 0 at the tip contact (α1 = {alpha1_rad} rad)")]
    PointedTooth {
        /// Which gear of the pair.
        wheel: Wheel,
        /// Tooth half-thickness ratio S at the tip contact (≤ 0 here).
        half_thickness_ratio: f64,
        /// Pressure angle α1 at the tip contact, in rad.
        alpha1_rad: f64,
    },
    /// Contact would run below a base circle at the given centre distance (s_A ≤ 0 or s_E ≥ T1T2).
    #[error("at centre distance {centre_distance_m} m the path of contact [{s_start_m}, {s_end_m}] m leaves (0, T1T2 = {t1t2_m}) m: tip interference; narrow centre_distance_below_m")]
    Interference {
        /// The centre distance at which contact fails, in m.
        centre_distance_m: f64,
        /// Start s_A of the path of contact on the line of action, in m.
        s_start_m: f64,
        /// End s_E of the path of contact on the line of action, in m.
        s_end_m: f64,
        /// Length of the line of action between the base-circle tangent points, T1T2, in m.
        t1t2_m: f64,
    },
    /// The table needs a fixed number of pairs per piece over its centre-distance span.
    #[error("contact ratio runs from {contact_ratio_max} (L = {centre_distance_lo_m} m) to {contact_ratio_min} (L = {centre_distance_hi_m} m): it must stay strictly between n and n + 1 for one integer n ≥ 1; narrow the centre-distance span")]
    ContactRatioSpan {
        /// Smallest contact ratio over the span (at the largest centre distance).
        contact_ratio_min: f64,
        /// Largest contact ratio over the span (at the smallest centre distance).
        contact_ratio_max: f64,
        /// Smallest centre distance of the span, in m.
        centre_distance_lo_m: f64,
        /// Largest centre distance of the span, in m.
        centre_distance_hi_m: f64,
    },
    /// A geometry error (centre distance not larger than R, …).
    #[error(transparent)]
    Geometry(#[from] GeometryError),
}

/// Which gear of the pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Wheel {
    /// The driving wheel (z_p teeth).
    Pinion,
    /// The driven wheel (z_g teeth).
    Gear,
}

impl std::fmt::Display for Wheel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Wheel::Pinion => "pinion",
            Wheel::Gear => "gear",
        })
    }
}

/// A result the caller should show the user (not an error).
#[derive(Debug, Clone, PartialEq)]
pub enum PemWarning {
    /// h_f = r_f / r_bore is outside Sainsot's validity range 1.4–7 and was clamped.
    FilletRatioClamped {
        /// Which gear of the pair.
        wheel: Wheel,
        /// The fillet ratio h_f = r_f / r_bore as computed.
        h_f: f64,
        /// The value used instead (1.4 or 7).
        clamped_to: f64,
    },
}

impl std::fmt::Display for PemWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PemWarning::FilletRatioClamped {
                wheel,
                h_f,
                clamped_to,
            } => write!(
                f,
                "{wheel}: fillet ratio h_f = r_f/r_bore = {h_f:.3} is outside Sainsot's validity range 1.4–7; \
                 clamped to {clamped_to:.3} (check the bore radius)"
            ),
        }
    }
}

/// Half tooth angle at the root θ_f used by the Sainsot fillet term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FilletAngleRule {
    /// θ_f = α3 = asin(r_b sin α2 / r_f): the root of the simplified PEM tooth (default; reproduces the
    /// notes' k_f values 2.9e8 / 6.0e8 / 7.9e8 N/m at h_f = 7 / 3.5 / 2.19).
    #[default]
    Alpha3,
    /// Ma et al. (2014) cutter-based θ_f = (1/z)(π/2 + 2 tan α0 (h_a* − ρ*) + 2ρ*/cos α0) (ROSS uses it).
    MaCutter,
}

/// Form of the shear and axial terms of the straight root segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RootSegmentForm {
    /// d1/r_b (dimensionally consistent, module-invariant; default).
    #[default]
    Consistent,
    /// d1 in metres, as the original design notes printed it; reproduces their numbers
    /// (docs/mesh-stiffness.md §8) but depends on the unit of length (kept for comparison only).
    NotesScript,
}

/// Settings of the potential-energy model and its table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PemSettings {
    /// Phase samples per mesh period, split between the two contact pieces in proportion to their
    /// length at L0 (default 256; 16–65536).
    pub phase_points: usize,
    /// Centre-distance nodes of the table (default 13; 2–1025).
    pub centre_distance_points: usize,
    /// Table span below L0, ΔL_lo ≥ 0 \[m\] (default 100e-6).
    pub centre_distance_below_m: f64,
    /// Table span above L0, ΔL_hi ≥ 0 \[m\] (default 500e-6). ΔL_lo + ΔL_hi must be > 0.
    pub centre_distance_above_m: f64,
    /// Include the Sainsot fillet-foundation compliance (default true).
    pub fillet: bool,
    /// Include the straight segment between root and base circle when r_f < r_b (default true).
    pub root_correction: bool,
    /// θ_f rule for the fillet term (default α3).
    pub fillet_angle: FilletAngleRule,
    /// Shear/axial form of the root segment (default dimensionally consistent).
    pub root_segment_form: RootSegmentForm,
    /// Gauss–Legendre points per tooth integral (default 32; 4–512).
    pub quadrature_points: usize,
}

impl Default for PemSettings {
    fn default() -> Self {
        Self {
            phase_points: 256,
            centre_distance_points: 13,
            centre_distance_below_m: 100e-6,
            centre_distance_above_m: 500e-6,
            fillet: true,
            root_correction: true,
            fillet_angle: FilletAngleRule::Alpha3,
            root_segment_form: RootSegmentForm::Consistent,
            quadrature_points: 32,
        }
    }
}

fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), MeshStiffnessError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(MeshStiffnessError::OutOfRange {
            name,
            value,
            allowed,
        })
    }
}

fn check_count(
    name: &'static str,
    value: usize,
    lo: usize,
    hi: usize,
    allowed: &'static str,
) -> Result<(), MeshStiffnessError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(MeshStiffnessError::CountOutOfRange {
            name,
            value,
            allowed,
        })
    }
}

impl PemSettings {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), MeshStiffnessError> {
        check_count("phase_points", self.phase_points, 16, 65536, "16..=65536")?;
        check_count(
            "centre_distance_points",
            self.centre_distance_points,
            2,
            1025,
            "2..=1025",
        )?;
        check_count(
            "quadrature_points",
            self.quadrature_points,
            4,
            512,
            "4..=512",
        )?;
        check(
            "centre_distance_below_m",
            self.centre_distance_below_m,
            self.centre_distance_below_m >= 0.0,
            ">= 0",
        )?;
        check(
            "centre_distance_above_m",
            self.centre_distance_above_m,
            self.centre_distance_above_m >= 0.0
                && self.centre_distance_above_m + self.centre_distance_below_m > 0.0,
            ">= 0, and below + above > 0",
        )?;
        Ok(())
    }
}

/// Material and tooth-body inputs of the potential energy method (same material for both gears).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToothStiffnessInputs {
    /// Young's modulus E \[Pa\].
    pub youngs_pa: f64,
    /// Poisson's ratio ν [–], 0 < ν < 0.5.
    pub poisson: f64,
    /// Face width B \[m\].
    pub face_width_m: f64,
    /// Pinion bore radius \[m\] (0 < r_bore < r_fp).
    pub bore_radius_p_m: f64,
    /// Gear bore radius \[m\] (0 < r_bore < r_fg).
    pub bore_radius_g_m: f64,
}

impl ToothStiffnessInputs {
    /// Checks each field against the pair's root radii; the error names the field.
    pub fn validate(&self, pair: &GearPair) -> Result<(), MeshStiffnessError> {
        check("youngs_pa", self.youngs_pa, self.youngs_pa > 0.0, "> 0")?;
        check(
            "poisson",
            self.poisson,
            self.poisson > 0.0 && self.poisson < 0.5,
            "0 < ν < 0.5",
        )?;
        check(
            "face_width_m",
            self.face_width_m,
            self.face_width_m > 0.0,
            "> 0",
        )?;
        for (name, bore, root) in [
            ("bore_radius_p_m", self.bore_radius_p_m, pair.r_fp),
            ("bore_radius_g_m", self.bore_radius_g_m, pair.r_fg),
        ] {
            check(name, bore, bore > 0.0, "> 0")?;
            if bore >= root {
                return Err(MeshStiffnessError::BoreNotInsideRoot {
                    name,
                    bore_radius_m: bore,
                    root_radius_m: root,
                });
            }
        }
        Ok(())
    }
}

/// A piece of the mesh cycle: mesh period `period` (φ/θ_m ∈ [period, period + 1)) and whether it is
/// the (n+1)-pair part at its start. k_m is smooth on a piece and jumps between pieces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshPiece {
    /// Period index ⌊φ/θ_m⌋ (a whole number, kept as f64 for the phase arithmetic).
    pub period: f64,
    /// Whether this is the (n+1)-pair part at the start of the period (otherwise the n-pair part).
    pub multi_pair: bool,
}

impl MeshPiece {
    /// The piece that follows: the n-pair part of the same period, or the next period's start.
    pub fn next(self) -> Self {
        if self.multi_pair {
            Self {
                multi_pair: false,
                ..self
            }
        } else {
            Self {
                period: self.period + 1.0,
                multi_pair: true,
            }
        }
    }
}

/// The mesh-stiffness model the dynamics calls (docs/model.md §4, switch `mesh_stiffness`).
#[derive(Debug, Clone, PartialEq)]
pub enum MeshStiffness {
    /// Potential energy method, tabulated in (φ, L).
    PotentialEnergy(std::sync::Arc<MeshStiffnessTable>),
    /// Yi/ROSS square wave.
    SquareWave(SquareWave),
    /// Constant stiffness \[N/m\].
    Constant(f64),
}

impl MeshStiffness {
    /// PEM table from the pair, material inputs and settings.
    ///
    /// Building a table takes milliseconds, and a study evaluates hundreds of points that share the
    /// gear geometry (only masses, backlash or clearances differ), so tables are kept in a small
    /// process-wide cache keyed by exactly these inputs (equal inputs give an identical table).
    pub fn potential_energy(
        pair: &GearPair,
        inputs: &ToothStiffnessInputs,
        settings: &PemSettings,
    ) -> Result<Self, MeshStiffnessError> {
        type Key = (GearPair, ToothStiffnessInputs, PemSettings);
        type Entry = (Key, std::sync::Arc<MeshStiffnessTable>);
        static TABLES: std::sync::Mutex<Vec<Entry>> = std::sync::Mutex::new(Vec::new());
        const KEEP: usize = 16;
        let key: Key = (*pair, *inputs, settings.clone());
        let lock = || TABLES.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, t)) = lock().iter().find(|(k, _)| *k == key) {
            return Ok(Self::PotentialEnergy(t.clone()));
        }
        let table = std::sync::Arc::new(MeshStiffnessTable::new(pair, inputs, settings)?);
        let mut tables = lock();
        if tables.len() >= KEEP {
            tables.remove(0);
        }
        tables.push((key, table.clone()));
        Ok(Self::PotentialEnergy(table))
    }

    /// Yi/ROSS square wave with mean ε(L0) B E / 18 and amplitude ratio a.
    pub fn square_wave(
        pair: &GearPair,
        face_width_m: f64,
        youngs_pa: f64,
        amplitude_ratio: f64,
    ) -> Result<Self, MeshStiffnessError> {
        Ok(Self::SquareWave(SquareWave::new(
            pair,
            face_width_m,
            youngs_pa,
            amplitude_ratio,
        )?))
    }

    /// Yi/ROSS square wave from the PEM inputs (B and E taken from them; the bores are not used).
    pub fn square_wave_from_inputs(
        pair: &GearPair,
        inputs: &ToothStiffnessInputs,
        amplitude_ratio: f64,
    ) -> Result<Self, MeshStiffnessError> {
        Ok(Self::SquareWave(SquareWave::from_inputs(
            pair,
            inputs,
            amplitude_ratio,
        )?))
    }

    /// Constant stiffness equal to the exact PEM period mean at L0, with the warnings of the PEM build.
    pub fn constant_pem_mean(
        pair: &GearPair,
        inputs: &ToothStiffnessInputs,
        settings: &PemSettings,
    ) -> Result<(Self, Vec<PemWarning>), MeshStiffnessError> {
        let table = MeshStiffnessTable::new(pair, inputs, settings)?;
        let k = table.mean_stiffness(pair.centre_distance0_m);
        Ok((Self::Constant(k), table.warnings().to_vec()))
    }

    /// Constant stiffness k > 0 \[N/m\].
    pub fn constant(stiffness_n_per_m: f64) -> Result<Self, MeshStiffnessError> {
        check(
            "mesh_stiffness_n_per_m",
            stiffness_n_per_m,
            stiffness_n_per_m > 0.0,
            "> 0",
        )?;
        Ok(Self::Constant(stiffness_n_per_m))
    }

    /// k_m \[N/m\] at mesh phase φ (pinion angle; any real, wrapped by θ_m) and centre distance L \[m\].
    /// Allocation free; safe to call in the right-hand side.
    #[inline]
    pub fn stiffness(&self, phase_rad: f64, centre_distance_m: f64) -> f64 {
        match self {
            Self::PotentialEnergy(t) => t.stiffness(phase_rad, centre_distance_m),
            Self::SquareWave(s) => s.stiffness(phase_rad, centre_distance_m),
            Self::Constant(k) => *k,
        }
    }

    /// The piece of the mesh cycle at (φ, L), consistent with [`Self::stiffness`] (the constant model
    /// has one endless piece).
    #[inline]
    pub fn piece_at(&self, phase_rad: f64, centre_distance_m: f64) -> MeshPiece {
        match self.piece_split(centre_distance_m) {
            Some((inv_theta_m, u_s)) => {
                let x = phase_rad * inv_theta_m;
                let period = x.floor();
                MeshPiece {
                    period,
                    multi_pair: x - period < u_s,
                }
            }
            None => MeshPiece {
                period: 0.0,
                multi_pair: false,
            },
        }
    }

    /// 1/θ_m and the share u_s of the period with n + 1 pairs, where the stiffness jumps; `None`
    /// for the constant model.
    #[inline]
    fn piece_split(&self, centre_distance_m: f64) -> Option<(f64, f64)> {
        match self {
            Self::PotentialEnergy(t) => Some(t.piece_split(centre_distance_m)),
            Self::SquareWave(s) => Some(s.piece_split(centre_distance_m)),
            Self::Constant(_) => None,
        }
    }

    /// k_m \[N/m\] on `piece`, continued smoothly past its ends: equal to [`Self::stiffness`] wherever
    /// [`Self::piece_at`] gives `piece`. An integrator holds the piece over a step (`simulate::switched_rk`).
    #[inline(always)]
    pub fn stiffness_on(&self, piece: MeshPiece, phase_rad: f64, centre_distance_m: f64) -> f64 {
        match self {
            Self::PotentialEnergy(t) => {
                t.stiffness_on_piece(piece.period, piece.multi_pair, phase_rad, centre_distance_m)
            }
            Self::SquareWave(s) => s.stiffness_on_piece(piece.multi_pair, centre_distance_m),
            Self::Constant(k) => *k,
        }
    }

    /// Guard of `piece`: the distance in mesh periods to its end, ≥ 0 while it holds (+∞ for the
    /// constant model).
    #[inline]
    pub fn piece_guard(&self, piece: MeshPiece, phase_rad: f64, centre_distance_m: f64) -> f64 {
        let Some((inv_theta_m, u_s)) = self.piece_split(centre_distance_m) else {
            return f64::INFINITY;
        };
        let u = phase_rad * inv_theta_m - piece.period;
        if piece.multi_pair {
            u_s - u
        } else {
            1.0 - u
        }
    }

    /// Mean k_m over one mesh period at centre distance L \[N/m\] (exact piecewise integral for PEM).
    pub fn mean_stiffness(&self, centre_distance_m: f64) -> f64 {
        match self {
            Self::PotentialEnergy(t) => t.mean_stiffness(centre_distance_m),
            Self::SquareWave(s) => s.mean_stiffness(centre_distance_m),
            Self::Constant(k) => *k,
        }
    }

    /// Mean k_m over one mesh period, O(1): for PEM interpolated from exact means at the table's
    /// centre distances (within 1e-5 of [`Self::mean_stiffness`]); used inside the statics iterations.
    pub fn mean_stiffness_interpolated(&self, centre_distance_m: f64) -> f64 {
        match self {
            Self::PotentialEnergy(t) => t.mean_stiffness_interpolated(centre_distance_m),
            _ => self.mean_stiffness(centre_distance_m),
        }
    }

    /// Number of tooth pairs in contact (the constant model reports 1).
    #[inline]
    pub fn contact_pairs(&self, phase_rad: f64, centre_distance_m: f64) -> usize {
        match self {
            Self::PotentialEnergy(t) => t.contact_pairs(phase_rad, centre_distance_m),
            Self::SquareWave(s) => s.contact_pairs(phase_rad, centre_distance_m),
            Self::Constant(_) => 1,
        }
    }

    /// Warnings recorded at construction (PEM fillet clamping); empty for the others.
    pub fn warnings(&self) -> &[PemWarning] {
        match self {
            Self::PotentialEnergy(t) => t.warnings(),
            _ => &[],
        }
    }
}

/// Fractional part in [0, 1) of x, for |x| < 2^51 (no int conversion: round to nearest by adding and
/// subtracting 1.5·2^52, then step down where that rounded up). NaN stays NaN.
#[inline(always)]
pub(crate) fn frac(x: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    let r = (x + MAGIC) - MAGIC;
    let fl = if r > x { r - 1.0 } else { r };
    let f = x - fl;
    // x − fl can round to 1.0 for x = −tiny.
    if f >= 1.0 {
        0.0
    } else {
        f
    }
}

#[cfg(test)]
mod tests {
    use super::frac;

    #[test]
    fn frac_wraps_into_unit_interval() {
        for (x, want) in [
            (0.0, 0.0),
            (0.25, 0.25),
            (1.0, 0.0),
            (3.75, 0.75),
            (-0.25, 0.75),
            (-1.0, 0.0),
            (-3.5, 0.5),
            (1e9 + 0.5, 0.5),
            (2.5, 0.5),
            (-2.5, 0.5),
        ] {
            assert_eq!(frac(x), want, "frac({x})");
        }
        assert_eq!(frac(-1e-300), 0.0);
        assert!(frac(f64::NAN).is_nan());
        for k in 0..10_000 {
            let x = (k as f64 - 5000.0) * 0.013_7;
            let f = frac(x);
            assert!((0.0..1.0).contains(&f), "frac({x}) = {f}");
            assert!(((x - f) - (x - f).round()).abs() < 1e-9);
        }
    }
}
