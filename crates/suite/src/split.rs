//! The train / held-out split every tuned constant respects: what is fitted or tuned
//! (calibration constants, tracker thresholds) may only look at [`Split::Train`] scenes;
//! [`Split::HeldOut`] scenes are for reporting. The split separates every axis the real world
//! varies: building kinds, drawing styles, seeds and the depth camera (resolution and field of
//! view), so a held-out number measures a building, a drawing style and a sensor never tuned
//! on.

use fpl_sim::WorldKind;
use fpl_sim::recipe::WorldChoice;
use fpl_sim::sensor::PinholeCamera;

fpl_core::named_enum! {
    /// Which side of the split a scene is on.
    pub enum Split ("split") {
        /// Scenes constants may be fitted and tuned on.
        Train = "train",
        /// Scenes never tuned on: reported only.
        HeldOut = "heldout",
    }
}

/// Generated building kinds of the training side.
pub const TRAIN_WORLDS: [WorldKind; 3] = [WorldKind::Rooms, WorldKind::Hall, WorldKind::Hotel];
/// Generated building kinds of the held-out side (plus the real MLStructFP drawings).
pub const HELD_OUT_WORLDS: [WorldKind; 2] = [WorldKind::Church, WorldKind::Symmetric];
/// MLStructFP floors of the held-out side (fp.json ids); none is used for training.
pub const HELD_OUT_REAL_FLOORS: [i64; 3] = [302, 966, 1059];

/// Drawing styles of the training side.
pub const TRAIN_STYLES: [&str; 4] = ["plain", "thin", "hatched", "cad-dark"];
/// Drawing styles of the held-out side.
pub const HELD_OUT_STYLES: [&str; 4] = ["architect", "scanned", "rotated", "coarse"];

/// Depth cameras of the training side: 160 x 120 at about 77 degrees and 320 x 240 at about
/// 77 degrees.
pub const TRAIN_CAMERAS: [PinholeCamera; 2] = [
    PinholeCamera {
        width_px: 160,
        height_px: 120,
        focal_px: 100.0,
    },
    PinholeCamera {
        width_px: 320,
        height_px: 240,
        focal_px: 200.0,
    },
];
/// Depth cameras of the held-out side: 640 x 480 at 90 degrees (strided to keep the cost
/// down by `reconstruction.depth_stride_px`) and 160 x 120 at about 60 degrees.
pub const HELD_OUT_CAMERAS: [PinholeCamera; 2] = [
    PinholeCamera {
        width_px: 640,
        height_px: 480,
        focal_px: 320.0,
    },
    PinholeCamera {
        width_px: 160,
        height_px: 120,
        focal_px: 138.6,
    },
];

/// First seed of each side: the ranges never overlap (`index` < 100,000).
const TRAIN_SEED_BASE: u64 = 100_000;
const HELD_OUT_SEED_BASE: u64 = 900_000;

impl Split {
    /// The building of scene `index` on this side (held-out: every third is a real drawing).
    pub fn world(self, index: usize) -> WorldChoice {
        match self {
            Split::Train => WorldChoice::Generated(TRAIN_WORLDS[index % TRAIN_WORLDS.len()]),
            Split::HeldOut if index % 3 == 2 => WorldChoice::Real {
                floor_id: HELD_OUT_REAL_FLOORS[(index / 3) % HELD_OUT_REAL_FLOORS.len()],
            },
            Split::HeldOut => {
                WorldChoice::Generated(HELD_OUT_WORLDS[(index - index / 3) % HELD_OUT_WORLDS.len()])
            }
        }
    }

    /// The drawing style of scene `index` (real drawings keep their own look).
    pub fn style(self, index: usize) -> &'static str {
        match self {
            Split::Train => TRAIN_STYLES[index % TRAIN_STYLES.len()],
            Split::HeldOut => HELD_OUT_STYLES[index % HELD_OUT_STYLES.len()],
        }
    }

    /// The depth camera of scene `index`.
    pub fn camera(self, index: usize) -> PinholeCamera {
        match self {
            Split::Train => TRAIN_CAMERAS[(index / 2) % TRAIN_CAMERAS.len()],
            Split::HeldOut => HELD_OUT_CAMERAS[(index / 2) % HELD_OUT_CAMERAS.len()],
        }
    }

    /// The seed of scene `index` of the suite numbered `suite` (distinct per suite, side
    /// and scene).
    pub fn seed(self, suite: u64, index: usize) -> u64 {
        let base = match self {
            Split::Train => TRAIN_SEED_BASE,
            Split::HeldOut => HELD_OUT_SEED_BASE,
        };
        base + suite * 10_000 + index as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sides_share_no_world_style_camera_or_seed() {
        let n = 60;
        for i in 0..n {
            for j in 0..n {
                let (t, h) = (Split::Train, Split::HeldOut);
                assert_ne!(t.world(i), h.world(j));
                assert_ne!(t.style(i), h.style(j));
                assert_ne!(t.camera(i), h.camera(j));
                assert_ne!(t.seed(3, i), h.seed(3, j));
            }
        }
        let real = (0..n)
            .filter(|&i| matches!(Split::HeldOut.world(i), WorldChoice::Real { .. }))
            .count();
        assert_eq!(real, n / 3);
        let generated: std::collections::BTreeSet<String> = (0..n)
            .map(|i| Split::HeldOut.world(i).to_string())
            .collect();
        assert!(generated.contains("church") && generated.contains("symmetric"));
    }
}
