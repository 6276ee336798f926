//! `check` and `run`: study files from the command line, with progress bars on stderr.

use super::CliError;
use geartol::interval::Progress;
use geartol::report::{check_output_target, format_short, Cell, Table};
use geartol::study::evaluation::cache::{nested, Cache};
use geartol::study::evaluation::evaluator::Evaluator;
use geartol::study::job::{estimate, JobSize};
use geartol::study::run::{run_study, RunSummary};
use geartol::study::spec::limits::{CONFIRM_EVALUATIONS, NOTICE_WALL_S};
use geartol::study::Study;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Cache options shared by the commands that evaluate the model.
#[derive(clap::Args, Debug, Clone)]
pub struct CacheArgs {
    /// Do not read or write the evaluation cache.
    #[arg(long)]
    pub no_cache: bool,
    /// Cache folder (default: $GEARTOL_CACHE_DIR, else .geartol-cache).
    #[arg(long, value_name = "DIR")]
    pub cache_dir: Option<PathBuf>,
    /// No progress bars, notes or result table (a long job's estimate and errors are still printed;
    /// the results are in the report folder, and on stdout with --json).
    #[arg(long)]
    pub quiet: bool,
}

/// Confirmation of a large job.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct JobArgs {
    /// Run a job past the size caps (more than 100,000 evaluations to compute, or an estimated
    /// 8 hours); without it such a job is refused before anything is computed.
    #[arg(long)]
    pub yes: bool,
}

impl CacheArgs {
    /// The cache to use (`None` with `--no-cache`); an empty `--cache-dir` or `GEARTOL_CACHE_DIR`
    /// is bad input.
    pub fn cache(&self) -> Result<Option<Cache>, CliError> {
        if self.no_cache {
            return Ok(None);
        }
        Cache::locate(self.cache_dir.as_deref())
            .map(Some)
            .map_err(CliError::bad_input)
    }
}

pub fn load(path: &Path) -> Result<Study, CliError> {
    Study::load(path).map_err(CliError::bad_input)
}

/// `check`: the study file, its report folder against the cache folder, and the job's size; says
/// when `run` will need `--yes`. Nothing is computed.
pub fn check(path: &Path, cache_args: &CacheArgs) -> Result<(), CliError> {
    let s = load(path)?;
    let cache = cache_args.cache()?;
    refuse_unusable_output(&s, cache.as_ref())?;
    let size = JobSize::of(&s)?;
    eprintln!(
        "{}: ok — study '{}', {} uncertain parameter(s), {} toleranced parameter(s), {} speed(s), report folder {}; at most {} true-model evaluations ({} planned, at most {} for verification, at most {} to refine rows that fail validation)",
        path.display(),
        s.source.name,
        s.analyses.as_ref().map_or(0, |a| a.uncertain.len()),
        s.allocation.as_ref().map_or(0, |a| a.tolerances.len()),
        s.model.speeds_rpm.len(),
        s.output_dir.display(),
        size.total(),
        size.planned(),
        size.verification_max(),
        size.refinement_max()
    );
    if let Some(note) = confirmation_note(&size) {
        eprintln!("{note}");
    }
    Ok(())
}

/// What `check` says when `run` will need `--yes` by the count of evaluations alone: the plan and
/// one verification round (as in `Estimate::needs_confirmation`, before the cache is counted).
/// The time criterion needs the model timed, which `check` does not do.
pub fn confirmation_note(size: &JobSize) -> Option<String> {
    let round: u128 = size.speeds.iter().map(|l| l.verification_round).sum();
    let count = size.planned().saturating_add(round);
    (count > CONFIRM_EVALUATIONS).then(|| {
        format!(
            "note: `geartol run` will need --yes: {count} evaluations to compute (the plan and one verification round) exceed {CONFIRM_EVALUATIONS}, unless the cache already holds enough of them; run also times the model and asks for --yes past an estimated {}",
            geartol::study::job::duration_text(geartol::study::spec::limits::CONFIRM_WALL_S)
        )
    })
}

/// Exit 2, naming the study file, `output_dir`'s line and the key, when the report folder exists
/// and is not a geartol report that may be replaced (see `geartol::report::output`), or when it
/// and the cache folder are the same or one holds the other (the report could then never be
/// written: the cache's entries are not the report's files; [`refuse_overlap`]).
pub fn refuse_unusable_output(study: &Study, cache: Option<&Cache>) -> Result<(), CliError> {
    check_output_target(&study.output_dir)
        .map_err(|e| CliError::bad_input(study.output_dir_error(e)))?;
    refuse_overlap(study, cache)
}

/// Exit 2 when the report folder and the cache folder are the same or one holds the other.
pub fn refuse_overlap(study: &Study, cache: Option<&Cache>) -> Result<(), CliError> {
    if let Some(c) = cache.filter(|c| nested(c.dir(), &study.output_dir)) {
        return Err(CliError::bad_input(study.output_dir_error(format!(
            "the report folder {} and the cache folder {} are the same or one holds the other: give them separate places (another output_dir, or --cache-dir)",
            study.output_dir.display(),
            c.dir().display()
        ))));
    }
    Ok(())
}

