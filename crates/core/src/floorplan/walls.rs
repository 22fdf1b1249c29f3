//! What "wall" means in a drawing of any style: the wall mask the matcher and the belief score
//! chunks against (method.md §1.4).
//!
//! A drawing's background is its dominant colour (white paper, black CAD screen); everything
//! that differs from it enough is ink. Ink is measured on the ORIGINAL raster and
//! area-averaged into a mask whose long side is at most [`BASE_LONG_SIDE_PX`] (a thin line
//! averaged over a `b x b` block keeps `~1/b` of its ink, so the average is multiplied by
//! `b / 2` before thresholding: thin and filled walls both become wall pixels). Small connected
//! components (text, symbols, dimension numbers) are dropped (cf. the text/graphics separation
//! of Fletcher & Kasturi 1988, which filters components by size).

use image::RgbImage;

/// The long side of the wall mask, pixels (the matcher's finest level).
pub const BASE_LONG_SIDE_PX: u32 = 1024;

/// Ink strength 0 below this colour difference from the background (max over channels), for
/// a drawing whose lines reach full contrast.
const INK_DIFF_LOW: f32 = 40.0;

/// Ink strength 1 at this colour difference from the background, for a drawing whose lines
/// reach full contrast.
const INK_DIFF_HIGH: f32 = 110.0;

/// Colour differences below this are paper texture, scanner noise or compression artefacts:
/// never ink, and not counted when the drawing's contrast is measured.
const NOISE_DIFF: u8 = 12;

/// The percentile of the ink pixels' colour differences taken as the drawing's line contrast
/// (chosen on the training floors and styles: 0.25 reads their walls as well at 960 px as at
/// full size; 0.5 and above miss the fainter half of the lines of a reduced drawing).
const CONTRAST_PERCENTILE: f64 = 0.25;

/// A mask pixel with at least this much (scaled) ink is a wall pixel.
const WALL_EVIDENCE: f32 = 0.25;

/// Components whose bounding box is shorter than this fraction of the mask's long side go.
const MIN_COMPONENT_FRACTION: f64 = 0.025;

/// The walls of a drawing on a raster of at most [`BASE_LONG_SIDE_PX`] on its long side.
#[derive(Debug, Clone, PartialEq)]
pub struct WallMask {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Drawing pixels per mask pixel (an integer block side).
    pub original_per_px: f64,
    /// Wall pixels, row-major.
    pub wall: Vec<bool>,
    /// The drawing's background colour.
    pub background: [u8; 3],
    /// The colour differences from the background that read as no ink and as full ink (lower
    /// than the defaults on a drawing whose lines are faint).
    pub ink_range: (f32, f32),
}

impl WallMask {
    /// The wall mask of `plan`; `None` when the image is empty or has no wall at all.
    pub fn from_image(plan: &RgbImage) -> Option<Self> {
        let (w, h) = plan.dimensions();
        if w == 0 || h == 0 {
            return None;
        }
        let background = dominant_colour(plan);
        let block = w.max(h).div_ceil(BASE_LONG_SIDE_PX).max(1);
        let (bw, bh) = (w.div_ceil(block) as usize, h.div_ceil(block) as usize);
        let range = ink_range(plan, background);
        let evidence = block_ink(plan, background, range, block, bw, bh);
        let mut wall: Vec<bool> = evidence.iter().map(|&e| e >= WALL_EVIDENCE).collect();
        let min_len = ((bw.max(bh) as f64 * MIN_COMPONENT_FRACTION).round() as usize).max(4);
        drop_small_components(&mut wall, bw, bh, min_len);
        if !wall.iter().any(|&b| b) {
            return None;
        }
        Some(Self {
            width: bw,
            height: bh,
            original_per_px: f64::from(block),
            wall,
            background,
            ink_range: range,
        })
    }

    /// The fraction of mask pixels that are wall.
    pub fn wall_fraction(&self) -> f64 {
        let n = self.wall.len().max(1);
        self.wall.iter().filter(|&&b| b).count() as f64 / n as f64
    }
}

/// Samples per side of the grid the dominant colour is counted on.
const COLOUR_SAMPLES_PER_SIDE: u32 = 512;

/// The most frequent colour (5 bits per channel), sampled on a grid of about
/// [`COLOUR_SAMPLES_PER_SIDE`] squared.
fn dominant_colour(plan: &RgbImage) -> [u8; 3] {
    let (w, h) = plan.dimensions();
    let step = (w.max(h) / COLOUR_SAMPLES_PER_SIDE).max(1);
    let mut hist = vec![0u32; 1 << 15];
    for y in (0..h).step_by(step as usize) {
        for x in (0..w).step_by(step as usize) {
            let p = plan.get_pixel(x, y).0;
            let bin = (usize::from(p[0] >> 3) << 10)
                | (usize::from(p[1] >> 3) << 5)
                | usize::from(p[2] >> 3);
            if let Some(v) = hist.get_mut(bin) {
                *v += 1;
            }
        }
    }
    let best = (0..hist.len())
        .max_by_key(|&i| hist.get(i).copied().unwrap_or(0))
        .unwrap_or(0);
    let chan = |shift: usize| (((best >> shift) & 31) as u8) * 8 + 4;
    [chan(10), chan(5), chan(0)]
}

