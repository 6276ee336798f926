//! # geartol — tolerance allocation for gear–bearing drive systems
//!
//! A hub with leaves: the stages `model`, `simulate`, `interval`, `allocate` and `report` import no
//! later stage (`simulate` uses `model`; `interval`, `allocate` and `report` use none of the others),
//! and `study` is the hub that connects them for a study file:
//!
//! ```text
//! study file (TOML) ─► study::Study ─► model::GearBearing (physics) ─► simulate (time series + metrics)
//!       ─► study::evaluation (rayon, cached) ─► interval::Surrogate (bounds, sensitivity)
//!       ─► allocate (min cost s.t. interval bounds ≤ limits; clarabel) ─► report (JSON, SVG/PNG, HTML)
//! ```
//!
//! Units: SI inside the library (m, kg, s, N, rad). Study files and the CLI use engineering units only
//! where the key says so (`half_backlash_um`, `face_width_mm`, rpm), converted once at load.
//!
//! References: Song et al., Sci. Rep. 2025 (the seed paper); Yi et al., MSSP 132 (2019) 18–34;
//! Wu et al., Appl. Math. Model. 37 (2013) (Chebyshev interval method); Sainsot et al., J. Mech. Des.
//! 126 (2004) (fillet foundation).

#![warn(missing_docs)]

pub mod allocate;
pub mod error_kind;
pub mod interval;
pub mod model;
pub mod report;
pub mod simulate;
pub mod study;
pub mod temp_files;

/// The README's Rust blocks (its library example), compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeExamples;
