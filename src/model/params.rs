//! Model parameters (paper Table 1 as read in docs/model.md §7), switches, presets and the parameter-key
//! registry shared by `--set`, study files and toleranced parameters.
//!
//! Every field is SI. Study files and the CLI name parameters by *keys* that carry their engineering unit
//! (`half_backlash_um`, `face_width_mm`, …); [`PARAMETERS`] lists each key with its unit, its SI scale, its
//! allowed range and a doc line. A value is converted once, at [`ModelParams::set`].
//!
//! Presets ([`Preset`], docs/model.md §9):
//! - `song2025`: Table 1 with module 10 mm, potential-energy mesh stiffness, Hertz ball bearings with the
//!   calibrated K_b = 5e9 N/m^1.5 (Table 1 prints 2e8; see docs/model.md §7), δ0 = 30 µm, J ∝ m.
//! - `yi2019`: Yi et al. (2019) as reproduced by the ROSS package: linear supports 1e8 N/m, square-wave
//!   stiffness, B = 30 mm, E = 200 GPa, mesh phase from the nominal rotation.
//! - `song2025-table2`: the linear modal model that reproduces Table 2: constant k_m = 5.1845e8 N/m,
//!   isotropic supports 2e9 N/m (pinion) and 1e8 N/m (gear).

use serde::{Deserialize, Serialize};
use std::fmt;
use thiserror::Error;

/// How the mesh force's generalised direction is formed (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshGradient {
    /// g = ∇δ ∓ ∇b including the dependence of ψ, α, β and b on the centre positions (default).
    Full,
    /// g = (sin ψ, cos ψ, r_bp, −sin ψ, −cos ψ, −r_bg): ψ and b frozen in the gradient.
    Frozen,
}

/// Which time-varying mesh stiffness model is used (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshStiffnessModel {
    /// Potential-energy stiffness from the tooth geometry (Hertz, bending, shear and
    /// axial-compression compliances and the fillet foundation), varying with the mesh position
    /// (docs/model.md §4).
    PotentialEnergy,
    /// Square wave between single- and double-contact stiffness (ROSS, Yi et al. 2019).
    SquareWave,
    /// Constant stiffness `constant_mesh_stiffness` (the linear modal model of Table 2).
    Constant,
}

/// How the gears are supported (docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SupportModel {
    /// Deep-groove ball bearings with radial clearance and rotating cage (eq 12).
    HertzBall,
    /// Isotropic linear spring–dampers per gear.
    Linear,
}

/// Whether the polar moment of inertia follows the mass (J = m r_gyr², docs/model.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InertiaScaling {
    /// J stays at the given value whatever the mass.
    Fixed,
    /// J scales with the mass: J = J_given · m / m_given (docs/model.md §8).
    WithMass,
}

/// Where the mesh phase (and hence k_m(t)) is read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshPhase {
    /// From the actual pinion angle θ_p(t).
    Actual,
    /// From the nominal rotation ω_p t (as ROSS does).
    Nominal,
}

