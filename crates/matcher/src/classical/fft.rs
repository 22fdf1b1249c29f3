//! 2D real-input FFTs for the coarse search's cross-correlations, on `rustfft` and `realfft`.
//!
//! The classical matcher finds translations by cross-correlating a rotated and scaled density
//! raster with the floorplan's wall-proximity map (the correlation theorem: correlation is a
//! product in the frequency domain; e.g. Reddy & Chatterji 1996, "An FFT-based technique for
//! translation, rotation, and scale-invariant image registration").
//!
//! [`Fft2`] transforms a row-major real `width x height` raster: a real-to-complex transform of
//! every row (`realfft`, half the work of a complex one), giving `width / 2 + 1` complex
//! columns, then a complex transform (`rustfft`) of each of those columns, which are
//! transposed to be contiguous first. A [`Spectrum`] keeps that column-major half spectrum;
//! the other half is its Hermitian mirror. The inverse undoes the two passes in reverse order,
//! so its last pass is per row: [`Fft2::inverse`] computes only the rows the caller reads, and
//! [`Fft2::forward`] skips rows that are all zero (their transform is zero), which the
//! density rasters mostly are. Sizes are even `2^a 3^b 5^c` ([`good_size`]): the caller pads.
//!
//! Determinism: `rustfft`'s default planner picks AVX, SSE or NEON code at run time, and those
//! use other algorithms (other rounding) than the scalar code. Both crates are built without
//! their SIMD features (Cargo.toml), so the planner `realfft` uses is the scalar one, and the
//! column transforms are planned with [`FftPlannerScalar`] explicitly: plain IEEE `f32`
//! arithmetic in a fixed order, no fused multiply-add, so the output is the same on every CPU
//! (a test checks that `realfft`'s planner gives the scalar plan's bits). Both crates compute
//! their twiddles with the platform's `f64` `sin` / `cos` and round them to `f32`, so another
//! libm could change a twiddle only where its `f64` result straddles an `f32` rounding. The AVX
//! planner takes about 15 % off the on-CPU time of the whole unknown-scale match on an x86-64
//! machine with AVX-512 (`cargo bench --bench matcher` against the same with `--features
//! rustfft/avx,rustfft/sse`), which does not pay for results that depend on the CPU.

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlannerScalar};
use std::sync::Arc;

/// A complex number in single precision.
pub type Complex = rustfft::num_complex::Complex32;

/// What can go wrong planning or running a transform.
#[derive(Debug, thiserror::Error)]
pub enum FftError {
    /// The raster sides are not ones [`Fft2`] plans.
    #[error("cannot plan a {width} x {height} FFT: the width must be even and both sides positive")]
    Size {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
    },
    /// A buffer does not match the plan.
    #[error("FFT buffer of {got} values where the plan needs {expected}")]
    Length {
        /// Values the plan needs.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// The real-input transform refused its buffers.
    #[error("real FFT failed")]
    Real(#[from] realfft::FftError),
}

/// The smallest even length `>= n` of the form `2^a 3^b 5^c`, which both crates transform
/// fast (`realfft` runs an even length as a complex transform of half of it).
pub fn good_size(n: usize) -> usize {
    let mut m = n.max(2);
    loop {
        if m % 2 == 0 {
            let mut r = m;
            for p in [2, 3, 5] {
                while r % p == 0 {
                    r /= p;
                }
            }
            if r == 1 {
                return m;
            }
        }
        m += 1;
    }
}

/// The half spectrum of a real `width x height` raster: `width / 2 + 1` frequency columns of
/// `height` values each, column-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    width: usize,
    height: usize,
    values: Vec<Complex>,
}

impl Spectrum {
    /// Raster columns.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Raster rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The coefficient of horizontal frequency `u` (`u <= width / 2`) and vertical frequency
    /// `v` (`v < height`), unnormalised (`sum_x f(x) exp(-2 pi i (u x / W + v y / H))`).
    pub fn get(&self, u: usize, v: usize) -> Option<Complex> {
        if u > self.width / 2 || v >= self.height {
            return None;
        }
        self.values.get(u * self.height + v).copied()
    }

