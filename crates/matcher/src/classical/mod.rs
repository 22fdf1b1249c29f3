//! `classical`: the weight-free density-map -> floorplan matcher (the default backend).
//!
//! The learned matcher of SceneAligner (paper Sec. 3.2; method.md §1.5) needs DINOv3 weights. This
//! backend needs none: it registers the density map's walls to the drawing's walls directly,
//! in the spirit of chamfer / distance-transform matching (Barrow et al. 1977; Borgefors 1988)
//! with an FFT translation search (Reddy & Chatterji 1996), then hands correspondences to the
//! same Sim(2) RANSAC as every backend (method.md §1.6).
//!
//! 1. [`plan_features`]: the drawing -> a wall mask pyramid (background = dominant colour,
//!    ink = colour difference, area-averaged, small components such as text dropped), with
//!    distance transforms and an interior mask; cached across chunks (same image, same
//!    features) behind a mutex keyed by size and a hash of the pixels.
//! 2. [`density_points`]: the density map -> wall points weighted by darkness; the dominant wall
//!    direction of both images modulo 90 degrees gives four rotation candidates, completed by a
//!    full circle at coarse steps when the scale is known (one scale: cheap) or either image
//!    has no dominant direction.
//! 3. [`search`]: per rotation and scale (the known scale, or log-spaced over the footprint
//!    range for an unknown one), the translation by FFT cross-correlation against the
//!    wall-proximity score map (minus an exterior penalty), at a pyramid level where it is cheap.
//! 4. [`refine`]: the best coarse candidates are refined by pattern search level by level to the
//!    finest; [`score`] suppresses repeats, rates the best by fit and by its margin over the
//!    best distinct alternative (e.g. the 180 degree flip of a symmetric building).
//! 5. [`correspondences`]: density pixels paired with their nearest plan wall pixel under the
//!    refined pose, in original plan pixels.
//!
//! Speed (at most 1 s per chunk on 2 cores; `cargo bench --bench matcher`, a 512 x 512 density
//! map against a 512 x 512 plan): the coarse search is mostly 2D FFTs ([`fft`]: `rustfft` and
//! `realfft`, real-input transforms of even `2^a 3^b 5^c` sizes, so a padded raster need not
//! double), then the peak scan, splatting and refinement. The forward transform of a density
//! raster skips its all-zero rows and the inverse computes only the rows of the translation
//! window; each hypothesis is one job on a queue the threads share, with one transform plan per
//! size. The transforms use `rustfft`'s scalar code on every CPU, so results do not depend on
//! the machine's SIMD support.

pub mod correspondences;
pub mod density_points;
pub mod fft;
pub mod free_space;
pub mod params;
pub mod plan_features;
pub mod refine;
pub mod score;
pub mod search;
pub mod volume;

#[cfg(test)]
pub(crate) mod synthetic;
#[cfg(test)]
mod tests;

pub use params::ClassicalParams;

use super::{
    Hypothesis, MatchInput, MatchResult, Matcher, MatcherError, ScoreVolume, VolumeRequest,
    image_hash,
};
use density_points::{WallPoint, dominant_orientation, wall_points};
use fpl_core::correspondence::Correspondence;
use fpl_core::density::DensityMap;
use fpl_core::frames::Sim2;
use free_space::FreeSpace;
use nalgebra::Point2;
use plan_features::PlanFeatures;
use refine::ScoreMap;
use search::{Candidate, Hypothesis2, SearchSettings};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
use std::sync::{Arc, Mutex};

/// The backend name of [`ClassicalMatcher`].
pub const CLASSICAL_BACKEND: &str = "classical";

/// Sigma of the wall-proximity map the free-space samples are checked against, finest-level px.
const FREE_SPACE_SIGMA_PX: f64 = 1.5;
/// Pyramid levels a refinement of a known place runs on (the finest ones).
const REFINE_LEVELS: usize = 3;
/// Narrowest wall-proximity sigma of a score volume, cells (a wall then still reaches the
/// cells beside it).
const VOLUME_MIN_SIGMA_CELLS: f64 = 0.75;
/// Narrowest sigma of the wall map a volume charges free space on, cells (narrower than the
/// fit's: a sample near a wall at the true place must cost little).
const VOLUME_MIN_FREE_SIGMA_CELLS: f64 = 0.5;
/// The longest level side the coarse search correlates at, px.
const MAX_SEARCH_SIDE_PX: usize = 512;
/// The longest density footprint the coarse search correlates, level px.
const MAX_SEARCH_FOOTPRINT_PX: f64 = 192.0;

