//! `presets`, `modes` and `simulate`: the deterministic model from the command line.

use super::{CliError, ModelArgs};
use geartol::model::params::{PARAMETERS, SWITCHES};
use geartol::model::{GearBearing, ModelParams, Preset};
use geartol::simulate::metrics::Metric;
use geartol::simulate::sanity::checked_modes;
use geartol::simulate::{simulate as run_simulation, SimError, SimSettings};
use serde_json::json;
use std::path::Path;

/// Parameters of a preset with `--set` overrides applied.
pub fn params_from(args: &ModelArgs) -> Result<ModelParams, CliError> {
    let preset = Preset::from_name(&args.preset)?;
    let mut p = preset.params();
    if args.sets.len() > geartol::study::spec::limits::MAX_SET_ASSIGNMENTS {
        return Err(CliError::bad_input(format!(
            "{} --set assignments: at most {}",
            args.sets.len(),
            geartol::study::spec::limits::MAX_SET_ASSIGNMENTS
        )));
    }
    p.apply_assignments(&args.sets)?;
    p.validate()?;
    Ok(p)
}

pub fn presets(json_out: bool) -> Result<(), CliError> {
    let song = ModelParams::song2025();
    if json_out {
        let v = json!({
            "presets": Preset::ALL.iter().map(|p| json!({"name": p.name(), "description": p.description()})).collect::<Vec<_>>(),
            "parameters": PARAMETERS.iter().map(|s| json!({
                "key": s.key,
                "unit": s.unit,
                "song2025": (s.get)(&song) / s.scale,
                "allowed": s.allowed(),
                "doc": s.doc,
            })).collect::<Vec<_>>(),
            "switches": SWITCHES.iter().map(|s| json!({
                "key": s.key,
                "song2025": (s.get)(&song).to_string(),
                "allowed": s.allowed,
                "doc": s.doc,
            })).collect::<Vec<_>>(),
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&v).expect("JSON of strings and numbers")
        );
        return Ok(());
    }
    println!("Presets:");
    for p in Preset::ALL {
        println!("  {:<16} {}", p.name(), p.description());
    }
    println!("\nParameter keys (value in the key's unit; song2025 value; allowed range):");
    for s in PARAMETERS {
        let v = (s.get)(&song) / s.scale;
        println!(
            "  {:<34} {:>12.6} {:<8} {:<18} {}",
            s.key,
            v,
            s.unit,
            s.allowed(),
            s.doc
        );
    }
    println!("\nSwitches:");
    for s in SWITCHES {
        println!(
            "  {:<34} {:>12} {:<27} {}",
            s.key,
            (s.get)(&song),
            s.allowed,
            s.doc
        );
    }
    Ok(())
}

/// The parameter point of `args` at `rpm`, for messages.
fn point_of(args: &ModelArgs, rpm: f64) -> String {
    let mut text = format!("preset {}", args.preset);
    if !args.sets.is_empty() {
        text.push_str(&format!(" with {}", args.sets.join(", ")));
    }
    format!("{text} ({rpm} rpm)")
}

/// A simulation error naming the parameter point when it is an implausible result.
fn named(e: SimError, args: &ModelArgs, rpm: f64) -> SimError {
    match e {
        SimError::Implausible(i) => SimError::Implausible(i.at_point(point_of(args, rpm))),
        e => e,
    }
}

pub fn modes(args: &ModelArgs, json_out: bool) -> Result<(), CliError> {
    let p = params_from(args)?;
    let model = GearBearing::new(&p, 1000.0)?;
    let modes = checked_modes(&model).map_err(|e| named(e, args, 1000.0))?;
    if json_out {
        let v = json!({
            "preset": args.preset,
            "sets": args.sets,
            "natural_frequencies_hz": modes.natural_frequencies_hz,
            "rigid_body_hz": modes.rigid_body_hz,
            "mesh_stiffness_n_per_m": modes.mesh_stiffness_n_per_m,
            "pinion_support_stiffness_n_per_m": modes.pinion_support_stiffness_n_per_m,
            "gear_support_stiffness_n_per_m": modes.gear_support_stiffness_n_per_m,
            "line_of_action_angle_rad": modes.line_of_action_angle_rad,
            "static_residual_rel": modes.static_residual_rel,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&v).expect("JSON of numbers")
        );
    } else {
        println!(
            "Natural frequencies, preset {} (linearised at the static equilibrium; they do not depend on the speed: the load is the mean torque)",
            args.preset
        );
        for (i, f) in modes.natural_frequencies_hz.iter().enumerate() {
            println!("  f{}  {:>10.2} Hz", i + 1, f);
        }
        println!(
            "  mean mesh stiffness {:.4e} N/m; static residual {:.1e} of the load",
            modes.mesh_stiffness_n_per_m, modes.static_residual_rel
        );
    }
    Ok(())
}

/// The model, settings and speed of `simulate`: a preset with `--set`, or a study's model and
/// `[simulation]` settings with `--set` on top.
fn simulation_setup(
    args: &ModelArgs,
    rpm: Option<f64>,
    study: Option<&Path>,
) -> Result<(ModelParams, SimSettings, f64, String), CliError> {
    let Some(path) = study else {
        return Ok((
            params_from(args)?,
            SimSettings::default(),
            rpm.unwrap_or(1000.0),
            args.preset.clone(),
        ));
    };
    let s = super::study_cmds::load(path)?;
    let mut p = s.model.params.clone();
    p.apply_assignments(&args.sets)?;
    p.validate()?;
    let label = format!("{} (study {})", s.model.preset, path.display());
    Ok((
        p,
        s.model.settings.clone(),
        rpm.unwrap_or(s.model.speeds_rpm[0]),
        label,
    ))
}

pub fn simulate(
    args: &ModelArgs,
    rpm: Option<f64>,
    study: Option<&Path>,
    json_out: bool,
    csv: Option<&Path>,
) -> Result<(), CliError> {
    let (p, settings, rpm, preset) = simulation_setup(args, rpm, study)?;
    let model = GearBearing::new(&p, rpm)?;
    let r = run_simulation(&model, &settings).map_err(|e| named(e, args, rpm))?;
    if let Some(path) = csv {
        std::fs::write(path, r.series.to_csv()).map_err(|e| {
            CliError::bad_input(format!("cannot write CSV file {}: {e}", path.display()))
        })?;
        eprintln!("wrote {} samples to {}", r.series.len(), path.display());
    }
    if json_out {
        let v = json!({
            "preset": preset,
            "sets": args.sets,
            "speed_rpm": rpm,
            "metrics": r.metrics,
            "window_s": [r.window_s.0, r.window_s.1],
            "sample_dt_s": r.sample_dt_s,
            "static_residual_rel": r.equilibrium.residual_rel,
            "stats": r.stats,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&v).expect("JSON of numbers")
        );
    } else {
        println!(
            "Steady response, preset {} at {rpm} rpm (window {:.4}–{:.4} s, {} samples)",
            preset,
            r.window_s.0,
            r.window_s.1,
            r.series.len()
        );
        for m in Metric::ALL {
            println!("  {:<34} {:>14.6} {}", m.name(), r.metrics[m], m.unit());
        }
    }
    Ok(())
}