/// A drawing's colour layers: the ink colours and their share of the ink, most used first, at
/// most `top` of them. A CAD export draws walls, furniture, text and hatching each in its own
/// colour; this is what a user picks `floorplan.wall_colours` from. A faint pixel (a reduced
/// drawing's line, an anti-aliased edge) counts for the full-strength colour it is a blend of:
/// its difference from the background is stretched until its largest channel reaches 0 or 255, then
/// rounded to eighths of the range.
pub fn ink_colours(plan: &RgbImage, top: usize) -> Vec<([u8; 3], f64)> {
    let bg = dominant_colour(plan);
    let (w, h) = plan.dimensions();
    let step = (w.max(h) / (2 * BASE_LONG_SIDE_PX)).max(1) as usize;
    let mut hist: std::collections::BTreeMap<[u8; 3], u64> = std::collections::BTreeMap::new();
    let mut total = 0u64;
    for y in (0..h).step_by(step) {
        for x in (0..w).step_by(step) {
            let p = plan.get_pixel(x, y).0;
            if colour_diff(p, bg) >= 2 * NOISE_DIFF {
                *hist.entry(full_strength(p, bg)).or_insert(0) += 1;
                total += 1;
            }
        }
    }
    let mut out: Vec<([u8; 3], f64)> = hist
        .into_iter()
        .map(|(c, n)| (c, n as f64 / total.max(1) as f64))
        .collect();
    out.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    out.truncate(top);
    out
}

/// The colour `p` is a blend of with `bg`, at full strength, in eighths of the range.
fn full_strength(p: [u8; 3], bg: [u8; 3]) -> [u8; 3] {
    let d: Vec<f32> = (0..3).map(|k| f32::from(p[k]) - f32::from(bg[k])).collect();
    // The stretch that takes the channel farthest from the background to 0 or 255 (the others
    // follow, clamped).
    let k = (0..3)
        .max_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs()))
        .unwrap_or(0);
    let b = f32::from(bg[k]);
    let s = match d[k] {
        v if v > 0.0 => (255.0 - b) / v,
        v if v < 0.0 => -b / v,
        _ => 1.0,
    };
    let s = if s.is_finite() { s } else { 1.0 };
    std::array::from_fn(|k| {
        let v = (f32::from(bg[k]) + d[k] * s).clamp(0.0, 255.0);
        ((v / 255.0 * 8.0).round() / 8.0 * 255.0) as u8
    })
}

/// Parses `floorplan.wall_colours`: `#rrggbb` colours separated by commas or spaces.
pub fn parse_colours(text: &str) -> Result<Vec<[u8; 3]>, String> {
    text.split([',', ' '])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            let hex = s.strip_prefix('#').unwrap_or(s);
            let byte = |i: usize| {
                hex.get(i..i + 2)
                    .and_then(|b| u8::from_str_radix(b, 16).ok())
            };
            match (hex.len(), byte(0), byte(2), byte(4)) {
                (6, Some(r), Some(g), Some(b)) => Ok([r, g, b]),
                _ => Err(format!("{s:?} is not a #rrggbb colour")),
            }
        })
        .collect()
}

/// Keeps only the ink of the given colour layers: every pixel that is not the background, nor
/// a blend of the background and one of `colours` (the anti-aliased or reduced edge of its
/// lines), becomes background. Returns the share of the ink kept.
pub fn keep_colours(plan: &mut RgbImage, colours: &[[u8; 3]]) -> f64 {
    let bg = dominant_colour(plan);
    let to_f = |c: [u8; 3]| c.map(f32::from);
    let b = to_f(bg);
    let dirs: Vec<([f32; 3], f32)> = colours
        .iter()
        .map(|&c| {
            let c = to_f(c);
            let d = [c[0] - b[0], c[1] - b[1], c[2] - b[2]];
            (d, d.iter().map(|v| v * v).sum::<f32>())
        })
        .filter(|(_, n)| *n > 0.0)
        .collect();
    let (mut ink, mut kept) = (0u64, 0u64);
    for p in plan.pixels_mut() {
        if colour_diff(p.0, bg) < NOISE_DIFF {
            continue;
        }
        ink += 1;
        let q = to_f(p.0);
        let v = [q[0] - b[0], q[1] - b[1], q[2] - b[2]];
        let near = dirs.iter().any(|(d, n)| {
            let t = (v[0] * d[0] + v[1] * d[1] + v[2] * d[2]) / n;
            let off = (0..3).map(|k| (v[k] - t * d[k]).abs()).fold(0f32, f32::max);
            (0.05..=1.25).contains(&t) && off <= COLOUR_LAYER_TOLERANCE * t.max(0.25) * n.sqrt()
        });
        if near {
            kept += 1;
        } else {
            p.0 = bg;
        }
    }
    kept as f64 / ink.max(1) as f64
}

