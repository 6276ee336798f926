//! `class_of = "pinion"` on an `[[allocation.tolerances]]` entry: the entries of one gear that
//! buy **one** ISO 1328 accuracy class together, as a drawing calls it up ("Pinion: ISO 1328-1
//! class 6"), instead of a flank class and a runout class chosen apart.
//!
//! ```toml
//! [[allocation.tolerances]]
//! parameter = "pinion_flank_te_um"
//! class_of = "pinion"
//! catalogue = { iso1328 = { classes = [5, 6, 7, 8] }, costs = { 5 = 24, 6 = 18, 7 = 14, 8 = 11 } }
//!
//! [[allocation.tolerances]]
//! parameter = "pinion_runout_um"
//! class_of = "pinion"
//! catalogue = { iso1328 = { classes = [5, 6, 7, 8] } }   # priced once, on the flank entry
//! ```
//!
//! Rules (each broken one is an error naming the entry's key):
//!
//! * `class_of` applies to `iso1328` catalogues only, and names the gear of the key
//!   (`"pinion"` for the `pinion_*` keys, `"gear"` for the `gear_*` keys);
//! * the entries of one gear offer the same `classes`, in the same order (the allocator links
//!   them by grade index: [`crate::allocate::Catalogue::link`]);
//! * the grid search and the method comparison (`grid_points > 0`, `compare_methods = true`),
//!   which choose each catalogue on its own, are not implemented with `class_of`;
//! * the class is **priced once**: exactly one entry of the gear gives `costs`, the others omit
//!   it and price their grades at 0, so the allocator's sum of the linked prices is the class's
//!   price (docs/costs.md §2.6).

use super::schema::{AllocationSpec, ToleranceSpec};
use super::source::{Source, StudyError};
use super::toleranced::{ToleranceKind, Toleranced};
use serde::Serialize;

/// The gears a class can belong to, with the prefix of their keys.
const GEARS: [(&str, &str); 2] = [("pinion", "pinion_"), ("gear", "gear_")];

/// One gear's class as the study buys it: the linked entries and the classes they offer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GearClass {
    /// `"pinion"` or `"gear"`.
    pub gear: String,
    /// The classes offered, in grade order (grade `k` of every member is class `classes[k]`).
    pub classes: Vec<u32>,
    /// The linked entries, as indices into the allocation's tolerances.
    pub members: Vec<usize>,
}

/// The class one gear's members hold in an allocation, as a drawing calls it up.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChosenClass {
    /// The gear: `"pinion"` or `"gear"`.
    pub gear: String,
    /// The ISO 1328 class number its members hold.
    pub class: u32,
    /// The drawing's call-out, e.g. `"Pinion: ISO 1328-1 class 6"` (ISO 1328-2 when the class
    /// covers the runout only).
    pub callout: String,
    /// The runout's call-out when the class covers it, e.g. `"ISO 1328-2 class 6"`.
    pub runout_callout: Option<String>,
    /// The linked tolerance keys.
    pub parameters: Vec<String>,
    /// The class's price: the sum of its members' grade prices (cost unit).
    pub cost: f64,
}

impl GearClass {
    /// The class `grades` (per tolerance, the allocated grade name) hold, `None` when the first
    /// member's grade is missing or unknown.
    pub fn chosen(
        &self,
        tolerances: &[Toleranced],
        grades: &[Option<String>],
    ) -> Option<ChosenClass> {
        let grade_of = |i: usize| match &tolerances[i].kind {
            ToleranceKind::Catalogue(c) => {
                let name = grades.get(i)?.as_ref()?;
                c.grades
                    .iter()
                    .position(|g| g.name == *name)
                    .map(|k| (k, c.grades[k].cost))
            }
            _ => None,
        };
        let (k, _) = grade_of(self.members[0])?;
        let class = *self.classes.get(k)?;
        let keys: Vec<String> = self
            .members
            .iter()
            .map(|&i| tolerances[i].key.clone())
            .collect();
        let has = |what: &str| keys.iter().any(|k| k.contains(what));
        let part = if has("_flank_") {
            "ISO 1328-1"
        } else {
            "ISO 1328-2"
        };
        let mut gear = self.gear.clone();
        gear[..1].make_ascii_uppercase();
        Some(ChosenClass {
            callout: format!("{gear}: {part} class {class}"),
            runout_callout: (has("_flank_") && has("_runout_"))
                .then(|| format!("ISO 1328-2 class {class}")),
            cost: self
                .members
                .iter()
                .filter_map(|&i| grade_of(i))
                .map(|g| g.1)
                .sum(),
            gear: self.gear.clone(),
            class,
            parameters: keys,
        })
    }
}

/// Links the `class_of` entries of `spec` in `tolerances` (parallel to its entries), checking the
/// rules of the module docs; the gears' classes, pinion first.
pub fn link_classes(
    src: &Source,
    spec: &AllocationSpec,
    tolerances: &mut [Toleranced],
) -> Result<Vec<GearClass>, StudyError> {
    let specs = &spec.tolerances;
    if let Some(first) = specs.iter().find_map(|t| t.class_of.as_ref()) {
        not_with_grid(src, spec, first)?;
    }
    for (i, t) in specs.iter().enumerate() {
        let Some(gear) = &t.class_of else { continue };
        check_link(src, specs, i)?;
        if let ToleranceKind::Catalogue(cat) = &mut tolerances[i].kind {
            cat.link = Some(gear.get_ref().clone());
        }
    }
    priced_once(src, specs)?;
    Ok(gear_classes(specs))
}

