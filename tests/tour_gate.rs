//! The real pipeline's localization over time, gated: the `tours-ci` suite (the first tours of
//! `tracking`, both sides of the train / held-out split, cut to 80 views, and the first two
//! `wrong-floorplan` tours) through `replay` with the default parameters and the classical
//! matcher. Floors on what a robot would have acted on: online precision, wrong-fix episodes,
//! tours localized, and nothing published on another building's drawing; and on the belief
//! itself against the true `map <- odom`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_suite::{GATE_SUITE, SceneGroup, SuiteOptions, run_suite};

/// Floors below the values measured on this suite (docs/suites/tours-ci.md), so that a
/// regression, not noise, fails the test.
const MIN_PRECISION: f64 = 0.9;
const MAX_WRONG_EPISODES: usize = 2;
const MIN_TOURS_FIXED: usize = 2;
const MIN_LEADER_RIGHT_LATE: f64 = 0.5;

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
        all.wrong_episodes <= MAX_WRONG_EPISODES,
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
