//! Graceful Ctrl-C (SIGINT) and SIGTERM (what Slurm sends on `scancel` or at the time limit) for the
//! commands that evaluate the model.
//!
//! Nothing needs saving at that moment: every finished evaluation is already in the cache (each entry
//! is written atomically), an entry being written is a temporary file that readers ignore, and a
//! report folder is only replaced once a run has completed. So the handler only says so and exits
//! with 128 + the signal number (130 for SIGINT, 143 for SIGTERM); a rerun of the same command
//! continues from the cache.

const MESSAGE: &str = "\ngeartol: interrupted. Every finished evaluation is kept in the evaluation cache and no report folder was replaced; rerun the same command to continue.";

/// Installs the handlers: a thread waits for SIGINT or SIGTERM (signal-hook's self-pipe, so the
/// signal handler itself does nothing unsafe), says so on stderr and exits with 128 + the signal.
/// A failure to install them is a warning: the run itself is unaffected (no-op off Unix).
pub fn install() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        use signal_hook::iterator::Signals;
        match Signals::new([SIGINT, SIGTERM]) {
            Ok(mut signals) => {
                std::thread::spawn(move || {
                    if let Some(sig) = signals.forever().next() {
                        eprintln!("{MESSAGE}");
                        std::process::exit(128 + sig);
                    }
                });
            }
            Err(e) => eprintln!("warning: Ctrl-C and SIGTERM handlers not installed: {e}"),
        }
    }
}