/// What the classical matcher found, pose included.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassicalAlignment {
    /// The best alignment, density px -> original plan px, with its confidence as the score.
    pub best: Hypothesis,
    /// Its fit: mean score-map value of the density mass on the finest level minus its chance
    /// level ([`corrected_fit`]).
    pub fit: f64,
    /// Distinct alternatives, best first, each scored by its fit quality.
    pub alternatives: Vec<Hypothesis>,
    /// Correspondences under `best` (density px -> original plan px).
    pub correspondences: Vec<Correspondence>,
    /// (rotation, scale) hypotheses searched.
    pub hypotheses_searched: usize,
}

/// Cached plan features with their key.
struct Cached {
    key: (u32, u32, u64),
    features: Arc<PlanFeatures>,
}

/// The weight-free matcher.
pub struct ClassicalMatcher {
    params: ClassicalParams,
    cache: Mutex<Option<Cached>>,
    cell_maps: Mutex<Option<(u64, Arc<volume::CellMap>)>>,
}

impl std::fmt::Debug for ClassicalMatcher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClassicalMatcher")
            .field("params", &self.params)
            .finish()
    }
}

impl ClassicalMatcher {
    /// A matcher with checked parameters.
    pub fn new(params: ClassicalParams) -> Result<Self, MatcherError> {
        params.validate()?;
        Ok(Self {
            params,
            cache: Mutex::new(None),
            cell_maps: Mutex::new(None),
        })
    }

    /// `initial` (density px -> original plan px, the scale kept) refined on the two or three
    /// finest levels of the wall pyramid by the pattern search of [`refine`]; the fit as the
    /// score. For a place localization over time already knows to a cell of the belief.
    pub fn refine_pose(
        &self,
        input: &MatchInput,
        initial: &Sim2,
    ) -> Result<Option<Hypothesis>, MatcherError> {
        check_density(input.density)?;
        if !initial.is_valid() {
            return Ok(None);
        }
        let plan = self.plan_features(input.floorplan)?;
        let size = input.density.size_px as usize;
        let points = wall_points(&input.density.pixels, size, self.params.min_weight);
        let Some(shape) = Footprint::of(&points) else {
            return Ok(None);
        };
        let start = REFINE_LEVELS.min(plan.levels.len()).saturating_sub(1);
        let sigma_d = self.params.sigma_density_px;
        let maps: Vec<ScoreMap> = (0..=start)
            .rev()
            .filter_map(|i| {
                let l = plan.levels.get(i)?;
                let q = search::sigma_quarters(sigma_d, initial.scale, l.original_per_level);
                Some(ScoreMap::new(
                    l,
                    f64::from(q) / 4.0,
                    self.params.exterior_penalty,
                ))
            })
            .collect();
        let chain: Vec<&ScoreMap> = maps.iter().collect();
        let Some(finest) = chain.last() else {
            return Ok(None);
        };
        let refined = refine::refine(
            &Candidate {
                plan_from_density: *initial,
                fit: f64::MIN,
                level: start,
            },
            &chain,
            &points,
            &shape.centroid,
            shape.extent_px / 2.0,
            true,
        );
        let fit = corrected_fit(finest, &refined.plan_from_density, &points, &shape.centroid);
        Ok(Some(Hypothesis {
            plan_from_density: refined.plan_from_density,
            score: score::fit_quality(fit),
        }))
    }