/// All model parameters, SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelParams {
    /// Pinion tooth count z_p [-].
    pub pinion_teeth: f64,
    /// Gear tooth count z_g [-].
    pub gear_teeth: f64,
    /// Module m \[m\].
    pub module: f64,
    /// Standard pressure angle α0 \[rad\].
    pub pressure_angle: f64,
    /// Face width B \[m\].
    pub face_width: f64,
    /// Young's modulus E \[Pa\].
    pub youngs_modulus: f64,
    /// Poisson's ratio ν [-].
    pub poisson_ratio: f64,
    /// Nominal centre distance L0 \[m\].
    pub centre_distance: f64,
    /// Bore (hub) radius of both gear bodies, for the fillet foundation \[m\].
    pub bore_radius: f64,
    /// Static transmission error amplitude e_a \[m\]; e(t) = e_a sin(z_p ω_p t).
    pub static_te_amplitude: f64,
    /// Pinion and gear masses \[kg\].
    pub pinion_mass: f64,
    /// Gear mass, in kg.
    pub gear_mass: f64,
    /// Pinion and gear polar moments of inertia [kg m²], given at the masses `*_inertia_mass`.
    pub pinion_inertia: f64,
    /// Gear polar moment of inertia, in kg m², given at `gear_inertia_mass`.
    pub gear_inertia: f64,
    /// The masses at which the inertias were given \[kg\] (used when J scales with m).
    pub pinion_inertia_mass: f64,
    /// Gear mass at which `gear_inertia` was given, in kg.
    pub gear_inertia_mass: f64,
    /// Mesh damping ratio ξ_m [-] (eq 14).
    pub mesh_damping_ratio: f64,
    /// Torques T = T_o + T_a sin(ω t) \[N m\] on the pinion (driving) and the gear (load).
    pub pinion_torque_mean: f64,
    /// Pinion torque amplitude T_a, in N m.
    pub pinion_torque_amplitude: f64,
    /// Gear (load) torque mean T_o, in N m.
    pub gear_torque_mean: f64,
    /// Gear (load) torque amplitude T_a, in N m.
    pub gear_torque_amplitude: f64,
    /// Initial half normal backlash b0 \[m\].
    pub half_backlash: f64,
    /// Gravitational acceleration g \[m/s²\], acting along −y.
    pub gravity: f64,
    /// Mass-centre eccentricities ρ \[m\] and their phases φ0 \[rad\] (eq 9).
    pub pinion_eccentricity: f64,
    /// Gear mass-centre eccentricity ρ_g, in m.
    pub gear_eccentricity: f64,
    /// Pinion unbalance phase φ_p0, in rad.
    pub pinion_unbalance_phase: f64,
    /// Gear unbalance phase φ_g0, in rad.
    pub gear_unbalance_phase: f64,
    /// Radial runouts F_r of the pinion and gear pitch circles \[m\] (total indicated runout; the
    /// pitch-circle centre is F_r/2 off the axis) and their phases φ0 \[rad\] (docs/model.md §2.1).
    #[serde(default)]
    pub pinion_runout: f64,
    /// Gear radial runout F_r,g (total indicated), in m.
    #[serde(default)]
    pub gear_runout: f64,
    /// Phase of the pinion's pitch-circle offset at t = 0 from the line of centres, in rad.
    #[serde(default)]
    pub pinion_runout_phase: f64,
    /// Phase of the gear's pitch-circle offset at t = 0 from the line of centres, in rad.
    #[serde(default)]
    pub gear_runout_phase: f64,
    /// The pinion's and gear's shares of the static transmission error amplitude \[m\]: the model's
    /// e_a is `static_te_amplitude + pinion_flank_te + gear_flank_te` (docs/gear-accuracy.md §3).
    #[serde(default)]
    pub pinion_flank_te: f64,
    /// Gear's share of the static transmission error amplitude, in m.
    #[serde(default)]
    pub gear_flank_te: f64,
    /// Bearing inner and outer raceway radii r_i, r_o \[m\] (cage speed ω_c = ω r_i/(r_i + r_o)).
    pub bearing_inner_radius: f64,
    /// Outer raceway radius r_o, in m.
    pub bearing_outer_radius: f64,
    /// Number of balls N_b [-].
    pub ball_count: f64,
    /// Viscous support damping c_b on x and y of each gear \[N s/m\].
    pub bearing_damping: f64,
    /// Hertz contact stiffness per ball K_b \[N/m^1.5\].
    pub hertz_stiffness: f64,
    /// Radial clearance δ0 of the pinion and gear bearings \[m\].
    pub pinion_bearing_clearance: f64,
    /// Radial clearance δ0 of the gear bearing, in m.
    pub gear_bearing_clearance: f64,
    /// Linear support stiffness per axis \[N/m\] (support = linear).
    pub pinion_support_stiffness: f64,
    /// Linear support stiffness of the gear per axis, in N/m (support = linear).
    pub gear_support_stiffness: f64,
    /// Mesh stiffness for mesh_stiffness = constant \[N/m\].
    pub constant_mesh_stiffness: f64,
    /// Square-wave amplitude ratio a: single/double-contact jump = 2a·K (ROSS: 0.275).
    pub square_wave_amplitude_ratio: f64,
    /// How the mesh force's generalised direction is formed.
    pub mesh_gradient: MeshGradient,
    /// Which time-varying mesh stiffness model is used.
    pub mesh_stiffness: MeshStiffnessModel,
    /// How the gears are supported (ball bearings or linear springs).
    pub support: SupportModel,
    /// Whether the polar moments of inertia follow the masses.
    pub inertia_scaling: InertiaScaling,
    /// Where the mesh phase is read from (actual or nominal pinion angle).
    pub mesh_phase: MeshPhase,
}

/// Errors in naming or setting parameters.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ParamError {
    /// The preset name is not one of the three known presets.
    #[error("unknown preset '{0}' (known: song2025, yi2019, song2025-table2)")]
    UnknownPreset(String),
    /// A key that is neither a parameter nor a switch.
    #[error("unknown parameter key '{key}'{hint}")]
    UnknownKey {
        /// The key as given.
        key: String,
        /// A " (did you mean ...)" suggestion or a pointer to `geartol presets`.
        hint: String,
    },
    /// A numeric value outside the key's allowed range.
    #[error("parameter {key} = {} is out of range: allowed {allowed} {unit}", short_number(*.value))]
    OutOfRange {
        /// The parameter key.
        key: String,
        /// The value given, in the key's unit.
        value: f64,
        /// The allowed range as text, in the key's unit.
        allowed: String,
        /// The key's unit.
        unit: &'static str,
    },
    /// A parameter value that does not parse as a number.
    #[error("parameter {key}: '{value}' is not a number")]
    NotANumber {
        /// The parameter key.
        key: String,
        /// The text given.
        value: String,
    },
    /// A switch value that is not one of the switch's choices.
    #[error("parameter {key}: '{value}' is not one of {allowed}")]
    BadChoice {
        /// The switch key.
        key: String,
        /// The text given.
        value: String,
        /// The allowed choices, `|`-separated.
        allowed: &'static str,
    },
    /// A switch given as a number: switches take text.
    #[error(
        "'{key}' is a model switch: give one of {allowed} as text, e.g. {key} = \"{example}\""
    )]
    SwitchNeedsText {
        /// The switch key.
        key: String,
        /// The allowed choices, `|`-separated.
        allowed: &'static str,
        /// The first allowed choice, for the hint.
        example: String,
    },
    /// A `--set` argument without `=` (the argument as given).
    #[error("bad --set argument '{0}': expected KEY=VALUE")]
    BadAssignment(String),
    /// Parameters that are each in range but inconsistent together (the message says which).
    #[error("{0}")]
    Inconsistent(String),
}

