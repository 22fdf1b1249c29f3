//! A small iterative radix-2 FFT (Cooley-Tukey, decimation in time) in one and two dimensions.
//!
//! The classical matcher finds translations by cross-correlating a rotated and scaled density
//! raster with the floorplan's wall-proximity map (the correlation theorem: correlation is a
//! product in the frequency domain; e.g. Reddy & Chatterji 1996, "An FFT-based technique for
//! translation, rotation, and scale-invariant image registration"). Sizes are powers of two;
//! the caller pads. Two real rasters are packed into one complex transform (real and
//! imaginary part) since correlation against a real map is linear.

use std::f32::consts::PI;

/// A complex number in single precision.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Complex {
    /// Real part.
    pub re: f32,
    /// Imaginary part.
    pub im: f32,
}

impl Complex {
    /// `a + ib`.
    pub fn new(re: f32, im: f32) -> Self {
        Self { re, im }
    }

    /// `self * other`.
    #[inline]
    pub fn times(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }

    /// `conj(self) * other`.
    #[inline]
    pub fn conj_mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re + self.im * o.im,
            self.re * o.im - self.im * o.re,
        )
    }
}

/// A planned 1D transform of one power-of-two length.
#[derive(Debug, Clone)]
pub struct Fft1 {
    len: usize,
    twiddles: Vec<Complex>,
    bit_reverse: Vec<usize>,
}

impl Fft1 {
    /// Plans a transform of `len` points; `None` unless `len` is a power of two.
    pub fn new(len: usize) -> Option<Self> {
        if !len.is_power_of_two() {
            return None;
        }
        let bits = len.trailing_zeros();
        let twiddles = (0..len / 2)
            .map(|k| {
                let a = -2.0 * PI * k as f32 / len as f32;
                Complex::new(a.cos(), a.sin())
            })
            .collect();
        let bit_reverse = (0..len)
            .map(|i| {
                if bits == 0 {
                    0
                } else {
                    i.reverse_bits() >> (usize::BITS - bits)
                }
            })
            .collect();
        Some(Self {
            len,
            twiddles,
            bit_reverse,
        })
    }

    /// Transforms `data` (length `len`) in place; `inverse` conjugates the twiddles and
    /// divides by `len`.
    pub fn run(&self, data: &mut [Complex], inverse: bool) {
        let n = self.len.min(data.len());
        for (i, &j) in self.bit_reverse.iter().enumerate().take(n) {
            if i < j && j < n {
                data.swap(i, j);
            }
        }
        let mut half = 1;
        while half < n {
            let stride = n / (2 * half);
            for start in (0..n).step_by(2 * half) {
                for k in 0..half {
                    let mut w = self.twiddles.get(k * stride).copied().unwrap_or_default();
                    if inverse {
                        w.im = -w.im;
                    }
                    let (a, b) = (start + k, start + k + half);
                    let (Some(&x), Some(&y)) = (data.get(a), data.get(b)) else {
                        continue;
                    };
                    let t = w.times(y);
                    data[a] = Complex::new(x.re + t.re, x.im + t.im);
                    data[b] = Complex::new(x.re - t.re, x.im - t.im);
                }
            }
            half *= 2;
        }
        if inverse {
            let s = 1.0 / n as f32;
            for v in data.iter_mut().take(n) {
                v.re *= s;
                v.im *= s;
            }
        }
    }
}

/// A planned 2D transform of a row-major `width x height` buffer (both powers of two).
#[derive(Debug, Clone)]
pub struct Fft2 {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    rows: Fft1,
    cols: Fft1,
}

impl Fft2 {
    /// Plans a transform; `None` unless both sides are powers of two.
    pub fn new(width: usize, height: usize) -> Option<Self> {
        Some(Self {
            width,
            height,
            rows: Fft1::new(width)?,
            cols: Fft1::new(height)?,
        })
    }

    /// Transforms `data` (`width * height` values) in place.
    pub fn run(&self, data: &mut [Complex], inverse: bool) {
        if data.len() != self.width * self.height {
            return;
        }
        for row in data.chunks_exact_mut(self.width) {
            self.rows.run(row, inverse);
        }
        let mut column = vec![Complex::default(); self.height];
        for c in 0..self.width {
            for (r, v) in column.iter_mut().enumerate() {
                *v = data[r * self.width + c];
            }
            self.cols.run(&mut column, inverse);
            for (r, v) in column.iter().enumerate() {
                data[r * self.width + c] = *v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_direct_dft_and_inverts() {
        let n = 16;
        let x: Vec<Complex> = (0..n)
            .map(|i| Complex::new((i as f32 * 0.7).sin(), (i as f32 * 0.3).cos()))
            .collect();
        let mut y = x.clone();
        let plan = Fft1::new(n).unwrap();
        plan.run(&mut y, false);
        for (k, yk) in y.iter().enumerate() {
            let mut acc = Complex::default();
            for (j, xj) in x.iter().enumerate() {
                let a = -2.0 * PI * (j * k) as f32 / n as f32;
                acc = Complex::new(
                    acc.re + xj.re * a.cos() - xj.im * a.sin(),
                    acc.im + xj.re * a.sin() + xj.im * a.cos(),
                );
            }
            assert!((acc.re - yk.re).abs() < 1e-4 && (acc.im - yk.im).abs() < 1e-4);
        }
        plan.run(&mut y, true);
        for (a, b) in x.iter().zip(&y) {
            assert!((a.re - b.re).abs() < 1e-5 && (a.im - b.im).abs() < 1e-5);
        }
        assert!(Fft1::new(12).is_none());
    }

    #[test]
    fn two_dimensional_correlation_finds_a_shift() {
        let (w, h) = (16, 8);
        let plan = Fft2::new(w, h).unwrap();
        let mut map = vec![Complex::default(); w * h];
        map[3 * w + 9] = Complex::new(1.0, 0.0);
        let mut probe = vec![Complex::default(); w * h];
        probe[w + 2] = Complex::new(1.0, 0.0);
        plan.run(&mut map, false);
        plan.run(&mut probe, false);
        let mut corr: Vec<Complex> = probe
            .iter()
            .zip(&map)
            .map(|(p, m)| p.conj_mul(*m))
            .collect();
        plan.run(&mut corr, true);
        let best = (0..w * h)
            .max_by(|&a, &b| corr[a].re.total_cmp(&corr[b].re))
            .unwrap();
        assert_eq!((best % w, best / w), (7, 2));
    }
}
