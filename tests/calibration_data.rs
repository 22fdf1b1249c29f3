//! `floorplan_localizer calibration-data` on a tiny train split: well-formed rows, a `right`
//! column that agrees with the row's own error columns, the chunk bookkeeping consistent, and
//! the same rows for a scene whether it is generated alone (`--seed-offset`) or with others.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_suite::calibration_data::CSV_HEADER;
use fpl_tracking::calibration::{RIGHT_WITHIN_DEG, RIGHT_WITHIN_M};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

fn generate(out: &Path, args: &[&str]) -> Vec<Vec<String>> {
    let run = Command::new(env!("CARGO_BIN_EXE_floorplan_localizer"))
        .arg("calibration-data")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(CSV_HEADER));
    lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn rows_are_well_formed_and_right_agrees_with_the_errors() {
    let dir = tempfile::tempdir().unwrap();
    let columns: Vec<&str> = CSV_HEADER.split(',').collect();
    let col = |name: &str| columns.iter().position(|c| *c == name).unwrap();
    let rows = generate(
        &dir.path().join("two.csv"),
        &["--split", "train", "--scenes", "2"],
    );
    assert!(!rows.is_empty());
    let f = |row: &[String], name: &str| -> f64 { row[col(name)].parse().unwrap() };
    let mut chunks: BTreeMap<(String, String), Vec<&Vec<String>>> = BTreeMap::new();
    for row in &rows {
        assert_eq!(row.len(), columns.len(), "{row:?}");
        assert_eq!(row[col("split")], "train");
        assert!(["0", "1"].contains(&row[col("scene")].as_str()));
        assert!(["robot", "handheld"].contains(&row[col("walk")].as_str()));
        let (pos, yaw) = (f(row, "position_error_m"), f(row, "yaw_error_deg"));
        let right = row[col("right")].as_str();
        assert!(right == "0" || right == "1", "{row:?}");
        let expected = pos <= RIGHT_WITHIN_M && yaw <= RIGHT_WITHIN_DEG;
        assert_eq!(right == "1", expected, "{row:?}");
        assert!(pos.is_nan() || pos >= 0.0);
        assert!(yaw.is_nan() || (0.0..=180.0).contains(&yaw), "{row:?}");
        let angular = f(row, "median_angular_error_deg");
        assert!(
            angular.is_nan() || (0.0..=180.0).contains(&angular),
            "{row:?}"
        );
        assert!(f(row, "score").is_finite() && f(row, "best_score").is_finite());
        assert!((1.0..=10.0).contains(&f(row, "chunk_views")));
        chunks
            .entry((row[col("scene")].clone(), row[col("chunk_id")].clone()))
            .or_default()
            .push(row);
    }
    let mut fitted = 0;
    for (key, members) in &chunks {
        let ranks: Vec<usize> = members
            .iter()
            .map(|r| r[col("rank")].parse().unwrap())
            .collect();
        assert!(
            ranks.windows(2).all(|w| w[0] < w[1]),
            "{key:?}: ranks {ranks:?} repeat or are out of order"
        );
        for r in members {
            assert_eq!(f(r, "num_candidates") as usize, members.len(), "{key:?}");
        }
        if ranks[0] == 0 {
            fitted += 1;
            // The fitted best's score is the chunk's best score.
            assert_eq!(
                members[0][col("score")],
                members[0][col("best_score")],
                "{key:?}"
            );
        }
    }
    assert!(fitted > 0, "no chunk was fitted: {chunks:?}");
    // Scene 1 alone gives the same rows as scene 1 of the two.
    let alone = generate(
        &dir.path().join("one.csv"),
        &["--split", "train", "--scenes", "1", "--seed-offset", "1"],
    );
    let scene_1: Vec<&Vec<String>> = rows.iter().filter(|r| r[col("scene")] == "1").collect();
    assert_eq!(alone.iter().collect::<Vec<_>>(), scene_1);
}

#[test]
fn a_bad_split_is_refused_with_the_choices() {
    let dir = tempfile::tempdir().unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_floorplan_localizer"))
        .args(["calibration-data", "--split", "validation", "--out"])
        .arg(dir.path().join("x.csv"))
        .output()
        .unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("train, heldout"), "{err}");
    assert!(!dir.path().join("x.csv").exists());
}
