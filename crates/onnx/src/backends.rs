//! The model traits of the pure layers, implemented on ONNX sessions, and the loading of the
//! models the parameters name.

use super::manifest::{Manifest, ModelKind};
use super::runtime::OnnxError;
use super::session::{ModelSession, SessionOptions};
use fpl_core::tensor::{ModelError, NamedTensors, TensorF32};
use fpl_engine::params::{GravitySource, MatcherBackend, Params, ReconstructionBackend};
use fpl_engine::{Engine, GravityNet, Models};
use fpl_matcher::{InputNormalization, PatchEncoder};
use fpl_reconstruction::learned::{ViewModel, ViewModelKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// The default model side of pi3 and VGGT (method.md §1.1).
pub const DEFAULT_VIEW_SIDE: u32 = 518;

fn contract(
    parameter: &'static str,
    s: &ModelSession,
    kind: &'static str,
    reason: String,
) -> OnnxError {
    OnnxError::Contract {
        parameter,
        path: s.path.clone(),
        kind,
        reason,
    }
}

/// Checks that `name` is a declared f32 input (or output) of `rank` dimensions.
fn require_port(
    parameter: &'static str,
    s: &ModelSession,
    kind: &'static str,
    name: &str,
    rank: usize,
    input: bool,
) -> Result<(), OnnxError> {
    let (port, list, what) = if input {
        (s.input(name), &s.inputs, "input")
    } else {
        (s.output(name), &s.outputs, "output")
    };
    let names: Vec<&str> = list.iter().map(|p| p.name.as_str()).collect();
    let Some(port) = port else {
        return Err(contract(
            parameter,
            s,
            kind,
            format!("no {what} `{name}` (it has {names:?})"),
        ));
    };
    match &port.dims {
        Some(dims) if port.is_f32 && dims.len() == rank => Ok(()),
        dims => Err(contract(
            parameter,
            s,
            kind,
            format!(
                "{what} `{name}` must be an f32 tensor of rank {rank}, it is {dims:?} (f32: {})",
                port.is_f32
            ),
        )),
    }
}

/// Checks that every one of `names` is a declared output.
fn require_outputs(
    parameter: &'static str,
    s: &ModelSession,
    kind: &'static str,
    names: &[&str],
) -> Result<(), OnnxError> {
    match names.iter().find(|n| s.output(n).is_none()) {
        None => Ok(()),
        Some(missing) => {
            let have: Vec<&str> = s.outputs.iter().map(|p| p.name.as_str()).collect();
            Err(contract(
                parameter,
                s,
                kind,
                format!("no output `{missing}` (it has {have:?})"),
            ))
        }
    }
}

fn open_checked(
    parameter: &'static str,
    path: &str,
    kind: ModelKind,
    options: &SessionOptions,
    notes: &mut Vec<String>,
) -> Result<(ModelSession, Option<Manifest>), OnnxError> {
    let path = Path::new(path);
    if let Err(source) = super::manifest::regular_file_size(path) {
        return Err(OnnxError::ModelFile {
            parameter,
            path: path.to_path_buf(),
            source,
        });
    }
    let manifest = Manifest::load_and_check(path, kind)?;
    let session = ModelSession::open(parameter, path, kind.name(), options)?;
    notes.push(match &manifest {
        Some(m) => format!(
            "{parameter}: {} model {} (source {}, commit {}, opset {}{})",
            kind.name(),
            path.display(),
            if m.source.is_empty() { "?" } else { &m.source },
            if m.commit.is_empty() { "?" } else { &m.commit },
            m.opset,
            if m.fixture { ", TEST FIXTURE" } else { "" }
        ),
        None => format!(
            "{parameter}: {} model {} has no manifest ({}); its inputs and outputs were checked, its origin was not",
            kind.name(),
            path.display(),
            super::manifest_path(path).display()
        ),
    });
    Ok((session, manifest))
}

/// pi3 or VGGT on ONNX Runtime.
pub struct OnnxViewModel {
    session: ModelSession,
    kind: ViewModelKind,
    side: u32,
}

impl OnnxViewModel {
    /// Opens `reconstruction.model_path` for `kind`.
    pub fn open(
        params: &Params,
        kind: ViewModelKind,
        notes: &mut Vec<String>,
    ) -> Result<Self, OnnxError> {
        let parameter = "reconstruction.model_path";
        let manifest_kind = match kind {
            ViewModelKind::Pi3 => ModelKind::Pi3,
            ViewModelKind::Vggt => ModelKind::Vggt,
        };
        let options = SessionOptions::from_params(&params.onnx);
        let (session, manifest) = open_checked(
            parameter,
            &params.reconstruction.model_path,
            manifest_kind,
            &options,
            notes,
        )?;
        let name = kind.name();
        require_port(parameter, &session, name, "images", 5, true)?;
        let required: &[&str] = match kind {
            ViewModelKind::Pi3 => &["local_points", "conf"],
            ViewModelKind::Vggt => &["pose_enc", "depth", "depth_conf"],
        };
        require_outputs(parameter, &session, name, required)?;
        if kind == ViewModelKind::Pi3
            && session.output("camera_poses").is_none()
            && (session.output("rotation_raw").is_none() || session.output("translation").is_none())
        {
            return Err(contract(
                parameter,
                &session,
                name,
                "needs `camera_poses`, or `rotation_raw` and `translation`".into(),
            ));
        }
        let declared = session
            .input("images")
            .and_then(|p| p.dims.clone())
            .unwrap_or_default();
        let (h, w) = (
            declared.get(3).copied().unwrap_or(-1),
            declared.get(4).copied().unwrap_or(-1),
        );
        let side = match manifest.as_ref().and_then(|m| m.input_size) {
            Some([mh, mw]) if mh == mw => mh,
            Some([mh, mw]) => {
                return Err(contract(
                    parameter,
                    &session,
                    name,
                    format!("input_size {mh} x {mw}: only square inputs are supported"),
                ));
            }
            None if h > 0 && h == w => u32::try_from(h).unwrap_or(DEFAULT_VIEW_SIDE),
            None => DEFAULT_VIEW_SIDE,
        };
        let views = params.chunk.max_views;
        let input = [1, views, 3, side as usize, side as usize];
        if let Err(reason) = options.check_tensor("input `images` of a full chunk", &input) {
            return Err(contract(parameter, &session, name, reason));
        }
        if (h > 0 && h != i64::from(side)) || (w > 0 && w != i64::from(side)) || side % 14 != 0 {
            return Err(contract(
                parameter,
                &session,
                name,
                format!(
                    "input `images` is declared {declared:?}, expected [1, N, 3, {side}, {side}] with {side} a multiple of 14"
                ),
            ));
        }
        Ok(Self {
            session,
            kind,
            side,
        })
    }
}

impl ViewModel for OnnxViewModel {
    fn kind(&self) -> ViewModelKind {
        self.kind
    }

    fn input_side(&self) -> u32 {
        self.side
    }

    fn run(&mut self, images: &TensorF32) -> Result<NamedTensors, ModelError> {
        self.session.run(vec![("images", images)])
    }
}

/// The matcher's encoder on ONNX Runtime.
pub struct OnnxEncoder {
    session: ModelSession,
    normalization: InputNormalization,
}

impl OnnxEncoder {
    /// Opens the encoder file `path` (named by `matcher.model_path`).
    pub fn open(
        path: &str,
        options: &SessionOptions,
        notes: &mut Vec<String>,
    ) -> Result<Self, OnnxError> {
        let parameter = "matcher.model_path";
        let (session, manifest) =
            open_checked(parameter, path, ModelKind::Encoder, options, notes)?;
        require_port(parameter, &session, "encoder", "image", 4, true)?;
        require_port(parameter, &session, "encoder", "patch_tokens", 3, false)?;
        let normalization = match manifest.as_ref().map(|m| m.normalization.as_str()) {
            Some("inside" | "none") => InputNormalization::UnitRange,
            _ => InputNormalization::ImageNet,
        };
        Ok(Self {
            session,
            normalization,
        })
    }
}

impl PatchEncoder for OnnxEncoder {
    fn normalization(&self) -> InputNormalization {
        self.normalization
    }

    fn encode(&mut self, image: &TensorF32) -> Result<TensorF32, ModelError> {
        let mut outputs = self.session.run(vec![("image", image)])?;
        outputs.take("encoder", "patch_tokens")
    }
}

/// GeoCalib's network on ONNX Runtime.
pub struct OnnxGravityNet {
    session: ModelSession,
    nmf_shape: Option<Vec<usize>>,
}

/// The random-bases input a GeoCalib export may declare.
pub const NMF_INPUT: &str = "nmf_bases";

impl OnnxGravityNet {
    /// Opens `gravity.model_path`.
    pub fn open(params: &Params, notes: &mut Vec<String>) -> Result<Self, OnnxError> {
        let parameter = "gravity.model_path";
        let options = SessionOptions::from_params(&params.onnx);
        let (session, _) = open_checked(
            parameter,
            &params.gravity.model_path,
            ModelKind::Geocalib,
            &options,
            notes,
        )?;
        require_port(parameter, &session, "geocalib", "image", 4, true)?;
        require_outputs(
            parameter,
            &session,
            "geocalib",
            &[
                "up_field",
                "up_confidence",
                "latitude_field",
                "latitude_confidence",
            ],
        )?;
        let nmf_shape = match session.input(NMF_INPUT) {
            None => None,
            Some(port) => {
                let dims = port.dims.clone().unwrap_or_default();
                let fixed: Option<Vec<usize>> = dims
                    .iter()
                    .map(|&d| usize::try_from(d).ok().filter(|&d| d > 0))
                    .collect();
                if let Some(f) = &fixed {
                    if let Err(reason) = options.check_tensor(&format!("input `{NMF_INPUT}`"), f) {
                        return Err(contract(parameter, &session, "geocalib", reason));
                    }
                }
                match fixed {
                    Some(f) if port.is_f32 && !f.is_empty() => Some(f),
                    _ => {
                        return Err(contract(
                            parameter,
                            &session,
                            "geocalib",
                            format!(
                                "input `{NMF_INPUT}` must be an f32 tensor of fixed shape, it is {dims:?}"
                            ),
                        ));
                    }
                }
            }
        };
        let extra: Vec<&str> = session
            .inputs
            .iter()
            .map(|p| p.name.as_str())
            .filter(|n| *n != "image" && *n != NMF_INPUT)
            .collect();
        if !extra.is_empty() {
            return Err(contract(
                parameter,
                &session,
                "geocalib",
                format!("unknown inputs {extra:?}"),
            ));
        }
        Ok(Self { session, nmf_shape })
    }
}

impl GravityNet for OnnxGravityNet {
    fn run(&mut self, image: &TensorF32, seed: u64) -> Result<NamedTensors, ModelError> {
        match &self.nmf_shape {
            None => self.session.run(vec![("image", image)]),
            Some(shape) => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let n: usize = shape.iter().product();
                let bases =
                    TensorF32::new(shape.clone(), (0..n).map(|_| rng.random::<f32>()).collect())?;
                self.session
                    .run(vec![("image", image), (NMF_INPUT, &bases)])
            }
        }
    }
}

