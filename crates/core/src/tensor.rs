//! Dense f32 tensors as the learned models exchange them: a shape and a row-major buffer.
//!
//! The networks of the learned path (method.md §2) run outside the pure layers; these types are the
//! boundary. Preprocessing builds [`TensorF32`] inputs, a runtime turns them into named
//! outputs ([`NamedTensors`]), decoding checks each output's shape against its contract and
//! reports a [`ModelError`] naming what was expected.

use image::RgbImage;
use thiserror::Error;

/// A row-major f32 tensor.
#[derive(Debug, Clone, PartialEq)]
pub struct TensorF32 {
    /// Dimensions, outermost first.
    pub shape: Vec<usize>,
    /// `shape.iter().product()` values.
    pub data: Vec<f32>,
}

impl TensorF32 {
    /// A tensor; the buffer must hold exactly the shape's number of values.
    pub fn new(shape: Vec<usize>, data: Vec<f32>) -> Result<Self, ModelError> {
        let expected: usize = shape.iter().product();
        if expected != data.len() {
            return Err(ModelError::BufferSize {
                shape,
                len: data.len(),
            });
        }
        Ok(Self { shape, data })
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// True when the tensor holds no value.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
}

/// `image` as a `[1, 3, H, W]` tensor of RGB in [0, 1] (channel planes, rows, columns).
pub fn rgb_to_chw(image: &RgbImage) -> TensorF32 {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let plane = w * h;
    let mut data = vec![0.0f32; 3 * plane];
    for (i, pixel) in image.pixels().enumerate() {
        for (c, value) in pixel.0.iter().enumerate() {
            if let Some(slot) = data.get_mut(c * plane + i) {
                *slot = f32::from(*value) / 255.0;
            }
        }
    }
    TensorF32 {
        shape: vec![1, 3, h, w],
        data,
    }
}

/// A model's outputs by name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NamedTensors(pub Vec<(String, TensorF32)>);

impl NamedTensors {
    /// The output called `name`, if the model produced one.
    pub fn get(&self, name: &str) -> Option<&TensorF32> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, t)| t)
    }

    /// The output called `name`, or an error naming the model and the missing output.
    pub fn require(
        &self,
        model: &'static str,
        name: &'static str,
    ) -> Result<&TensorF32, ModelError> {
        self.get(name).ok_or_else(|| ModelError::MissingOutput {
            model,
            name,
            available: self.0.iter().map(|(n, _)| n.clone()).collect(),
        })
    }

    /// Takes the output called `name` out of the set.
    pub fn take(
        &mut self,
        model: &'static str,
        name: &'static str,
    ) -> Result<TensorF32, ModelError> {
        match self.0.iter().position(|(n, _)| n == name) {
            Some(i) => Ok(self.0.swap_remove(i).1),
            None => Err(ModelError::MissingOutput {
                model,
                name,
                available: self.0.iter().map(|(n, _)| n.clone()).collect(),
            }),
        }
    }
}

/// Why a learned model could not be run or its outputs not be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A buffer does not match its shape.
    #[error("a tensor of shape {shape:?} cannot hold {len} values")]
    BufferSize {
        /// The declared shape.
        shape: Vec<usize>,
        /// The buffer's length.
        len: usize,
    },
    /// The model did not produce an output the contract requires.
    #[error("the {model} model has no output `{name}` (it has: {available:?}; see docs/models.md)")]
    MissingOutput {
        /// Which model.
        model: &'static str,
        /// The missing output.
        name: &'static str,
        /// The outputs it has.
        available: Vec<String>,
    },
    /// An output's shape differs from the contract.
    #[error(
        "the {model} model's `{name}` has shape {got:?}, expected {expected} (see docs/models.md)"
    )]
    Shape {
        /// Which model.
        model: &'static str,
        /// The output (or input).
        name: &'static str,
        /// Its shape.
        got: Vec<usize>,
        /// The contract, in words (`[1, N, H, W, 3]`).
        expected: String,
    },
    /// An output holds NaN or infinite values where a number is needed.
    #[error("the {model} model's `{name}` holds {count} non-finite values")]
    NonFinite {
        /// Which model.
        model: &'static str,
        /// The output.
        name: &'static str,
        /// How many.
        count: usize,
    },
    /// A pose output is not a rigid transform.
    #[error("the {model} model's `{name}` is not a rigid pose: {reason}")]
    Pose {
        /// Which model.
        model: &'static str,
        /// The output.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// An input image cannot be fed to the model.
    #[error("input image {index}: {reason}")]
    BadImage {
        /// The image's index in the chunk.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// The chunk has more views than the model is run with at once.
    #[error("{views} views in one reconstruction, at most {max} (chunk.max_views)")]
    TooManyViews {
        /// Views given.
        views: usize,
        /// The limit.
        max: usize,
    },
    /// The runtime failed (out of memory, an operator error, a wrong input shape, ...).
    #[error("{model} model: {message}")]
    Runtime {
        /// Which model.
        model: &'static str,
        /// The runtime's message.
        message: String,
    },
}

/// Checks that `tensor` has `rank` dimensions and the given ones where `Some`.
pub fn check_shape(
    model: &'static str,
    name: &'static str,
    tensor: &TensorF32,
    expected: &[Option<usize>],
    in_words: &str,
) -> Result<(), ModelError> {
    let fits = tensor.shape.len() == expected.len()
        && tensor
            .shape
            .iter()
            .zip(expected)
            .all(|(got, want)| want.is_none_or(|w| w == *got));
    if fits {
        Ok(())
    } else {
        Err(ModelError::Shape {
            model,
            name,
            got: tensor.shape.clone(),
            expected: in_words.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_and_names_are_checked() {
        assert!(TensorF32::new(vec![2, 3], vec![0.0; 5]).is_err());
        let t = TensorF32::new(vec![1, 2, 3], vec![0.0; 6]).unwrap();
        assert!(check_shape("m", "x", &t, &[Some(1), None, Some(3)], "[1, N, 3]").is_ok());
        let err = check_shape("m", "x", &t, &[Some(1), Some(3)], "[1, 3]").unwrap_err();
        assert!(err.to_string().contains("expected [1, 3]"), "{err}");
        let mut outs = NamedTensors(vec![("a".into(), t.clone())]);
        assert_eq!(outs.get("a"), Some(&t));
        let err = outs.require("pi3", "conf").unwrap_err();
        assert!(err.to_string().contains("[\"a\"]"), "{err}");
        assert!(outs.take("pi3", "a").is_ok());
        assert!(outs.get("a").is_none());
    }
}