/// What `floorplan.wall_colours` asks for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum WallColours {
    /// Empty: every ink is wall evidence (furniture and columns a drawing shows are there for
    /// the cameras too).
    All,
    /// `auto`: the colour layers that draw the building's walls, chosen by
    /// [`choose_wall_layers`] (every ink when it cannot tell).
    Auto,
    /// These colour layers only.
    These(Vec<[u8; 3]>),
}

/// Parses `floorplan.wall_colours`: empty (every ink), `auto`, or `#rrggbb` colours.
pub fn parse_wall_colours(text: &str) -> Result<WallColours, String> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(WallColours::All);
    }
    if t.eq_ignore_ascii_case("auto") {
        return Ok(WallColours::Auto);
    }
    parse_colours(t).map(WallColours::These)
}

/// One colour layer as [`choose_wall_layers`] judged it.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerVerdict {
    /// Its colours at full strength (shades one step apart are one layer).
    pub colours: Vec<[u8; 3]>,
    /// Its share of the drawing's ink.
    pub ink_share: f64,
    /// The share of its mask pixels in strokes that span at least
    /// [`SPANNING_FRACTION`] of the drawing's walls.
    pub spanning_share: f64,
    /// Whether it reads as walls.
    pub walls: bool,
}

/// The automatic choice of a drawing's wall layers.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerChoice {
    /// The judged layers, most ink first.
    pub layers: Vec<LayerVerdict>,
    /// The colours kept as walls, when the choice drops some layers; `None`: every ink stays.
    pub kept: Option<Vec<[u8; 3]>>,
    /// Why every ink stays, when it does.
    pub reason: Option<String>,
}

impl LayerChoice {
    /// One line for the log: what was kept and dropped, or why nothing was.
    pub fn describe(&self) -> String {
        let name = |l: &LayerVerdict| {
            let c: Vec<String> = l.colours.iter().map(|c| hex(*c)).collect();
            format!(
                "{} ({:.0} % of the ink, {:.0} % in long strokes)",
                c.join("/"),
                100.0 * l.ink_share,
                100.0 * l.spanning_share
            )
        };
        match (&self.kept, &self.reason) {
            (Some(_), _) => {
                let kept: Vec<String> = self.layers.iter().filter(|l| l.walls).map(name).collect();
                let dropped: Vec<String> =
                    self.layers.iter().filter(|l| !l.walls).map(name).collect();
                format!(
                    "colour layers read as walls: {}; dropped: {}",
                    kept.join(", "),
                    dropped.join(", ")
                )
            }
            (None, Some(reason)) => format!("every ink read as walls: {reason}"),
            (None, None) => "every ink read as walls".into(),
        }
    }
}

/// `#rrggbb`.
pub fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// Full-strength colours at most this far apart (one eighth of the range, the quantisation of
/// [`ink_colours`]) are shades of one layer.
const SHADE_STEP: u8 = 33;

/// The largest channel difference between `c` and the nearest of `colours`.
fn shade_distance(c: [u8; 3], colours: &[[u8; 3]]) -> u8 {
    colours
        .iter()
        .map(|&d| colour_diff(c, d))
        .min()
        .unwrap_or(u8::MAX)
}

/// Colour layers with less of the ink than this are not judged on their own.
const MIN_LAYER_SHARE: f64 = 0.01;

/// At most this many colour layers are judged.
const MAX_LAYERS: usize = 8;

/// A stroke spans the drawing when its bounding box's long side reaches this fraction of the
/// long side of all the walls' bounding box (a wall network does; furniture, door swings,
/// symbols and labels do not).
pub const SPANNING_FRACTION: f64 = 0.15;

/// A layer reads as walls when at least this share of its mask pixels is in spanning strokes.
const WALL_LAYER_SPANNING_SHARE: f64 = 0.5;

/// Layers are dropped only when the wall layers hold at least this share of the ink (a
/// façade or dimension layer alone is not the building's walls).
const MIN_WALL_LAYER_INK: f64 = 0.5;