/// What a command will compute of a study's job.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobPart {
    /// The whole job (`run`).
    Whole,
    /// One shard of `n` of the plan (`eval`).
    Shard(usize),
    /// Nothing: the plan is only listed (`plan`); never refused.
    Listing,
}

/// Before computing: estimates the job (evaluations, measured time) and prints it on stderr — also
/// with `--quiet` when it is long ([`NOTICE_WALL_S`]) — and refuses a job past the caps of
/// `Estimate::needs_confirmation` unless `yes` (exit 2). A shard is judged by its share.
/// A command model's command line, printed (even with --quiet) before anything starts it.
fn announce_command(study: &Study) {
    if let Some(spec) = &study.model.command {
        eprintln!(
            "model command: {} (in {}, timeout {} s per evaluation)",
            spec.command_line(),
            spec.working_dir.display(),
            spec.timeout_s
        );
    }
}

pub fn announce_job(
    study: &Study,
    cache: Option<&Cache>,
    quiet: bool,
    yes: bool,
    part: JobPart,
) -> Result<(), CliError> {
    let mut est = estimate(study, cache)?;
    if !matches!(part, JobPart::Listing) {
        announce_command(study);
    }
    if let JobPart::Shard(n) = part {
        est = est.shard_share(n);
    }
    let confirm = match part {
        JobPart::Listing => None,
        _ => est.needs_confirmation(),
    };
    if !quiet || est.expected_wall_s > NOTICE_WALL_S || confirm.is_some() {
        eprintln!("{}", est.summary());
    }
    match confirm {
        Some(why) if !yes => Err(CliError::bad_input(format!(
            "{}: this job is large ({why}); rerun with --yes to run it, or shrink the study (fewer parameters, a lower surrogate.order, fewer verification_points)",
            study.source.source_path.display()
        ))),
        _ => Ok(()),
    }
}

/// A progress reporter: one bar per stage, on stderr.
pub struct Bars {
    quiet: bool,
    current: Mutex<Option<(String, ProgressBar)>>,
}

impl Bars {
    pub fn new(quiet: bool) -> Self {
        Self {
            quiet,
            current: Mutex::new(None),
        }
    }

    pub fn finish(&self) {
        if let Some((_, bar)) = self
            .current
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
        {
            bar.finish();
        }
    }
}