    /// The score volume of `request` (see [`volume`]): the plan's walls on the request's
    /// cells, cached while the drawing and the grid stay the same.
    pub fn volume(
        &self,
        input: &MatchInput,
        request: &VolumeRequest,
    ) -> Result<ScoreVolume, MatcherError> {
        check_density(input.density)?;
        let ok_request = request.scale.is_finite()
            && request.scale > 0.0
            && request.cell_px.is_finite()
            && request.cell_px > 0.0
            && request.width > 0
            && request.height > 0
            && request.rotations_rad.iter().all(|r| r.is_finite())
            && request.anchor_density_px.iter().all(|v| v.is_finite());
        if !ok_request {
            return Err(MatcherError::BadVolumeRequest {
                reason: format!("{request:?}"),
            });
        }
        let plan = self.plan_features(input.floorplan)?;
        let size = input.density.size_px as usize;
        let points = wall_points(&input.density.pixels, size, self.params.min_weight);
        if points.is_empty() {
            return Err(MatcherError::NoDarkPixels {
                min_weight: self.params.min_weight,
            });
        }
        let reach = volume::reach(&points, request);
        let key = image_hash(input.floorplan);
        let cached = self.cell_maps.lock().ok().and_then(|g| {
            g.as_ref()
                .filter(|(k, m)| *k == key && m.fits(request, reach))
                .map(|(_, m)| Arc::clone(m))
        });
        let map = match cached {
            Some(m) => m,
            None => {
                // Room for the farthest point a depth camera sees, so the map rarely rebuilds.
                let pad =
                    2 * (reach.ceil() as usize).max(request.width.max(request.height) / 4) + 2;
                let sigma_cells = (self.params.sigma_density_px * request.scale / request.cell_px)
                    .max(VOLUME_MIN_SIGMA_CELLS);
                let per = plan.levels.first().map_or(1.0, |l| l.original_per_level);
                let free_sigma_cells =
                    (FREE_SPACE_SIGMA_PX * per / request.cell_px).max(VOLUME_MIN_FREE_SIGMA_CELLS);
                let m = Arc::new(volume::CellMap::new(
                    &plan,
                    request,
                    sigma_cells,
                    free_sigma_cells,
                    self.params.exterior_penalty,
                    pad,
                )?);
                if let Ok(mut g) = self.cell_maps.lock() {
                    *g = Some((key, Arc::clone(&m)));
                }
                m
            }
        };
        let free = FreeSpace::carve(
            &input.density.pixels,
            size,
            input.view_positions_px,
            &points,
            self.params.min_weight,
        );
        let charge = volume::FreeSamples {
            samples: &free.samples,
            weight: self.params.free_space_weight,
        };
        volume::score_volume(&map, &points, charge, request, self.params.threads)
    }

    /// The parameters.
    pub fn params(&self) -> &ClassicalParams {
        &self.params
    }

    /// The plan's features, from the cache when the same image was seen last.
    pub fn plan_features(&self, plan: &image::RgbImage) -> Result<Arc<PlanFeatures>, MatcherError> {
        let (w, h) = plan.dimensions();
        if w == 0 || h == 0 {
            return Err(MatcherError::EmptyFloorplan {
                width: w,
                height: h,
            });
        }
        let key = (w, h, image_hash(plan));
        if let Ok(guard) = self.cache.lock() {
            if let Some(c) = guard.as_ref().filter(|c| c.key == key) {
                return Ok(Arc::clone(&c.features));
            }
        }
        let features = Arc::new(PlanFeatures::from_image(plan).ok_or(
            MatcherError::NoPlanWalls {
                width: w,
                height: h,
            },
        )?);
        if let Ok(mut guard) = self.cache.lock() {
            *guard = Some(Cached {
                key,
                features: Arc::clone(&features),
            });
        }
        Ok(features)
    }

    /// Aligns the chunk's density map to the floorplan.
    pub fn align(&self, input: &MatchInput) -> Result<ClassicalAlignment, MatcherError> {
        let density = input.density;
        check_density(density)?;
        let (pw, ph) = input.floorplan.dimensions();
        if (pw, ph) != (input.geometry.width_px, input.geometry.height_px) {
            return Err(MatcherError::GeometryMismatch {
                image_width: pw,
                image_height: ph,
                geometry_width: input.geometry.width_px,
                geometry_height: input.geometry.height_px,
            });
        }
        let plan = self.plan_features(input.floorplan)?;
        let size = density.size_px as usize;
        let points = wall_points(&density.pixels, size, self.params.min_weight);
        let shape = Footprint::of(&points).ok_or(MatcherError::NoDarkPixels {
            min_weight: self.params.min_weight,
        })?;
        let known = self.known_scale(input);
        let hypotheses = self.hypotheses(&plan, &density.pixels, size, &shape, known);
        let settings = SearchSettings {
            sigma_density_px: self.params.sigma_density_px,
            exterior_penalty: self.params.exterior_penalty,
            peaks_per_hypothesis: 3,
            max_level_side_px: MAX_SEARCH_SIDE_PX,
            max_footprint_px: MAX_SEARCH_FOOTPRINT_PX,
            threads: self.params.threads,
        };
        let coarse = search::coarse_search(&plan, &points, &hypotheses, shape.extent_px, &settings);
        let mut refined = self.refine_all(&plan, &coarse, &points, &shape, known.is_some());
        let free = FreeSpace::carve(
            &density.pixels,
            size,
            input.view_positions_px,
            &points,
            self.params.min_weight,
        );
        if let (false, Some(level)) = (free.is_empty(), plan.levels.first()) {
            let map = ScoreMap::new(level, FREE_SPACE_SIGMA_PX, 0.0);
            for c in &mut refined {
                c.fit -= self.params.free_space_weight * free.violation(&map, &c.plan_from_density);
            }
        }
        let ranked = score::suppress(refined, &shape.centroid, shape.extent_px);
        let Some(best) = ranked.first().copied() else {
            return Err(MatcherError::NoAlignment {
                hypotheses: hypotheses.len(),
                why: no_alignment_reason(&plan, points.len(), &shape, known),
            });
        };
        let alternative_fit = ranked.get(1).map(|c| c.fit);
        let confidence = score::confidence(best.fit, alternative_fit);
        let finest = plan.levels.first().ok_or(MatcherError::NoPlanWalls {
            width: pw,
            height: ph,
        })?;
        let correspondences = correspondences::correspondences(
            density,
            finest,
            &best.plan_from_density,
            self.params.num_correspondences,
            self.params.min_weight,
            input.seed,
        );
        Ok(ClassicalAlignment {
            best: Hypothesis {
                plan_from_density: best.plan_from_density,
                score: confidence,
            },
            fit: best.fit,
            alternatives: ranked
                .iter()
                .skip(1)
                .take(self.params.max_alternatives)
                .map(|c| Hypothesis {
                    plan_from_density: c.plan_from_density,
                    score: score::fit_quality(c.fit),
                })
                .collect(),
            correspondences,
            hypotheses_searched: hypotheses.len(),
        })
    }