/// Chooses the colour layers that draw the walls of a CAD-style drawing, where walls,
/// furniture, door swings, columns and labels each have their own colour: a layer reads as
/// walls when most of its strokes span the building. Every ink stays (`kept: None`) when the
/// drawing has one colour layer, when no layer or every layer reads as walls, or when the wall
/// layers hold less than half of the ink.
pub fn choose_wall_layers(plan: &RgbImage) -> LayerChoice {
    let keep_all = |layers: Vec<LayerVerdict>, reason: String| LayerChoice {
        layers,
        kept: None,
        reason: Some(reason),
    };
    let (w, h) = plan.dimensions();
    if w == 0 || h == 0 {
        return keep_all(Vec::new(), "the drawing is empty".into());
    }
    let mut groups: Vec<(Vec<[u8; 3]>, f64)> = Vec::new();
    for (c, share) in ink_colours(plan, MAX_LAYERS) {
        if share < MIN_LAYER_SHARE {
            continue;
        }
        // Shades one quantisation step apart (an anti-aliased edge, a darker pen of the same
        // layer) are one layer.
        match groups
            .iter_mut()
            .find(|(cs, _)| shade_distance(c, cs) <= SHADE_STEP)
        {
            Some(g) => {
                g.0.push(c);
                g.1 += share;
            }
            None => groups.push((vec![c], share)),
        }
    }
    if groups.len() < 2 {
        return keep_all(
            groups
                .into_iter()
                .map(|(colours, ink_share)| LayerVerdict {
                    colours,
                    ink_share,
                    spanning_share: 1.0,
                    walls: true,
                })
                .collect(),
            "the drawing has one colour layer".into(),
        );
    }
    let bg = dominant_colour(plan);
    let block = w.max(h).div_ceil(BASE_LONG_SIDE_PX).max(1);
    let (bw, bh) = (w.div_ceil(block) as usize, h.div_ceil(block) as usize);
    let range = ink_range(plan, bg);
    let n_layers = groups.len() + 1; // the last one: ink of no judged layer
    // The layer of every colour, on 5 bits per channel.
    let lut: Vec<u8> = (0..1usize << 15)
        .map(|q| {
            let c = [
                ((q >> 10) & 31) as u8 * 8 + 4,
                ((q >> 5) & 31) as u8 * 8 + 4,
                (q & 31) as u8 * 8 + 4,
            ];
            let fs = full_strength(c, bg);
            let best = groups
                .iter()
                .enumerate()
                .map(|(i, (cs, _))| (i, shade_distance(fs, cs)))
                .min_by_key(|&(_, d)| d);
            match best {
                Some((i, d)) if d <= SHADE_STEP => i as u8,
                _ => (n_layers - 1) as u8,
            }
        })
        .collect();
    let evidence = layer_block_ink(plan, bg, range, block, (bw, bh), &lut, n_layers);
    let cells = bw * bh;
    let union: Vec<bool> = (0..cells)
        .map(|i| {
            (0..n_layers)
                .map(|l| evidence[l * cells + i])
                .sum::<f32>()
                .min(1.0)
                >= WALL_EVIDENCE
        })
        .collect();
    let Some(extent) = bbox_long_side(&union, bw) else {
        return keep_all(Vec::new(), "the drawing has no wall-like ink".into());
    };
    let min_span = ((extent as f64 * SPANNING_FRACTION).round() as usize).max(4);
    let layers: Vec<LayerVerdict> = groups
        .into_iter()
        .enumerate()
        .map(|(l, (colours, ink_share))| {
            let mask: Vec<bool> = evidence[l * cells..(l + 1) * cells]
                .iter()
                .map(|&e| e >= WALL_EVIDENCE)
                .collect();
            let total = mask.iter().filter(|&&b| b).count();
            let spanning = spanning_pixels(&mask, bw, bh, min_span);
            let spanning_share = if total == 0 {
                0.0
            } else {
                spanning as f64 / total as f64
            };
            LayerVerdict {
                colours,
                ink_share,
                spanning_share,
                walls: spanning_share >= WALL_LAYER_SPANNING_SHARE,
            }
        })
        .collect();
    let n_walls = layers.iter().filter(|l| l.walls).count();
    if n_walls == 0 {
        return keep_all(
            layers,
            "no colour layer draws strokes that span the building".into(),
        );
    }
    if n_walls == layers.len() {
        return keep_all(
            layers,
            "every colour layer draws the building's walls".into(),
        );
    }
    let wall_ink: f64 = layers.iter().filter(|l| l.walls).map(|l| l.ink_share).sum();
    if wall_ink < MIN_WALL_LAYER_INK {
        let reason = format!(
            "the layers whose strokes span the building hold only {:.0} % of the ink",
            100.0 * wall_ink
        );
        return keep_all(layers, reason);
    }
    let kept = layers
        .iter()
        .filter(|l| l.walls)
        .flat_map(|l| l.colours.iter().copied())
        .collect();
    LayerChoice {
        layers,
        kept: Some(kept),
        reason: None,
    }
}

