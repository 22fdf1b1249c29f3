//! One ONNX model: a session with its declared inputs and outputs, run on [`TensorF32`]s.

use super::runtime::{OnnxError, init_runtime};
use fpl_core::tensor::{ModelError, NamedTensors, TensorF32};
use fpl_engine::params::OnnxDevice;
use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::{TensorRef, ValueType};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// How sessions are made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionOptions {
    /// `onnx.runtime_path`.
    pub runtime_path: String,
    /// `onnx.device`.
    pub device: OnnxDevice,
    /// `onnx.threads` (0 = ONNX Runtime's choice).
    pub threads: usize,
    /// `onnx.max_memory_mb` in bytes: the most one input tensor may take.
    pub max_tensor_bytes: u64,
}

impl SessionOptions {
    /// The options of the parameters.
    pub fn from_params(p: &fpl_engine::params::OnnxParams) -> Self {
        Self {
            runtime_path: p.runtime_path.clone(),
            device: p.device,
            threads: p.threads,
            max_tensor_bytes: (p.max_memory_mb as u64).saturating_mul(1 << 20),
        }
    }

    /// `Ok` when a tensor of `dims` f32 values fits in `onnx.max_memory_mb`; the error says
    /// what it would take. Checked before the tensor is allocated.
    pub fn check_tensor(&self, what: &str, dims: &[usize]) -> Result<(), String> {
        let bytes = dims
            .iter()
            .try_fold(4u64, |acc, &d| acc.checked_mul(d as u64));
        match bytes {
            Some(b) if b <= self.max_tensor_bytes => Ok(()),
            _ => Err(format!(
                "{what} {dims:?} would take {} MiB, more than onnx.max_memory_mb = {}",
                bytes.map_or("more than 2^64 bytes".to_string(), |b| (b >> 20)
                    .to_string()),
                self.max_tensor_bytes >> 20
            )),
        }
    }
}

/// A declared input or output: name and dimensions (-1 = dynamic).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Port {
    /// Name.
    pub name: String,
    /// Dimensions; `None` for a non-tensor value.
    pub dims: Option<Vec<i64>>,
    /// True for f32 tensors.
    pub is_f32: bool,
}

/// An open model.
pub struct ModelSession {
    session: Session,
    /// The file.
    pub path: PathBuf,
    /// Which contract, for errors.
    pub model: &'static str,
    /// Declared inputs.
    pub inputs: Vec<Port>,
    /// Declared outputs.
    pub outputs: Vec<Port>,
}

fn port(name: &str, ty: &ValueType) -> Port {
    match ty {
        ValueType::Tensor { ty, shape, .. } => Port {
            name: name.to_string(),
            dims: Some(shape.iter().copied().collect()),
            is_f32: *ty == ort::value::TensorElementType::Float32,
        },
        _ => Port {
            name: name.to_string(),
            dims: None,
            is_f32: false,
        },
    }
}

fn execution_providers(
    device: OnnxDevice,
) -> Result<Vec<ort::ep::ExecutionProviderDispatch>, OnnxError> {
    match device {
        OnnxDevice::Cpu => Ok(Vec::new()),
        #[cfg(feature = "cuda")]
        OnnxDevice::Cuda => Ok(vec![ort::ep::CUDA::default().build().error_on_failure()]),
        #[cfg(not(feature = "cuda"))]
        OnnxDevice::Cuda => Err(OnnxError::Device {
            device: device.to_string(),
            reason: "this binary was built without CUDA support: rebuild with `cargo build \
                     --release --features cuda` and point onnx.runtime_path at the GPU build of \
                     ONNX Runtime (scripts/setup_onnxruntime.sh --gpu)"
                .into(),
        }),
    }
}

impl ModelSession {
    /// Opens `path` (named by `parameter`) as a `model` contract.
    pub fn open(
        parameter: &'static str,
        path: &Path,
        model: &'static str,
        options: &SessionOptions,
    ) -> Result<Self, OnnxError> {
        std::fs::metadata(path).map_err(|source| OnnxError::ModelFile {
            parameter,
            path: path.to_path_buf(),
            source,
        })?;
        let environment = init_runtime(&options.runtime_path)?;
        let session_error = |message: String| OnnxError::Session {
            parameter,
            path: path.to_path_buf(),
            message,
        };
        let providers = execution_providers(options.device)?;
        let mut builder = Session::builder(environment)
            .map_err(|e| session_error(e.to_string()))?
            .with_optimization_level(GraphOptimizationLevel::All)
            .map_err(|e| session_error(e.to_string()))?;
        if options.threads > 0 {
            builder = builder
                .with_intra_threads(options.threads)
                .map_err(|e| session_error(e.to_string()))?;
        }
        if !providers.is_empty() {
            builder = builder.with_execution_providers(providers).map_err(|e| OnnxError::Device {
                device: options.device.to_string(),
                reason: format!(
                    "{e} (the CUDA provider needs the onnxruntime-gpu library and CUDA 12 / cuDNN 9 on the library path)"
                ),
            })?;
        }
        let session = builder
            .commit_from_file(path)
            .map_err(|e| session_error(e.to_string()))?;
        let inputs = session
            .inputs()
            .iter()
            .map(|o| port(o.name(), o.dtype()))
            .collect();
        let outputs = session
            .outputs()
            .iter()
            .map(|o| port(o.name(), o.dtype()))
            .collect();
        Ok(Self {
            session,
            path: path.to_path_buf(),
            model,
            inputs,
            outputs,
        })
    }

    /// The declared input called `name`.
    pub fn input(&self, name: &str) -> Option<&Port> {
        self.inputs.iter().find(|p| p.name == name)
    }

    /// The declared output called `name`.
    pub fn output(&self, name: &str) -> Option<&Port> {
        self.outputs.iter().find(|p| p.name == name)
    }

    /// Runs the model on named f32 inputs and returns every f32 output.
    pub fn run(&mut self, inputs: Vec<(&str, &TensorF32)>) -> Result<NamedTensors, ModelError> {
        let model = self.model;
        let runtime = |message: String| ModelError::Runtime { model, message };
        let mut values = Vec::with_capacity(inputs.len());
        for (name, tensor) in inputs {
            // A view of the caller's buffer: inputs are not copied.
            let value = TensorRef::from_array_view((tensor.shape.clone(), tensor.data.as_slice()))
                .map_err(|e| runtime(format!("input {name}: {e}")))?;
            values.push((
                Cow::Owned(name.to_string()),
                ort::session::SessionInputValue::from(value),
            ));
        }
        let outputs = self
            .session
            .run(values)
            .map_err(|e| runtime(e.to_string()))?;
        let mut named = Vec::new();
        for (name, value) in outputs.iter() {
            let Ok((shape, data)) = value.try_extract_tensor::<f32>() else {
                continue;
            };
            let shape: Vec<usize> = shape
                .iter()
                .map(|&d| usize::try_from(d).unwrap_or(0))
                .collect();
            named.push((name.to_string(), TensorF32::new(shape, data.to_vec())?));
        }
        Ok(NamedTensors(named))
    }
}
