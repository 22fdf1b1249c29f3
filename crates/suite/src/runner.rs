//! Runs a suite: every scene simulated, replayed and scored into one [`SuiteTable`], written
//! as `<out>/<suite>.md`, `<out>/<suite>_chunks.csv` and `<out>/<suite>_scenes.csv`; each
//! scene's report stays in `<out>/<suite>/<scene>/report` (the bags are removed unless
//! `keep_bags`).

use super::SuiteError;
use super::catalog::{SUITE_VERSION, suite_scenes};
use super::run::{OUTPUT_DIR, SCENE_DIR, SceneRun, run_scene};
use super::split::Split;
use super::table::{CORRECT_DEG, CORRECT_POS, ChunkRecord, SceneRecord, SuiteTable};
use fpl_report::{OnlineMetrics, online_metrics};
use std::path::{Path, PathBuf};

/// What to run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SuiteOptions {
    /// The suite name.
    pub name: String,
    /// Output folder.
    pub out: PathBuf,
    /// `name:=value` overrides for every replay.
    pub overrides: Vec<String>,
    /// The MLStructFP folder (`None`: [`fpl_sim::recipe::default_data_dir`]).
    pub data_dir: Option<PathBuf>,
    /// Keep the simulated and output bags.
    pub keep_bags: bool,
    /// Run only the first N scenes (quick checks; the table says so).
    pub limit: Option<usize>,
}

/// A finished suite.
#[derive(Debug, Clone)]
pub struct SuiteResult {
    /// The table.
    pub table: SuiteTable,
    /// `<suite>.md`.
    pub markdown: PathBuf,
    /// `<suite>_chunks.csv`.
    pub csv: PathBuf,
    /// `<suite>_scenes.csv`.
    pub scenes_csv: PathBuf,
}

/// The online metrics of a scene run (`None` when the drawing has no known resolution).
pub fn online_of(run: &SceneRun) -> Option<OnlineMetrics> {
    run.report.geometry.has_metric_scale().then(|| {
        let kidnap = run.scene.kidnapped_at.map(|k| run.scene.stamp_ns(k));
        online_metrics(&run.detail.online_input(kidnap, 1.0))
    })
}

/// The chunk records of one scene run.
pub fn chunk_records(
    suite: &str,
    scene: &str,
    split: Option<Split>,
    run: &SceneRun,
) -> Vec<ChunkRecord> {
    let beliefs = crate::belief_eval::belief_records(&run.detail, 1.0);
    run.report
        .chunks
        .rows
        .iter()
        .map(|row| {
            let c = &row.chunk;
            let ok = c.is_ok();
            let correct = ok
                && row
                    .median_angular_error_deg
                    .is_some_and(|a| a <= CORRECT_DEG)
                && row
                    .median_positional_error
                    .is_some_and(|p| p <= CORRECT_POS);
            ChunkRecord {
                suite: suite.into(),
                scene: scene.into(),
                chunk_id: c.chunk_id,
                status: c.status.clone(),
                score: c.score,
                inliers: c.num_inliers,
                correct,
                median_angular_deg: row.median_angular_error_deg,
                median_positional: row.median_positional_error,
                processing_ms: run
                    .detail
                    .chunk_timings
                    .iter()
                    .find(|t| t.chunk_id == c.chunk_id)
                    .map(|t| t.processing_ms),
                split,
                state: run
                    .detail
                    .alignments
                    .iter()
                    .find(|a| a.chunk_id == c.chunk_id)
                    .map(|a| a.state.clone())
                    .unwrap_or_default(),
                belief: beliefs.iter().find(|b| b.chunk_id == c.chunk_id).cloned(),
            }
        })
        .collect()
}

fn write(path: &Path, text: &str) -> Result<(), SuiteError> {
    std::fs::write(path, text).map_err(|source| SuiteError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Runs the suite; `progress` is called with each finished scene's one-line summary.
pub fn run_suite(
    options: &SuiteOptions,
    mut progress: impl FnMut(&str),
) -> Result<SuiteResult, SuiteError> {
    let mut scenes = suite_scenes(&options.name, options.data_dir.as_deref())?;
    let total = scenes.len();
    if let Some(n) = options.limit {
        scenes.truncate(n);
    }
    let mut table = SuiteTable {
        suite: options.name.clone(),
        version: SUITE_VERSION,
        notes: vec![format!(
            "command: floorplan_localizer suite --name {}{}",
            options.name,
            options
                .overrides
                .iter()
                .map(|o| format!(" -p {o}"))
                .collect::<String>()
        )],
        ..SuiteTable::default()
    };
    if scenes.len() < total {
        table.notes.push(format!(
            "only the first {} of {total} scenes (--limit)",
            scenes.len()
        ));
    }
    let suite_dir = options.out.join(&options.name);
    for scene in &scenes {
        let dir = suite_dir.join(&scene.name);
        let run = run_scene(&scene.recipe, &dir, &options.overrides, false)?;
        for note in run
            .report
            .notes
            .iter()
            .filter(|n| n.starts_with("matcher.backend"))
        {
            if !table.notes.contains(note) {
                table.notes.push(note.clone());
            }
        }
        let records = chunk_records(&options.name, &scene.name, scene.split, &run);
        let summary = run.report.metrics.overall.clone();
        let online = online_of(&run);
        // On another building's drawing the truth is not on it: nothing to judge.
        let belief = if run.scene.options.wrong_floorplan.is_some() {
            None
        } else {
            crate::belief_eval::summarize(&crate::belief_eval::belief_records(&run.detail, 1.0))
        };
        progress(&format!(
            "{}: {} views, coverage {:.0} %, combined {:.0} %, {} of {} chunks ok{}{}",
            scene.name,
            run.report.counts.evaluated,
            100.0 * summary.coverage,
            100.0 * summary.combined_recall,
            records.iter().filter(|r| r.published()).count(),
            records.len(),
            online.as_ref().map_or_else(String::new, |o| format!(
                ", online recall {:.0} %",
                100.0 * o.recall
            )),
            belief.map_or_else(String::new, |b| format!(
                ", belief leader right {:.0} % (late {:.0} %), median mass on the truth {:.2}",
                100.0 * b.leader_right,
                100.0 * b.late_leader_right.unwrap_or(0.0),
                b.truth_mass_median
            )),
        ));
        table.scenes.push(SceneRecord {
            scene: scene.name.clone(),
            views: run.report.counts.evaluated,
            summary,
            split: scene.split,
            kidnapped: run.scene.kidnapped_at.is_some(),
            wrong_floorplan: run.scene.options.wrong_floorplan.is_some(),
            online,
            belief,
        });
        table.chunks.extend(records);
        if !options.keep_bags {
            for sub in [SCENE_DIR, OUTPUT_DIR] {
                let p = dir.join(sub);
                std::fs::remove_dir_all(&p).map_err(|source| SuiteError::Io {
                    path: p.clone(),
                    source,
                })?;
            }
        }
    }
    let markdown = options.out.join(format!("{}.md", options.name));
    let csv = options.out.join(format!("{}_chunks.csv", options.name));
    let scenes_csv = options.out.join(format!("{}_scenes.csv", options.name));
    write(&markdown, &table.markdown())?;
    write(&csv, &table.csv())?;
    write(&scenes_csv, &table.scenes_csv())?;
    Ok(SuiteResult {
        table,
        markdown,
        csv,
        scenes_csv,
    })
}
