//! A small iterative radix-2 FFT (Cooley-Tukey, decimation in time) in one and two dimensions.
//!
//! The classical matcher finds translations by cross-correlating a rotated and scaled density
//! raster with the floorplan's wall-proximity map (the correlation theorem: correlation is a
//! product in the frequency domain; e.g. Reddy & Chatterji 1996, "An FFT-based technique for
//! translation, rotation, and scale-invariant image registration"). Sizes are `2^a`, `3 * 2^a`
//! or `5 * 2^a` ([`good_size`]; mixed-radix Cooley-Tukey, e.g. Duhamel & Vetterli 1990); the
//! caller pads. Two real rasters are packed into one complex transform (real and
//! imaginary part) since correlation against a real map is linear.
//!
//! Speed (the coarse search is mostly transforms): each stage's butterflies run over
//! contiguous slices with a per-stage twiddle table (no bounds checks, vectorisable), and the
//! column pass transforms blocks of [`COLUMN_BLOCK`] columns at once, gathered into a scratch
//! buffer that stays in cache, so the butterflies of a stage run across the block's columns.
//! The arithmetic of every butterfly is that of the textbook loop (same twiddles, same order),
//! so results are bit-identical to it. [`Fft2::forward_sparse`] skips rows that are all zero
//! (their transform is zero) and [`Fft2::inverse_columns`] transforms only the columns the
//! caller reads.

use std::f32::consts::PI;

/// Columns transformed together by the 2D column pass.
pub const COLUMN_BLOCK: usize = 16;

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

/// One radix-2 butterfly: `(x, y) <- (x + w y, x - w y)`.
#[inline(always)]
fn butterfly(x: &mut Complex, y: &mut Complex, w: Complex) {
    let t = w.times(*y);
    let a = *x;
    *x = Complex::new(a.re + t.re, a.im + t.im);
    *y = Complex::new(a.re - t.re, a.im - t.im);
}

/// A planned radix-2 transform of one power-of-two length.
#[derive(Debug, Clone)]
struct Radix2 {
    len: usize,
    /// Per stage (half = 1, 2, 4, ...), the `half` twiddles `exp(-2 pi i k / (2 half))`,
    /// concatenated: stage `half` starts at `half - 1`.
    forward: Vec<Complex>,
    /// The same, conjugated.
    inverse: Vec<Complex>,
    /// Index pairs `(i, j)`, `i < j`, swapped by the bit-reversal permutation.
    swaps: Vec<(usize, usize)>,
}

impl Radix2 {
    /// Plans a transform of `len` points; `None` unless `len` is a power of two.
    pub fn new(len: usize) -> Option<Self> {
        if !len.is_power_of_two() {
            return None;
        }
        let bits = len.trailing_zeros();
        // The textbook table, sampled per stage exactly as the textbook loop does.
        let table: Vec<Complex> = (0..len / 2)
            .map(|k| {
                let a = -2.0 * PI * k as f32 / len as f32;
                Complex::new(a.cos(), a.sin())
            })
            .collect();
        let mut forward = Vec::with_capacity(len);
        let mut half = 1;
        while half < len {
            let stride = len / (2 * half);
            forward.extend((0..half).map(|k| table.get(k * stride).copied().unwrap_or_default()));
            half *= 2;
        }
        let inverse = forward.iter().map(|w| Complex::new(w.re, -w.im)).collect();
        let swaps = (0..len)
            .filter_map(|i| {
                let j = if bits == 0 {
                    0
                } else {
                    i.reverse_bits() >> (usize::BITS - bits)
                };
                (i < j).then_some((i, j))
            })
            .collect();
        Some(Self {
            len,
            forward,
            inverse,
            swaps,
        })
    }

    /// The twiddles of the stage with `half` butterflies per block.
    fn stage(&self, half: usize, inverse: bool) -> &[Complex] {
        let table = if inverse {
            &self.inverse
        } else {
            &self.forward
        };
        table.get(half - 1..2 * half - 1).unwrap_or(&[])
    }

