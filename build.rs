//! Build script: fingerprints the source of everything that determines a true-model evaluation
//! (`src/model`, `src/simulate`, `src/study/evaluation/evaluate.rs`), so that the evaluation cache
//! never serves results computed by different physics or numerics (even a round-off-level change
//! would otherwise make a cached run differ from a fresh one). Every path must exist: a missing one
//! reruns the script, and so rebuilds the library, on every cargo call.
//!
//! Only the code counts: lines that are comments (`//`, `///`, `//!`) and blank lines are left out
//! and each line is trimmed, so a documentation edit or a reformat keeps every cache entry valid.
//! (A comment after code on the same line still counts: cheap to be conservative there.)

use std::path::Path;

fn fnv1a(hash: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *hash ^= u64::from(*b);
        *hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

fn visit(dir: &Path, files: &mut Vec<std::path::PathBuf>) {
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                visit(&p, files);
            } else if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
}

fn main() {
    let mut files = Vec::new();
    for d in ["src/model", "src/simulate"] {
        println!("cargo:rerun-if-changed={d}");
        visit(Path::new(d), &mut files);
    }
    let evaluate = "src/study/evaluation/evaluate.rs";
    assert!(
        Path::new(evaluate).is_file(),
        "build.rs fingerprints {evaluate}: missing"
    );
    files.push(evaluate.into());
    println!("cargo:rerun-if-changed={evaluate}");
    files.sort();
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    for f in &files {
        fnv1a(&mut hash, f.to_string_lossy().replace('\\', "/").as_bytes());
        let text = std::fs::read_to_string(f).unwrap_or_default();
        for line in text.lines().map(str::trim) {
            if !line.is_empty() && !line.starts_with("//") {
                fnv1a(&mut hash, line.as_bytes());
                fnv1a(&mut hash, b"\n");
            }
        }
    }
    println!("cargo:rustc-env=GEARTOL_MODEL_SOURCE_HASH={hash:016x}");
}
