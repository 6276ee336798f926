//! The atomic report-folder writer and the CSV helpers.

use crate::report_support;

use std::fs;
use std::path::{Path, PathBuf};

use geartol::report::*;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("geartol-report-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

fn bundle() -> ReportBundle {
    let th = report_support::time_history();
    let csv = time_history_csv(&th, "N").unwrap();
    ReportBundle {
        results_json: Some(ResultsJson::Value(
            serde_json::json!({"study": "demo", "f1": [1.0, 2.0]}),
        )),
        figures: vec![
            Figure::new(
                "mesh_force",
                "Mesh force envelope",
                FigureKind::TimeHistory(th),
            ),
            Figure::new(
                "tornado",
                "Ranking",
                FigureKind::Tornado(report_support::tornado()),
            ),
        ],
        report: Some(Report {
            title: "Demo study".into(),
            ..Default::default()
        }),
        csv_files: vec![CsvFile {
            name: "mesh_force_envelope".into(),
            contents: csv,
        }],
    }
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn writes_all_files_and_replaces_previous() {
    let root = scratch("replace");
    let target = root.join("demo");
    let w = write_report_folder(&target, &bundle()).unwrap();
    assert_eq!(
        listing(&target),
        [
            ".geartol-report.json",
            "mesh_force.png",
            "mesh_force.svg",
            "mesh_force_envelope.csv",
            "report.html",
            "results.json",
            "tornado.png",
            "tornado.svg"
        ]
    );
    assert_eq!(w.files.len(), 7);
    assert!(w.stale_previous.is_none());
    let json: serde_json::Value =
        serde_json::from_slice(&fs::read(target.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["study"], "demo");
    let html = fs::read_to_string(target.join("report.html")).unwrap();
    assert_eq!(html.matches("<svg").count(), 2, "both figures inline");
    let png = image::open(target.join("tornado.png")).unwrap();
    assert_eq!((png.width(), png.height()), (1200, 800));
    let csv = fs::read_to_string(target.join("mesh_force_envelope.csv")).unwrap();
    assert!(csv.starts_with("t_s,lower_N,nominal_N,upper_N\n"));
    assert_eq!(csv.lines().count(), 2001);

    // A file someone added makes the folder not ours: refused, and it stays.
    fs::write(target.join("stale.txt"), "old").unwrap();
    let mut b = bundle();
    b.report.as_mut().unwrap().title = "Second run".into();
    let e = write_report_folder(&target, &b).unwrap_err();
    assert!(matches!(e, ReportError::ForeignFolder { .. }), "{e}");
    assert!(e.to_string().contains("stale.txt"), "{e}");
    assert_eq!(fs::read_to_string(target.join("stale.txt")).unwrap(), "old");
    // Without it, our own report is replaced.
    fs::remove_file(target.join("stale.txt")).unwrap();
    write_report_folder(&target, &b).unwrap();
    assert!(fs::read_to_string(target.join("report.html"))
        .unwrap()
        .contains("Second run"));
    // Nothing left beside it.
    assert_eq!(listing(&root), ["demo"]);
}

#[test]
fn failing_figure_leaves_previous_folder_untouched() {
    let root = scratch("fail");
    let target = root.join("demo");
    write_report_folder(&target, &bundle()).unwrap();
    let before: Vec<(String, Vec<u8>)> = listing(&target)
        .into_iter()
        .map(|n| {
            let b = fs::read(target.join(&n)).unwrap();
            (n, b)
        })
        .collect();

    // The second figure fails after results.json, the CSV and the first figure were written.
    let mut b = bundle();
    b.report.as_mut().unwrap().title = "Must not appear".into();
    let mut bad = report_support::tornado();
    bad.bars[2].low = f64::NAN;
    b.figures[1] = Figure::new("tornado", "Ranking", FigureKind::Tornado(bad));
    let err = write_report_folder(&target, &b).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("figure 'tornado'") && msg.contains("Bearing clearance"),
        "{msg}"
    );

    let after: Vec<(String, Vec<u8>)> = listing(&target)
        .into_iter()
        .map(|n| {
            let b = fs::read(target.join(&n)).unwrap();
            (n, b)
        })
        .collect();
    assert_eq!(before, after, "previous report changed");
    assert_eq!(listing(&root), ["demo"], "temporary folder left behind");
}

#[test]
fn failure_without_previous_folder_creates_nothing() {
    let root = scratch("fresh");
    let target = root.join("new");
    let mut b = bundle();
    let mut th = report_support::time_history();
    th.nominal[3] = f64::NAN;
    b.figures[0] = Figure::new("mesh_force", "", FigureKind::TimeHistory(th));
    assert!(write_report_folder(&target, &b).is_err());
    assert!(!target.exists());
    assert!(listing(&root).is_empty());
}

#[test]
fn bad_names_are_refused_before_writing() {
    let root = scratch("names");
    let target = root.join("demo");
    let mut b = bundle();
    b.figures[0].name = "../escape".into();
    assert!(matches!(
        write_report_folder(&target, &b),
        Err(ReportError::InvalidName(_))
    ));
    let mut b = bundle();
    b.figures[1].name = "mesh_force".into();
    assert!(matches!(
        write_report_folder(&target, &b),
        Err(ReportError::DuplicateName(_))
    ));
    let mut b = bundle();
    b.csv_files[0].name = "results".into();
    b.csv_files.push(CsvFile {
        name: "results".into(),
        contents: String::new(),
    });
    assert!(matches!(
        write_report_folder(&target, &b),
        Err(ReportError::DuplicateName(_))
    ));
    assert!(listing(&root).is_empty());
}

#[test]
fn target_that_is_a_file_is_not_clobbered() {
    let root = scratch("file");
    let target = root.join("demo");
    fs::write(&target, "precious").unwrap();
    let e = write_folder_atomically(&target, &[("a.txt".into(), b"x".to_vec())]).unwrap_err();
    assert!(matches!(e, ReportError::ForeignFolder { .. }), "{e}");
    assert_eq!(fs::read_to_string(&target).unwrap(), "precious");
    assert_eq!(listing(&root), ["demo"]);
}

#[test]
fn raw_json_bytes_are_written_as_given() {
    let root = scratch("bytes");
    let target = root.join("out");
    let b = ReportBundle {
        results_json: Some(ResultsJson::Bytes(b"{\"a\":1}".to_vec())),
        ..Default::default()
    };
    write_report_folder(&target, &b).unwrap();
    assert_eq!(fs::read(target.join("results.json")).unwrap(), b"{\"a\":1}");
}

#[test]
fn table_csv_quotes_text_and_keeps_full_precision_without_float_noise() {
    let t = Table {
        caption: "x".into(),
        headers: vec!["name".into(), "value [N]".into()],
        rows: vec![
            vec!["a, \"quoted\"".into(), Cell::Number(0.1 + 0.2)],
            vec!["b".into(), Cell::Integer(3)],
            vec!["c".into(), Cell::Number(0.17653003297363698)],
            vec!["d".into(), Cell::Number(2560.0 - 2559.9999999999995)],
        ],
        precision: 2,
        note: None,
    };
    // 0.1 + 0.2's last bit is noise (0.3); a real value keeps its 17 digits; a difference's
    // residue far below the column's values is 0
    assert_eq!(
        table_csv(&t),
        "name,value [N]\n\"a, \"\"quoted\"\"\",0.3\nb,3\nc,0.17653003297363698\nd,0\n"
    );
}

#[test]
fn table_csv_rounds_a_value_before_a_run_of_eight_nines_or_zeros() {
    // the optimiser's half-width at its bound t_max = 0.3 kg (catalogue-iso5753), a sum's last bit,
    // and a real value with seven nines, which stays
    let t = Table {
        caption: "x".into(),
        headers: vec!["name".into(), "± half-width [kg]".into()],
        rows: vec![
            vec!["a".into(), Cell::Number(0.2999999999935009)],
            vec!["b".into(), Cell::Number(6.9869061390995855)],
            vec!["c".into(), Cell::Number(123.000000004)],
            vec!["d".into(), Cell::Number(0.2999999912)],
        ],
        precision: 5,
        note: None,
    };
    assert_eq!(
        table_csv(&t),
        "name,± half-width [kg]\na,0.3\nb,6.9869061390995855\nc,123\nd,0.2999999912\n"
    );
    assert_eq!(numfmt::round_before_noise_run(1000000001.0), 1000000001.0);
}
