//! Replays the checked-in fuzz corpus (`tests/fuzz/corpus/<target>/`) through the fuzz targets,
//! without a fuzzer: every seed, every malformed variant and every crash input ever found (each
//! added as a regression case) runs on every `cargo test --workspace`. A panic in a target fails
//! the test and names the file.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

fn replay(target: &str, f: fn(&[u8]), at_least: usize) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(
        files.len() >= at_least,
        "{}: {} files, expected at least {at_least}",
        dir.display(),
        files.len()
    );
    let mut failed = Vec::new();
    for p in &files {
        let data = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        if catch_unwind(AssertUnwindSafe(|| f(&data))).is_err() {
            failed.push(p.display().to_string());
        }
    }
    assert!(
        failed.is_empty(),
        "{target}: {} of {} corpus files panicked (messages above):\n{}",
        failed.len(),
        files.len(),
        failed.join("\n")
    );
    println!("{target}: {} corpus files replayed", files.len());
}

#[test]
fn scenario_corpus() {
    replay("scenario", cropdust_fuzz::scenario, 20);
}

#[test]
fn design_corpus() {
    replay("design", cropdust_fuzz::design, 15);
}

#[test]
fn evaluate_corpus() {
    replay("evaluate", cropdust_fuzz::evaluate, 15);
}

/// The targets do reject what they must: a broken invariant panics (so the replay above can
/// fail).
#[test]
fn broken_invariants_panic() {
    use cropdust_core::{Outcome, Scenario};
    let s = Scenario::<f64>::seed();
    let mut o = Outcome::<f64>::default();
    o.n_physical = 10;
    o.simulated = 2;
    o.landed = 1;
    o.targets_total = 1000;
    o.pi1 = 1.0;
    o.pi2 = 1.0;
    o.pi = 2.0;
    // Fate counts (1) do not add up to the parcels simulated (2).
    assert!(catch_unwind(|| cropdust_fuzz::check_outcome(&s, &o, &[], 1000)).is_err());
    // Pi above w1 + w2 (nothing simulated, so every count agrees).
    o.n_physical = 0;
    o.simulated = 0;
    o.landed = 0;
    o.pi = 2.5;
    assert!(catch_unwind(|| cropdust_fuzz::check_outcome(&s, &o, &[], 1000)).is_err());
}
