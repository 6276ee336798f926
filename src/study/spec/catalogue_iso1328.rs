//! `catalogue = { iso1328 = { classes = [6, 7, 8] }, costs = { 6 = 3.0, 7 = 2.0, 8 = 1.5 } }`: the
//! ISO 1328 flank tolerance classes of one gear ([`crate::allocate::iso1328`]) as interval grades of
//! one of its accuracy keys, with the gear's module, reference diameter d = z m, face width and
//! pressure angle read from the study's model:
//!
//! | key                                   | grade of class Q            | name                   |
//! |---------------------------------------|-----------------------------|------------------------|
//! | `pinion_runout_um`, `gear_runout_um`   | `[0, F_r(Q)]`               | `ISO 1328-2 class Q`   |
//! | `pinion_flank_te_um`, `gear_flank_te_um` | `[0, ½(f_pt cos α0 + F_α)]` | `ISO 1328-1 class Q`   |
//!
//! Each class needs a price in `costs` and each price a class in `classes` (docs/costs.md §2.5),
//! except on an entry linked to its gear's class by `class_of` ([`super::gear_class`]) whose
//! class is priced on another entry: its grades cost 0 ([`Prices::Elsewhere`]).

use super::source::{Source, StudyError};
use crate::allocate::iso1328::{tolerances, FlankTolerances};
use crate::allocate::{Catalogue, Grade};
use crate::model::ModelParams;
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// `iso1328 = { classes = [...] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Iso1328Spec {
    /// The classes offered, e.g. `[6, 7, 8]`.
    pub classes: Vec<u32>,
}

/// Which gear and which deviation an accuracy key tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Accuracy {
    Runout,
    FlankTe,
}

/// The gear's tooth count.
type Teeth = fn(&ModelParams) -> f64;

/// The keys `iso1328` applies to: (key, the gear's tooth count, what it holds).
const ISO1328_KEYS: [(&str, Teeth, Accuracy); 4] = [
    ("pinion_runout_um", |p| p.pinion_teeth, Accuracy::Runout),
    ("gear_runout_um", |p| p.gear_teeth, Accuracy::Runout),
    ("pinion_flank_te_um", |p| p.pinion_teeth, Accuracy::FlankTe),
    ("gear_flank_te_um", |p| p.gear_teeth, Accuracy::FlankTe),
];

/// The grade of class tolerances `t` for the deviation `what` \[µm\], named as a drawing states it.
fn grade(what: Accuracy, t: &FlankTolerances, pressure_angle_rad: f64, cost: f64) -> Grade {
    match what {
        Accuracy::Runout => Grade::with_interval(
            format!("ISO 1328-2 class {}", t.class),
            0.0,
            t.runout_um,
            cost,
        ),
        Accuracy::FlankTe => Grade::with_interval(
            format!("ISO 1328-1 class {}", t.class),
            0.0,
            t.te_amplitude_um(pressure_angle_rad),
            cost,
        ),
    }
}

type Costs = Spanned<BTreeMap<Spanned<String>, Spanned<f64>>>;

/// The price `costs` gives class `class` (keyed by the class number as text).
fn price_of(costs: &Costs, class: u32) -> Option<f64> {
    costs
        .get_ref()
        .iter()
        .find(|(name, _)| name.get_ref().trim() == class.to_string())
        .map(|(_, c)| *c.get_ref())
}

/// Where an `iso1328` catalogue's class prices are.
#[derive(Debug, Clone, Copy)]
pub enum Prices<'a> {
    /// In its own `costs` (required).
    Given(Option<&'a Costs>),
    /// On another entry of the same gear's class (`class_of`, [`super::gear_class`]): its grades
    /// cost 0 and the class is priced once there.
    Elsewhere,
}

/// Expands `iso1328` with its `prices` for `parameter` of the gear pair in `params`; `key` is the
/// catalogue's dotted path.
pub fn expand(
    src: &Source,
    iso: &Spanned<Iso1328Spec>,
    prices: Prices<'_>,
    parameter: &str,
    params: &ModelParams,
    key: &str,
) -> Result<Catalogue, StudyError> {
    let here = |k: &str| format!("{key}.{k}");
    let Some(&(_, teeth_of, what)) = ISO1328_KEYS.iter().find(|(k, ..)| *k == parameter) else {
        let keys: Vec<&str> = ISO1328_KEYS.iter().map(|(k, ..)| *k).collect();
        return Err(src.error_at(
            &iso.span(),
            &here("iso1328"),
            format!(
                "the ISO 1328 classes give gear runouts and flank deviations; they apply to {}, not {parameter}",
                keys.join(", ")
            ),
        ));
    };
    let costs = match prices {
        Prices::Elsewhere => {
            return Ok(Catalogue::new(class_grades(
                src,
                iso,
                what,
                (teeth_of(params), params),
                key,
                |_| Ok(0.0),
            )?))
        }
        Prices::Given(costs) => costs,
    };
    let Some(costs) = costs.filter(|c| !c.get_ref().is_empty()) else {
        return Err(src.error_at(
            &iso.span(),
            &here("costs"),
            "give the price of each class offered, e.g. costs = { 6 = 3.0, 7 = 2.0 }",
        ));
    };
    let price = |class: u32| {
        price_of(costs, class).ok_or_else(|| {
            src.error_at(
                &costs.span(),
                &here("costs"),
                format!("class {class} is offered in iso1328.classes but has no price in costs"),
            )
        })
    };
    let grades = class_grades(src, iso, what, (teeth_of(params), params), key, price)?;
    every_price_offered(src, iso, costs, &here)?;
    Ok(Catalogue::new(grades))
}

/// Every class priced in `costs` is one of `iso1328.classes`.
fn every_price_offered(
    src: &Source,
    iso: &Spanned<Iso1328Spec>,
    costs: &Costs,
    here: &dyn Fn(&str) -> String,
) -> Result<(), StudyError> {
    let classes = &iso.get_ref().classes;
    match costs
        .get_ref()
        .keys()
        .find(|n| !classes.iter().any(|c| c.to_string() == n.get_ref().trim()))
    {
        Some(name) => Err(src.error_at(
            &name.span(),
            &here(&format!("costs.{}", name.get_ref())),
            format!(
                "'{}' is priced but not a class in iso1328.classes {classes:?}",
                name.get_ref()
            ),
        )),
        None => Ok(()),
    }
}

/// The grade of every offered class for the deviation `what` of the gear with `teeth` teeth,
/// priced by `price`.
fn class_grades(
    src: &Source,
    iso: &Spanned<Iso1328Spec>,
    what: Accuracy,
    (teeth, params): (f64, &ModelParams),
    key: &str,
    price: impl Fn(u32) -> Result<f64, StudyError>,
) -> Result<Vec<Grade>, StudyError> {
    let (m_mm, b_mm) = (params.module * 1e3, params.face_width * 1e3);
    iso.get_ref()
        .classes
        .iter()
        .map(|&class| {
            let cost = price(class)?;
            let t = tolerances(m_mm, teeth * m_mm, b_mm, class)
                .map_err(|e| src.error_at(&iso.span(), &format!("{key}.iso1328.classes"), e))?;
            Ok(grade(what, &t, params.pressure_angle, cost))
        })
        .collect()
}
