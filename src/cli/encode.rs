//! `floorplan_localizer encode`: one image through the learned matcher's encoder, exactly as
//! the matcher feeds it (letterboxed to 512 x 512 unless already that size, normalised as the
//! model's manifest says), the patch tokens written as a NumPy `.npy` file. For checking an
//! export against PyTorch / Python ONNX Runtime (tools/verify_encoder_export.py) and for
//! timing the forward pass (`--repeat`: one JSON line per run on stdout).

use anyhow::{Context, Result, bail};
use fpl_core::floorplan::{LetterboxParams, decode_floorplan, letterbox};
use fpl_core::tensor::TensorF32;
use fpl_engine::params::OnnxDevice;
use fpl_matcher::PatchEncoder;
use fpl_matcher::learned::image_to_tensor;
use fpl_onnx::{OnnxEncoder, SessionOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of the subcommand.
#[derive(Debug, clap::Args)]
pub struct EncodeArgs {
    /// The encoder (ONNX, docs/models.md contract `encoder`).
    #[arg(long, value_name = "ENCODER.onnx")]
    pub model: PathBuf,
    /// The image (PNG or JPEG); letterboxed to 512 x 512 unless it is that size.
    #[arg(long, value_name = "IMAGE.png")]
    pub image: PathBuf,
    /// Where the patch tokens go (`.npy`, float32, shape [1, P, C]).
    #[arg(long, value_name = "TOKENS.npy")]
    pub out: PathBuf,
    /// Run the encoder this many times and print each run's time as a JSON line.
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// ONNX Runtime library (default: ORT_DYLIB_PATH, then .onnxruntime/).
    #[arg(long, value_name = "libonnxruntime.so")]
    pub onnx_runtime: Option<PathBuf>,
    /// Intra-op threads (0 = ONNX Runtime's choice).
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Execution provider.
    #[arg(long, default_value = "cpu", value_parser = ["cpu", "cuda"])]
    pub device: String,
}

/// Writes a float32 C-order `.npy` file (format version 1.0).
pub fn write_npy(path: &Path, tensor: &TensorF32) -> Result<()> {
    let dims: Vec<String> = tensor.shape.iter().map(ToString::to_string).collect();
    let shape = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut bytes = Vec::with_capacity(10 + header.len() + 4 * tensor.data.len());
    bytes.extend_from_slice(b"\x93NUMPY\x01\x00");
    bytes.extend_from_slice(
        &u16::try_from(header.len())
            .context("npy header too long")?
            .to_le_bytes(),
    );
    bytes.extend_from_slice(header.as_bytes());
    for v in &tensor.data {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    std::fs::File::create(path)
        .and_then(|mut f| f.write_all(&bytes))
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Runs the subcommand.
pub fn run(args: &EncodeArgs) -> Result<()> {
    if args.repeat == 0 {
        bail!("--repeat must be >= 1");
    }
    let bytes = std::fs::read(&args.image)
        .with_context(|| format!("cannot read {}", args.image.display()))?;
    let image = decode_floorplan(&bytes).with_context(|| args.image.display().to_string())?;
    let image = if image.dimensions() == (fpl_core::CANVAS_PX, fpl_core::CANVAS_PX) {
        image
    } else {
        letterbox(&image, &LetterboxParams::default())?.image
    };
    let options = SessionOptions {
        runtime_path: args
            .onnx_runtime
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
        device: if args.device == "cuda" {
            OnnxDevice::Cuda
        } else {
            OnnxDevice::Cpu
        },
        threads: args.threads,
        ..SessionOptions::from_params(&fpl_engine::params::OnnxParams::default())
    };
    let mut notes = Vec::new();
    let mut encoder = OnnxEncoder::open(&args.model.display().to_string(), &options, &mut notes)?;
    for note in notes {
        eprintln!("{note}");
    }
    let input = image_to_tensor(&image, encoder.normalization());
    let mut tokens = None;
    for run in 0..args.repeat {
        let started = Instant::now();
        let out = encoder.encode(&input)?;
        let ms = started.elapsed().as_secs_f64() * 1e3;
        if args.repeat > 1 {
            println!("{{\"run\": {run}, \"ms\": {ms:.3}}}");
        }
        tokens = Some(out);
    }
    let tokens = tokens.context("no run")?;
    write_npy(&args.out, &tokens)?;
    eprintln!("patch_tokens {:?} -> {}", tokens.shape, args.out.display());
    Ok(())
}
