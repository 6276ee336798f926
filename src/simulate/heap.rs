//! Keeping the simulation's buffers resident: glibc's malloc told once per process to keep freed
//! memory instead of handing it back to the kernel.
//!
//! A simulation allocates its window's samples (5120 × 12 f64 ≈ 0.5 MB for song2025) and its
//! [`super::series::TimeSeries`] (the times and 18 channels ≈ 0.8 MB) and frees both when the caller drops the
//! response. With glibc's defaults (`M_TRIM_THRESHOLD` 128 KiB, rising only to twice the largest
//! freed `mmap` chunk) the heap top is returned to the kernel after every simulation, and the next
//! one faults its ~250 pages back in, each zeroed by the kernel: 16,572 minor page faults for one
//! run of `benches/model.rs` (63 simulations), about a tenth of its CPU time as system time
//! (`/usr/bin/time`; `perf` shows the kernel's `post_alloc_hook` under `TimeSeries::push`). With
//! [`keep_freed_memory`] the same run takes 464.
//!
//! The thresholds, per glibc's `mallopt(3)`: blocks up to [`MMAP_THRESHOLD_BYTES`] come from the
//! heap (not a fresh `mmap` per allocation), and the heap is trimmed only when more than
//! [`TRIM_THRESHOLD_BYTES`] lie free at its top. The peak footprint is unchanged (memory is kept
//! after a free, never taken earlier); a process ends with at most the trim threshold more resident
//! than before. Setting either turns off glibc's dynamic adjustment of both. Numbers never depend on
//! it. On other C libraries (musl, non-Linux) it does nothing.

use std::sync::Once;

/// Allocations at or above this size \[bytes\] get their own `mmap` (glibc's default: 128 KiB).
pub const MMAP_THRESHOLD_BYTES: i32 = 32 << 20;

/// Free memory at the heap top beyond this \[bytes\] is returned to the kernel (default: 128 KiB).
pub const TRIM_THRESHOLD_BYTES: i32 = 64 << 20;

/// Sets glibc's thresholds (module docs) the first time it is called in the process.
pub fn keep_freed_memory() {
    static ONCE: Once = Once::new();
    ONCE.call_once(set_thresholds);
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn set_thresholds() {
    // SAFETY: mallopt only changes malloc's tuning parameters; it is thread-safe in glibc and the
    // values are within its documented ranges (the mmap threshold at most HEAP_MAX_SIZE / 2 = 32 MiB).
    // A refusal (return value 0) leaves glibc's defaults, which are correct, only slower.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES);
        libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn set_thresholds() {}
