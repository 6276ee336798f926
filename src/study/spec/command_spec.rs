//! `[model] command = [...]`: a user's own model, run as a command per evaluation (the protocol is in
//! `crate::study::truth::command` and docs/external-models.md). Wire types and their validation
//! into a [`CommandSpec`]: the program resolved to a path that exists (nothing is started), the
//! parameters with nominals inside their ranges, the outputs, and the content hash of every file the
//! argv names.

use super::output::ExternalOutput;
use super::source::{Source, StudyError};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Default per-evaluation time limit \[s\].
pub const DEFAULT_TIMEOUT_S: f64 = 600.0;

/// `[[model.parameters]]` of a command model.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandParameterSpec {
    /// The parameter's key, as the command receives it.
    pub key: Spanned<String>,
    /// Value used when the parameter is not toleranced, in its unit.
    pub nominal: Spanned<f64>,
    /// Lower end of the admissible range, in its unit: a tolerance box must stay inside it.
    pub min: Spanned<f64>,
    /// Upper end of the admissible range, in its unit.
    pub max: Spanned<f64>,
    /// The parameter's unit (for the report; default none).
    #[serde(default)]
    pub unit: Option<String>,
}

/// `[[model.outputs]]` of a command model.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandOutputSpec {
    /// The output's name, as the command prints it (letters, digits, `_`).
    pub name: Spanned<String>,
    /// The output's unit (default none).
    #[serde(default)]
    pub unit: Option<String>,
    /// The output's physical range (e.g. a clearance ≥ 0), in its unit.
    #[serde(default)]
    pub lower_limit: Option<f64>,
    /// Upper end of the output's physical range, in its unit (see `lower_limit`).
    #[serde(default)]
    pub upper_limit: Option<f64>,
}

/// A command model's parameter.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CommandParameter {
    /// The parameter's key, as the command receives it.
    pub key: String,
    /// The parameter's unit (empty when none was given).
    pub unit: String,
    /// Value used when the parameter is not toleranced, in its unit.
    pub nominal: f64,
    /// Lower end of the admissible range, in its unit.
    pub min: f64,
    /// Upper end of the admissible range, in its unit.
    pub max: f64,
}

/// A command model's output.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CommandOutput {
    /// The output's name and unit (interned: one instance per name and unit).
    pub output: &'static ExternalOutput,
    /// Lower end of the output's physical range, in its unit (`None`: unbounded).
    pub lower_limit: Option<f64>,
    /// Upper end of the output's physical range, in its unit (`None`: unbounded).
    pub upper_limit: Option<f64>,
}

/// A validated command model (serialised into results.json's `study.model.command`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CommandSpec {
    /// The argv as given (no shell).
    pub argv: Vec<String>,
    /// `argv[0]` resolved: relative to the working directory when it names a path, else on `PATH`.
    pub program: PathBuf,
    /// The study file's folder: the command's working directory.
    pub working_dir: PathBuf,
    /// The model's version string: part of the cache identity (change it when the model's answers
    /// change).
    pub version: String,
    /// Per-evaluation time limit \[s\].
    pub timeout_s: f64,
    /// Evaluations run at once (`None`: the thread count).
    pub jobs: Option<usize>,
    /// Environment variables passed on (besides `PATH`), when set.
    pub env: Vec<String>,
    /// The model's input parameters, in study order.
    pub parameters: Vec<CommandParameter>,
    /// The model's outputs, in study order.
    pub outputs: Vec<CommandOutput>,
    /// Each argv entry that names an existing file (relative to the working directory): the
    /// entry and the SHA-256 of the file's content.
    pub file_hashes: Vec<(String, String)>,
}

impl CommandSpec {
    /// The command line as it is run, for messages (`python3 stack.py`).
    pub fn command_line(&self) -> String {
        self.argv
            .iter()
            .map(|a| {
                if a.is_empty() || a.contains(char::is_whitespace) {
                    format!("{a:?}")
                } else {
                    a.clone()
                }
            })
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The parameter named `key`, if the model has one.
    pub fn parameter(&self, key: &str) -> Option<&CommandParameter> {
        self.parameters.iter().find(|p| p.key == key)
    }

    /// The output of a name, if the model declares it.
    pub fn output(&self, name: &str) -> Option<&CommandOutput> {
        self.outputs.iter().find(|o| o.output.name == name)
    }
}

/// The raw `[model]` keys of a command model, as the wire type holds them.
pub struct CommandWire<'a> {
    /// `command`: the argv.
    pub command: &'a Spanned<Vec<String>>,
    /// `version`.
    pub version: Option<&'a Spanned<String>>,
    /// `timeout_s`, in s.
    pub timeout_s: Option<&'a Spanned<f64>>,
    /// `jobs`.
    pub jobs: Option<&'a Spanned<i64>>,
    /// `env`.
    pub env: &'a [Spanned<String>],
    /// `[[model.parameters]]`.
    pub parameters: &'a [CommandParameterSpec],
    /// `[[model.outputs]]`.
    pub outputs: &'a [CommandOutputSpec],
}

