//! A suite's numbers: one [`ChunkRecord`] per chunk (the CSV), one [`SceneRecord`] per scene,
//! and the suite table (Markdown): SPEC 4 metrics averaged over scenes (each scene's value is
//! already its views' mean), coverage, published-pose precision (fraction of published
//! chunks whose views' median errors are within (30 deg, 20 %)), rejection rate, the
//! precision/recall of "correct" above a few score thresholds, and wall time per chunk.

use crate::core::metrics::{MetricSummary, RecallAt};
use crate::core::stats::percentile;
use std::fmt::Write as _;

/// Angular bound of a correct chunk, degrees.
pub const CORRECT_DEG: f64 = 30.0;
/// Positional bound of a correct chunk (fraction of the letterboxed diagonal).
pub const CORRECT_POS: f64 = 0.20;
/// Score thresholds of the precision/recall curve.
pub const SCORE_THRESHOLDS: [f64; 6] = [0.0, 0.1, 0.2, 0.3, 0.5, 0.7];

/// One chunk of one scene.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkRecord {
    /// The suite.
    pub suite: String,
    /// The scene.
    pub scene: String,
    /// The chunk id.
    pub chunk_id: u32,
    /// `ok` or the reason.
    pub status: String,
    /// `ChunkAlignment.score`.
    pub score: f64,
    /// `ChunkAlignment.num_inliers`.
    pub inliers: u32,
    /// Published and its views' median errors within (30 deg, 20 %).
    pub correct: bool,
    /// Median angular error of its views, degrees.
    pub median_angular_deg: Option<f64>,
    /// Median positional error of its views (fraction of the diagonal).
    pub median_positional: Option<f64>,
    /// Wall time of the engine call that closed the chunk, ms.
    pub processing_ms: Option<f64>,
}

impl ChunkRecord {
    /// True when the chunk was published (status `ok`).
    pub fn published(&self) -> bool {
        self.status == "ok"
    }
}

/// One scene's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneRecord {
    /// The scene.
    pub scene: String,
    /// Views with ground truth.
    pub views: usize,
    /// The scene's SPEC 4 values.
    pub summary: MetricSummary,
}

/// Everything a suite table is made of.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SuiteTable {
    /// The suite.
    pub suite: String,
    /// The catalog version.
    pub version: u32,
    /// How it was run (matcher backend, overrides).
    pub notes: Vec<String>,
    /// Per scene.
    pub scenes: Vec<SceneRecord>,
    /// Per chunk.
    pub chunks: Vec<ChunkRecord>,
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(String::new, |x| format!("{x:.digits$}"))
}

fn mean(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = values.into_iter().collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn pct(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |x| format!("{:.1} %", 100.0 * x))
}