    /// Adds `k` times `other` (the spectrum of a raster of the same size).
    pub fn add_scaled(&mut self, other: &Spectrum, k: f32) -> Result<(), FftError> {
        if (other.width, other.height) != (self.width, self.height) {
            return Err(FftError::Length {
                expected: self.values.len(),
                got: other.values.len(),
            });
        }
        for (a, b) in self.values.iter_mut().zip(&other.values) {
            *a += b * k;
        }
        Ok(())
    }

    /// Replaces `self`, the spectrum of `a`, by that of the circular cross-correlation
    /// `c(t) = sum_x a(x) b(x + t)` with `b`, the raster of `other`:
    /// `conj(A) B / (width * height)`, the normalisation of the inverse folded in.
    pub fn correlate_with(&mut self, other: &Spectrum) -> Result<(), FftError> {
        if (other.width, other.height) != (self.width, self.height) {
            return Err(FftError::Length {
                expected: self.values.len(),
                got: other.values.len(),
            });
        }
        let s = 1.0 / (self.width * self.height) as f32;
        for (a, b) in self.values.iter_mut().zip(&other.values) {
            *a = a.conj() * b * s;
        }
        Ok(())
    }
}

/// A planned 2D transform of a row-major real `width x height` raster.
#[derive(Clone)]
pub struct Fft2 {
    /// Columns (even).
    pub width: usize,
    /// Rows.
    pub height: usize,
    rows_forward: Arc<dyn RealToComplex<f32>>,
    rows_inverse: Arc<dyn ComplexToReal<f32>>,
    cols_forward: Arc<dyn Fft<f32>>,
    cols_inverse: Arc<dyn Fft<f32>>,
}

impl std::fmt::Debug for Fft2 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fft2")
            .field("width", &self.width)
            .field("height", &self.height)
            .finish()
    }
}

impl Fft2 {
    /// Plans a transform; `width` must be even and both sides positive.
    pub fn new(width: usize, height: usize) -> Result<Self, FftError> {
        if width == 0 || width % 2 != 0 || height == 0 {
            return Err(FftError::Size { width, height });
        }
        let mut rows = RealFftPlanner::<f32>::new();
        let mut cols = FftPlannerScalar::<f32>::new();
        Ok(Self {
            width,
            height,
            rows_forward: rows.plan_fft_forward(width),
            rows_inverse: rows.plan_fft_inverse(width),
            cols_forward: cols.plan_fft_forward(height),
            cols_inverse: cols.plan_fft_inverse(height),
        })
    }

    /// Frequency columns of the half spectrum.
    fn half_width(&self) -> usize {
        self.width / 2 + 1
    }

    /// The spectrum of `raster` (`width * height` values, row-major; overwritten, it serves as
    /// scratch space). Rows that are all zero are skipped: their transform is zero.
    pub fn forward(&self, raster: &mut [f32]) -> Result<Spectrum, FftError> {
        let (w, h, hw) = (self.width, self.height, self.half_width());
        if raster.len() != w * h {
            return Err(FftError::Length {
                expected: w * h,
                got: raster.len(),
            });
        }
        let mut rows = vec![Complex::default(); hw * h];
        let mut scratch = vec![
            Complex::default();
            self.rows_forward
                .get_scratch_len()
                .max(self.cols_forward.get_inplace_scratch_len())
        ];
        for (src, dst) in raster.chunks_exact_mut(w).zip(rows.chunks_exact_mut(hw)) {
            if src.iter().any(|&v| v != 0.0) {
                self.rows_forward
                    .process_with_scratch(src, dst, &mut scratch)?;
            }
        }
        let mut values = vec![Complex::default(); hw * h];
        transpose::transpose(&rows, &mut values, hw, h);
        self.cols_forward
            .process_with_scratch(&mut values, &mut scratch);
        Ok(Spectrum {
            width: w,
            height: h,
            values,
        })
    }

