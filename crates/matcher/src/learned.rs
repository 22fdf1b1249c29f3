//! The `learned` matcher (SceneAligner Sec. 3.3; method.md §1.5): one shared encoder (DINOv3
//! ViT-B/16 with the LoRA adapter merged) embeds the density map and the letterboxed
//! floorplan; [`match_density_to_floorplan`] turns the two feature grids into reliable
//! correspondences, which go back to ORIGINAL floorplan pixels through the letterbox.
//!
//! The network runs behind [`PatchEncoder`] (the ONNX adapter implements it). The floorplan's
//! features are computed once per floorplan and kept. The density map is fed as its RGB
//! rendering (gray in all three channels), as the authors do. The score is the mean
//! confidence (max softmax probability) of the kept matches.

use super::{MatchInput, MatchResult, Matcher, MatcherError, image_hash};
use fpl_core::correspondence::{FeatureMap, MatchingParams, match_density_to_floorplan};
use fpl_core::floorplan::{Letterbox, LetterboxParams, letterbox};
use fpl_core::tensor::{ModelError, TensorF32, check_shape, rgb_to_chw};
use image::{GrayImage, RgbImage};
use std::sync::Mutex;

/// The name `matcher.backend` uses.
pub const LEARNED_BACKEND: &str = "learned";

/// ImageNet mean of the encoder's input normalisation (method.md §1.5).
pub const IMAGENET_MEAN: [f32; 3] = [0.485, 0.456, 0.406];
/// ImageNet standard deviation.
pub const IMAGENET_STD: [f32; 3] = [0.229, 0.224, 0.225];

/// How an image becomes the encoder's input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputNormalization {
    /// RGB in [0, 1], then `(x - mean) / std` with the ImageNet constants.
    ImageNet,
    /// RGB in [0, 1] (the model normalises inside, or needs none).
    UnitRange,
}

/// A patch encoder: `image` [1, 3, S, S] in, `patch_tokens` [1, P, C] out.
pub trait PatchEncoder: Send {
    /// How inputs must be normalised.
    fn normalization(&self) -> InputNormalization;
    /// Runs the encoder.
    fn encode(&mut self, image: &TensorF32) -> Result<TensorF32, ModelError>;
}

/// `image` as a [1, 3, H, W] tensor.
pub fn image_to_tensor(image: &RgbImage, normalization: InputNormalization) -> TensorF32 {
    let mut tensor = rgb_to_chw(image);
    if normalization == InputNormalization::ImageNet {
        let plane = tensor.len() / 3;
        for (c, channel) in tensor.data.chunks_mut(plane.max(1)).enumerate() {
            let (mean, std) = (IMAGENET_MEAN[c % 3], IMAGENET_STD[c % 3]);
            for x in channel {
                *x = (*x - mean) / std;
            }
        }
    }
    tensor
}

/// Runs the encoder on a square image and reads the tokens as a grid.
pub fn encode_image(
    encoder: &mut dyn PatchEncoder,
    image: &RgbImage,
) -> Result<FeatureMap, ModelError> {
    let input = image_to_tensor(image, encoder.normalization());
    let tokens = encoder.encode(&input)?;
    check_shape(
        "encoder",
        "patch_tokens",
        &tokens,
        &[Some(1), None, None],
        "[1, P, C]",
    )?;
    let (num_tokens, channels) = (tokens.shape[1], tokens.shape[2]);
    let non_finite = tokens.data.iter().filter(|x| !x.is_finite()).count();
    if non_finite > 0 {
        return Err(ModelError::NonFinite {
            model: "encoder",
            name: "patch_tokens",
            count: non_finite,
        });
    }
    FeatureMap::from_patch_tokens(tokens.data, num_tokens, channels).map_err(|e| {
        ModelError::Shape {
            model: "encoder",
            name: "patch_tokens",
            got: vec![1, num_tokens, channels],
            expected: format!("[1, P, C] with P a square number of patches ({e})"),
        }
    })
}

/// The floorplan's features, kept while the floorplan stays the same.
struct PlanFeatures {
    key: (u32, u32, u64),
    features: FeatureMap,
    letterbox: Letterbox,
}

/// The learned matcher.
pub struct LearnedMatcher {
    encoder: Mutex<Box<dyn PatchEncoder>>,
    plan: Mutex<Option<PlanFeatures>>,
    params: MatchingParams,
}