/// Applies `floorplan.wall_colours` to a drawing before its walls are read: keeps every ink,
/// the named layers, or the layers [`choose_wall_layers`] reads as walls. Returns a line for
/// the log saying what was kept (`None` for every ink).
pub fn apply_wall_colours(plan: &mut RgbImage, setting: &WallColours) -> Option<String> {
    match setting {
        WallColours::All => None,
        WallColours::These(colours) => {
            let names: Vec<String> = colours.iter().map(|c| hex(*c)).collect();
            let kept = keep_colours(plan, colours);
            Some(format!(
                "floorplan.wall_colours {}: kept {:.0} % of the drawing's ink as walls",
                names.join(", "),
                100.0 * kept
            ))
        }
        WallColours::Auto => {
            let choice = choose_wall_layers(plan);
            let line = choice.describe();
            match &choice.kept {
                Some(colours) => {
                    let kept = keep_colours(plan, colours);
                    Some(format!("{line}: kept {:.0} % of the ink", 100.0 * kept))
                }
                None => Some(line),
            }
        }
    }
}

/// [`block_ink`] per colour layer (`lut`: the layer of each 5-bit colour): `layers` planes of
/// `bw x bh` cells.
fn layer_block_ink(
    plan: &RgbImage,
    bg: [u8; 3],
    (low, high): (f32, f32),
    block: u32,
    (bw, bh): (usize, usize),
    lut: &[u8],
    layers: usize,
) -> Vec<f32> {
    let (w, h) = (plan.width() as usize, plan.height() as usize);
    let block = block as usize;
    let ink = ink_of_difference(low, high);
    let cells = bw * bh;
    let mut sum = vec![0f32; layers * cells];
    let raw = plan.as_raw();
    for y in 0..h {
        let row = &raw[y * w * 3..(y + 1) * w * 3];
        let base = (y / block) * bw;
        for (x, p) in row.chunks_exact(3).enumerate() {
            let q = [p[0], p[1], p[2]];
            let v = ink[usize::from(colour_diff(q, bg))];
            if v <= 0.0 {
                continue;
            }
            let idx = (usize::from(q[0] >> 3) << 10)
                | (usize::from(q[1] >> 3) << 5)
                | usize::from(q[2] >> 3);
            let l = usize::from(lut.get(idx).copied().unwrap_or(0)).min(layers - 1);
            if let Some(s) = sum.get_mut(l * cells + base + x / block) {
                *s += v;
            }
        }
    }
    cell_means(&mut sum, block, (bw, bh), (w, h));
    sum
}

/// The ink of every colour difference from the background.
fn ink_of_difference(low: f32, high: f32) -> Vec<f32> {
    let span = high - low;
    (0..=255u8)
        .map(|d| ((f32::from(d) - low) / span).clamp(0.0, 1.0))
        .collect()
}

/// Turns per-cell ink sums (one or more planes of `bw x bh` cells) into each cell's mean,
/// scaled by `block / 2` for thin lines and clipped to 1. A cell's pixel count is `block`
/// squared, less where the `w x h` drawing ends inside it.
fn cell_means(sum: &mut [f32], block: usize, (bw, bh): (usize, usize), (w, h): (usize, usize)) {
    let gain = if block > 1 { block as f32 / 2.0 } else { 1.0 };
    let side = |k: usize, n: usize| (n - k * block).min(block);
    let cells = (bw * bh).max(1);
    for (j, s) in sum.iter_mut().enumerate() {
        let i = j % cells;
        let c = side(i % bw, w) * side(i / bw, h);
        *s = if c == 0 {
            0.0
        } else {
            (*s / c as f32 * gain).min(1.0)
        };
    }
}

/// The long side of the bounding box of the set pixels.
fn bbox_long_side(mask: &[bool], w: usize) -> Option<usize> {
    let (mut c0, mut c1, mut r0, mut r1) = (usize::MAX, 0, usize::MAX, 0);
    for (i, _) in mask.iter().enumerate().filter(|(_, b)| **b) {
        let (r, c) = (i / w, i % w);
        (c0, c1, r0, r1) = (c0.min(c), c1.max(c), r0.min(r), r1.max(r));
    }
    (c0 != usize::MAX).then(|| (c1 - c0 + 1).max(r1 - r0 + 1))
}

/// The number of set pixels in 8-connected components whose bounding box's long side is at
/// least `min_len`.
fn spanning_pixels(mask: &[bool], w: usize, h: usize, min_len: usize) -> usize {
    let mut kept = mask.to_vec();
    drop_small_components(&mut kept, w, h, min_len);
    kept.iter().filter(|&&b| b).count()
}

