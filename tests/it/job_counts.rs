//! Issue 23 item 6: the job size `check` announces ([`JobSize::of`], counted arithmetically) agrees,
//! for every study in studies/, with the point sets the run builds — without evaluating any of
//! them: the planned evaluations exactly (analyses and allocation surrogates, built by the plan),
//! and the Monte Carlo parts of each speed's probability constraints exactly as the verification
//! draws them, counted in every verification round of the bound.

use geartol::study::allocation::probability::true_model_parts;
use geartol::study::allocation::worst_case_companion::worst_case_study;
use geartol::study::job::{monte_carlo_parts, JobSize};
use geartol::study::Study;
use std::path::PathBuf;

/// Every study file shipped in studies/.
fn shipped_studies() -> Vec<(String, Study)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 10, "{} study files", paths.len());
    paths
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let study = Study::load(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
            (name, study)
        })
        .collect()
}

#[test]
fn the_planned_count_is_the_plan_built_for_every_study() {
    for (name, study) in shipped_studies() {
        let size = JobSize::of(&study).unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut built = 0u128;
        if study.analyses.is_some() {
            let plan = geartol::study::analysis::plan(&study).unwrap();
            built += plan.evaluations().len() as u128;
        }
        if let Some(a) = &study.allocation {
            built += geartol::study::allocation::planned(&study, a)
                .unwrap()
                .len() as u128;
        }
        assert_eq!(size.planned(), built, "{name}: counted vs built");
        // the listing `plan` shards is the same points without repeats
        let listed = geartol::study::plan::planned_evaluations(&study).unwrap();
        assert!(listed.len() as u128 <= built, "{name}");
    }
}

#[test]
fn the_monte_carlo_parts_counted_are_the_parts_built_for_every_study() {
    let mut statistical = 0;
    for (name, study) in shipped_studies() {
        let Some(a) = &study.allocation else { continue };
        let mut parts_per_round = 0u128;
        for (s, &speed) in study.model.speeds_rpm.iter().enumerate() {
            let here: Vec<usize> = (0..a.constraints.len())
                .filter(|&j| a.constraints[j].speed == s)
                .collect();
            let counted = monte_carlo_parts(a, s);
            let built = true_model_parts(a, &here, speed).map_or(0, |p| p.len() as u128);
            assert_eq!(counted, built, "{name} at {speed} rpm: counted vs drawn");
            parts_per_round += counted;
        }
        if parts_per_round == 0 {
            continue;
        }
        statistical += 1;
        // the bound counts the parts in every round: the same study with its probability limits
        // asked of every part (no Monte Carlo) is smaller by at least the rounds' parts
        let mut worst_case = study.clone();
        let mut wc = worst_case_study(a);
        wc.worst_case_companion = a.worst_case_companion;
        worst_case.allocation = Some(wc);
        let with = JobSize::of(&study).unwrap().verification_max();
        let without = JobSize::of(&worst_case).unwrap().verification_max();
        let rounds = u128::from(a.verification_rounds) * parts_per_round;
        assert!(
            with >= without + rounds,
            "{name}: {with} vs {without} + {rounds} parts"
        );
    }
    assert!(
        statistical > 0,
        "no shipped study has a probability constraint"
    );
}
