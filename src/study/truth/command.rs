//! A user's own model, run as a command per evaluation (`[model] command = [...]`).
//!
//! # Protocol
//! For each evaluation geartol starts `argv` (no shell) in the study file's folder, with a minimal
//! environment (`PATH` and the variables the study lists in `env`, when set), writes one JSON object
//! to its standard input and closes it:
//! `{"parameters": {"x_mm": 10.25, ...}, "condition": {"speed_rpm": 1000.0}}` (every declared
//! parameter: the point's values for the toleranced ones, the nominal for the others), and reads one
//! JSON object from its standard output: `{"outputs": {"gap_um": 3.2, ...}}` with every declared
//! output once, each a finite number. Anything else is a failed evaluation, whose message quotes the
//! last lines of the command's standard error: a non-zero exit or a signal, more than `timeout_s`
//! (the command's process group is killed), no output, output that is not that JSON (NaN and
//! Infinity are not JSON numbers), an output missing, undeclared, given twice or not a finite number,
//! and more than [`MAX_STDOUT_BYTES`] on standard output (cut off and killed).
//!
//! # Cache identity
//! The argv, the version, the SHA-256 of every file the argv names that exists (an edited script is
//! recomputed), the declared parameters and outputs; a point's key adds every parameter's value
//! and the condition. geartol's own version is not part of it: a new geartol reuses the results of
//! an expensive model. Change `version` when the model changes in a way its files do not show (a
//! new solver release, an input deck the script reads).