impl LearnedMatcher {
    /// A matcher around `encoder` with the method.md §1.5 constants.
    pub fn new(
        encoder: Box<dyn PatchEncoder>,
        params: MatchingParams,
    ) -> Result<Self, MatcherError> {
        params
            .validate()
            .map_err(|e| MatcherError::Learned(e.to_string()))?;
        Ok(Self {
            encoder: Mutex::new(encoder),
            plan: Mutex::new(None),
            params,
        })
    }

    fn encoder(&self) -> std::sync::MutexGuard<'_, Box<dyn PatchEncoder>> {
        self.encoder
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// The floorplan's letterbox and features, computed on first use.
    fn plan_features<T>(
        &self,
        floorplan: &RgbImage,
        with: impl FnOnce(&FeatureMap, &Letterbox) -> T,
    ) -> Result<T, MatcherError> {
        let key = (floorplan.width(), floorplan.height(), image_hash(floorplan));
        let mut plan = self
            .plan
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if plan.as_ref().is_none_or(|p| p.key != key) {
            let boxed = letterbox(floorplan, &LetterboxParams::default())
                .map_err(|e| MatcherError::Learned(format!("floorplan letterbox: {e}")))?;
            let features = encode_image(self.encoder().as_mut(), &boxed.image)?;
            *plan = Some(PlanFeatures {
                key,
                features,
                letterbox: boxed.letterbox,
            });
        }
        match plan.as_ref() {
            Some(p) => Ok(with(&p.features, &p.letterbox)),
            None => Err(MatcherError::Learned("floorplan features missing".into())),
        }
    }
}