impl SuiteTable {
    /// The per-chunk CSV (header + one row per chunk).
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "suite,scene,chunk_id,status,score,inliers,correct,median_angular_deg,median_positional,processing_ms\n",
        );
        for c in &self.chunks {
            let _ = writeln!(
                s,
                "{},{},{},\"{}\",{:.4},{},{},{},{},{}",
                c.suite,
                c.scene,
                c.chunk_id,
                c.status.replace('"', "'"),
                c.score,
                c.inliers,
                if c.correct { "yes" } else { "no" },
                opt(c.median_angular_deg, 3),
                opt(c.median_positional, 5),
                opt(c.processing_ms, 2),
            );
        }
        s
    }

    /// Mean over scenes of one recall list's entry `k`.
    fn mean_recall(
        &self,
        pick: impl Fn(&MetricSummary) -> Option<&Vec<RecallAt>>,
        k: usize,
    ) -> Option<f64> {
        mean(
            self.scenes
                .iter()
                .filter_map(|s| pick(&s.summary).and_then(|v| v.get(k)).map(|r| r.recall)),
        )
    }

    /// Published-pose precision.
    pub fn precision(&self) -> Option<f64> {
        let published: Vec<&ChunkRecord> = self.chunks.iter().filter(|c| c.published()).collect();
        (!published.is_empty())
            .then(|| published.iter().filter(|c| c.correct).count() as f64 / published.len() as f64)
    }

    /// Fraction of chunks rejected.
    pub fn rejection_rate(&self) -> Option<f64> {
        (!self.chunks.is_empty()).then(|| {
            self.chunks.iter().filter(|c| !c.published()).count() as f64 / self.chunks.len() as f64
        })
    }

    /// `(threshold, precision, recall, published)` of "correct" among published chunks with
    /// `score >= threshold` (recall over all correct published chunks).
    pub fn score_curve(&self) -> Vec<(f64, Option<f64>, Option<f64>, usize)> {
        let correct_total = self
            .chunks
            .iter()
            .filter(|c| c.published() && c.correct)
            .count();
        SCORE_THRESHOLDS
            .iter()
            .map(|&t| {
                let kept: Vec<&ChunkRecord> = self
                    .chunks
                    .iter()
                    .filter(|c| c.published() && c.score >= t)
                    .collect();
                let hits = kept.iter().filter(|c| c.correct).count();
                let precision = (!kept.is_empty()).then(|| hits as f64 / kept.len() as f64);
                let recall = (correct_total > 0).then(|| hits as f64 / correct_total as f64);
                (t, precision, recall, kept.len())
            })
            .collect()
    }

    /// The suite's Markdown table.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# Suite `{}` (version {})\n", self.suite, self.version);
        for n in &self.notes {
            let _ = writeln!(s, "- {n}");
        }
        let views: usize = self.scenes.iter().map(|x| x.views).sum();
        let published = self.chunks.iter().filter(|c| c.published()).count();
        let times: Vec<f64> = self.chunks.iter().filter_map(|c| c.processing_ms).collect();
        let q = |p: f64| percentile(&times, p).ok();
        let m = |f: &dyn Fn(&MetricSummary) -> Option<f64>| {
            mean(self.scenes.iter().filter_map(|x| f(&x.summary)))
        };
        let _ = writeln!(s, "\n| metric | value |\n|---|---|");
        let rows: Vec<(String, String)> = vec![
            (
                "scenes / views / chunks".into(),
                format!("{} / {} / {}", self.scenes.len(), views, self.chunks.len()),
            ),
            ("coverage".into(), pct(m(&|x| Some(x.coverage)))),
            (
                "combined (30 deg, 20 %)".into(),
                pct(m(&|x| Some(x.combined_recall))),
            ),
            (
                "Ang@5 / 10 / 20 / 30 deg".into(),
                (0..4)
                    .map(|k| pct(self.mean_recall(|x| Some(&x.angular_recall), k)))
                    .collect::<Vec<_>>()
                    .join(" / "),
            ),
            (
                "Pos@5 / 10 / 20 %".into(),
                (0..3)
                    .map(|k| pct(self.mean_recall(|x| Some(&x.positional_recall), k)))
                    .collect::<Vec<_>>()
                    .join(" / "),
            ),
            (
                "metric @0.1 / 0.5 / 1 m".into(),
                (0..3)
                    .map(|k| pct(self.mean_recall(|x| x.metric_recall.as_ref(), k)))
                    .collect::<Vec<_>>()
                    .join(" / "),
            ),
            (
                "combined metric (30 deg, 1 m)".into(),
                pct(m(&|x| x.combined_metric_recall)),
            ),
            (
                format!("published-pose precision ({published} published)"),
                pct(self.precision()),
            ),
            ("rejection rate".into(), pct(self.rejection_rate())),
            (
                "time per chunk, ms (median / p90)".into(),
                format!("{} / {}", opt(q(50.0), 1), opt(q(90.0), 1)),
            ),
        ];
        for (k, v) in rows {
            let _ = writeln!(s, "| {k} | {v} |");
        }
        let _ = writeln!(
            s,
            "\nScore threshold -> precision / recall of correct published chunks:\n"
        );
        let _ = writeln!(
            s,
            "| score >= | published | precision | recall |\n|---|---|---|---|"
        );
        for (t, p, r, n) in self.score_curve() {
            let _ = writeln!(s, "| {t:.2} | {n} | {} | {} |", pct(p), pct(r));
        }
        let _ = writeln!(
            s,
            "\n| scene | views | coverage | combined | chunks ok / total |\n|---|---|---|---|---|"
        );
        for sc in &self.scenes {
            let of_scene: Vec<&ChunkRecord> =
                self.chunks.iter().filter(|c| c.scene == sc.scene).collect();
            let ok = of_scene.iter().filter(|c| c.published()).count();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {ok} / {} |",
                sc.scene,
                sc.views,
                pct(Some(sc.summary.coverage)),
                pct(Some(sc.summary.combined_recall)),
                of_scene.len()
            );
        }
        s
    }
}