use super::record::{EvalError, PointRecord};
use super::{Condition, InvalidPoint, OutputInfo, ParameterInfo, TrueModel};
use crate::study::spec::command_spec::CommandSpec;
use serde::de::{Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use serde_json::json;
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// Most bytes read from a command's standard output; more is a failed evaluation.
pub const MAX_STDOUT_BYTES: usize = 16 << 20;
/// Lines of standard error quoted in a failure's message.
pub const STDERR_LINES: usize = 10;
/// Bytes of standard error kept (its tail).
const STDERR_KEPT_BYTES: usize = 64 << 10;
/// The protocol's version, part of the cache identity.
const PROTOCOL: u32 = 1;

/// A command model as evaluated in one batch: the validated command and the keys a point sets.
#[derive(Debug, Clone)]
pub struct CommandModel {
    /// The validated command: argv, version, time limit, parameters and outputs.
    pub spec: Arc<CommandSpec>,
    /// The parameter keys a point assigns, in point order (each a declared parameter).
    pub keys: Vec<String>,
    slots: Arc<Slots>,
}

impl CommandModel {
    /// The model with `keys` set by each point. At most `jobs` of its evaluations run at once
    /// (batches are evaluated one after the other, so this bounds the whole run).
    pub fn new(spec: Arc<CommandSpec>, keys: Vec<String>) -> Self {
        let slots = Arc::new(Slots::new(spec.jobs));
        Self { spec, keys, slots }
    }

    /// Every parameter's value at `point` (the nominal where the point sets none).
    fn values_at(&self, point: &[f64]) -> Result<BTreeMap<String, f64>, InvalidPoint> {
        let mut values: BTreeMap<String, f64> = self
            .spec
            .parameters
            .iter()
            .map(|p| (p.key.clone(), p.nominal))
            .collect();
        for (k, v) in self.keys.iter().zip(point) {
            let p = self.spec.parameter(k).ok_or_else(|| {
                InvalidPoint(format!("'{k}' is not a parameter of the command model"))
            })?;
            if !(v.is_finite() && (p.min..=p.max).contains(v)) {
                return Err(InvalidPoint(format!(
                    "{k} = {v} is outside its range [{}, {}]",
                    p.min, p.max
                )));
            }
            values.insert(k.clone(), *v);
        }
        Ok(values)
    }

    /// The JSON written to the command's standard input.
    fn input(&self, values: &BTreeMap<String, f64>, condition: &Condition) -> String {
        json!({ "parameters": values, "condition": condition }).to_string()
    }

    /// The failure message: the command, what went wrong and the last lines of standard error.
    fn failure(&self, what: &str, stderr: &[u8]) -> EvalError {
        EvalError::Command(format!(
            "command `{}` {what}{}",
            self.spec.command_line(),
            stderr_tail(stderr)
        ))
    }
}

impl TrueModel for CommandModel {
    fn identity(&self) -> serde_json::Value {
        let s = &self.spec;
        json!({
            "format": super::record::RECORD_FORMAT,
            "model": "command",
            "protocol": PROTOCOL,
            "argv": s.argv,
            "version": s.version,
            "files": s.file_hashes,
            "parameters": s.parameters.iter().map(|p| &p.key).collect::<Vec<_>>(),
            "outputs": s.outputs.iter().map(|o| o.output.name).collect::<Vec<_>>(),
        })
    }

    fn parameters(&self) -> Vec<ParameterInfo> {
        self.keys
            .iter()
            .filter_map(|k| self.spec.parameter(k))
            .map(|p| ParameterInfo {
                key: p.key.clone(),
                unit: p.unit.clone(),
                min: p.min,
                max: p.max,
            })
            .collect()
    }

    fn outputs(&self) -> Vec<OutputInfo> {
        self.spec
            .outputs
            .iter()
            .map(|o| OutputInfo {
                name: o.output.name.to_string(),
                unit: o.output.unit.to_string(),
                lower_limit: o.lower_limit,
                upper_limit: o.upper_limit,
            })
            .collect()
    }

    fn cache_key(
        &self,
        point: &[f64],
        condition: &Condition,
    ) -> Result<serde_json::Value, InvalidPoint> {
        Ok(json!({
            "model": self.identity(),
            "values": self.values_at(point)?,
            "condition": condition,
        }))
    }

    fn evaluate(&self, point: &[f64], condition: &Condition) -> Result<PointRecord, EvalError> {
        let values = self.values_at(point)?;
        let input = self.input(&values, condition);
        let _slot = self.slots.acquire();
        let run = run_command(&self.spec, input.as_bytes())
            .map_err(|e| self.failure(&format!("could not be started: {e}"), b""))?;
        let what = match run.ending {
            Ending::Exited(status) if status.success() => None,
            Ending::Exited(status) => Some(exit_text(status)),
            Ending::TimedOut => Some(format!(
                "did not finish within timeout_s = {} s (killed)",
                self.spec.timeout_s
            )),
            Ending::Flooded => Some(format!(
                "wrote more than {} MiB to standard output (cut off and killed)",
                MAX_STDOUT_BYTES >> 20
            )),
        };
        if let Some(what) = what {
            return Err(self.failure(&what, &run.stderr));
        }
        parse_outputs(&self.spec, &run.stdout).map_err(|what| self.failure(&what, &run.stderr))
    }

    fn tightened(&self) -> Option<Arc<dyn TrueModel>> {
        None
    }

    fn describe(&self) -> String {
        let files = if self.spec.file_hashes.is_empty() {
            String::new()
        } else {
            let list: Vec<String> = self
                .spec
                .file_hashes
                .iter()
                .map(|(f, h)| format!("{f} (SHA-256 {})", &h[..16]))
                .collect();
            format!(", files {}", list.join(", "))
        };
        format!(
            "the user's command `{}` (version {}{files}), run once per evaluation with the point as JSON on standard input",
            self.spec.command_line(),
            self.spec.version
        )
    }
}

/// The Method section's paragraphs on a command model: the command, its version and file hashes,
/// the protocol and the limits it ran under.
pub fn method_paragraphs(spec: &Arc<CommandSpec>) -> Vec<String> {
    let model = CommandModel::new(spec.clone(), Vec::new());
    let params: Vec<String> = spec
        .parameters
        .iter()
        .map(|p| {
            format!(
                "{} (nominal {} {}, range [{}, {}])",
                p.key, p.nominal, p.unit, p.min, p.max
            )
        })
        .collect();
    let outputs: Vec<String> = spec
        .outputs
        .iter()
        .map(|o| {
            let range = match (o.lower_limit, o.upper_limit) {
                (None, None) => String::new(),
                (lo, hi) => format!(
                    ", physically in [{}, {}]",
                    lo.map_or("−∞".into(), |v| v.to_string()),
                    hi.map_or("∞".into(), |v| v.to_string())
                ),
            };
            format!("{} [{}]{range}", o.output.name, o.output.unit)
        })
        .collect();
    let env = if spec.env.is_empty() {
        "PATH only".to_string()
    } else {
        format!("PATH and {}", spec.env.join(", "))
    };
    vec![
        format!("True model: {}.", model.describe()),
        format!(
            "Parameters: {}. Outputs: {}. Each evaluation is one process started in {} with the environment {env}, given at most {} s (timeout_s){}; a failed evaluation (non-zero exit, timeout, missing, duplicated or non-finite output, output that is not the protocol's JSON) is handled by on_failure (docs/external-models.md).",
            params.join(", "),
            outputs.join(", "),
            spec.working_dir.display(),
            spec.timeout_s,
            spec.jobs.map_or(String::new(), |j| format!(", at most {j} at once")),
        ),
    ]
}

/// How a command run ended.
enum Ending {
    Exited(ExitStatus),
    TimedOut,
    Flooded,
}

/// What one run of the command produced.
struct Run {
    ending: Ending,
    stdout: Vec<u8>,
    stderr: Vec<u8>,
}

/// The minimal environment: `PATH` and the listed variables that are set.
fn environment(spec: &CommandSpec) -> Vec<(String, std::ffi::OsString)> {
    std::iter::once("PATH")
        .chain(spec.env.iter().map(String::as_str))
        .filter_map(|k| std::env::var_os(k).map(|v| (k.to_string(), v)))
        .collect()
}

/// Starts the command in its own process group, feeds it `input`, and collects its output until it
/// exits, times out or floods standard output.
fn run_command(spec: &CommandSpec, input: &[u8]) -> std::io::Result<Run> {
    let mut child = Command::new(&spec.program)
        .args(&spec.argv[1..])
        .current_dir(&spec.working_dir)
        .env_clear()
        .envs(environment(spec))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0)
        .spawn()?;
    let mut stdin = child.stdin.take().expect("piped");
    let input = input.to_vec();
    // A command that never reads its input must not block us: write from a thread.
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(&input);
    });
    let flooded = Arc::new(AtomicBool::new(false));
    let out = reader(
        child.stdout.take().expect("piped"),
        MAX_STDOUT_BYTES,
        Some(flooded.clone()),
    );
    let err = reader(child.stderr.take().expect("piped"), usize::MAX, None);
    let ending = wait(&mut child, spec.timeout_s, &flooded)?;
    let _ = writer.join();
    let stdout = join_reader(out, &child);
    let stderr = join_reader(err, &child);
    Ok(Run {
        ending,
        stdout,
        stderr,
    })
}