/// How far (a fraction of the layer colour's distance from the background, at full strength)
/// a pixel may be from the blend of the background and a layer colour and still be that layer.
const COLOUR_LAYER_TOLERANCE: f32 = 0.25;

/// The largest colour difference from `bg` over the channels.
#[inline]
fn colour_diff(p: [u8; 3], bg: [u8; 3]) -> u8 {
    p[0].abs_diff(bg[0])
        .max(p[1].abs_diff(bg[1]))
        .max(p[2].abs_diff(bg[2]))
}

/// The colour differences that map to ink 0 and 1: `(INK_DIFF_LOW, INK_DIFF_HIGH)` for a
/// drawing whose lines reach full contrast, scaled down with the drawing's own line contrast
/// (the [`CONTRAST_PERCENTILE`] of its ink pixels' differences) when they do not: a drawing
/// reduced by a user averages its one-pixel lines into faint ones, which are still its walls.
fn ink_range(plan: &RgbImage, bg: [u8; 3]) -> (f32, f32) {
    let (w, h) = plan.dimensions();
    let step = (w.max(h) / (2 * BASE_LONG_SIDE_PX)).max(1) as usize;
    let mut hist = [0u64; 256];
    for y in (0..h).step_by(step) {
        for x in (0..w).step_by(step) {
            let d = colour_diff(plan.get_pixel(x, y).0, bg);
            if d >= NOISE_DIFF {
                if let Some(c) = hist.get_mut(usize::from(d)) {
                    *c += 1;
                }
            }
        }
    }
    let total: u64 = hist.iter().sum();
    if total == 0 {
        return (INK_DIFF_LOW, INK_DIFF_HIGH);
    }
    let want = (total as f64 * CONTRAST_PERCENTILE).ceil() as u64;
    let mut seen = 0u64;
    let mut contrast = 255u8;
    for (d, &c) in hist.iter().enumerate() {
        seen += c;
        if seen >= want {
            contrast = d as u8;
            break;
        }
    }
    let high = f32::from(contrast).min(INK_DIFF_HIGH);
    let low = (high * INK_DIFF_LOW / INK_DIFF_HIGH).max(f32::from(NOISE_DIFF));
    (low, high.max(low + 1.0))
}

/// The ink of each `block x block` cell, scaled by `block / 2` for thin lines, in [0, 1].
fn block_ink(
    plan: &RgbImage,
    bg: [u8; 3],
    (low, high): (f32, f32),
    block: u32,
    bw: usize,
    bh: usize,
) -> Vec<f32> {
    let (w, h) = (plan.width() as usize, plan.height() as usize);
    let block = block as usize;
    let ink = ink_of_difference(low, high);
    let mut sum = vec![0f32; bw * bh];
    let raw = plan.as_raw();
    for y in 0..h {
        let row = &raw[y * w * 3..(y + 1) * w * 3];
        let cells = &mut sum[(y / block) * bw..(y / block + 1) * bw];
        // Each cell's pixels of the row in order, as a pixel-by-pixel sum adds them.
        for (cell, px) in cells.iter_mut().zip(row.chunks(3 * block)) {
            let mut s = *cell;
            for p in px.chunks_exact(3) {
                s += ink[usize::from(colour_diff([p[0], p[1], p[2]], bg))];
            }
            *cell = s;
        }
    }
    cell_means(&mut sum, block, (bw, bh), (w, h));
    sum
}