impl Progress for Bars {
    fn update(&self, stage: &str, done: usize, total: usize) {
        if self.quiet {
            return;
        }
        let mut cur = self.current.lock().unwrap_or_else(|e| e.into_inner());
        let same = cur.as_ref().is_some_and(|(s, _)| s == stage);
        if !same {
            if let Some((_, bar)) = cur.take() {
                bar.finish();
            }
            let bar = ProgressBar::new(total as u64);
            bar.set_style(
                ProgressStyle::with_template(
                    "{msg:<40} [{bar:30}] {pos}/{len} evaluations, ETA {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar.set_message(stage.to_string());
            *cur = Some((stage.to_string(), bar));
        }
        if let Some((_, bar)) = cur.as_ref() {
            bar.set_position(done as u64);
        }
    }
}

/// The default study, embedded in the binary.
pub const DEFAULT_STUDY: &str = include_str!("../../studies/default.toml");

/// Runs the embedded default study (`geartol` without a command).
pub fn run_default(cache_args: &CacheArgs, json_out: bool) -> Result<(), CliError> {
    let study = Study::from_text(Path::new("studies/default.toml (embedded)"), DEFAULT_STUDY)
        .map_err(CliError::bad_input)?;
    run_loaded(study, cache_args, &JobArgs::default(), json_out)
}

pub fn run(
    path: &Path,
    cache_args: &CacheArgs,
    job: &JobArgs,
    json_out: bool,
) -> Result<(), CliError> {
    run_loaded(load(path)?, cache_args, job, json_out)
}

/// Prints the allocation's overview tables (stdout), the report's own columns.
fn print_allocation(
    alloc: &geartol::study::spec::allocation::AllocationStudy,
    o: &geartol::study::allocation::AllocationOutcome,
) {
    for t in geartol::study::presentation::allocation_report::overview_tables(alloc, o) {
        print_table(&t);
    }
    println!(
        "  verification: {} true-model samples, max violation {} ({})",
        o.samples.len(),
        o.verified
            .verification
            .max_violation
            .map_or("—".into(), |v| format!("{v:.3e}")),
        if o.verified.verification.passed {
            "all constraints hold"
        } else {
            "NOT verified"
        }
    );
    let words = geartol::study::presentation::drawing_report::cli_lines(o)
        .into_iter()
        .chain(geartol::study::presentation::companion_report::paragraph(o));
    for line in words {
        println!("{line}");
    }
}

/// A table as aligned plain text: the caption, then the header and rows indented, numbers to the
/// table's significant digits and right-aligned, an empty cell as `—`.
fn print_table(t: &Table) {
    let text = |c: &Cell| match c {
        Cell::Number(x) => format_short(*x, t.precision),
        Cell::Empty => "—".to_string(),
        c => c.to_plain(),
    };
    let rows: Vec<Vec<String>> = t
        .rows
        .iter()
        .map(|r| r.iter().map(text).collect())
        .collect();
    let width = |i: usize| {
        rows.iter()
            .map(|r| r[i].chars().count())
            .chain([t.headers[i].chars().count()])
            .max()
            .unwrap_or(0)
    };
    let widths: Vec<usize> = (0..t.headers.len()).map(width).collect();
    let numeric: Vec<bool> = (0..t.headers.len())
        .map(|i| {
            t.rows
                .iter()
                .any(|r| matches!(r[i], Cell::Number(_) | Cell::Integer(_)))
        })
        .collect();
    let line = |cells: &[String]| {
        let padded: Vec<String> = cells
            .iter()
            .zip(widths.iter().zip(&numeric))
            .map(|(c, (&w, &right))| match right {
                true => format!("{c:>w$}"),
                false => format!("{c:<w$}"),
            })
            .collect();
        println!("  {}", padded.join("  ").trim_end());
    };
    println!("{}", t.caption);
    line(&t.headers);
    for r in &rows {
        line(r);
    }
}

/// Prints the warnings the run's evaluator logged (the library never prints), one per line on stderr.
pub fn print_warnings(evaluator: &Evaluator) {
    for line in evaluator.log_snapshot().warning_lines() {
        eprintln!("{line}");
    }
}

fn run_loaded(
    study: Study,
    cache_args: &CacheArgs,
    job: &JobArgs,
    json_out: bool,
) -> Result<(), CliError> {
    let cache = cache_args.cache()?;
    refuse_unusable_output(&study, cache.as_ref())?;
    announce_job(
        &study,
        cache.as_ref(),
        cache_args.quiet,
        job.yes,
        JobPart::Whole,
    )?;
    let bars = Bars::new(cache_args.quiet);
    let evaluator = Evaluator::new(cache.as_ref(), &bars);
    let result = run_study(&study, &evaluator);
    bars.finish();
    print_warnings(&evaluator);
    let summary = result?;
    if json_out {
        print_run_json(&study, &summary);
    } else if !cache_args.quiet {
        if let (Some(o), Some(a)) = (&summary.allocation, &study.allocation) {
            print_allocation(a, o);
        }
        eprintln!(
            "wrote {} ({} files){}",
            summary.written.dir.display(),
            summary.written.files.len(),
            if summary.flags > 0 {
                format!("; {} flag(s): see report.html", summary.flags)
            } else {
                String::new()
            }
        );
    }
    allocation_failure(&summary).map_or(Ok(()), Err)
}

/// `run --json`: the report folder, its files, the flags and the allocation's status and cost.
fn print_run_json(study: &Study, summary: &RunSummary) {
    let v = serde_json::json!({
        "study": study.source.name,
        "report_dir": summary.written.dir,
        "files": summary.written.files,
        "flags": summary.flags,
        "allocation_status": summary.allocation.as_ref().map(geartol::study::presentation::allocation_report::status_word),
        "total_cost": summary.allocation.as_ref().and_then(|o| o.verified.allocation.total_cost),
    });
    println!("{}", serde_json::to_string_pretty(&v).expect("JSON"));
}

/// The error of a run whose allocation produced no verified design: exit 3 (infeasible), or 4 for
/// an `unresolved` search (not proven infeasible); `None` otherwise.
fn allocation_failure(summary: &RunSummary) -> Option<CliError> {
    if !summary.allocation_failed() {
        return None;
    }
    let o = summary.allocation.as_ref().expect("failed allocation");
    let status = geartol::study::presentation::allocation_report::status_word(o);
    // not proven infeasible: the search ran out without a verified design (exit 4, not 3)
    let error = match status {
        "unresolved" => CliError::numerical,
        _ => CliError::infeasible,
    };
    // the allocator's message is about the surrogate bounds: a verdict only where the true model
    // showed it (proven infeasible), otherwise said as what the surrogate suggests
    let surrogate = match status {
        "unresolved" => "the surrogate bounds suggest (not shown on the true model): ",
        _ => "",
    };
    Some(error(format!(
        "no verified tolerance design: allocation status {}: {surrogate}{}{} (report written to {})",
        status,
        o.verified.allocation.message,
        geartol::study::presentation::allocation_report::true_model_verdict(o)
            .map_or(String::new(), |t| format!("; {t}")),
        summary.written.dir.display()
    )))
}