    /// The scale of `plan_from_density` when it is known (method.md §3.3 `alignment.known_scale`).
    fn known_scale(&self, input: &MatchInput) -> Option<f64> {
        if !self.params.known_scale {
            return None;
        }
        input
            .geometry
            .known_plan_from_density_scale(input.density.projection.scale)
    }

    /// Every (rotation, scale) pair to search.
    fn hypotheses(
        &self,
        plan: &PlanFeatures,
        pixels: &[u8],
        size: usize,
        shape: &Footprint,
        known: Option<f64>,
    ) -> Vec<Hypothesis2> {
        let rotations = self.rotations(plan, pixels, size, known.is_some());
        let scales = match known {
            Some(s) => vec![s],
            None => {
                let long = f64::from(plan.original_width.max(plan.original_height));
                let lo = self.params.min_footprint_fraction * long / shape.extent_px;
                let hi = self.params.max_footprint_fraction * long / shape.extent_px;
                let step = if rotations.len() > 8 {
                    self.params.scale_step.powf(1.6)
                } else {
                    self.params.scale_step
                };
                let n = ((hi / lo).ln() / step.ln()).ceil().max(0.0) as usize;
                (0..=n).map(|i| lo * step.powi(i as i32)).collect()
            }
        };
        rotations
            .iter()
            .flat_map(|&r| {
                scales.iter().map(move |&s| Hypothesis2 {
                    rotation_rad: r,
                    scale: s,
                })
            })
            .collect()
    }

    /// Rotation candidates: the dominant-direction difference plus k * 90 degrees, and a full
    /// circle at coarse steps too when the scale is known (cheap) or either image lacks a
    /// dominant direction.
    fn rotations(
        &self,
        plan: &PlanFeatures,
        pixels: &[u8],
        size: usize,
        known_scale: bool,
    ) -> Vec<f64> {
        let dark: Vec<f32> = pixels
            .iter()
            .map(|&g| (f32::from(255 - g) / 255.0).powi(2))
            .collect();
        let d = dominant_orientation(&dark, size, size);
        let level = plan
            .levels
            .iter()
            .find(|l| l.width.max(l.height) <= MAX_SEARCH_SIDE_PX)
            .or(plan.levels.last());
        let p = level.and_then(|l| {
            let ink: Vec<f32> = l.wall.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
            dominant_orientation(&ink, l.width, l.height)
        });
        let mut out = Vec::new();
        if let (Some(d), Some(p)) = (d, p) {
            let base = p.angle_rad - d.angle_rad;
            out.extend((0..4).map(|k| base + f64::from(k) * FRAC_PI_2));
            let strong = d.peakedness >= self.params.min_peakedness
                && p.peakedness >= self.params.min_peakedness;
            if strong && !known_scale {
                return out;
            }
        }
        let step = self.params.fallback_rotation_step_deg.to_radians();
        let n = (std::f64::consts::TAU / step).round().max(1.0) as usize;
        out.extend((0..n).map(|i| i as f64 * step));
        out
    }