    /// Transforms `data` (length `len`) in place; `inverse` conjugates the twiddles and
    /// divides by `len`. Does nothing to a slice of another length.
    fn run(&self, data: &mut [Complex], inverse: bool) {
        if data.len() != self.len {
            return;
        }
        for &(i, j) in &self.swaps {
            data.swap(i, j);
        }
        let mut half = 1;
        while half < self.len {
            let tw = self.stage(half, inverse);
            for block in data.chunks_exact_mut(2 * half) {
                let (a, b) = block.split_at_mut(half);
                for ((x, y), &w) in a.iter_mut().zip(b.iter_mut()).zip(tw) {
                    butterfly(x, y, w);
                }
            }
            half *= 2;
        }
        if inverse {
            scale(data, 1.0 / self.len as f32);
        }
    }

    /// Transforms `lanes` interleaved sequences at once: element `k` of lane `j` is
    /// `data[k * lanes + j]` (a block of columns gathered row by row).
    fn run_lanes(&self, data: &mut [Complex], lanes: usize, inverse: bool) {
        if lanes == 0 || data.len() != self.len * lanes {
            return;
        }
        for &(i, j) in &self.swaps {
            let (lo, hi) = data.split_at_mut(j * lanes);
            if let (Some(a), Some(b)) =
                (lo.get_mut(i * lanes..(i + 1) * lanes), hi.get_mut(..lanes))
            {
                a.swap_with_slice(b);
            }
        }
        let mut half = 1;
        while half < self.len {
            let tw = self.stage(half, inverse);
            for block in data.chunks_exact_mut(2 * half * lanes) {
                let (a, b) = block.split_at_mut(half * lanes);
                for ((xs, ys), &w) in a
                    .chunks_exact_mut(lanes)
                    .zip(b.chunks_exact_mut(lanes))
                    .zip(tw)
                {
                    for (x, y) in xs.iter_mut().zip(ys.iter_mut()) {
                        butterfly(x, y, w);
                    }
                }
            }
            half *= 2;
        }
        if inverse {
            scale(data, 1.0 / self.len as f32);
        }
    }
}

/// A planned 1D transform of `len = 2^a * 3^b * 5^c` points: radix 2 (bit-identical to the
/// textbook loop) for powers of two, otherwise one mixed-radix Cooley-Tukey step of radix 3 or
/// 5 (`X[k + qM] = sum_r w_p^(rq) W_N^(rk) F_r[k]` over the `M = N / p` point transforms `F_r`
/// of the decimated sequences `x[pm + r]`) over a smaller plan.
#[derive(Debug, Clone)]
pub struct Fft1 {
    len: usize,
    kind: Kind,
}

/// How a [`Fft1`] is computed.
#[derive(Debug, Clone)]
enum Kind {
    Radix2(Radix2),
    Split(Box<Split>),
}

/// One mixed-radix step.
#[derive(Debug, Clone)]
struct Split {
    radix: usize,
    inner: Fft1,
    /// `W_N^(r k)` at `k * radix + r`, `k < M`, `r < radix`.
    twiddles: Vec<Complex>,
    /// `w_p^j = exp(-2 pi i j / p)`, `j < p`.
    roots: Vec<Complex>,
}

/// `exp(-2 pi i num / den)` (in f64, then rounded).
fn root(num: usize, den: usize) -> Complex {
    let a = -std::f64::consts::TAU * num as f64 / den as f64;
    Complex::new(a.cos() as f32, a.sin() as f32)
}

/// The conjugate of `w` when `inverse`.
#[inline(always)]
fn conj_if(w: Complex, inverse: bool) -> Complex {
    if inverse {
        Complex::new(w.re, -w.im)
    } else {
        w
    }
}

/// The smallest transform length `>= n` that [`Fft1`] plans cheaply: `2^a`, `3 * 2^a` or
/// `5 * 2^a` (the power of two at least 16, so the radix-2 part does most of the work).
pub fn good_size(n: usize) -> usize {
    let n = n.max(1);
    [1, 3, 5]
        .iter()
        .map(|&m| {
            m * n
                .div_ceil(m)
                .next_power_of_two()
                .max(if m == 1 { 1 } else { 16 })
        })
        .min()
        .unwrap_or(n)
}

