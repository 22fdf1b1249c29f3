//! A suite's numbers: one [`ChunkRecord`] per chunk (the CSV), one [`SceneRecord`] per scene,
//! and the suite table (Markdown): method.md §4 metrics averaged over scenes (each scene's value is
//! already its views' mean), coverage, published-pose precision (fraction of published
//! chunks whose views' median errors are within (30 deg, 20 %)), rejection rate, the
//! precision/recall of "correct" above a few score thresholds, and wall time per chunk; and
//! localization over time ([`fpl_report::online`]) per scene and per side of the train /
//! held-out split (Markdown, and the per-scene CSV with one aggregate row per side).

use super::split::Split;
use fpl_core::metrics::{MetricSummary, RecallAt};
use fpl_core::stats::percentile;
use fpl_report::OnlineMetrics;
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
    /// The scene's side of the split.
    pub split: Option<Split>,
    /// `ChunkAlignment.state`.
    pub state: String,
    /// The belief after the chunk against the truth (robot mode).
    pub belief: Option<crate::belief_eval::BeliefRecord>,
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
    /// The scene's method.md §4 values.
    pub summary: MetricSummary,
    /// Its side of the split.
    pub split: Option<Split>,
    /// Localization over time (`None` without a known resolution).
    pub online: Option<OnlineMetrics>,
    /// The robot was kidnapped.
    pub kidnapped: bool,
    /// The floorplan showed another building.
    pub wrong_floorplan: bool,
    /// The belief against the truth (`None` without localization over time).
    pub belief: Option<crate::belief_eval::BeliefSummary>,
}

/// A group of scenes the online numbers are aggregated over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneGroup {
    /// One side of the split.
    Side(Split),
    /// Every scene.
    All,
}

impl SceneGroup {
    /// Its label in the tables.
    pub fn label(&self) -> &'static str {
        match self {
            Self::Side(Split::Train) => "train",
            Self::Side(Split::HeldOut) => "held-out",
            Self::All => "all",
        }
    }

    fn contains(&self, scene: &SceneRecord) -> bool {
        match self {
            Self::Side(s) => scene.split == Some(*s),
            Self::All => true,
        }
    }
}

/// The online numbers of a group of scenes.
#[derive(Debug, Clone, PartialEq)]
pub struct OnlineAggregate {
    /// Scenes with online metrics.
    pub scenes: usize,
    /// Mean online recall.
    pub recall: Option<f64>,
    /// Mean late recall.
    pub late_recall: Option<f64>,
    /// Mean online precision over the scenes that published.
    pub precision: Option<f64>,
    /// Scenes with a first correct fix.
    pub fixed: usize,
    /// Medians over the fixed scenes: views, seconds, metres to the first correct fix.
    pub fix_median: Option<(f64, f64, f64)>,
    /// Wrong-fix episodes, all scenes together.
    pub wrong_episodes: usize,
    /// Scenes with at least one wrong-fix episode.
    pub scenes_with_wrong: usize,
    /// Kidnapped scenes and those recovered within the bound.
    pub kidnapped: usize,
    /// Of them, recovered.
    pub recovered: usize,
    /// Median chunks to recovery over the recovered-at-all scenes.
    pub recovery_median: Option<f64>,
    /// Wrong-floorplan scenes.
    pub wrong_floorplan: usize,
    /// Of them, those where nothing was published.
    pub nothing_published: usize,
    /// Of them, those that reached `FLOORPLAN_MISMATCH`.
    pub mismatch_reached: usize,
    /// Scenes that published any pose.
    pub published_any: usize,
    /// Scenes that reached `FLOORPLAN_MISMATCH`.
    pub mismatch_any: usize,
    /// Mean share of chunks whose belief leader is the truth (scenes of the right drawing).
    pub belief_leader_right: Option<f64>,
    /// The same after the first third of each scene.
    pub belief_late_leader_right: Option<f64>,
    /// Mean of the scenes' median mass on the truth.
    pub belief_truth_mass: Option<f64>,
    /// Mean over scenes of the share of chunks whose own evidence is highest at the truth.
    pub evidence_points_at_truth: Option<f64>,
    /// Mean over scenes of the median evidence margin at the truth, nats.
    pub evidence_margin: Option<f64>,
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

fn median_of(values: &[f64]) -> Option<f64> {
    percentile(values, 50.0).ok()
}

fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// One of the chunk's own evidence values (see [`crate::belief_eval::BeliefRecord::evidence`]).
fn evidence(
    c: &ChunkRecord,
    pick: impl Fn(&fpl_engine::TruthEvidence) -> Option<f32>,
) -> Option<f64> {
    c.belief
        .as_ref()
        .and_then(|b| b.evidence.as_ref())
        .and_then(pick)
        .map(f64::from)
}

fn split_label(s: Option<Split>) -> &'static str {
    match s {
        Some(s) => SceneGroup::Side(s).label(),
        None => "-",
    }
}