    /// The inverse transform of `spectrum` (unnormalised: `width * height` times the raster
    /// unless [`Spectrum::correlate_with`] folded that in), row-major, in the rows `r` with
    /// `wanted(r)`; the other rows are zero.
    pub fn inverse(
        &self,
        mut spectrum: Spectrum,
        wanted: &dyn Fn(usize) -> bool,
    ) -> Result<Vec<f32>, FftError> {
        let (w, h, hw) = (self.width, self.height, self.half_width());
        if (spectrum.width, spectrum.height) != (w, h) || spectrum.values.len() != hw * h {
            return Err(FftError::Length {
                expected: hw * h,
                got: spectrum.values.len(),
            });
        }
        let mut scratch = vec![
            Complex::default();
            self.rows_inverse
                .get_scratch_len()
                .max(self.cols_inverse.get_inplace_scratch_len())
        ];
        self.cols_inverse
            .process_with_scratch(&mut spectrum.values, &mut scratch);
        let mut rows = vec![Complex::default(); hw * h];
        transpose::transpose(&spectrum.values, &mut rows, h, hw);
        let mut out = vec![0.0f32; w * h];
        for (r, (src, dst)) in rows
            .chunks_exact_mut(hw)
            .zip(out.chunks_exact_mut(w))
            .enumerate()
        {
            if !wanted(r) {
                continue;
            }
            // The spectrum of a real row has real DC and Nyquist terms; drop the rounding.
            if let Some(first) = src.first_mut() {
                first.im = 0.0;
            }
            if let Some(last) = src.last_mut() {
                last.im = 0.0;
            }
            self.rows_inverse
                .process_with_scratch(src, dst, &mut scratch)?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A deterministic test raster: smooth plus a few spikes, with rows of zeros.
    fn raster(w: usize, h: usize, zero_rows_from: usize) -> Vec<f32> {
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                if i / w >= zero_rows_from {
                    0.0
                } else {
                    (x * 0.37).sin() * (y * 0.21).cos() + if i % 97 == 5 { 3.0 } else { 0.0 }
                }
            })
            .collect()
    }

    /// The direct 1D DFT in f64 (`sign` -1 forward).
    fn dft(x: &[(f64, f64)], sign: f64) -> Vec<(f64, f64)> {
        let n = x.len();
        (0..n)
            .map(|k| {
                x.iter()
                    .enumerate()
                    .fold((0.0, 0.0), |acc, (j, &(re, im))| {
                        let a = sign * TAU * ((j * k) % n) as f64 / n as f64;
                        let (s, c) = a.sin_cos();
                        (acc.0 + re * c - im * s, acc.1 + re * s + im * c)
                    })
            })
            .collect()
    }

    /// The direct 2D DFT of a real raster in f64, row-major `(re, im)`.
    fn dft2(x: &[f32], w: usize, h: usize) -> Vec<(f64, f64)> {
        let mut rows: Vec<(f64, f64)> = x
            .chunks_exact(w)
            .flat_map(|r| {
                dft(
                    &r.iter().map(|&v| (f64::from(v), 0.0)).collect::<Vec<_>>(),
                    -1.0,
                )
            })
            .collect();
        for c in 0..w {
            let col: Vec<(f64, f64)> = (0..h).map(|r| rows[r * w + c]).collect();
            for (r, v) in dft(&col, -1.0).into_iter().enumerate() {
                rows[r * w + c] = v;
            }
        }
        rows
    }

    #[test]
    fn forward_matches_the_direct_dft_on_mixed_radix_sizes() {
        // Relative to the largest coefficient: f32 transforms of a few hundred points round
        // to about 1e-6 of it.
        const TOL: f64 = 1e-5;
        for (w, h) in [
            (48, 80),
            (96, 100),
            (120, 48),
            (360, 20),
            (20, 360),
            (2, 1),
            (6, 5),
        ] {
            let plan = Fft2::new(w, h).unwrap();
            let x = raster(w, h, h * 2 / 3 + 1);
            let spectrum = plan.forward(&mut x.clone()).unwrap();
            let expected = dft2(&x, w, h);
            let peak = expected.iter().map(|v| v.0.hypot(v.1)).fold(0.0, f64::max);
            let mut worst = 0.0f64;
            for u in 0..=w / 2 {
                for v in 0..h {
                    let got = spectrum.get(u, v).unwrap();
                    let e = expected[v * w + u];
                    worst = worst.max((f64::from(got.re) - e.0).hypot(f64::from(got.im) - e.1));
                }
            }
            assert!(
                worst <= TOL * peak,
                "{w} x {h}: error {worst} of peak {peak}"
            );
            assert!(spectrum.get(w / 2 + 1, 0).is_none() && spectrum.get(0, h).is_none());
        }
    }