impl Fft1 {
    /// Plans a transform of `len` points; `None` unless `len = 2^a * 3^b * 5^c`, `len > 0`.
    pub fn new(len: usize) -> Option<Self> {
        if len == 0 {
            return None;
        }
        if len.is_power_of_two() {
            return Some(Self {
                len,
                kind: Kind::Radix2(Radix2::new(len)?),
            });
        }
        let radix = [3, 5].into_iter().find(|p| len % p == 0)?;
        let m = len / radix;
        let inner = Fft1::new(m)?;
        let twiddles = (0..m)
            .flat_map(|k| (0..radix).map(move |r| root(r * k, len)))
            .collect();
        let roots = (0..radix).map(|j| root(j, radix)).collect();
        Some(Self {
            len,
            kind: Kind::Split(Box::new(Split {
                radix,
                inner,
                twiddles,
                roots,
            })),
        })
    }

    /// Transforms `data` (length `len`) in place; `inverse` conjugates the twiddles and
    /// divides by `len`. Does nothing to a slice of another length.
    pub fn run(&self, data: &mut [Complex], inverse: bool) {
        self.run_lanes(data, 1, inverse);
    }

    /// Transforms `lanes` interleaved sequences at once: element `k` of lane `j` is
    /// `data[k * lanes + j]` (a block of columns gathered row by row).
    fn run_lanes(&self, data: &mut [Complex], lanes: usize, inverse: bool) {
        if lanes == 0 || data.len() != self.len * lanes {
            return;
        }
        match &self.kind {
            Kind::Radix2(plan) if lanes == 1 => plan.run(data, inverse),
            Kind::Radix2(plan) => plan.run_lanes(data, lanes, inverse),
            Kind::Split(split) => split.run_lanes(data, lanes, inverse),
        }
    }
}

impl Split {
    fn run_lanes(&self, data: &mut [Complex], lanes: usize, inverse: bool) {
        let (p, m) = (self.radix, self.inner.len);
        // Decimate: sub-sequence r holds x[p i + r], lane-interleaved.
        let mut sub = vec![Complex::default(); data.len()];
        for (i, group) in data.chunks_exact(p * lanes).enumerate() {
            for (r, x) in group.chunks_exact(lanes).enumerate() {
                let at = (r * m + i) * lanes;
                if let Some(dst) = sub.get_mut(at..at + lanes) {
                    dst.copy_from_slice(x);
                }
            }
        }
        for s in sub.chunks_exact_mut(m * lanes) {
            self.inner.run_lanes(s, lanes, inverse);
        }
        let s = if inverse { 1.0 / p as f32 } else { 1.0 };
        let mut t = [Complex::default(); 5];
        for k in 0..m {
            for j in 0..lanes {
                for (r, tr) in t.iter_mut().enumerate().take(p) {
                    let w = self.twiddles.get(k * p + r).copied().unwrap_or_default();
                    let f = sub
                        .get((r * m + k) * lanes + j)
                        .copied()
                        .unwrap_or_default();
                    *tr = conj_if(w, inverse).times(f);
                }
                for q in 0..p {
                    let mut acc = Complex::default();
                    for (r, tr) in t.iter().enumerate().take(p) {
                        let w = self.roots.get(r * q % p).copied().unwrap_or_default();
                        let v = conj_if(w, inverse).times(*tr);
                        acc = Complex::new(acc.re + v.re, acc.im + v.im);
                    }
                    if let Some(x) = data.get_mut(((q * m) + k) * lanes + j) {
                        *x = Complex::new(acc.re * s, acc.im * s);
                    }
                }
            }
        }
    }
}

/// Multiplies every value by `s`.
fn scale(data: &mut [Complex], s: f32) {
    for v in data {
        v.re *= s;
        v.im *= s;
    }
}

