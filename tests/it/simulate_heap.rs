//! A warm simulation keeps its buffers resident (`geartol::simulate::heap`): glibc no longer hands
//! the freed window samples and series back to the kernel, so repeating a simulation on one thread
//! faults in almost no fresh pages. Without `heap::keep_freed_memory` each song2025 simulation
//! faulted its ~1.3 MB of buffers back in, about 250 minor page faults.

use geartol::model::{GearBearing, Preset};
use geartol::simulate::{simulate, SimSettings};

/// Minor page faults of the calling thread so far.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn thread_minor_faults() -> i64 {
    // SAFETY: `usage` is a valid, writable rusage; RUSAGE_THREAD is a Linux constant.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let rc = unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut usage) };
    assert_eq!(rc, 0, "getrusage failed");
    usage.ru_minflt
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
#[test]
fn a_repeated_simulation_faults_in_almost_no_fresh_pages() {
    let model = GearBearing::new(&Preset::Song2025.params(), 1000.0).unwrap();
    let settings = SimSettings {
        transient_s: 0.02,
        ..SimSettings::default()
    };
    // Warm-up: the first simulation on this thread grows the heap.
    for _ in 0..2 {
        drop(simulate(&model, &settings).unwrap());
    }
    let before = thread_minor_faults();
    let response = simulate(&model, &settings).unwrap();
    let faults = thread_minor_faults() - before;
    // The window's buffers alone are 5120 samples × (12 state + 19 series) f64 ≈ 310 pages of 4 KiB.
    assert_eq!(response.series.len(), 5120);
    assert!(
        faults < 60,
        "{faults} minor page faults in a warm simulation (about 250 when glibc trims the heap)"
    );
}