impl Matcher for LearnedMatcher {
    fn name(&self) -> &'static str {
        LEARNED_BACKEND
    }

    fn find(&self, input: &MatchInput) -> Result<MatchResult, MatcherError> {
        let d = input.density;
        let gray = GrayImage::from_raw(d.size_px, d.size_px, d.pixels.clone()).ok_or(
            MatcherError::DensitySize {
                pixels: d.pixels.len(),
                size_px: d.size_px,
            },
        )?;
        let rgb = image::DynamicImage::ImageLuma8(gray.clone()).to_rgb8();
        let density_features = encode_image(self.encoder().as_mut(), &rgb)?;
        let output = self.plan_features(input.floorplan, |plan_features, letterbox| {
            match_density_to_floorplan(
                &gray,
                &density_features,
                plan_features,
                &self.params,
                input.seed,
            )
            .map(|out| (out, *letterbox))
        })?;
        let (mut output, letterbox) = output.map_err(|e| MatcherError::Learned(e.to_string()))?;
        for c in &mut output.correspondences {
            c.target = letterbox.to_original(&c.target);
        }
        let kept = output.correspondences.len();
        let score = if kept == 0 {
            0.0
        } else {
            output
                .correspondences
                .iter()
                .map(|c| c.confidence)
                .sum::<f64>()
                / kept as f64
        };
        Ok(MatchResult {
            correspondences: output.correspondences,
            score: score.clamp(0.0, 1.0),
            alternatives: Vec::new(),
            backend: LEARNED_BACKEND,
        })
    }

    /// The matches as votes: every correspondence (density px -> original plan px, weighted by
    /// its confidence) puts the anchor where the request's rotation and scale say, bilinearly on
    /// the request's cells; the volume is the share of the votes near each cell (a 3 x 3 box
    /// around it). A place many confident matches agree on scores high.
    fn score_volume(
        &self,
        input: &MatchInput,
        request: &crate::VolumeRequest,
    ) -> Result<crate::ScoreVolume, MatcherError> {
        let matched = self.find(input)?;
        let total: f64 = matched.correspondences.iter().map(|c| c.confidence).sum();
        let (w, h) = (request.width, request.height);
        let mut scores = Vec::with_capacity(w * h * request.rotations_rad.len());
        for &r in &request.rotations_rad {
            let (sin, cos) = r.sin_cos();
            let mut votes = vec![0.0f64; w * h];
            for c in &matched.correspondences {
                let d = c.source - request.anchor_density_px;
                let rotated = nalgebra::Vector2::new(cos * d.x - sin * d.y, sin * d.x + cos * d.y);
                let anchor = c.target - request.scale * rotated;
                let (x, y) = (
                    anchor.x / request.cell_px - 0.5,
                    anchor.y / request.cell_px - 0.5,
                );
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = (x - x0, y - y0);
                for (dx, dy, k) in [
                    (0.0, 0.0, (1.0 - fx) * (1.0 - fy)),
                    (1.0, 0.0, fx * (1.0 - fy)),
                    (0.0, 1.0, (1.0 - fx) * fy),
                    (1.0, 1.0, fx * fy),
                ] {
                    let (i, j) = (x0 + dx, y0 + dy);
                    if i >= 0.0 && j >= 0.0 && (i as usize) < w && (j as usize) < h {
                        votes[j as usize * w + i as usize] += c.confidence * k;
                    }
                }
            }
            for j in 0..h {
                for i in 0..w {
                    let mut near = 0.0;
                    for jj in j.saturating_sub(1)..(j + 2).min(h) {
                        for ii in i.saturating_sub(1)..(i + 2).min(w) {
                            near += votes[jj * w + ii];
                        }
                    }
                    scores.push(if total > 0.0 {
                        (near / total) as f32
                    } else {
                        0.0
                    });
                }
            }
        }
        Ok(crate::ScoreVolume {
            width: w,
            height: h,
            rotations: request.rotations_rad.len(),
            scores,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    /// An encoder whose token at patch (r, c) is the one-hot of the patch's mean darkness
    /// bucket plus its position, so identical patches match.
    struct MeanEncoder {
        calls: std::sync::Arc<std::sync::atomic::AtomicUsize>,
    }

    impl PatchEncoder for MeanEncoder {
        fn normalization(&self) -> InputNormalization {
            InputNormalization::UnitRange
        }
        fn encode(&mut self, image: &TensorF32) -> Result<TensorF32, ModelError> {
            self.calls.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            let side = image.shape[3];
            let grid = side / 16;
            let mut data = Vec::new();
            for r in 0..grid {
                for c in 0..grid {
                    // Channels: the 16 x 16 patch of channel 0, downsampled 4 x 4.
                    for y in 0..4 {
                        for x in 0..4 {
                            let mut s = 0.0;
                            for dy in 0..4 {
                                for dx in 0..4 {
                                    let v = (r * 16 + y * 4 + dy) * side + c * 16 + x * 4 + dx;
                                    s += 1.0 - image.data[v];
                                }
                            }
                            data.push(s);
                        }
                    }
                }
            }
            Ok(TensorF32::new(vec![1, grid * grid, 16], data).unwrap())
        }
    }

    #[test]
    fn the_image_tensor_is_normalised_per_channel() {
        let img = RgbImage::from_pixel(2, 1, Rgb([255, 0, 128]));
        let t = image_to_tensor(&img, InputNormalization::ImageNet);
        assert_eq!(t.shape, vec![1, 3, 1, 2]);
        assert!((t.data[0] - (1.0 - 0.485) / 0.229).abs() < 1e-6);
        assert!((t.data[2] - (0.0 - 0.456) / 0.224).abs() < 1e-6);
        let t = image_to_tensor(&img, InputNormalization::UnitRange);
        assert!((t.data[4] - 128.0 / 255.0).abs() < 1e-6);
    }

    #[test]
    fn floorplan_features_are_computed_once_and_bad_tokens_are_refused() {
        let calls = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let m = LearnedMatcher::new(
            Box::new(MeanEncoder {
                calls: calls.clone(),
            }),
            MatchingParams::default(),
        )
        .unwrap();
        let plan = RgbImage::from_fn(1024, 512, |x, y| {
            if (x / 40 + y / 40) % 3 == 0 {
                Rgb([0; 3])
            } else {
                Rgb([255; 3])
            }
        });
        let a = m.plan_features(&plan, |f, l| (f.rows, l.scale)).unwrap();
        assert_eq!(a, (32, 0.5));
        m.plan_features(&plan, |_, _| ()).unwrap();
        assert_eq!(calls.load(std::sync::atomic::Ordering::SeqCst), 1);
        let other = RgbImage::from_pixel(1024, 512, Rgb([255; 3]));
        m.plan_features(&other, |_, _| ()).unwrap();
        assert_eq!(calls.load(std::sync::atomic::Ordering::SeqCst), 2);

        struct Broken;
        impl PatchEncoder for Broken {
            fn normalization(&self) -> InputNormalization {
                InputNormalization::ImageNet
            }
            fn encode(&mut self, _: &TensorF32) -> Result<TensorF32, ModelError> {
                Ok(TensorF32::new(vec![1, 1000, 2], vec![0.0; 2000]).unwrap())
            }
        }
        let err = encode_image(&mut Broken, &plan).unwrap_err();
        assert!(err.to_string().contains("square number"), "{err}");
    }

    /// An encoder that knows the truth: a patch's features are a smooth code of where its
    /// centre lies on the letterboxed floorplan (density patches through the true alignment),
    /// so a correct matcher must return correspondences on the truth.
    struct TruthEncoder {
        plan_from_density: fpl_core::frames::Sim2,
        letterbox: fpl_core::floorplan::Letterbox,
        calls: usize,
    }

    impl TruthEncoder {
        fn code(p: nalgebra::Point2<f64>) -> Vec<f32> {
            let mut v = Vec::with_capacity(64);
            for i in 0..8 {
                for j in 0..8 {
                    let c = nalgebra::Point2::new(
                        32.0 + 64.0 * f64::from(j),
                        32.0 + 64.0 * f64::from(i),
                    );
                    v.push((-(p - c).norm_squared() / (2.0 * 45.0 * 45.0)).exp() as f32);
                }
            }
            v
        }
    }

    impl PatchEncoder for TruthEncoder {
        fn normalization(&self) -> InputNormalization {
            InputNormalization::ImageNet
        }
        fn encode(&mut self, image: &TensorF32) -> Result<TensorF32, ModelError> {
            assert_eq!(image.shape, vec![1, 3, 512, 512]);
            // The matcher encodes the density map first, then the floorplan once (call 1);
            // every later call is a density map.
            let density = self.calls != 1;
            self.calls += 1;
            let mut data = Vec::with_capacity(1024 * 64);
            for r in 0..32 {
                for c in 0..32 {
                    let centre =
                        nalgebra::Point2::new(16.0 * f64::from(c) + 8.0, 16.0 * f64::from(r) + 8.0);
                    let on_plan = if density {
                        self.letterbox
                            .to_letterboxed(&self.plan_from_density.apply(&centre))
                    } else {
                        centre
                    };
                    data.extend(Self::code(on_plan));
                }
            }
            TensorF32::new(vec![1, 1024, 64], data)
        }
    }

    #[test]
    fn correspondences_follow_the_features_back_to_original_floorplan_pixels() {
        use crate::classical::synthetic;
        use fpl_core::poses::MapGeometry;
        let walls = synthetic::office();
        let res = 0.06;
        let plan = synthetic::draw(&walls, res, synthetic::Style::ThinBlack, 1);
        let window = synthetic::Window {
            x0: 4.0,
            y0: 1.0,
            x1: 16.0,
            y1: 13.0,
        };
        let chunk = synthetic::chunk(&walls, &window, res, 0.6, 3);
        let boxed = letterbox(&plan, &LetterboxParams::default()).unwrap();
        let encoder = TruthEncoder {
            plan_from_density: chunk.truth,
            letterbox: boxed.letterbox,
            calls: 0,
        };
        let m = LearnedMatcher::new(Box::new(encoder), MatchingParams::default()).unwrap();
        let geometry: MapGeometry = synthetic::geometry(&plan, res);
        let input = MatchInput::without_views(&chunk.density, &plan, &geometry, 7);
        let found = m.find(&input).unwrap();
        assert_eq!(found.backend, LEARNED_BACKEND);
        assert!(
            found.correspondences.len() >= 100,
            "{}",
            found.correspondences.len()
        );
        assert!(found.score > 0.0 && found.score <= 1.0);
        let mut errors: Vec<f64> = found
            .correspondences
            .iter()
            .map(|c| (c.target - chunk.truth.apply(&c.source)).norm())
            .collect();
        errors.sort_by(f64::total_cmp);
        // One letterboxed patch is 16 px = 16 / scale original px.
        let patch = 16.0 / boxed.letterbox.scale;
        let median = errors[errors.len() / 2];
        assert!(
            median < patch,
            "median error {median:.1} px, a patch is {patch:.1} px"
        );
        // The same seed gives the same correspondences; the floorplan is not encoded again.
        let again = m.find(&input).unwrap();
        assert_eq!(again.correspondences, found.correspondences);
    }
}
