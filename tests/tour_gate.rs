//! The real pipeline's localization over time, gated: the `tours-ci` suite (the first tours of
//! `tracking`, both sides of the train / held-out split, cut to 80 views, and the first two
//! `wrong-floorplan` tours) through `replay` with the default parameters and the classical
//! matcher. Floors on what a robot would have acted on: online precision, wrong-fix episodes,
//! tours localized, and nothing published on another building's drawing; and on the belief
//! itself against the true `map <- odom`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_suite::{GATE_SUITE, SceneGroup, SuiteOptions, run_suite};

// Floors at or below what this suite measured (docs/suites/tours-ci.md: precision 100 %, no
// wrong-fix episode, 3 of 4 tours fixed, the leader the truth in 75 % of the late chunks): the
// run is deterministic, so a change of the pipeline, not noise, fails the test.
/// Online precision (20 deg, 1 m) over the tours that published.
const MIN_PRECISION: f64 = 0.95;
/// Tracking tours with a correct fix (of 4).
const MIN_TOURS_FIXED: usize = 2;
/// Share of the late chunks whose belief leader is the truth (mean over the tracking tours).
const MIN_LEADER_RIGHT_LATE: f64 = 0.6;

#[test]
fn the_gate_tours_localize_with_the_classical_matcher_and_publish_nothing_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let options = SuiteOptions {
        name: GATE_SUITE.into(),
        out: dir.path().to_path_buf(),
        overrides: vec![],
        data_dir: None,
        keep_bags: false,
        limit: None,
    };
    let result = run_suite(&options, |line| eprintln!("{line}")).unwrap();
    let t = &result.table;
    eprintln!("{}", t.online_markdown());
    assert!(
        t.notes.iter().any(|n| n == "matcher.backend: classical"),
        "{:?}",
        t.notes
    );
    let all = t.online_aggregate(SceneGroup::All);
    assert_eq!(all.scenes, 6);
    assert_eq!(all.wrong_floorplan, 2);
    assert_eq!(
        all.nothing_published, all.wrong_floorplan,
        "another building's drawing was published"
    );
    let precision = all.precision.unwrap_or(1.0);
    assert!(precision >= MIN_PRECISION, "online precision {precision}");
    assert!(
        all.wrong_episodes == 0,
        "{} wrong-fix episodes",
        all.wrong_episodes
    );
    assert!(
        all.fixed >= MIN_TOURS_FIXED,
        "{} tours with a correct fix",
        all.fixed
    );
    let late = all.belief_late_leader_right.unwrap();
    assert!(
        late >= MIN_LEADER_RIGHT_LATE,
        "the belief's leader is the truth in {late} of the late chunks"
    );
}