/// Validates a command model: nothing is started.
pub fn validate_command(src: &Source, w: &CommandWire) -> Result<CommandSpec, StudyError> {
    let argv = w.command.get_ref().clone();
    let span = w.command.span();
    if argv.is_empty() || argv[0].is_empty() {
        return Err(src.error_at(
            &span,
            "model.command",
            "give the program and its arguments, e.g. [\"python3\", \"model.py\"]",
        ));
    }
    let working_dir = study_folder(src.path);
    let program = resolve_program(&argv[0], &working_dir)
        .map_err(|m| src.error_at(&span, "model.command", m))?;
    let (version, timeout_s, jobs) = run_settings(src, w)?;
    let env = environment(src, w.env)?;
    let parameters = parameters(src, w.parameters)?;
    let outputs = outputs(src, w.outputs)?;
    let file_hashes = file_hashes(src, &argv, &working_dir)?;
    Ok(CommandSpec {
        argv,
        program,
        working_dir,
        version,
        timeout_s,
        jobs,
        env,
        parameters,
        outputs,
        file_hashes,
    })
}

/// `version` (required, non-empty), `timeout_s` (> 0, default [`DEFAULT_TIMEOUT_S`]) and `jobs`
/// (1 to 4096, default the thread count).
fn run_settings(src: &Source, w: &CommandWire) -> Result<(String, f64, Option<usize>), StudyError> {
    let version = match w.version {
        Some(v) if !v.get_ref().trim().is_empty() => v.get_ref().clone(),
        Some(v) => return Err(src.error_at(&v.span(), "model.version", "give a non-empty version")),
        None => return Err(src.error("model.version", "give the model's version (part of the cache identity: change it when the model changes in a way its files do not show)")),
    };
    let timeout_s = match w.timeout_s {
        Some(t) if t.get_ref().is_finite() && *t.get_ref() > 0.0 => *t.get_ref(),
        Some(t) => {
            return Err(src.error_at(
                &t.span(),
                "model.timeout_s",
                format!("{} is not a positive number of seconds", t.get_ref()),
            ))
        }
        None => DEFAULT_TIMEOUT_S,
    };
    let jobs = match w.jobs {
        Some(j) if *j.get_ref() >= 1 && *j.get_ref() <= 4096 => Some(*j.get_ref() as usize),
        Some(j) => {
            return Err(src.error_at(
                &j.span(),
                "model.jobs",
                format!(
                    "{} is not a number of evaluations at once (1 to 4096)",
                    j.get_ref()
                ),
            ))
        }
        None => None,
    };
    Ok((version, timeout_s, jobs))
}

/// The folder of the study file (the current folder for a bare file name).
fn study_folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `p` as an absolute path without `.` components, for a message that says where the program was
/// looked for whatever the current folder.
fn looked_at(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    abs.components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect()
}

/// `argv[0]` as a path that exists: a name with a `/` relative to `dir`, else the first match on
/// `PATH`. The error names every place looked at.
pub fn resolve_program(name: &str, dir: &Path) -> Result<PathBuf, String> {
    if name.contains('/') {
        let p = dir.join(name);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!(
                "program '{name}' does not exist: looked for {}",
                looked_at(&p).display()
            ))
        };
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut looked = Vec::new();
    for d in std::env::split_paths(&path) {
        let p = d.join(name);
        if p.is_file() {
            return Ok(p);
        }
        looked.push(p.display().to_string());
    }
    Err(format!(
        "program '{name}' does not exist: looked for {}",
        if looked.is_empty() {
            "it on an empty PATH".to_string()
        } else {
            looked.join(", ")
        }
    ))
}

/// `env = [...]`: variable names, each once.
fn environment(src: &Source, env: &[Spanned<String>]) -> Result<Vec<String>, StudyError> {
    let mut out: Vec<String> = Vec::new();
    for (i, v) in env.iter().enumerate() {
        let name = v.get_ref();
        let valid = !name.is_empty()
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && !name.starts_with(|c: char| c.is_ascii_digit());
        if !valid || out.contains(name) {
            return Err(src.error_at(
                &v.span(),
                &format!("model.env[{i}]"),
                format!("'{name}' is not a variable name given once (letters, digits, _)"),
            ));
        }
        out.push(name.clone());
    }
    Ok(out)
}

