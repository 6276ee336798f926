//! A toleranced parameter in drawing terms (`[[allocation.tolerances]]` keys `label`, `round_to`,
//! `current`), validated:
//!
//! - `label`: the name the drawing gives the feature (`"Pinion mass"`, `"Backlash (normal)"`),
//!   1 … [`MAX_LABEL`] characters, no control characters; the report's call-outs use it.
//! - `round_to`: the drawing precision of the half-width, in the key's unit (`0.05` kg: call-outs
//!   in steps of 0.05); finite, > 0 and at most `t_max`. Continuous tolerances and processes only
//!   (a catalogue grade is already a drawing value). Without it the call-out precision defaults to
//!   two significant digits.
//! - `current`: the tolerance on today's drawing — a half-width in the key's unit for a continuous
//!   tolerance (inside `t_min … t_max`, where its cost model is defined), a grade name for a
//!   catalogue, or a process name for processes (that process at its loosest half-width).
//!
//! Rounding the allocated design to `round_to` and pricing and verifying `current` need true-model
//! runs in the allocation workflow; this module only reads and checks the keys.

use super::schema::{CurrentSpec, Source, StudyError, ToleranceSpec};
use crate::model::params::did_you_mean;
use serde::Serialize;

/// Longest `label` (characters).
pub const MAX_LABEL: usize = 80;

/// The tolerance on the current drawing.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Current {
    /// A half-width, in the key's unit.
    HalfWidth(f64),
    /// A catalogue grade's name.
    Grade(String),
    /// A process's name.
    Process(String),
}

/// The drawing keys of one tolerance, validated.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Drawing {
    /// The drawing's name of the feature, e.g. `Pinion mass`.
    pub label: Option<String>,
    /// The drawing precision of the half-width, in the key's unit.
    pub round_to: Option<f64>,
    /// The tolerance on the current drawing.
    pub current: Option<Current>,
}

/// How the tolerance is bought, as far as the drawing keys care: a continuous range, the names of
/// a catalogue's grades, or each process's name with its range.
pub enum Bought<'a> {
    /// A continuous range of half-widths.
    Continuous {
        /// Smallest half-width, in the key's unit.
        t_min: f64,
        /// Largest half-width, in the key's unit.
        t_max: f64,
    },
    /// The names of a catalogue's grades.
    Grades(Vec<&'a str>),
    /// Each process's name with its half-width range (t_min, t_max), in the key's unit.
    Processes(Vec<(&'a str, f64, f64)>),
}

/// Reads and checks `label`, `round_to` and `current` of entry `t` (`here` names a key of it).
pub fn drawing(
    src: &Source,
    t: &ToleranceSpec,
    here: &dyn Fn(&str) -> String,
    bought: &Bought,
) -> Result<Drawing, StudyError> {
    let label = match &t.label {
        None => None,
        Some(l) => {
            let text = l.get_ref().trim();
            let n = text.chars().count();
            if n == 0 || n > MAX_LABEL || text.chars().any(char::is_control) {
                return Err(src.error_at(
                    &l.span(),
                    &here("label"),
                    format!("give the drawing's name of the feature: 1 … {MAX_LABEL} characters, no control characters"),
                ));
            }
            Some(text.to_string())
        }
    };
    Ok(Drawing {
        label,
        round_to: round_to(src, t, here, bought)?,
        current: current(src, t, here, bought)?,
    })
}

fn round_to(
    src: &Source,
    t: &ToleranceSpec,
    here: &dyn Fn(&str) -> String,
    bought: &Bought,
) -> Result<Option<f64>, StudyError> {
    let Some(r) = &t.round_to else {
        return Ok(None);
    };
    let v = *r.get_ref();
    let widest = match bought {
        Bought::Continuous { t_max, .. } => *t_max,
        Bought::Processes(ps) => ps.iter().map(|p| p.2).fold(0.0, f64::max),
        Bought::Grades(_) => {
            return Err(src.error_at(
                &r.span(),
                &here("round_to"),
                "a catalogue grade is already a drawing value: drop `round_to`",
            ))
        }
    };
    if !(v.is_finite() && v > 0.0 && v <= widest) {
        return Err(src.error_at(
            &r.span(),
            &here("round_to"),
            format!("the drawing precision must be > 0 and at most the widest half-width {widest} (got {v})"),
        ));
    }
    Ok(Some(v))
}

fn current(
    src: &Source,
    t: &ToleranceSpec,
    here: &dyn Fn(&str) -> String,
    bought: &Bought,
) -> Result<Option<Current>, StudyError> {
    let Some(c) = &t.current else {
        return Ok(None);
    };
    let err = |m: String| Err(src.error_at(&c.span(), &here("current"), m));
    match (c.get_ref(), bought) {
        (CurrentSpec::HalfWidth(h), Bought::Continuous { t_min, t_max }) => {
            if h.is_finite() && (*t_min..=*t_max).contains(h) {
                Ok(Some(Current::HalfWidth(*h)))
            } else {
                err(format!("the current half-width must lie in t_min … t_max = {t_min} … {t_max}, where the cost model is defined (got {h})"))
            }
        }
        (CurrentSpec::Name(n), Bought::Grades(names)) => known(n, names)
            .map(|_| Some(Current::Grade(n.clone())))
            .or_else(|m| err(format!("no grade '{n}' in the catalogue{m}"))),
        (CurrentSpec::Name(n), Bought::Processes(ps)) => {
            let names: Vec<&str> = ps.iter().map(|p| p.0).collect();
            known(n, &names)
                .map(|_| Some(Current::Process(n.clone())))
                .or_else(|m| err(format!("no process '{n}'{m}")))
        }
        (CurrentSpec::HalfWidth(_), _) => {
            err("give the current grade or process by its name (a string)".into())
        }
        (CurrentSpec::Name(_), Bought::Continuous { .. }) => {
            err("give the current half-width as a number in the key's unit".into())
        }
    }
}

/// `Ok` if `name` is one of `names`, else the hint to append to the message.
fn known(name: &str, names: &[&str]) -> Result<(), String> {
    if names.contains(&name) {
        return Ok(());
    }
    Err(match did_you_mean(name, names.iter().copied()) {
        Some(s) => format!(" (did you mean '{s}'?); known: {}", names.join(", ")),
        None => format!("; known: {}", names.join(", ")),
    })
}