type Reader = (
    std::thread::JoinHandle<Vec<u8>>,
    std::sync::mpsc::Receiver<()>,
);

/// Reads a pipe to its end on a thread: at most `limit` bytes are kept (stdout; `flood` is set past
/// it and reading stops), or only the last [`STDERR_KEPT_BYTES`] (stderr, `limit` = MAX).
fn reader(
    mut pipe: impl Read + Send + 'static,
    limit: usize,
    flood: Option<Arc<AtomicBool>>,
) -> Reader {
    let (done, finished) = std::sync::mpsc::channel();
    let handle = std::thread::spawn(move || {
        let mut kept = Vec::new();
        let mut buf = [0u8; 8192];
        loop {
            let n = match pipe.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => n,
            };
            kept.extend_from_slice(&buf[..n]);
            if let Some(f) = &flood {
                if kept.len() > limit {
                    f.store(true, Ordering::SeqCst);
                    break;
                }
            } else if kept.len() > 2 * STDERR_KEPT_BYTES {
                kept.drain(..kept.len() - STDERR_KEPT_BYTES);
            }
        }
        let _ = done.send(());
        kept
    });
    (handle, finished)
}

/// The reader's bytes. If the pipe stays open after the command exited (a child of it holds it),
/// the rest of its process group is killed after a grace second.
fn join_reader((handle, finished): Reader, child: &Child) -> Vec<u8> {
    if finished.recv_timeout(Duration::from_secs(1)).is_err() {
        kill_group(child);
    }
    handle.join().unwrap_or_default()
}

/// Waits for the command: its exit, or the timeout or a flood (then its process group is killed).
fn wait(child: &mut Child, timeout_s: f64, flooded: &AtomicBool) -> std::io::Result<Ending> {
    let start = Instant::now();
    let mut pause = Duration::from_millis(1);
    loop {
        if let Some(status) = child.try_wait()? {
            // A command cut off mid-flood may die of the closed pipe before we look.
            if flooded.load(Ordering::SeqCst) {
                return Ok(Ending::Flooded);
            }
            return Ok(Ending::Exited(status));
        }
        let ending = if flooded.load(Ordering::SeqCst) {
            Some(Ending::Flooded)
        } else if start.elapsed().as_secs_f64() > timeout_s {
            Some(Ending::TimedOut)
        } else {
            None
        };
        if let Some(ending) = ending {
            kill_group(child);
            let _ = child.wait();
            return Ok(ending);
        }
        std::thread::sleep(pause);
        pause = (pause * 2).min(Duration::from_millis(20));
    }
}