/// A number as text: plain decimals, but scientific notation for very small or large magnitudes
/// (1e-300 rather than 300 digits).
fn short_number(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e16).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A named preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// Song et al. 2025 Table 1 with the calibrated Hertz ball bearings (`song2025`).
    Song2025,
    /// Yi et al. 2019 as reproduced by ROSS: linear supports, square-wave stiffness (`yi2019`).
    Yi2019,
    /// The linear modal model that reproduces Song et al. 2025 Table 2 (`song2025-table2`).
    Song2025Table2,
}

impl Preset {
    /// Every preset, in the order `geartol presets` lists them.
    pub const ALL: [Preset; 3] = [Preset::Song2025, Preset::Yi2019, Preset::Song2025Table2];

    /// The preset's name as written in study files and `--preset`.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Song2025 => "song2025",
            Preset::Yi2019 => "yi2019",
            Preset::Song2025Table2 => "song2025-table2",
        }
    }

    /// A one-line description for `geartol presets`.
    pub fn description(self) -> &'static str {
        match self {
            Preset::Song2025 => "Song et al. 2025 Table 1 (module 10 mm, PEM stiffness, Hertz ball bearings, K_b 5e9 calibrated, δ0 30 µm)",
            Preset::Yi2019 => "Yi et al. 2019 as in ROSS (linear supports 1e8 N/m, square-wave stiffness, B 30 mm, E 200 GPa)",
            Preset::Song2025Table2 => "linear modal model reproducing Table 2 (k_m 5.1845e8 N/m, supports 2e9/1e8 N/m)",
        }
    }

    /// Typical operating speed for the preset \[rpm\].
    pub fn default_speed_rpm(self) -> f64 {
        1000.0
    }

    /// Looks a preset up by its name; an unknown name is an error listing the known ones.
    pub fn from_name(name: &str) -> Result<Self, ParamError> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| ParamError::UnknownPreset(name.to_string()))
    }

    /// The preset's full parameter set (SI units).
    pub fn params(self) -> ModelParams {
        let song = ModelParams::song2025();
        match self {
            Preset::Song2025 => song,
            Preset::Yi2019 => ModelParams {
                face_width: 0.030,
                youngs_modulus: 200e9,
                support: SupportModel::Linear,
                pinion_support_stiffness: 1e8,
                gear_support_stiffness: 1e8,
                mesh_stiffness: MeshStiffnessModel::SquareWave,
                mesh_phase: MeshPhase::Nominal,
                inertia_scaling: InertiaScaling::Fixed,
                ..song
            },
            Preset::Song2025Table2 => ModelParams {
                support: SupportModel::Linear,
                pinion_support_stiffness: 2e9,
                gear_support_stiffness: 1e8,
                mesh_stiffness: MeshStiffnessModel::Constant,
                constant_mesh_stiffness: 5.1845e8,
                ..song
            },
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl ModelParams {
    /// Song et al. 2025, Table 1 as read in docs/model.md §7.
    pub fn song2025() -> Self {
        Self {
            pinion_teeth: 20.0,
            gear_teeth: 20.0,
            module: 0.010,
            pressure_angle: 20f64.to_radians(),
            face_width: 0.022,
            youngs_modulus: 206e9,
            poisson_ratio: 0.3,
            centre_distance: 0.200,
            bore_radius: 0.03345,
            static_te_amplitude: 20e-6,
            pinion_mass: 6.57,
            gear_mass: 6.57,
            pinion_inertia: 0.0365,
            gear_inertia: 0.0365,
            pinion_inertia_mass: 6.57,
            gear_inertia_mass: 6.57,
            mesh_damping_ratio: 0.07,
            pinion_torque_mean: 300.0,
            pinion_torque_amplitude: 100.0,
            gear_torque_mean: 300.0,
            gear_torque_amplitude: 100.0,
            half_backlash: 50e-6,
            gravity: 9.85,
            pinion_eccentricity: 0.0,
            gear_eccentricity: 0.0,
            pinion_unbalance_phase: 0.0,
            gear_unbalance_phase: 0.0,
            pinion_runout: 0.0,
            gear_runout: 0.0,
            pinion_runout_phase: 0.0,
            gear_runout_phase: 0.0,
            pinion_flank_te: 0.0,
            gear_flank_te: 0.0,
            bearing_inner_radius: 0.010,
            bearing_outer_radius: 0.0235,
            ball_count: 10.0,
            bearing_damping: 512.64,
            hertz_stiffness: 5e9,
            pinion_bearing_clearance: 30e-6,
            gear_bearing_clearance: 30e-6,
            pinion_support_stiffness: 1e8,
            gear_support_stiffness: 1e8,
            constant_mesh_stiffness: 5.1845e8,
            square_wave_amplitude_ratio: 0.275,
            mesh_gradient: MeshGradient::Full,
            mesh_stiffness: MeshStiffnessModel::PotentialEnergy,
            support: SupportModel::HertzBall,
            inertia_scaling: InertiaScaling::WithMass,
            mesh_phase: MeshPhase::Actual,
        }
    }

    /// The model's static TE amplitude e_a \[m\]: the pair's own plus the pinion's and gear's flank shares.
    pub fn te_amplitude(&self) -> f64 {
        self.static_te_amplitude + self.pinion_flank_te + self.gear_flank_te
    }

    /// Effective pinion inertia [kg m²] (scaled with mass when `inertia_scaling = with-mass`).
    pub fn pinion_inertia_effective(&self) -> f64 {
        match self.inertia_scaling {
            InertiaScaling::Fixed => self.pinion_inertia,
            InertiaScaling::WithMass => {
                self.pinion_inertia * self.pinion_mass / self.pinion_inertia_mass
            }
        }
    }

    /// Effective gear inertia [kg m²].
    pub fn gear_inertia_effective(&self) -> f64 {
        match self.inertia_scaling {
            InertiaScaling::Fixed => self.gear_inertia,
            InertiaScaling::WithMass => self.gear_inertia * self.gear_mass / self.gear_inertia_mass,
        }
    }

    /// Reads a numeric parameter by key (engineering unit of the key).
    pub fn get(&self, key: &str) -> Result<f64, ParamError> {
        let spec = ParamSpec::find(key)?;
        Ok((spec.get)(self) / spec.scale)
    }

    /// Sets a numeric parameter by key (value in the key's unit), checking its range.
    pub fn set(&mut self, key: &str, value: f64) -> Result<(), ParamError> {
        if let Some(sw) = SWITCHES.iter().find(|s| s.key == key) {
            return Err(ParamError::SwitchNeedsText {
                key: key.to_string(),
                allowed: sw.allowed,
                example: sw
                    .allowed
                    .split('|')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .to_string(),
            });
        }
        let spec = ParamSpec::find(key)?;
        spec.check(value)?;
        (spec.set)(self, value * spec.scale);
        Ok(())
    }

    /// Sets a parameter or switch from text (`--set KEY=VALUE`).
    pub fn set_text(&mut self, key: &str, value: &str) -> Result<(), ParamError> {
        if let Some(sw) = SWITCHES.iter().find(|s| s.key == key) {
            return (sw.set)(self, value.trim()).map_err(|()| ParamError::BadChoice {
                key: key.to_string(),
                value: value.to_string(),
                allowed: sw.allowed,
            });
        }
        let spec = ParamSpec::find(key)?;
        let v: f64 = value.trim().parse().map_err(|_| ParamError::NotANumber {
            key: spec.key.to_string(),
            value: value.to_string(),
        })?;
        self.set(spec.key, v)
    }

    /// Applies `KEY=VALUE` assignments in order.
    pub fn apply_assignments<S: AsRef<str>>(&mut self, sets: &[S]) -> Result<(), ParamError> {
        for s in sets {
            let s = s.as_ref();
            let (k, v) = s
                .split_once('=')
                .ok_or_else(|| ParamError::BadAssignment(s.to_string()))?;
            self.set_text(k.trim(), v)?;
        }
        Ok(())
    }

    /// Checks every numeric parameter against its range (for values built in code or deserialised).
    pub fn validate(&self) -> Result<(), ParamError> {
        for spec in PARAMETERS {
            if spec.group {
                continue;
            }
            spec.check((spec.get)(self) / spec.scale)?;
        }
        if self.bearing_outer_radius <= self.bearing_inner_radius {
            return Err(ParamError::Inconsistent(format!(
                "bearing_outer_radius_mm = {} must exceed bearing_inner_radius_mm = {}",
                self.bearing_outer_radius * 1e3,
                self.bearing_inner_radius * 1e3
            )));
        }
        Ok(())
    }
}

/// Relative round-off admitted at an inclusive bound by [`ParamSpec::check`]: 8 ulps.
pub const BOUND_ROUNDOFF: f64 = 8.0 * f64::EPSILON;

/// One numeric parameter key.
pub struct ParamSpec {
    /// Study-file / `--set` key, with its unit in the name.
    pub key: &'static str,
    /// Unit of the key's value.
    pub unit: &'static str,
    /// SI value = key value × scale.
    pub scale: f64,
    /// Allowed range in the key's unit: (min, max, min exclusive).
    pub min: f64,
    /// Upper end of the allowed range, in the key's unit (inclusive).
    pub max: f64,
    /// Whether the lower end `min` is excluded from the range.
    pub min_exclusive: bool,
    /// What the parameter is.
    pub doc: &'static str,
    /// A group key sets several fields (e.g. both bearing clearances); `get` reads the first.
    pub group: bool,
    /// Reads the key's value from the parameters, in SI units.
    pub get: fn(&ModelParams) -> f64,
    /// Writes an SI value to the field (or fields, for a group key).
    pub set: fn(&mut ModelParams, f64),
}

impl ParamSpec {
    /// Looks a key up; an unknown key is an error with a did-you-mean hint.
    pub fn find(key: &str) -> Result<&'static ParamSpec, ParamError> {
        PARAMETERS.iter().find(|p| p.key == key).ok_or_else(|| {
            let hint = did_you_mean(
                key,
                PARAMETERS
                    .iter()
                    .map(|p| p.key)
                    .chain(SWITCHES.iter().map(|s| s.key)),
            )
            .map(|k| format!(" (did you mean '{k}'?)"))
            .unwrap_or_else(|| " (see `geartol presets` for every key)".to_string());
            ParamError::UnknownKey {
                key: key.to_string(),
                hint,
            }
        })
    }

    /// Checks a value in the key's unit. Inclusive bounds admit a relative round-off of
    /// [`BOUND_ROUNDOFF`] (a few ulps): a documented bound converted to SI and back
    /// (1000 µm → 1e-3 m → 1000.0000000000001 µm) is still the bound.
    pub fn check(&self, value: f64) -> Result<(), ParamError> {
        let slack = |b: f64| b.abs() * BOUND_ROUNDOFF;
        let lo_ok = if self.min_exclusive {
            value > self.min
        } else {
            value >= self.min - slack(self.min)
        };
        if value.is_finite() && lo_ok && value <= self.max + slack(self.max) {
            Ok(())
        } else {
            Err(ParamError::OutOfRange {
                key: self.key.to_string(),
                value,
                allowed: self.allowed(),
                unit: self.unit,
            })
        }
    }

    /// The allowed range as text, e.g. "(0, 1000]".
    pub fn allowed(&self) -> String {
        format!(
            "{}{}, {}]",
            if self.min_exclusive { "(" } else { "[" },
            short_number(self.min),
            short_number(self.max)
        )
    }
}

/// The candidate closest to a misspelled `word`, if it is a typo of it: within a third of its
/// length of edits (at least 2), never an unrelated word.
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|k| (edit_distance(k, word), k))
        .min()
        .filter(|&(d, k)| d > 0 && d <= (k.chars().count() / 3).max(2))
        .map(|(_, k)| k)
}