/// Checks entry `i`'s `class_of`: an ISO 1328 catalogue, the gear its key belongs to, and the same
/// classes as the gear's first linked entry.
fn check_link(src: &Source, specs: &[ToleranceSpec], i: usize) -> Result<(), StudyError> {
    let t = &specs[i];
    let Some(gear) = &t.class_of else {
        return Ok(());
    };
    let here = |k: &str| format!("allocation.tolerances[{i}].{k}");
    let iso = t
        .catalogue
        .as_ref()
        .and_then(|c| c.get_ref().iso1328.as_ref());
    let Some(iso) = iso else {
        return Err(src.error_at(
            &gear.span(),
            &here("class_of"),
            "class_of links ISO 1328 classes: it needs catalogue = { iso1328 = { classes = [...] } }",
        ));
    };
    let key = t.parameter.get_ref();
    if !GEARS
        .iter()
        .any(|(g, prefix)| g == gear.get_ref() && key.starts_with(prefix))
    {
        return Err(src.error_at(
            &gear.span(),
            &here("class_of"),
            format!(
                "'{}' is not the gear of {key}: class_of names the gear the key belongs to (\"pinion\" for pinion_* keys, \"gear\" for gear_* keys)",
                gear.get_ref()
            ),
        ));
    }
    let first =
        (0..i).find(|&k| specs[k].class_of.as_ref().map(|g| g.get_ref()) == Some(gear.get_ref()));
    match first {
        Some(k) => same_classes(src, (&specs[k], k), (iso, i), gear.get_ref()),
        None => Ok(()),
    }
}

/// Each linked gear's classes (its first entry's) and member entries, pinion first.
fn gear_classes(specs: &[ToleranceSpec]) -> Vec<GearClass> {
    GEARS
        .iter()
        .filter_map(|(gear, _)| {
            let members: Vec<usize> = (0..specs.len())
                .filter(|&i| {
                    specs[i].class_of.as_ref().map(|g| g.get_ref().as_str()) == Some(*gear)
                })
                .collect();
            let classes = specs[*members.first()?]
                .catalogue
                .as_ref()?
                .get_ref()
                .iso1328
                .as_ref()?
                .get_ref()
                .classes
                .clone();
            Some(GearClass {
                gear: gear.to_string(),
                classes,
                members,
            })
        })
        .collect()
}

/// The grid search and the method comparison choose every catalogue on its own, so they would
/// judge mixed classes: a study with `class_of` turns them off.
fn not_with_grid(
    src: &Source,
    spec: &AllocationSpec,
    class_of: &toml::Spanned<String>,
) -> Result<(), StudyError> {
    let (key, on) = if *spec.grid_points.get_ref() > 0 {
        ("allocation.grid_points", "grid_points > 0")
    } else if spec.compare_methods {
        ("allocation.compare_methods", "compare_methods = true")
    } else {
        return Ok(());
    };
    Err(src.error_at(
        &class_of.span(),
        key,
        format!("{on} is not implemented with class_of: the grid search and the method comparison choose each catalogue on its own and would mix a gear's classes; set grid_points = 0 and compare_methods = false"),
    ))
}

/// Entry `i`'s classes are those of the gear's first entry `k`.
fn same_classes(
    src: &Source,
    (first, k): (&ToleranceSpec, usize),
    (iso, i): (&toml::Spanned<super::catalogue_iso1328::Iso1328Spec>, usize),
    gear: &str,
) -> Result<(), StudyError> {
    let theirs = first
        .catalogue
        .as_ref()
        .and_then(|c| c.get_ref().iso1328.as_ref())
        .map(|s| s.get_ref().classes.clone())
        .unwrap_or_default();
    if theirs == iso.get_ref().classes {
        return Ok(());
    }
    Err(src.error_at(
        &iso.span(),
        &format!("allocation.tolerances[{i}].catalogue.iso1328.classes"),
        format!(
            "{:?} differs from {:?} of allocation.tolerances[{k}] ({}): the entries of class_of = \"{gear}\" buy one class and offer the same classes",
            iso.get_ref().classes,
            theirs,
            first.parameter.get_ref()
        ),
    ))
}

/// Exactly one entry of each gear's class gives `costs`.
fn priced_once(src: &Source, specs: &[ToleranceSpec]) -> Result<(), StudyError> {
    for (gear, _) in GEARS {
        let members: Vec<usize> = (0..specs.len())
            .filter(|&i| specs[i].class_of.as_ref().map(|g| g.get_ref().as_str()) == Some(gear))
            .collect();
        let priced: Vec<usize> = members
            .iter()
            .copied()
            .filter(|&i| {
                specs[i]
                    .catalogue
                    .as_ref()
                    .is_some_and(|c| c.get_ref().costs.is_some())
            })
            .collect();
        let (Some(&first), true) = (members.first(), priced.len() != 1) else {
            continue;
        };
        let (at, why) = match priced.get(1) {
            Some(&second) => (
                second,
                format!(
                    "the {gear}'s class is priced once: allocation.tolerances[{}] already gives its costs; remove them here",
                    priced[0]
                ),
            ),
            None => (
                first,
                format!("give the {gear}'s class prices (costs = {{ 6 = …, 7 = … }}) on one of its class_of = \"{gear}\" entries"),
            ),
        };
        return Err(src.error_at(
            &specs[at].parameter.span(),
            &format!("allocation.tolerances[{at}].catalogue.costs"),
            why,
        ));
    }
    Ok(())
}