/// SIGKILL to the command's process group (the command and whatever it started).
fn kill_group(child: &Child) {
    if let Ok(pid) = i32::try_from(child.id()) {
        // SAFETY: kill(2) with a negative pid signals the process group `pid`, which the child
        // leads (process_group(0)); it has no memory effects on this process.
        unsafe {
            libc::kill(-pid, libc::SIGKILL);
        }
    }
}

fn exit_text(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exited with status {c}"),
        (None, Some(s)) => format!("was killed by signal {s} (crashed)"),
        _ => "ended abnormally".to_string(),
    }
}

/// The last [`STDERR_LINES`] lines of standard error, quoted, or a note that it was empty.
pub fn stderr_tail(stderr: &[u8]) -> String {
    let text = String::from_utf8_lossy(stderr);
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    if lines.is_empty() {
        return "; standard error was empty".to_string();
    }
    let tail = &lines[lines.len().saturating_sub(STDERR_LINES)..];
    let quoted: Vec<String> = tail
        .iter()
        .map(|l| format!("  | {}", l.chars().take(300).collect::<String>()))
        .collect();
    format!("; last lines of standard error:\n{}", quoted.join("\n"))
}

/// The record of the command's standard output: `{"outputs": {name: number, ...}}` with every
/// declared output once, each finite, and nothing undeclared.
fn parse_outputs(spec: &CommandSpec, stdout: &[u8]) -> Result<PointRecord, String> {
    if stdout.iter().all(u8::is_ascii_whitespace) {
        return Err("exited with status 0 but printed nothing on standard output (expected {\"outputs\": {...}})".into());
    }
    let reply: Reply = serde_json::from_slice(stdout).map_err(|e| {
        let shown: String = String::from_utf8_lossy(stdout).chars().take(120).collect();
        format!(
            "printed something that is not the JSON object {{\"outputs\": {{...}}}} ({e}; NaN and Infinity are not JSON numbers); it began: {shown:?}"
        )
    })?;
    let mut metrics = BTreeMap::new();
    for (name, value) in reply.outputs.0 {
        if spec.output(&name).is_none() {
            return Err(format!(
                "printed output '{name}', which [[model.outputs]] does not declare"
            ));
        }
        if metrics.contains_key(&name) {
            return Err(format!("printed output '{name}' twice"));
        }
        let v = value.as_f64().filter(|v| v.is_finite()).ok_or_else(|| {
            format!("printed output '{name}' = {value}, which is not a finite number")
        })?;
        metrics.insert(name, Some(v));
    }
    if let Some(missing) = spec
        .outputs
        .iter()
        .find(|o| !metrics.contains_key(o.output.name))
    {
        return Err(format!("did not print output '{}'", missing.output.name));
    }
    Ok(PointRecord {
        natural_frequencies_hz: Vec::new(),
        metrics,
        series_t0_s: 0.0,
        series_dt_s: 0.0,
        series: BTreeMap::new(),
        static_residual_rel: 0.0,
        rhs_evaluations: 0,
    })
}

/// The command's reply.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Reply {
    outputs: Pairs,
}

/// A JSON object's entries in order, duplicates kept (a map would silently keep the last).
struct Pairs(Vec<(String, serde_json::Value)>);

impl<'de> Deserialize<'de> for Pairs {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Pairs;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object of output names and numbers")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Pairs, A::Error> {
                let mut v = Vec::new();
                while let Some(entry) = map.next_entry::<String, serde_json::Value>()? {
                    v.push(entry);
                }
                Ok(Pairs(v))
            }
        }
        d.deserialize_map(V)
    }
}

/// At most `jobs` evaluations of a command at once (a counting semaphore); unlimited without.
#[derive(Debug, Default)]
pub struct Slots {
    jobs: Option<usize>,
    busy: Mutex<usize>,
    freed: Condvar,
}

impl Slots {
    /// At most `jobs` evaluations at once (`None`: unlimited).
    pub fn new(jobs: Option<usize>) -> Self {
        Self {
            jobs,
            ..Self::default()
        }
    }