    /// Refines the best coarse candidates, coarse to fine; each ends with its fit on the finest
    /// level.
    fn refine_all(
        &self,
        plan: &PlanFeatures,
        coarse: &[Candidate],
        points: &[WallPoint],
        shape: &Footprint,
        fixed_scale: bool,
    ) -> Vec<Candidate> {
        let picked = pick_distinct(coarse, self.params.refined_candidates, shape);
        let sigma_d = self.params.sigma_density_px;
        // Score maps by (level, sigma in quarter px), built once for all candidates.
        let mut keys: Vec<(usize, i32)> = picked
            .iter()
            .flat_map(|c| {
                plan.levels
                    .iter()
                    .enumerate()
                    .take(c.level + 1)
                    .map(move |(i, l)| {
                        (
                            i,
                            search::sigma_quarters(
                                sigma_d,
                                c.plan_from_density.scale,
                                l.original_per_level,
                            ),
                        )
                    })
            })
            .collect();
        keys.sort_unstable();
        keys.dedup();
        let maps: Vec<ScoreMap> = keys
            .iter()
            .filter_map(|&(i, q)| {
                plan.levels
                    .get(i)
                    .map(|l| ScoreMap::new(l, f64::from(q) / 4.0, self.params.exterior_penalty))
            })
            .collect();
        let map_for = |level: usize, scale: f64| -> Option<&ScoreMap> {
            let l = plan.levels.get(level)?;
            let q = search::sigma_quarters(sigma_d, scale, l.original_per_level);
            keys.iter()
                .position(|&k| k == (level, q))
                .and_then(|i| maps.get(i))
        };
        let run = |cands: &[Candidate]| -> Vec<Candidate> {
            cands
                .iter()
                .map(|c| {
                    let s = c.plan_from_density.scale;
                    let chain: Vec<&ScoreMap> =
                        (0..=c.level).rev().filter_map(|l| map_for(l, s)).collect();
                    let mut r = refine::refine(
                        c,
                        &chain,
                        points,
                        &shape.centroid,
                        shape.extent_px / 2.0,
                        fixed_scale,
                    );
                    r.fit = map_for(0, s).map_or(f64::MIN, |m| {
                        corrected_fit(m, &r.plan_from_density, points, &shape.centroid)
                    });
                    r
                })
                .collect()
        };
        if self.params.threads >= 2 && picked.len() >= 2 {
            let (a, b) = picked.split_at(picked.len() / 2);
            std::thread::scope(|s| {
                let h = s.spawn(|| run(b));
                let mut first = run(a);
                first.extend(h.join().unwrap_or_default());
                first
            })
        } else {
            run(&picked)
        }
    }
}

/// The fit minus its chance level: the mean of the fits with the density map turned by
/// +/- 45 degrees about its centroid (walls then cross the drawing's walls instead of lying on
/// them), which measures how much wall ink the area holds anyway. Without it a density map
/// shrunk onto a cluttered patch of the drawing would fit as well as the right alignment.
pub fn corrected_fit(
    map: &ScoreMap,
    pose: &Sim2,
    points: &[WallPoint],
    centroid: &Point2<f64>,
) -> f64 {
    let chance: f64 = [-FRAC_PI_4, FRAC_PI_4]
        .iter()
        .map(|&turn| {
            let mut p = *pose;
            p.rotation_rad += turn;
            let shift = pose.apply(centroid) - p.apply(centroid);
            p.translation += shift;
            map.fit(&p, refine::stride_subset(points, 3000).as_slice())
        })
        .sum::<f64>()
        / 2.0;
    map.fit(pose, points) - chance.max(0.0)
}

/// Ratio between scale buckets whose best candidates are always refined.
const SCALE_BUCKET_RATIO: f64 = 1.4;