/// Clears 8-connected components whose bounding box's long side is below `min_len`.
fn drop_small_components(wall: &mut [bool], w: usize, h: usize, min_len: usize) {
    let mut seen = vec![false; wall.len()];
    let mut stack = Vec::new();
    let mut members = Vec::new();
    for start in 0..wall.len() {
        if !wall[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        members.clear();
        let (mut c0, mut c1, mut r0, mut r1) = (usize::MAX, 0, usize::MAX, 0);
        while let Some(i) = stack.pop() {
            members.push(i);
            let (r, c) = (i / w, i % w);
            (c0, c1, r0, r1) = (c0.min(c), c1.max(c), r0.min(r), r1.max(r));
            for dr in [-1i64, 0, 1] {
                for dc in [-1i64, 0, 1] {
                    let (nr, nc) = (r as i64 + dr, c as i64 + dc);
                    if nr < 0 || nc < 0 || nr >= h as i64 || nc >= w as i64 {
                        continue;
                    }
                    let j = nr as usize * w + nc as usize;
                    if wall[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        if (c1 - c0 + 1).max(r1 - r0 + 1) < min_len {
            for &i in &members {
                wall[i] = false;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn block_ink_is_the_mean_ink_of_each_cell_edges_included() {
        // 37 x 23 px of varied colours in blocks of 4: the last column and row of cells are
        // partial.
        let img = RgbImage::from_fn(37, 23, |x, y| {
            Rgb([
                (x * 7 + y * 3) as u8,
                (x * x + 5 * y) as u8,
                (250 - x - 2 * y) as u8,
            ])
        });
        let (bg, range, block) = ([255, 255, 255], (40.0, 110.0), 4);
        let (bw, bh) = (10, 6);
        let got = block_ink(&img, bg, range, block, bw, bh);
        for cy in 0..bh {
            for cx in 0..bw {
                let (mut s, mut n) = (0.0f32, 0u32);
                for y in (cy as u32 * block)..((cy as u32 + 1) * block).min(23) {
                    for x in (cx as u32 * block)..((cx as u32 + 1) * block).min(37) {
                        let d = colour_diff(img.get_pixel(x, y).0, bg);
                        s += ((f32::from(d) - range.0) / (range.1 - range.0)).clamp(0.0, 1.0);
                        n += 1;
                    }
                }
                let want = (s / n as f32 * block as f32 / 2.0).min(1.0);
                assert_eq!(got[cy * bw + cx], want, "cell ({cx}, {cy})");
            }
        }
    }

    /// A 400 x 300 drawing of a rectangle of one-pixel lines in `ink` on black, with a bright
    /// cross in one corner.
    fn thin_lines(ink: [u8; 3]) -> RgbImage {
        let mut img = RgbImage::from_pixel(400, 300, Rgb([0, 0, 0]));
        for x in 40..360 {
            img.put_pixel(x, 40, Rgb(ink));
            img.put_pixel(x, 260, Rgb(ink));
        }
        for y in 40..=260 {
            img.put_pixel(40, y, Rgb(ink));
            img.put_pixel(360, y, Rgb(ink));
        }
        img
    }

    /// Area-averages `img` by `f` (what a user's image editor does when a drawing is reduced).
    fn reduce(img: &RgbImage, f: u32) -> RgbImage {
        let (w, h) = (img.width() / f, img.height() / f);
        RgbImage::from_fn(w, h, |x, y| {
            let mut s = [0u32; 3];
            for yy in y * f..(y + 1) * f {
                for xx in x * f..(x + 1) * f {
                    for (c, v) in s.iter_mut().zip(img.get_pixel(xx, yy).0) {
                        *c += u32::from(v);
                    }
                }
            }
            Rgb(s.map(|v| (v / (f * f)) as u8))
        })
    }

    #[test]
    fn one_pixel_lines_reduced_five_times_are_still_walls() {
        let full = thin_lines([255, 255, 0]);
        let small = reduce(&full, 5);
        // Each line is now a run of pixels at a fifth of its contrast (51 of 255).
        let mask = WallMask::from_image(&small).unwrap();
        assert!(mask.ink_range.1 < INK_DIFF_HIGH, "{:?}", mask.ink_range);
        let row = |r: usize| {
            (0..mask.width)
                .filter(|&c| mask.wall[r * mask.width + c])
                .count()
        };
        assert!(row(8) >= 60, "top wall: {} of 65 px", row(8));
        assert_eq!(row(30), 2, "inside the room only the two side walls");
    }

    #[test]
    fn keeping_a_colour_layer_drops_the_others_and_keeps_its_faint_edges() {
        let mut img = RgbImage::from_pixel(50, 20, Rgb([0, 0, 0]));
        for x in 0..50 {
            img.put_pixel(x, 5, Rgb([0, 255, 0])); // the wall layer
            img.put_pixel(x, 6, Rgb([0, 60, 0])); // its faint edge (a blend with black)
            img.put_pixel(x, 10, Rgb([255, 0, 255])); // furniture
            img.put_pixel(x, 14, Rgb([0, 255, 255])); // text, close to green but not a blend
        }
        let kept = keep_colours(&mut img, &parse_colours("#00ff00").unwrap());
        assert!((kept - 0.5).abs() < 1e-9, "{kept}");
        assert_eq!(img.get_pixel(3, 5).0, [0, 255, 0]);
        assert_eq!(img.get_pixel(3, 6).0, [0, 60, 0]);
        assert_eq!(img.get_pixel(3, 10).0, [4, 4, 4]);
        assert_eq!(img.get_pixel(3, 14).0, [4, 4, 4]);
        let layers = ink_colours(&thin_lines([255, 255, 0]), 3);
        assert_eq!(layers, vec![([255, 255, 0], 1.0)]);
        // A reduced drawing's faint green is still the green layer.
        let faint = RgbImage::from_fn(40, 40, |x, _| {
            Rgb(if x % 4 == 0 { [4, 60, 4] } else { [4, 4, 4] })
        });
        assert_eq!(ink_colours(&faint, 3), vec![([0, 255, 0], 1.0)]);
    }

    /// A 300 x 200 sheet: a rectangle of 2-px `wall` lines, and `boxes` small filled squares
    /// of `clutter` inside it.
    fn layered(wall: [u8; 3], clutter: [u8; 3], boxes: usize) -> RgbImage {
        let mut img = RgbImage::from_pixel(300, 200, Rgb([0, 0, 0]));
        for t in 0..2 {
            for x in 20..280 {
                img.put_pixel(x, 20 + t, Rgb(wall));
                img.put_pixel(x, 178 + t, Rgb(wall));
            }
            for y in 20..180 {
                img.put_pixel(20 + t, y, Rgb(wall));
                img.put_pixel(278 + t, y, Rgb(wall));
            }
        }
        for k in 0..boxes {
            let (x0, y0) = (30 + (k % 12) * 20, 30 + (k / 12) * 20);
            for y in y0..y0 + 8 {
                for x in x0..x0 + 8 {
                    img.put_pixel(x as u32, y as u32, Rgb(clutter));
                }
            }
        }
        img
    }

    #[test]
    fn the_layer_whose_strokes_span_the_building_is_kept_and_clutter_layers_dropped() {
        let mut img = layered([255, 255, 255], [255, 0, 255], 12);
        let choice = choose_wall_layers(&img);
        assert_eq!(choice.kept, Some(vec![[255, 255, 255]]), "{choice:?}");
        let furniture = choice.layers.iter().find(|l| !l.walls).unwrap();
        assert_eq!(furniture.colours, vec![[255, 0, 255]]);
        assert_eq!(furniture.spanning_share, 0.0);
        assert!(
            choice.describe().contains("dropped: #ff00ff"),
            "{}",
            choice.describe()
        );
        let before = WallMask::from_image(&img).unwrap();
        let line = apply_wall_colours(&mut img, &WallColours::Auto).unwrap();
        assert!(
            line.starts_with("colour layers read as walls: #ffffff"),
            "{line}"
        );
        let after = WallMask::from_image(&img).unwrap();
        assert!(before.wall[35 * 300 + 35], "the box was wall before");
        assert!(!after.wall[35 * 300 + 35], "and is not after");
        assert!(after.wall[21 * 300 + 100], "the wall stays");
        // The default keeps every ink.
        let mut all = layered([255, 255, 255], [255, 0, 255], 12);
        assert_eq!(apply_wall_colours(&mut all, &WallColours::All), None);
        assert_eq!(WallMask::from_image(&all).unwrap(), before);
    }

    #[test]
    fn every_ink_stays_when_the_choice_cannot_tell() {
        // One colour layer.
        let one = choose_wall_layers(&thin_lines([255, 255, 0]));
        assert_eq!(one.kept, None);
        assert!(one.reason.unwrap().contains("one colour layer"));
        // Two shades of one pen are one layer.
        let shades = choose_wall_layers(&layered([255, 0, 0], [223, 0, 0], 12));
        assert_eq!(shades.kept, None, "{shades:?}");
        assert_eq!(shades.layers.len(), 1);
        // The spanning layer holds less than half of the ink (clutter everywhere).
        let cluttered = choose_wall_layers(&layered([255, 255, 255], [255, 0, 255], 84));
        assert_eq!(cluttered.kept, None, "{cluttered:?}");
        assert!(cluttered.reason.unwrap().contains("hold only"));
    }

    #[test]
    fn wall_colours_settings_parse() {
        assert_eq!(parse_wall_colours(" "), Ok(WallColours::All));
        assert_eq!(parse_wall_colours("AUTO"), Ok(WallColours::Auto));
        assert_eq!(
            parse_wall_colours("#00ff00"),
            Ok(WallColours::These(vec![[0, 255, 0]]))
        );
        assert!(parse_wall_colours("walls").is_err());
    }

    #[test]
    fn wall_colours_parse_or_name_the_bad_one() {
        assert_eq!(
            parse_colours("#00ff00, #FF0000").unwrap(),
            vec![[0, 255, 0], [255, 0, 0]]
        );
        assert_eq!(parse_colours("").unwrap(), Vec::<[u8; 3]>::new());
        assert!(parse_colours("#00ff0").unwrap_err().contains("#00ff0"));
        assert!(parse_colours("green").is_err());
    }

    #[test]
    fn full_contrast_drawings_keep_the_default_ink_range() {
        let mask = WallMask::from_image(&thin_lines([255, 255, 255])).unwrap();
        assert_eq!(mask.ink_range, (INK_DIFF_LOW, INK_DIFF_HIGH));
    }

    #[test]
    fn noise_below_the_floor_is_never_a_wall() {
        let img = RgbImage::from_fn(300, 200, |x, y| {
            let n = ((x * 7 + y * 13) % 11) as u8;
            Rgb([240 + n, 240 + n, 240 + n])
        });
        assert!(WallMask::from_image(&img).is_none());
    }
}