/// Levenshtein distance, for "did you mean" hints.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

macro_rules! param {
    ($key:literal, $unit:literal, $scale:expr, $min:expr, $max:expr, $excl:expr, $doc:literal, $field:ident) => {
        ParamSpec {
            key: $key,
            unit: $unit,
            scale: $scale,
            min: $min,
            max: $max,
            min_exclusive: $excl,
            doc: $doc,
            group: false,
            get: |p| p.$field,
            set: |p, v| p.$field = v,
        }
    };
}

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Every numeric parameter key. Ranges are physical plausibility limits, not design advice: the
/// lower bounds exclude values no gear drive has (a 1e-300 kg pinion, a 1e-6 N/m mesh) while
/// admitting micro and plastic gears (module 0.05 mm, 1 g, E 0.1 GPa, stiffnesses from 1e3 N/m).
/// Both ends are inclusive up to round-off (see [`ParamSpec::check`]).
pub static PARAMETERS: &[ParamSpec] = &[
    param!(
        "pinion_teeth",
        "-",
        1.0,
        8.0,
        500.0,
        false,
        "pinion tooth count z_p",
        pinion_teeth
    ),
    param!(
        "gear_teeth",
        "-",
        1.0,
        8.0,
        2000.0,
        false,
        "gear tooth count z_g",
        gear_teeth
    ),
    param!(
        "module_mm",
        "mm",
        1e-3,
        0.05,
        100.0,
        false,
        "module m",
        module
    ),
    param!(
        "pressure_angle_deg",
        "deg",
        DEG,
        10.0,
        35.0,
        false,
        "standard pressure angle α0",
        pressure_angle
    ),
    param!(
        "face_width_mm",
        "mm",
        1e-3,
        0.1,
        2000.0,
        false,
        "face width B",
        face_width
    ),
    param!(
        "youngs_modulus_gpa",
        "GPa",
        1e9,
        0.1,
        1000.0,
        false,
        "Young's modulus E",
        youngs_modulus
    ),
    param!(
        "poisson_ratio",
        "-",
        1.0,
        0.0,
        0.499,
        true,
        "Poisson's ratio ν",
        poisson_ratio
    ),
    param!(
        "centre_distance_mm",
        "mm",
        1e-3,
        0.1,
        1e5,
        false,
        "nominal centre distance L0",
        centre_distance
    ),
    param!(
        "bore_radius_mm",
        "mm",
        1e-3,
        0.01,
        1e4,
        false,
        "bore radius of the gear bodies (fillet foundation)",
        bore_radius
    ),
    param!(
        "static_te_amplitude_um",
        "µm",
        1e-6,
        0.0,
        1000.0,
        false,
        "static transmission error amplitude e_a",
        static_te_amplitude
    ),
    param!(
        "pinion_mass_kg",
        "kg",
        1.0,
        1e-3,
        1e5,
        false,
        "pinion mass m_p",
        pinion_mass
    ),
    param!(
        "gear_mass_kg",
        "kg",
        1.0,
        1e-3,
        1e5,
        false,
        "gear mass m_g",
        gear_mass
    ),
    param!(
        "pinion_inertia_kg_m2",
        "kg m²",
        1.0,
        1e-9,
        1e5,
        false,
        "pinion polar inertia J_p (at pinion_inertia_mass_kg)",
        pinion_inertia
    ),
    param!(
        "gear_inertia_kg_m2",
        "kg m²",
        1.0,
        1e-9,
        1e5,
        false,
        "gear polar inertia J_g (at gear_inertia_mass_kg)",
        gear_inertia
    ),
    param!(
        "pinion_inertia_mass_kg",
        "kg",
        1.0,
        1e-3,
        1e5,
        false,
        "mass at which J_p is given (J ∝ m when inertia_scaling = with-mass)",
        pinion_inertia_mass
    ),
    param!(
        "gear_inertia_mass_kg",
        "kg",
        1.0,
        1e-3,
        1e5,
        false,
        "mass at which J_g is given",
        gear_inertia_mass
    ),
    param!(
        "mesh_damping_ratio",
        "-",
        1.0,
        0.0,
        1.0,
        false,
        "mesh damping ratio ξ_m (eq 14)",
        mesh_damping_ratio
    ),
    param!(
        "pinion_torque_mean_n_m",
        "N m",
        1.0,
        -1e6,
        1e6,
        false,
        "mean driving torque T_o1",
        pinion_torque_mean
    ),
    param!(
        "pinion_torque_amplitude_n_m",
        "N m",
        1.0,
        0.0,
        1e6,
        false,
        "driving torque amplitude T_a1",
        pinion_torque_amplitude
    ),
    param!(
        "gear_torque_mean_n_m",
        "N m",
        1.0,
        -1e6,
        1e6,
        false,
        "mean load torque T_o2",
        gear_torque_mean
    ),
    param!(
        "gear_torque_amplitude_n_m",
        "N m",
        1.0,
        0.0,
        1e6,
        false,
        "load torque amplitude T_a2",
        gear_torque_amplitude
    ),
    param!(
        "half_backlash_um",
        "µm",
        1e-6,
        0.0,
        5000.0,
        false,
        "initial half normal backlash b0",
        half_backlash
    ),
    param!(
        "gravity_m_s2",
        "m/s²",
        1.0,
        0.0,
        100.0,
        false,
        "gravitational acceleration g (along −y)",
        gravity
    ),
    param!(
        "pinion_eccentricity_um",
        "µm",
        1e-6,
        0.0,
        1e4,
        false,
        "pinion mass-centre eccentricity ρ_p",
        pinion_eccentricity
    ),
    param!(
        "gear_eccentricity_um",
        "µm",
        1e-6,
        0.0,
        1e4,
        false,
        "gear mass-centre eccentricity ρ_g",
        gear_eccentricity
    ),
    param!(
        "pinion_unbalance_phase_deg",
        "deg",
        DEG,
        -360.0,
        360.0,
        false,
        "pinion unbalance phase φ_p0",
        pinion_unbalance_phase
    ),
    param!(
        "gear_unbalance_phase_deg",
        "deg",
        DEG,
        -360.0,
        360.0,
        false,
        "gear unbalance phase φ_g0",
        gear_unbalance_phase
    ),
    param!(
        "pinion_runout_um",
        "µm",
        1e-6,
        0.0,
        1e4,
        false,
        "pinion radial runout F_r,p (pitch-circle centre F_r/2 off the axis)",
        pinion_runout
    ),
    param!(
        "gear_runout_um",
        "µm",
        1e-6,
        0.0,
        1e4,
        false,
        "gear radial runout F_r,g (pitch-circle centre F_r/2 off the axis)",
        gear_runout
    ),
    param!(
        "pinion_runout_phase_deg",
        "deg",
        DEG,
        -360.0,
        360.0,
        false,
        "phase of the pinion's pitch-circle offset at t = 0, from the line of centres",
        pinion_runout_phase
    ),
    param!(
        "gear_runout_phase_deg",
        "deg",
        DEG,
        -360.0,
        360.0,
        false,
        "phase of the gear's pitch-circle offset at t = 0, from the line of centres",
        gear_runout_phase
    ),
    param!(
        "pinion_flank_te_um",
        "µm",
        1e-6,
        0.0,
        1000.0,
        false,
        "pinion's share of the static TE amplitude (added to e_a)",
        pinion_flank_te
    ),
    param!(
        "gear_flank_te_um",
        "µm",
        1e-6,
        0.0,
        1000.0,
        false,
        "gear's share of the static TE amplitude (added to e_a)",
        gear_flank_te
    ),
    param!(
        "bearing_inner_radius_mm",
        "mm",
        1e-3,
        0.1,
        1e4,
        false,
        "inner raceway radius r_i",
        bearing_inner_radius
    ),
    param!(
        "bearing_outer_radius_mm",
        "mm",
        1e-3,
        0.1,
        1e4,
        false,
        "outer raceway radius r_o",
        bearing_outer_radius
    ),
    param!(
        "ball_count",
        "-",
        1.0,
        3.0,
        100.0,
        false,
        "number of balls N_b",
        ball_count
    ),
    param!(
        "bearing_damping_n_s_per_m",
        "N s/m",
        1.0,
        0.0,
        1e8,
        false,
        "support viscous damping c_b",
        bearing_damping
    ),
    param!(
        "hertz_stiffness_n_per_m1_5",
        "N/m^1.5",
        1.0,
        1e5,
        1e13,
        false,
        "Hertz contact stiffness per ball K_b",
        hertz_stiffness
    ),
    ParamSpec {
        key: "bearing_clearance_um",
        unit: "µm",
        scale: 1e-6,
        min: 0.0,
        max: 1000.0,
        min_exclusive: false,
        doc: "radial clearance δ0 of both bearings (sets pinion and gear)",
        group: true,
        get: |p| p.pinion_bearing_clearance,
        set: |p, v| {
            p.pinion_bearing_clearance = v;
            p.gear_bearing_clearance = v;
        },
    },
    param!(
        "pinion_bearing_clearance_um",
        "µm",
        1e-6,
        0.0,
        1000.0,
        false,
        "radial clearance δ0 of the pinion bearing",
        pinion_bearing_clearance
    ),
    param!(
        "gear_bearing_clearance_um",
        "µm",
        1e-6,
        0.0,
        1000.0,
        false,
        "radial clearance δ0 of the gear bearing",
        gear_bearing_clearance
    ),
    param!(
        "pinion_support_stiffness_n_per_m",
        "N/m",
        1.0,
        1e3,
        1e13,
        false,
        "linear support stiffness of the pinion (support = linear)",
        pinion_support_stiffness
    ),
    param!(
        "gear_support_stiffness_n_per_m",
        "N/m",
        1.0,
        1e3,
        1e13,
        false,
        "linear support stiffness of the gear (support = linear)",
        gear_support_stiffness
    ),
    param!(
        "constant_mesh_stiffness_n_per_m",
        "N/m",
        1.0,
        1e3,
        1e13,
        false,
        "mesh stiffness when mesh_stiffness = constant",
        constant_mesh_stiffness
    ),
    param!(
        "square_wave_amplitude_ratio",
        "-",
        1.0,
        0.0,
        0.49,
        false,
        "square-wave amplitude ratio (jump = 2a K)",
        square_wave_amplitude_ratio
    ),
];

