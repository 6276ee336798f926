//! Graceful Ctrl-C (SIGINT) and SIGTERM (what Slurm sends on `scancel` or at the time limit) for the
//! commands that evaluate the model.
//!
//! Nothing needs saving at that moment: every finished evaluation is already in the cache (each entry
//! is written atomically), an entry being written is a temporary file that readers ignore, and a
//! report folder is only replaced once a run has completed. So the handler only says so and exits
//! with 128 + the signal number (130 for SIGINT, 143 for SIGTERM); a rerun of the same command
//! continues from the cache.

#[cfg(unix)]
mod imp {
    const SIGINT: i32 = 2;
    const SIGTERM: i32 = 15;

    const MESSAGE: &[u8] = b"\ngeartol: interrupted. Every finished evaluation is kept in the evaluation cache and no report folder was replaced; rerun the same command to continue.\n";

    extern "C" {
        fn signal(signum: i32, handler: extern "C" fn(i32)) -> usize;
        fn write(fd: i32, buf: *const u8, count: usize) -> isize;
        fn _exit(status: i32) -> !;
    }

    extern "C" fn on_signal(sig: i32) {
        // SAFETY: write(2) and _exit(2) are async-signal-safe; MESSAGE is a static byte string.
        unsafe {
            let _ = write(2, MESSAGE.as_ptr(), MESSAGE.len());
            _exit(128 + sig)
        }
    }

    pub fn install() {
        // SAFETY: installs a handler that only calls async-signal-safe functions.
        unsafe {
            signal(SIGINT, on_signal);
            signal(SIGTERM, on_signal);
        }
    }
}

/// Installs the handlers (no-op off Unix).
pub fn install() {
    #[cfg(unix)]
    imp::install();
}