    /// Waits for a free slot; it is given back when the guard drops.
    fn acquire(&self) -> SlotGuard<'_> {
        let mut busy = self.busy.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(jobs) = self.jobs {
            while *busy >= jobs {
                busy = self.freed.wait(busy).unwrap_or_else(|p| p.into_inner());
            }
        }
        *busy += 1;
        SlotGuard(self)
    }
}

struct SlotGuard<'a>(&'a Slots);

impl Drop for SlotGuard<'_> {
    fn drop(&mut self) {
        let mut busy = self.0.busy.lock().unwrap_or_else(|p| p.into_inner());
        *busy -= 1;
        self.0.freed.notify_one();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::spec::command_spec::{CommandOutput, CommandParameter};
    use crate::study::spec::output::ExternalOutput;

    fn spec() -> CommandSpec {
        CommandSpec {
            argv: vec!["python3".into(), "m.py".into()],
            program: "/usr/bin/python3".into(),
            working_dir: ".".into(),
            version: "1".into(),
            timeout_s: 1.0,
            jobs: None,
            env: vec![],
            parameters: vec![CommandParameter {
                key: "x_mm".into(),
                unit: "mm".into(),
                nominal: 1.0,
                min: 0.0,
                max: 2.0,
            }],
            outputs: ["a", "b"]
                .iter()
                .map(|n| CommandOutput {
                    output: ExternalOutput::intern(n, "um"),
                    lower_limit: None,
                    upper_limit: None,
                })
                .collect(),
            file_hashes: vec![],
        }
    }

    #[test]
    fn replies_are_read_strictly() {
        let s = spec();
        let rec = parse_outputs(&s, br#" {"outputs": {"b": 2, "a": 1.5}} "#).unwrap();
        assert_eq!(rec.metrics["a"], Some(1.5));
        assert_eq!(rec.metrics["b"], Some(2.0));
        for (reply, needle) in [
            ("", "printed nothing"),
            ("  \n", "printed nothing"),
            (r#"{"outputs": {"a": 1, "a": 2, "b": 0}}"#, "'a' twice"),
            (r#"{"outputs": {"a": 1}}"#, "did not print output 'b'"),
            (
                r#"{"outputs": {"a": 1, "b": 2, "c": 3}}"#,
                "does not declare",
            ),
            (r#"{"outputs": {"a": null, "b": 2}}"#, "not a finite number"),
            (r#"{"outputs": {"a": NaN, "b": 2}}"#, "NaN and Infinity"),
            (
                r#"{"outputs": {"a": 1e999, "b": 2}}"#,
                "not the JSON object",
            ),
            (r#"{"outputs": {"a": 1, "b": 2}} {"#, "not the JSON object"),
            (
                r#"{"outputs": {"a": 1, "b": 2}, "extra": 1}"#,
                "not the JSON object",
            ),
            ("[1, 2]", "not the JSON object"),
        ] {
            let e = parse_outputs(&s, reply.as_bytes()).unwrap_err();
            assert!(e.contains(needle), "{reply:?}: {e}");
        }
    }

    #[test]
    fn points_outside_the_range_are_invalid_and_the_rest_take_the_nominal() {
        let m = CommandModel::new(Arc::new(spec()), vec!["x_mm".into()]);
        assert_eq!(m.values_at(&[1.5]).unwrap()["x_mm"], 1.5);
        assert!(m.values_at(&[2.5]).is_err());
        assert!(m.values_at(&[f64::NAN]).is_err());
        let none = CommandModel::new(Arc::new(spec()), vec![]);
        assert_eq!(none.values_at(&[]).unwrap()["x_mm"], 1.0);
        // The key holds every value and the condition; the identity holds no geartol version.
        let c = Condition { speed_rpm: 10.0 };
        assert_ne!(
            m.cache_key(&[1.5], &c).unwrap(),
            m.cache_key(&[1.25], &c).unwrap()
        );
        assert!(m.identity().get("crate_version").is_none());
    }

    #[test]
    fn stderr_tail_quotes_the_last_lines() {
        let text: String = (0..30).map(|i| format!("line {i}\n")).collect();
        let tail = stderr_tail(text.as_bytes());
        assert!(tail.contains("| line 29") && tail.contains("| line 20"));
        assert!(!tail.contains("line 19"));
        assert!(stderr_tail(b"").contains("was empty"));
    }
}