/// One switch key (text-valued).
pub struct SwitchSpec {
    /// Study-file / `--set` key.
    pub key: &'static str,
    /// The allowed values, `|`-separated (e.g. `full | frozen`).
    pub allowed: &'static str,
    /// What the switch selects.
    pub doc: &'static str,
    /// Reads the switch's current value as text.
    pub get: fn(&ModelParams) -> &'static str,
    /// Sets the switch from text; `Err(())` for a value not in `allowed`.
    pub set: fn(&mut ModelParams, &str) -> Result<(), ()>,
}

/// Every model switch (docs/model.md).
pub static SWITCHES: &[SwitchSpec] = &[
    SwitchSpec {
        key: "mesh_gradient",
        allowed: "full | frozen",
        doc: "generalised mesh-force direction: full gradient of δ ∓ b, or frozen ψ and b",
        get: |p| match p.mesh_gradient {
            MeshGradient::Full => "full",
            MeshGradient::Frozen => "frozen",
        },
        set: |p, v| {
            p.mesh_gradient = match v {
                "full" => MeshGradient::Full,
                "frozen" => MeshGradient::Frozen,
                _ => return Err(()),
            };
            Ok(())
        },
    },
    SwitchSpec {
        key: "mesh_stiffness",
        allowed: "potential-energy | square-wave | constant",
        doc: "time-varying mesh stiffness model",
        get: |p| match p.mesh_stiffness {
            MeshStiffnessModel::PotentialEnergy => "potential-energy",
            MeshStiffnessModel::SquareWave => "square-wave",
            MeshStiffnessModel::Constant => "constant",
        },
        set: |p, v| {
            p.mesh_stiffness = match v {
                "potential-energy" => MeshStiffnessModel::PotentialEnergy,
                "square-wave" => MeshStiffnessModel::SquareWave,
                "constant" => MeshStiffnessModel::Constant,
                _ => return Err(()),
            };
            Ok(())
        },
    },
    SwitchSpec {
        key: "support",
        allowed: "hertz-ball | linear",
        doc: "gear supports: ball bearings with clearance (eq 12) or linear spring–dampers",
        get: |p| match p.support {
            SupportModel::HertzBall => "hertz-ball",
            SupportModel::Linear => "linear",
        },
        set: |p, v| {
            p.support = match v {
                "hertz-ball" => SupportModel::HertzBall,
                "linear" => SupportModel::Linear,
                _ => return Err(()),
            };
            Ok(())
        },
    },
    SwitchSpec {
        key: "inertia_scaling",
        allowed: "fixed | with-mass",
        doc: "whether J follows the mass (J = m r_gyr²)",
        get: |p| match p.inertia_scaling {
            InertiaScaling::Fixed => "fixed",
            InertiaScaling::WithMass => "with-mass",
        },
        set: |p, v| {
            p.inertia_scaling = match v {
                "fixed" => InertiaScaling::Fixed,
                "with-mass" => InertiaScaling::WithMass,
                _ => return Err(()),
            };
            Ok(())
        },
    },
    SwitchSpec {
        key: "mesh_phase",
        allowed: "actual | nominal",
        doc: "mesh phase from the actual pinion angle or the nominal rotation ω t",
        get: |p| match p.mesh_phase {
            MeshPhase::Actual => "actual",
            MeshPhase::Nominal => "nominal",
        },
        set: |p, v| {
            p.mesh_phase = match v {
                "actual" => MeshPhase::Actual,
                "nominal" => MeshPhase::Nominal,
                _ => return Err(()),
            };
            Ok(())
        },
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip_in_their_units() {
        let mut p = ModelParams::song2025();
        p.set("half_backlash_um", 60.0).unwrap();
        assert!((p.half_backlash - 60e-6).abs() < 1e-18);
        assert!((p.get("half_backlash_um").unwrap() - 60.0).abs() < 1e-12);
        p.set("bearing_clearance_um", 25.0).unwrap();
        assert_eq!(p.gear_bearing_clearance, p.pinion_bearing_clearance);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn bad_keys_and_values_name_the_key() {
        let mut p = ModelParams::song2025();
        let e = p.set("pinion_mass_kg", -1.0).unwrap_err();
        assert!(e.to_string().contains("pinion_mass_kg"), "{e}");
        let e = p.set_text("half_backlash", "50").unwrap_err();
        assert!(
            e.to_string().contains("did you mean 'half_backlash_um'"),
            "{e}"
        );
        let e = p.set_text("support", "rubber").unwrap_err();
        assert!(e.to_string().contains("hertz-ball"), "{e}");
    }

    #[test]
    fn every_key_is_unique() {
        let mut keys: Vec<_> = PARAMETERS.iter().map(|p| p.key).collect();
        keys.extend(SWITCHES.iter().map(|s| s.key));
        let n = keys.len();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), n);
    }

    /// Every key's documented bounds (as `presets` prints them) are accepted by `--set` and, read
    /// back after the conversion to SI, by `ParamSpec::check` (what `validate` applies); values a
    /// little outside are refused.
    #[test]
    fn documented_bounds_are_inclusive_up_to_round_off() {
        for spec in PARAMETERS {
            let mut ends = vec![spec.max];
            if !spec.min_exclusive {
                ends.push(spec.min);
            }
            for end in ends {
                let text = format!("{end}");
                let mut p = ModelParams::song2025();
                p.set_text(spec.key, &text)
                    .unwrap_or_else(|e| panic!("--set {}={text}: {e}", spec.key));
                let back = p.get(spec.key).unwrap();
                spec.check(back)
                    .unwrap_or_else(|e| panic!("{} read back as {back}: {e}", spec.key));
                assert!(spec.check(end).is_ok());
            }
            let above = spec.max + spec.max.abs().max(1.0) * 1e-9;
            assert!(spec.check(above).is_err(), "{} = {above}", spec.key);
            let below = spec.min - spec.min.abs().max(1.0) * 1e-9;
            assert!(spec.check(below).is_err(), "{} = {below}", spec.key);
        }
        // The case reported: 1000 µm → 1000.0000000000001 after the round trip through metres.
        let mut p = ModelParams::song2025();
        p.set("bearing_clearance_um", 1000.0).unwrap();
        p.validate().unwrap();
    }

    /// The presets' values lie inside the (tightened) ranges; absurd ones do not.
    #[test]
    fn ranges_are_physical() {
        for preset in Preset::ALL {
            preset.params().validate().unwrap();
        }
        let mut p = ModelParams::song2025();
        for (key, absurd) in [
            ("pinion_mass_kg", 1e-300),
            ("gear_inertia_kg_m2", 1e-300),
            ("module_mm", 1e-300),
            ("constant_mesh_stiffness_n_per_m", 1e-6),
            ("pinion_support_stiffness_n_per_m", 1e-6),
            ("hertz_stiffness_n_per_m1_5", 1e-6),
            ("youngs_modulus_gpa", 1e-9),
        ] {
            let e = p.set(key, absurd).unwrap_err();
            assert!(e.to_string().contains(key), "{e}");
        }
    }
}
