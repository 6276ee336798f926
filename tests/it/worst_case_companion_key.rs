//! `allocation.worst_case_companion`: on by default for a study with a probability limit, off on
//! request, and an error naming the key when asked for without a probability limit.

use geartol::study::Study;
use std::path::{Path, PathBuf};

fn text(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("studies")
        .join(name);
    std::fs::read_to_string(path).unwrap()
}

/// `name`'s text with `line` added to its `[allocation]` table.
fn with_key(name: &str, line: &str) -> Result<Study, String> {
    let t = text(name).replacen("[allocation]\n", &format!("[allocation]\n{line}\n"), 1);
    Study::from_text(Path::new(name), &t).map_err(|e| e.to_string())
}

fn companion(s: &Study) -> bool {
    s.allocation.as_ref().unwrap().worst_case_companion
}

#[test]
fn a_statistical_study_has_a_companion_unless_turned_off() {
    assert!(companion(
        &with_key("default-statistical.toml", "").unwrap()
    ));
    let off = with_key("default-statistical.toml", "worst_case_companion = false").unwrap();
    assert!(!companion(&off));
}

#[test]
fn a_worst_case_study_has_none_and_refuses_one() {
    assert!(!companion(&with_key("default.toml", "").unwrap()));
    let e = with_key("default.toml", "worst_case_companion = true").unwrap_err();
    assert!(e.contains("allocation.worst_case_companion"), "{e}");
    assert!(e.contains("no probability limit"), "{e}");
    let e = with_key("default.toml", "worst_case_companion = 1").unwrap_err();
    assert!(e.contains("worst_case_companion"), "{e}");
}