    #[test]
    fn correlation_matches_the_direct_sum_and_skips_only_unwanted_rows() {
        // Relative to the largest |correlation|.
        const TOL: f64 = 1e-5;
        for (w, h) in [(48, 40), (100, 24), (80, 30)] {
            let plan = Fft2::new(w, h).unwrap();
            let a = raster(w, h, h / 3);
            let b: Vec<f32> = (0..w * h)
                .map(|i| ((i * 7919) % 23) as f32 / 23.0 - 0.4)
                .collect();
            let mut sa = plan.forward(&mut a.clone()).unwrap();
            let sb = plan.forward(&mut b.clone()).unwrap();
            sa.correlate_with(&sb).unwrap();
            let wanted = |r: usize| r % 3 != 1;
            let got = plan.inverse(sa, &wanted).unwrap();
            let mut expected = vec![0.0f64; w * h];
            for (t, e) in expected.iter_mut().enumerate() {
                let (tx, ty) = (t % w, t / w);
                for (i, &av) in a.iter().enumerate() {
                    let (x, y) = ((i % w + tx) % w, (i / w + ty) % h);
                    *e += f64::from(av) * f64::from(b[y * w + x]);
                }
            }
            let peak = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (t, (&g, &e)) in got.iter().zip(&expected).enumerate() {
                if wanted(t / w) {
                    let err = (f64::from(g) - e).abs();
                    assert!(err <= TOL * peak, "{w} x {h} at {t}: {g} vs {e}");
                } else {
                    assert_eq!(g, 0.0);
                }
            }
        }
    }

    #[test]
    fn correlation_finds_a_shift() {
        let (w, h) = (16, 8);
        let plan = Fft2::new(w, h).unwrap();
        let mut map = vec![0.0f32; w * h];
        map[3 * w + 9] = 1.0;
        let mut probe = vec![0.0f32; w * h];
        probe[w + 2] = 1.0;
        let map = plan.forward(&mut map).unwrap();
        let mut corr = plan.forward(&mut probe).unwrap();
        corr.correlate_with(&map).unwrap();
        let c = plan.inverse(corr, &|_| true).unwrap();
        let best = (0..w * h).max_by(|&a, &b| c[a].total_cmp(&c[b])).unwrap();
        assert_eq!((best % w, best / w), (7, 2));
        assert!((c[best] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn real_planner_is_the_scalar_planner() {
        // realfft plans its inner complex transform with rustfft's default planner, which uses
        // SIMD code when rustfft's SIMD features are on and the CPU has it; built as in
        // Cargo.toml it is the scalar planner, whose bits are the same on every CPU.
        for n in [24usize, 60, 64, 96, 120, 360, 768] {
            let x: Vec<Complex> = (0..n)
                .map(|i| Complex::new((i as f32 * 0.3).sin(), (i as f32 * 0.11).cos()))
                .collect();
            let mut default = x.clone();
            rustfft::FftPlanner::<f32>::new()
                .plan_fft_forward(n)
                .process(&mut default);
            let mut scalar = x;
            FftPlannerScalar::<f32>::new()
                .plan_fft_forward(n)
                .process(&mut scalar);
            assert_eq!(default, scalar, "n {n}");
        }
    }

    #[test]
    fn sizes_and_errors() {
        assert_eq!(
            [1, 2, 3, 7, 17, 651, 600, 512, 652].map(good_size),
            [2, 2, 4, 8, 18, 720, 600, 512, 720]
        );
        assert!(matches!(Fft2::new(7, 4), Err(FftError::Size { .. })));
        assert!(matches!(Fft2::new(8, 0), Err(FftError::Size { .. })));
        let plan = Fft2::new(8, 4).unwrap();
        assert!(matches!(
            plan.forward(&mut [0.0; 31]),
            Err(FftError::Length {
                expected: 32,
                got: 31
            })
        ));
        let other = Fft2::new(8, 6).unwrap();
        let mut a = plan.forward(&mut [1.0; 32]).unwrap();
        let b = other.forward(&mut [1.0; 48]).unwrap();
        assert!(a.correlate_with(&b).is_err());
        assert!(other.inverse(a, &|_| true).is_err());
    }
}