/// Coarse candidates to refine: the best two of every scale bucket (so that no scale range is
/// crowded out), then the best overall, `n` in all beyond the buckets; never a repeat.
fn pick_distinct(coarse: &[Candidate], n: usize, shape: &Footprint) -> Vec<Candidate> {
    let mut picked: Vec<Candidate> = Vec::new();
    let fresh = |picked: &[Candidate], c: &Candidate| {
        picked.iter().all(|p| {
            !score::same_alignment(
                &p.plan_from_density,
                &c.plan_from_density,
                &shape.centroid,
                shape.extent_px / 2.0,
            )
        })
    };
    let bucket =
        |c: &Candidate| (c.plan_from_density.scale.ln() / SCALE_BUCKET_RATIO.ln()).floor() as i64;
    let mut per_bucket: Vec<(i64, usize)> = Vec::new();
    for c in coarse {
        let b = bucket(c);
        let count = per_bucket.iter().find(|e| e.0 == b).map_or(0, |e| e.1);
        if count < 2 && fresh(&picked, c) {
            picked.push(*c);
            match per_bucket.iter_mut().find(|e| e.0 == b) {
                Some(e) => e.1 += 1,
                None => per_bucket.push((b, 1)),
            }
        }
    }
    let buckets = picked.len();
    for c in coarse {
        if picked.len() >= buckets + n {
            break;
        }
        if fresh(&picked, c) {
            picked.push(*c);
        }
    }
    picked
}

/// Wall pixels below which a chunk's density map is too sparse to place (a few wall
/// fragments fit almost anywhere, or nowhere).
const SPARSE_WALL_PIXELS: usize = 200;

/// Why no placement of the chunk survived: the chunk's walls too sparse, its known scale too
/// large for the drawing, or (otherwise) no placement inside the drawing fitting its walls.
fn no_alignment_reason(
    plan: &PlanFeatures,
    wall_pixels: usize,
    shape: &Footprint,
    known_scale: Option<f64>,
) -> String {
    let long = f64::from(plan.original_width.max(plan.original_height));
    if let Some(s) = known_scale {
        let span = shape.extent_px * s;
        if span > long {
            return format!(
                "scale out of range: at the known scale the chunk spans {span:.0} drawing px, \
                 more than the drawing's {long:.0} px (check floorplan.resolution)"
            );
        }
    }
    if wall_pixels < SPARSE_WALL_PIXELS {
        return format!(
            "too sparse: the chunk's density map has {wall_pixels} wall pixels \
             (fewer than {SPARSE_WALL_PIXELS}); more views or more walls in view are needed"
        );
    }
    "no placement inside the drawing fits the chunk's walls".to_string()
}

/// Where the density's wall mass is.
#[derive(Debug, Clone, Copy)]
struct Footprint {
    centroid: Point2<f64>,
    /// Side of the square with the points' bounding-box area... its diagonal over sqrt 2, px.
    extent_px: f64,
}

impl Footprint {
    fn of(points: &[WallPoint]) -> Option<Self> {
        let total: f64 = points.iter().map(|p| p.weight).sum();
        if total <= 0.0 {
            return None;
        }
        let mut c = nalgebra::Vector2::zeros();
        let (mut lo, mut hi) = (
            nalgebra::Vector2::repeat(f64::MAX),
            nalgebra::Vector2::repeat(f64::MIN),
        );
        for p in points {
            c += p.position.coords * p.weight;
            lo = lo.inf(&p.position.coords);
            hi = hi.sup(&p.position.coords);
        }
        let extent = ((hi - lo).norm() / std::f64::consts::SQRT_2).max(1.0);
        Some(Self {
            centroid: Point2::from(c / total),
            extent_px: extent,
        })
    }
}

/// Checks the density buffer and projection.
fn check_density(density: &DensityMap) -> Result<(), MatcherError> {
    let n = density.size_px as usize;
    if density.pixels.len() != n * n {
        return Err(MatcherError::DensitySize {
            pixels: density.pixels.len(),
            size_px: density.size_px,
        });
    }
    let s = density.projection.scale;
    if !(s.is_finite() && s > 0.0) {
        return Err(MatcherError::InvalidProjection { scale: s });
    }
    Ok(())
}

impl Matcher for ClassicalMatcher {
    fn name(&self) -> &'static str {
        CLASSICAL_BACKEND
    }

    fn find(&self, input: &MatchInput) -> Result<MatchResult, MatcherError> {
        let a = self.align(input)?;
        Ok(MatchResult {
            correspondences: a.correspondences,
            score: a.best.score,
            alternatives: a.alternatives,
            backend: CLASSICAL_BACKEND,
        })
    }

    fn score_volume(
        &self,
        input: &MatchInput,
        request: &VolumeRequest,
    ) -> Result<ScoreVolume, MatcherError> {
        self.volume(input, request)
    }

    fn refine(
        &self,
        input: &MatchInput,
        initial: &Sim2,
    ) -> Result<Option<Hypothesis>, MatcherError> {
        self.refine_pose(input, initial)
    }
}