/// Opens the models the parameters ask for; returns them with one line per model for the log.
pub fn load_models(params: &Params) -> Result<(Models, Vec<String>), OnnxError> {
    let mut notes = Vec::new();
    let mut models = Models::default();
    let view_kind = match params.reconstruction.backend {
        ReconstructionBackend::Depth => None,
        ReconstructionBackend::Pi3 => Some(ViewModelKind::Pi3),
        ReconstructionBackend::Vggt => Some(ViewModelKind::Vggt),
    };
    if let Some(kind) = view_kind {
        models.view_model = Some(Box::new(OnnxViewModel::open(params, kind, &mut notes)?));
    }
    if params.matcher.backend == MatcherBackend::Learned {
        let options = SessionOptions::from_params(&params.onnx);
        models.encoder = Some(Box::new(OnnxEncoder::open(
            &params.matcher.model_path,
            &options,
            &mut notes,
        )?));
    }
    if params.gravity.source == GravitySource::Geocalib {
        models.gravity_net = Some(Box::new(OnnxGravityNet::open(params, &mut notes)?));
    }
    Ok((models, notes))
}

/// The engine for `params`, with the models it needs loaded (none for the default pipeline,
/// which then never touches ONNX Runtime); the log lines of the loaded models.
pub fn engine_with_models(params: Params) -> Result<(Engine, Vec<String>), OnnxError> {
    params.validate().map_err(|e| OnnxError::Engine(e.into()))?;
    let (models, notes) = load_models(&params)?;
    Ok((Engine::with_models(params, models)?, notes))
}