impl SuiteTable {
    /// The per-chunk CSV (header + one row per chunk).
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "suite,scene,chunk_id,status,score,inliers,correct,median_angular_deg,median_positional,processing_ms,split,state,\
             leader_mass,truth_mass,null,leader_error_m,leader_error_deg,chunk_llr_at_leader,\
             chunk_llr_at_truth,chunk_llr_elsewhere\n",
        );
        for c in &self.chunks {
            let _ = writeln!(
                s,
                "{},{},{},\"{}\",{:.4},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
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
                split_label(c.split),
                c.state.replace(',', ";"),
                opt(c.belief.as_ref().map(|b| b.leader_mass), 4),
                opt(c.belief.as_ref().map(|b| b.truth_mass), 4),
                opt(c.belief.as_ref().map(|b| b.null), 4),
                opt(
                    c.belief.as_ref().and_then(|b| b.leader_error).map(|e| e.0),
                    3
                ),
                opt(
                    c.belief.as_ref().and_then(|b| b.leader_error).map(|e| e.1),
                    2
                ),
                opt(c.belief.as_ref().and_then(|b| b.chunk_llr), 2),
                opt(evidence(c, |e| e.at_truth), 2),
                opt(evidence(c, |e| e.elsewhere), 2),
            );
        }
        s
    }

    /// The groups with scenes: train and held-out when the split is known, and all.
    pub fn groups(&self) -> Vec<SceneGroup> {
        let mut g: Vec<SceneGroup> = [Split::Train, Split::HeldOut]
            .into_iter()
            .map(SceneGroup::Side)
            .filter(|g| self.scenes.iter().any(|s| g.contains(s)))
            .collect();
        g.push(SceneGroup::All);
        g
    }

    /// The online numbers of `group`.
    pub fn online_aggregate(&self, group: SceneGroup) -> OnlineAggregate {
        let scenes: Vec<(&SceneRecord, &OnlineMetrics)> = self
            .scenes
            .iter()
            .filter(|s| group.contains(s))
            .filter_map(|s| s.online.as_ref().map(|o| (s, o)))
            .collect();
        let fixes: Vec<_> = scenes.iter().filter_map(|(_, o)| o.first_fix).collect();
        let col = |f: &dyn Fn(&fpl_report::online::FirstFix) -> f64| -> Vec<f64> {
            fixes.iter().map(f).collect()
        };
        let fix_median = match (
            median_of(&col(&|f| f.views as f64)),
            median_of(&col(&|f| f.seconds)),
            median_of(&col(&|f| f.metres)),
        ) {
            (Some(v), Some(s), Some(m)) => Some((v, s, m)),
            _ => None,
        };
        let kidnapped: Vec<_> = scenes
            .iter()
            .filter(|(s, _)| s.kidnapped)
            .filter_map(|(_, o)| o.kidnap)
            .collect();
        let recoveries: Vec<f64> = kidnapped
            .iter()
            .filter_map(|k| k.chunks_to_recovery.map(|c| c as f64))
            .collect();
        let beliefs: Vec<crate::belief_eval::BeliefSummary> = scenes
            .iter()
            .filter(|(s, _)| !s.wrong_floorplan)
            .filter_map(|(s, _)| s.belief)
            .collect();
        let wrong: Vec<&OnlineMetrics> = scenes
            .iter()
            .filter(|(s, _)| s.wrong_floorplan)
            .map(|(_, o)| *o)
            .collect();
        OnlineAggregate {
            scenes: scenes.len(),
            recall: mean(scenes.iter().map(|(_, o)| o.recall)),
            late_recall: mean(scenes.iter().filter_map(|(_, o)| o.late_recall)),
            precision: mean(scenes.iter().filter_map(|(_, o)| o.precision)),
            fixed: fixes.len(),
            fix_median,
            wrong_episodes: scenes.iter().map(|(_, o)| o.wrong_episodes).sum(),
            scenes_with_wrong: scenes.iter().filter(|(_, o)| o.wrong_episodes > 0).count(),
            kidnapped: kidnapped.len(),
            recovered: kidnapped.iter().filter(|k| k.recovered).count(),
            recovery_median: median_of(&recoveries),
            wrong_floorplan: wrong.len(),
            nothing_published: wrong.iter().filter(|o| !o.published_any).count(),
            mismatch_reached: wrong.iter().filter(|o| o.mismatch_reached).count(),
            published_any: scenes.iter().filter(|(_, o)| o.published_any).count(),
            mismatch_any: scenes.iter().filter(|(_, o)| o.mismatch_reached).count(),
            belief_leader_right: mean(beliefs.iter().map(|b| b.leader_right)),
            belief_late_leader_right: mean(beliefs.iter().filter_map(|b| b.late_leader_right)),
            belief_truth_mass: mean(beliefs.iter().map(|b| b.truth_mass_median)),
            evidence_points_at_truth: mean(
                beliefs.iter().filter_map(|b| b.evidence_points_at_truth),
            ),
            evidence_margin: mean(beliefs.iter().filter_map(|b| b.evidence_margin_median)),
        }
    }

    /// The per-scene CSV: one row per scene with its split and online numbers, then one
    /// aggregate row per group (`scene` = `(train)`, `(held-out)`, `(all)`; means, medians
    /// and counts as in the Markdown table; `kidnap_recovered`, `published_any` and
    /// `mismatch_reached` as `count/scenes`).
    pub fn scenes_csv(&self) -> String {
        let mut s = String::from(
            "suite,scene,split,views,coverage,combined,online_recall,late_recall,online_precision,\
             first_fix_views,first_fix_s,first_fix_m,wrong_episodes,longest_wrong_episode,\
             chunks,chunks_published,chunks_wrong,kidnap_recovery_chunks,kidnap_recovered,\
             published_any,mismatch_reached,final_state\n",
        );
        for sc in &self.scenes {
            let o = sc.online.as_ref();
            let fix = o.and_then(|o| o.first_fix);
            let kid = o.and_then(|o| o.kidnap);
            let _ = writeln!(
                s,
                "{},{},{},{},{:.4},{:.4},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                self.suite,
                sc.scene,
                split_label(sc.split),
                sc.views,
                sc.summary.coverage,
                sc.summary.combined_recall,
                opt(o.map(|o| o.recall), 4),
                opt(o.and_then(|o| o.late_recall), 4),
                opt(o.and_then(|o| o.precision), 4),
                fix.map_or_else(String::new, |f| f.views.to_string()),
                opt(fix.map(|f| f.seconds), 2),
                opt(fix.map(|f| f.metres), 2),
                o.map_or_else(String::new, |o| o.wrong_episodes.to_string()),
                o.map_or_else(String::new, |o| o.longest_wrong_episode.to_string()),
                o.map_or_else(String::new, |o| o.chunks.to_string()),
                o.map_or_else(String::new, |o| o.chunks_published.to_string()),
                o.map_or_else(String::new, |o| o.chunks_wrong.to_string()),
                kid.and_then(|k| k.chunks_to_recovery)
                    .map_or_else(String::new, |c| c.to_string()),
                kid.map_or("", |k| yes_no(k.recovered)),
                o.map_or("", |o| yes_no(o.published_any)),
                o.map_or("", |o| yes_no(o.mismatch_reached)),
                o.and_then(|o| o.final_state.clone())
                    .unwrap_or_default()
                    .replace(',', ";"),
            );
        }
        for g in self.groups() {
            let a = self.online_aggregate(g);
            let views: usize = self
                .scenes
                .iter()
                .filter(|sc| g.contains(sc))
                .map(|sc| sc.views)
                .sum();
            let m = |f: &dyn Fn(&SceneRecord) -> f64| {
                mean(self.scenes.iter().filter(|sc| g.contains(sc)).map(f))
            };
            let _ = writeln!(
                s,
                "{},({}),{},{},{},{},{},{},{},{},{},{},{},,,,,{},{},{},{},",
                self.suite,
                g.label(),
                g.label(),
                views,
                opt(m(&|sc| sc.summary.coverage), 4),
                opt(m(&|sc| sc.summary.combined_recall), 4),
                opt(a.recall, 4),
                opt(a.late_recall, 4),
                opt(a.precision, 4),
                opt(a.fix_median.map(|f| f.0), 1),
                opt(a.fix_median.map(|f| f.1), 2),
                opt(a.fix_median.map(|f| f.2), 2),
                a.wrong_episodes,
                opt(a.recovery_median, 1),
                if a.kidnapped > 0 {
                    format!("{}/{}", a.recovered, a.kidnapped)
                } else {
                    String::new()
                },
                format_args!("{}/{}", a.published_any, a.scenes),
                format_args!("{}/{}", a.mismatch_any, a.scenes),
            );
        }
        s
    }

    /// The Markdown section on localization over time (empty without online metrics).
    pub fn online_markdown(&self) -> String {
        let mut s = String::new();
        if self.scenes.iter().all(|sc| sc.online.is_none()) {
            return s;
        }
        let groups = self.groups();
        let _ = writeln!(
            s,
            "\n## Localization over time\n\nFrom the published outputs in log order: each \
             view's FIRST published pose (`~/alignment` status ok). Online recall: share of all \
             views whose first pose is within (10 deg, 0.5 m); late: the same over the views \
             after the first third; precision: share of first poses within (20 deg, 1 m). A \
             correct chunk: median error within (10 deg, 0.5 m); a wrong one: published and \
             outside (20 deg, 1 m); a wrong-fix episode: a run of consecutive wrong chunks. \
             Kidnap recovery: chunks from the kidnapping to the first correct one (<= 3). Chunk \
             evidence: each chunk's own calibrated score volume, before the belief, at the truth \
             (its best cell within 1 m / 15 deg of the true map <- odom) against its best cell \
             beyond that, over the chunks whose volume scored the truth. Means over scenes, \
             medians over the scenes that have the value.\n"
        );
        let _ = write!(s, "| metric |");
        for g in &groups {
            let _ = write!(s, " {} |", g.label());
        }
        let _ = writeln!(s, "\n|---|{}", "---|".repeat(groups.len()));
        let aggs: Vec<OnlineAggregate> = groups.iter().map(|g| self.online_aggregate(*g)).collect();
        let mut row = |name: &str, f: &dyn Fn(&OnlineAggregate) -> String| {
            let _ = write!(s, "| {name} |");
            for a in &aggs {
                let _ = write!(s, " {} |", f(a));
            }
            let _ = writeln!(s);
        };
        row("scenes", &|a| a.scenes.to_string());
        row("online recall (10 deg, 0.5 m)", &|a| pct(a.recall));
        row("late online recall (after the first third)", &|a| {
            pct(a.late_recall)
        });
        row("online precision (20 deg, 1 m)", &|a| pct(a.precision));
        row("scenes with a correct fix", &|a| {
            format!("{} / {}", a.fixed, a.scenes)
        });
        row("to the first correct fix: views / s / m (median)", &|a| {
            a.fix_median.map_or_else(
                || "-".into(),
                |(v, t, m)| format!("{v:.0} / {t:.1} / {m:.1}"),
            )
        });
        row("belief: leader is the truth (share of chunks)", &|a| {
            pct(a.belief_leader_right)
        });
        row("belief: the same after the first third", &|a| {
            pct(a.belief_late_leader_right)
        });
        row("belief: median mass on the truth", &|a| {
            opt(a.belief_truth_mass, 2)
        });
        row(
            "chunk evidence: higher at the truth than anywhere else (share of chunks)",
            &|a| pct(a.evidence_points_at_truth),
        );
        row(
            "chunk evidence: at the truth less the best elsewhere, nats (median)",
            &|a| opt(a.evidence_margin, 2),
        );
        row("wrong-fix episodes (scenes with any)", &|a| {
            format!("{} ({})", a.wrong_episodes, a.scenes_with_wrong)
        });
        if aggs.iter().any(|a| a.kidnapped > 0) {
            row("kidnap recovered within 3 chunks", &|a| {
                format!("{} / {}", a.recovered, a.kidnapped)
            });
            row("chunks to recovery (median)", &|a| {
                opt(a.recovery_median, 1)
            });
        }
        if aggs.iter().any(|a| a.wrong_floorplan > 0) {
            row("wrong floorplan: nothing published", &|a| {
                format!("{} / {}", a.nothing_published, a.wrong_floorplan)
            });
            row("wrong floorplan: FLOORPLAN_MISMATCH reached", &|a| {
                format!("{} / {}", a.mismatch_reached, a.wrong_floorplan)
            });
        }
        let _ = writeln!(
            s,
            "\n| scene | split | recall | late | precision | fix views / s / m | wrong episodes | kidnap chunks | published any | belief leader right (late) / mass on truth | final state |\n|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for sc in &self.scenes {
            let Some(o) = &sc.online else { continue };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                sc.scene,
                split_label(sc.split),
                pct(Some(o.recall)),
                pct(o.late_recall),
                pct(o.precision),
                o.first_fix.map_or_else(
                    || "-".into(),
                    |f| format!("{} / {:.1} / {:.1}", f.views, f.seconds, f.metres)
                ),
                o.wrong_episodes,
                o.kidnap.map_or_else(
                    || "-".into(),
                    |k| k
                        .chunks_to_recovery
                        .map_or_else(|| "never".into(), |c| c.to_string())
                ),
                yes_no(o.published_any),
                sc.belief.map_or_else(
                    || "-".into(),
                    |b| format!(
                        "{} ({}) / {:.2}",
                        pct(Some(b.leader_right)),
                        pct(b.late_leader_right),
                        b.truth_mass_median
                    )
                ),
                o.final_state
                    .as_deref()
                    .filter(|s| !s.is_empty())
                    .unwrap_or("-"),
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
        let split_known = self.scenes.iter().any(|sc| sc.split.is_some());
        let _ = writeln!(
            s,
            "\n| scene |{} views | coverage | combined | chunks ok / total |\n|---|{}---|---|---|---|",
            if split_known { " split |" } else { "" },
            if split_known { "---|" } else { "" },
        );
        for sc in &self.scenes {
            let of_scene: Vec<&ChunkRecord> =
                self.chunks.iter().filter(|c| c.scene == sc.scene).collect();
            let ok = of_scene.iter().filter(|c| c.published()).count();
            let _ = writeln!(
                s,
                "| {} |{} {} | {} | {} | {ok} / {} |",
                sc.scene,
                if split_known {
                    format!(" {} |", split_label(sc.split))
                } else {
                    String::new()
                },
                sc.views,
                pct(Some(sc.summary.coverage)),
                pct(Some(sc.summary.combined_recall)),
                of_scene.len()
            );
        }
        s.push_str(&self.online_markdown());
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_core::metrics::MetricSummary;
    use fpl_report::online::{FirstFix, KidnapRecovery};

    fn online(recall: f64, fix_views: Option<usize>, kidnap: Option<usize>) -> OnlineMetrics {
        OnlineMetrics {
            views: 10,
            views_published: 5,
            recall,
            late_recall: Some(recall),
            precision: Some(0.5),
            chunks: 2,
            chunks_published: 1,
            chunks_wrong: 1,
            first_fix: fix_views.map(|v| FirstFix {
                chunk_id: 1,
                views: v,
                seconds: v as f64 / 2.0,
                metres: v as f64,
            }),
            wrong_episodes: 1,
            longest_wrong_episode: 1,
            kidnap: kidnap.map(|c| KidnapRecovery {
                chunks_to_recovery: Some(c),
                recovered: c <= 3,
                wrong_chunks_after: 0,
            }),
            published_any: true,
            mismatch_reached: false,
            final_state: Some("LOCALIZED".into()),
            view_rows: vec![],
            chunk_rows: vec![],
        }
    }

    fn summary() -> MetricSummary {
        MetricSummary {
            coverage: 0.5,
            angular_recall: vec![],
            positional_recall: vec![],
            combined_recall: 0.25,
            metric_recall: None,
            combined_metric_recall: None,
            pck: None,
            rmse: None,
        }
    }

    fn scene(name: &str, split: Split, o: OnlineMetrics) -> SceneRecord {
        SceneRecord {
            scene: name.into(),
            views: 10,
            summary: summary(),
            split: Some(split),
            kidnapped: o.kidnap.is_some(),
            wrong_floorplan: false,
            belief: None,
            online: Some(o),
        }
    }

    #[test]
    fn online_numbers_are_reported_per_side_of_the_split() {
        let table = SuiteTable {
            suite: "kidnap".into(),
            version: 3,
            scenes: vec![
                scene("a", Split::Train, online(0.2, Some(10), Some(2))),
                scene("b", Split::HeldOut, online(0.4, Some(20), Some(5))),
                scene("c", Split::HeldOut, online(0.8, None, Some(1))),
            ],
            ..SuiteTable::default()
        };
        assert_eq!(
            table.groups(),
            vec![
                SceneGroup::Side(Split::Train),
                SceneGroup::Side(Split::HeldOut),
                SceneGroup::All
            ]
        );
        let train = table.online_aggregate(SceneGroup::Side(Split::Train));
        let held = table.online_aggregate(SceneGroup::Side(Split::HeldOut));
        let all = table.online_aggregate(SceneGroup::All);
        assert_eq!((train.scenes, held.scenes, all.scenes), (1, 2, 3));
        assert!((held.recall.unwrap() - 0.6).abs() < 1e-12);
        assert!((all.recall.unwrap() - 1.4 / 3.0).abs() < 1e-12);
        assert_eq!((held.fixed, held.fix_median.unwrap().0), (1, 20.0));
        assert_eq!((all.fixed, all.fix_median.unwrap().0), (2, 15.0));
        assert_eq!((held.kidnapped, held.recovered), (2, 1));
        assert_eq!(all.recovery_median, Some(2.0));
        assert_eq!(all.wrong_episodes, 3);
        let md = table.markdown();
        assert!(md.contains("## Localization over time"), "{md}");
        assert!(md.contains("| metric | train | held-out | all |"), "{md}");
        assert!(md.contains("| online recall (10 deg, 0.5 m) | 20.0 % | 60.0 % | 46.7 % |"));
        assert!(md.contains("| kidnap recovered within 3 chunks | 1 / 1 | 1 / 2 | 2 / 3 |"));
        assert!(md.contains("| scene | split | views |"));
        let csv = table.scenes_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 1 + 3 + 3);
        let columns = lines[0].split(',').count();
        assert!(
            lines.iter().all(|l| l.split(',').count() == columns),
            "{csv}"
        );
        assert!(lines[2].starts_with("kidnap,b,held-out,10,"));
        assert!(lines[5].starts_with("kidnap,(held-out),held-out,20,"));
        assert!(lines[5].ends_with(",1/2,2/2,0/2,"), "{}", lines[5]);
    }

    #[test]
    fn tables_without_the_split_keep_their_layout() {
        let table = SuiteTable {
            suite: "indoor".into(),
            scenes: vec![SceneRecord {
                split: None,
                online: None,
                ..scene("x", Split::Train, online(0.0, None, None))
            }],
            ..SuiteTable::default()
        };
        let md = table.markdown();
        assert!(md.contains("| scene | views | coverage |"), "{md}");
        assert!(!md.contains("Localization over time"));
        assert_eq!(table.groups(), vec![SceneGroup::All]);
    }
}