/// A planned 2D transform of a row-major `width x height` buffer (sides as for [`Fft1`]).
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
    /// Plans a transform; `None` unless both sides are lengths [`Fft1`] plans.
    pub fn new(width: usize, height: usize) -> Option<Self> {
        Some(Self {
            width,
            height,
            rows: Fft1::new(width)?,
            cols: Fft1::new(height)?,
        })
    }

    /// Transforms `data` (`width * height` values) in place: rows, then columns.
    pub fn run(&self, data: &mut [Complex], inverse: bool) {
        if data.len() != self.width * self.height {
            return;
        }
        for row in data.chunks_exact_mut(self.width) {
            self.rows.run(row, inverse);
        }
        self.columns(data, inverse, &|_| true);
    }

    /// The forward transform of `data`, skipping rows that are all zero (the same result as
    /// [`Fft2::run`]: such a row transforms to zeros).
    pub fn forward_sparse(&self, data: &mut [Complex]) {
        if data.len() != self.width * self.height {
            return;
        }
        for row in data.chunks_exact_mut(self.width) {
            if row.iter().any(|v| v.re != 0.0 || v.im != 0.0) {
                self.rows.run(row, false);
            }
        }
        self.columns(data, false, &|_| true);
    }

    /// The inverse transform of `data`, correct in the columns `c` with `wanted(c)` only (the
    /// others hold a half-transformed state); same values there as [`Fft2::run`].
    pub fn inverse_columns(&self, data: &mut [Complex], wanted: &dyn Fn(usize) -> bool) {
        if data.len() != self.width * self.height {
            return;
        }
        for row in data.chunks_exact_mut(self.width) {
            self.rows.run(row, true);
        }
        self.columns(data, true, wanted);
    }

    /// The column pass over the blocks of [`COLUMN_BLOCK`] columns holding a wanted column.
    fn columns(&self, data: &mut [Complex], inverse: bool, wanted: &dyn Fn(usize) -> bool) {
        let (w, h) = (self.width, self.height);
        let lanes = COLUMN_BLOCK.min(w);
        let mut scratch = vec![Complex::default(); h * lanes];
        for c0 in (0..w).step_by(lanes) {
            let n = lanes.min(w - c0);
            if !(c0..c0 + n).any(wanted) {
                continue;
            }
            let scratch = &mut scratch[..h * n];
            for (dst, row) in scratch.chunks_exact_mut(n).zip(data.chunks_exact(w)) {
                if let Some(src) = row.get(c0..c0 + n) {
                    dst.copy_from_slice(src);
                }
            }
            self.cols.run_lanes(scratch, n, inverse);
            for (src, row) in scratch.chunks_exact(n).zip(data.chunks_exact_mut(w)) {
                if let Some(dst) = row.get_mut(c0..c0 + n) {
                    dst.copy_from_slice(src);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The textbook radix-2 loop the planned transforms must reproduce bit for bit.
    fn textbook(data: &mut [Complex], inverse: bool) {
        let n = data.len();
        let bits = n.trailing_zeros();
        for i in 0..n {
            let j = i
                .reverse_bits()
                .checked_shr(usize::BITS - bits)
                .unwrap_or(0);
            if i < j {
                data.swap(i, j);
            }
        }
        let table: Vec<Complex> = (0..n / 2)
            .map(|k| {
                let a = -2.0 * PI * k as f32 / n as f32;
                Complex::new(a.cos(), a.sin())
            })
            .collect();
        let mut half = 1;
        while half < n {
            let stride = n / (2 * half);
            for start in (0..n).step_by(2 * half) {
                for k in 0..half {
                    let mut w = table[k * stride];
                    if inverse {
                        w.im = -w.im;
                    }
                    let (x, y) = (data[start + k], data[start + k + half]);
                    let t = w.times(y);
                    data[start + k] = Complex::new(x.re + t.re, x.im + t.im);
                    data[start + k + half] = Complex::new(x.re - t.re, x.im - t.im);
                }
            }
            half *= 2;
        }
        if inverse {
            let s = 1.0 / n as f32;
            for v in data.iter_mut() {
                v.re *= s;
                v.im *= s;
            }
        }
    }

    fn signal(n: usize) -> Vec<Complex> {
        (0..n)
            .map(|i| Complex::new((i as f32 * 0.7).sin(), (i as f32 * 0.3).cos()))
            .collect()
    }

    #[test]
    fn matches_the_direct_dft_and_inverts() {
        let n = 16;
        let x = signal(n);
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
        assert!(Fft1::new(14).is_none() && Fft1::new(0).is_none());
    }

    fn direct_dft(x: &[Complex], inverse: bool) -> Vec<Complex> {
        let n = x.len();
        let sign = if inverse { 1.0 } else { -1.0 };
        (0..n)
            .map(|k| {
                let mut acc = (0.0f64, 0.0f64);
                for (j, xj) in x.iter().enumerate() {
                    let a = sign * std::f64::consts::TAU * ((j * k) % n) as f64 / n as f64;
                    let (re, im) = (f64::from(xj.re), f64::from(xj.im));
                    acc.0 += re * a.cos() - im * a.sin();
                    acc.1 += re * a.sin() + im * a.cos();
                }
                let s = if inverse { 1.0 / n as f64 } else { 1.0 };
                Complex::new((acc.0 * s) as f32, (acc.1 * s) as f32)
            })
            .collect()
    }

    #[test]
    fn mixed_radix_lengths_match_the_direct_dft() {
        for n in [3, 5, 9, 12, 20, 48, 80, 96, 15] {
            let plan = Fft1::new(n).unwrap();
            for inverse in [false, true] {
                let mut y = signal(n);
                plan.run(&mut y, inverse);
                let expected = direct_dft(&signal(n), inverse);
                for (a, b) in y.iter().zip(&expected) {
                    assert!(
                        (a.re - b.re).abs() < 1e-4 && (a.im - b.im).abs() < 1e-4,
                        "n {n}"
                    );
                }
            }
        }
        // The blocked column pass of a 24 x 40 transform equals per-column transforms.
        let (w, h) = (24, 40);
        let plan = Fft2::new(w, h).unwrap();
        let mut data = signal(w * h);
        let mut expected = data.clone();
        for row in expected.chunks_exact_mut(w) {
            plan.rows.run(row, false);
        }
        for c in 0..w {
            let mut col: Vec<Complex> = (0..h).map(|r| expected[r * w + c]).collect();
            plan.cols.run(&mut col, false);
            for (r, v) in col.into_iter().enumerate() {
                expected[r * w + c] = v;
            }
        }
        plan.run(&mut data, false);
        assert_eq!(data, expected);
        assert_eq!(
            (good_size(651), good_size(600), good_size(512)),
            (768, 640, 512)
        );
        assert_eq!((good_size(1), good_size(17), good_size(0)), (1, 32, 1));
    }

    #[test]
    fn planned_transforms_are_bit_identical_to_the_textbook_loop() {
        for n in [1, 2, 4, 64, 512] {
            let plan = Fft1::new(n).unwrap();
            for inverse in [false, true] {
                let (mut a, mut b) = (signal(n), signal(n));
                plan.run(&mut a, inverse);
                textbook(&mut b, inverse);
                assert_eq!(a, b, "n {n} inverse {inverse}");
            }
        }
        // 2D: rows then columns, the column pass in blocks (40 columns: a partial block).
        let (w, h) = (64, 32);
        let plan = Fft2::new(w, h).unwrap();
        let mut data = signal(w * h);
        for row in data.chunks_exact_mut(w).skip(5) {
            row.fill(Complex::default());
        }
        let mut expected = data.clone();
        for row in expected.chunks_exact_mut(w) {
            textbook(row, false);
        }
        for c in 0..w {
            let mut col: Vec<Complex> = (0..h).map(|r| expected[r * w + c]).collect();
            textbook(&mut col, false);
            for (r, v) in col.into_iter().enumerate() {
                expected[r * w + c] = v;
            }
        }
        let mut dense = data.clone();
        plan.run(&mut dense, false);
        plan.forward_sparse(&mut data);
        assert_eq!(dense, expected);
        assert_eq!(data, expected);
        // The inverse of the wanted columns equals the full inverse there.
        let mut full = expected.clone();
        plan.run(&mut full, true);
        let wanted = |c: usize| (20..23).contains(&c);
        plan.inverse_columns(&mut expected, &wanted);
        for r in 0..h {
            for c in (0..w).filter(|&c| wanted(c)) {
                assert_eq!(expected[r * w + c], full[r * w + c]);
            }
        }
        let narrow = Fft2::new(8, 4).unwrap();
        let mut x = signal(32);
        let y = x.clone();
        narrow.run(&mut x, false);
        narrow.run(&mut x, true);
        for (a, b) in x.iter().zip(&y) {
            assert!((a.re - b.re).abs() < 1e-5 && (a.im - b.im).abs() < 1e-5);
        }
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
        plan.forward_sparse(&mut probe);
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