fn parameters(
    src: &Source,
    ps: &[CommandParameterSpec],
) -> Result<Vec<CommandParameter>, StudyError> {
    if ps.is_empty() {
        return Err(src.error(
            "model.parameters",
            "a command model needs at least one [[model.parameters]] entry",
        ));
    }
    let mut out: Vec<CommandParameter> = Vec::new();
    for (i, p) in ps.iter().enumerate() {
        let here = |k: &str| format!("model.parameters[{i}].{k}");
        let key = p.key.get_ref();
        if key.is_empty() || out.iter().any(|q| q.key == *key) {
            return Err(src.error_at(
                &p.key.span(),
                &here("key"),
                format!("'{key}' is not a parameter key given once"),
            ));
        }
        let (min, max, nominal) = (*p.min.get_ref(), *p.max.get_ref(), *p.nominal.get_ref());
        if !(min.is_finite() && max.is_finite() && min < max) {
            return Err(src.error_at(
                &p.max.span(),
                &here("max"),
                format!("the range [{min}, {max}] is not finite and increasing"),
            ));
        }
        if !(nominal.is_finite() && (min..=max).contains(&nominal)) {
            return Err(src.error_at(
                &p.nominal.span(),
                &here("nominal"),
                format!("{nominal} is outside [{min}, {max}]"),
            ));
        }
        out.push(CommandParameter {
            key: key.clone(),
            unit: p.unit.clone().unwrap_or_default(),
            nominal,
            min,
            max,
        });
    }
    Ok(out)
}

fn outputs(src: &Source, os: &[CommandOutputSpec]) -> Result<Vec<CommandOutput>, StudyError> {
    if os.is_empty() {
        return Err(src.error(
            "model.outputs",
            "a command model needs at least one [[model.outputs]] entry",
        ));
    }
    let mut out: Vec<CommandOutput> = Vec::new();
    for (i, o) in os.iter().enumerate() {
        let name = o.name.get_ref();
        let here = format!("model.outputs[{i}].name");
        let plain = !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !plain || out.iter().any(|q| q.output.name == name) {
            return Err(src.error_at(
                &o.name.span(),
                &here,
                format!("'{name}' is not an output name given once (letters, digits, _)"),
            ));
        }
        if let (Some(lo), Some(hi)) = (o.lower_limit, o.upper_limit) {
            if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
                return Err(src.error_at(
                    &o.name.span(),
                    &format!("model.outputs[{i}].upper_limit"),
                    format!("the physical range [{lo}, {hi}] is empty"),
                ));
            }
        }
        out.push(CommandOutput {
            output: ExternalOutput::intern(name, o.unit.as_deref().unwrap_or("")),
            lower_limit: o.lower_limit,
            upper_limit: o.upper_limit,
        });
    }
    Ok(out)
}

/// The SHA-256 of every argv entry naming an existing file in (or relative to) `dir`.
fn file_hashes(
    src: &Source,
    argv: &[String],
    dir: &Path,
) -> Result<Vec<(String, String)>, StudyError> {
    let mut out = Vec::new();
    for a in argv {
        let p = dir.join(a);
        if a.is_empty() || !p.is_file() {
            continue;
        }
        let bytes = std::fs::read(&p)
            .map_err(|e| src.error("model.command", format!("cannot read {}: {e}", p.display())))?;
        out.push((a.clone(), crate::report::sha256_hex(&bytes)));
    }
    Ok(out)
}

/// The [`ParamSpec`](crate::model::params::ParamSpec) of a command model's parameter, for the
/// allocation's checks (range, unit). Allocated once per parameter of each study file loaded: the
/// allocation's validation holds `&'static ParamSpec`s of the built-in table.
pub fn param_spec(p: &CommandParameter) -> &'static crate::model::params::ParamSpec {
    Box::leak(Box::new(crate::model::params::ParamSpec {
        key: Box::leak(p.key.clone().into_boxed_str()),
        unit: Box::leak(p.unit.clone().into_boxed_str()),
        scale: 1.0,
        min: p.min,
        max: p.max,
        min_exclusive: false,
        doc: "a parameter of the command model",
        group: false,
        get: |_| f64::NAN,
        set: |_, _| {},
    }))
}
