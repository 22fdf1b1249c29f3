//! The localization state a robot acts on, and why a chunk's poses were not published: typed,
//! so the node, `replay`, the reports and `/diagnostics` read the same decision (the names are
//! those of `ChunkAlignment.state`, [`fpl_msgs::floorplan_localizer`]).

use fpl_msgs::diagnostic_msgs::DiagnosticStatus;
use fpl_msgs::floorplan_localizer as names;
use std::fmt;

/// What localization over time would let a robot act on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TrackerState {
    /// No place is trusted yet.
    NotLocalized,
    /// Two or more places share the probability.
    Ambiguous,
    /// One place leads: poses and map -> odom are published.
    Localized,
    /// The evidence contradicts the place the robot was localized at.
    Lost,
    /// No place of the drawing explains the chunks: probably the wrong floorplan.
    FloorplanMismatch,
}

impl TrackerState {
    /// Every state.
    pub const ALL: [TrackerState; 5] = [
        Self::NotLocalized,
        Self::Ambiguous,
        Self::Localized,
        Self::Lost,
        Self::FloorplanMismatch,
    ];

    /// The name `ChunkAlignment.state` carries.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::NotLocalized => names::STATE_NOT_LOCALIZED,
            Self::Ambiguous => names::STATE_AMBIGUOUS,
            Self::Localized => names::STATE_LOCALIZED,
            Self::Lost => names::STATE_LOST,
            Self::FloorplanMismatch => names::STATE_FLOORPLAN_MISMATCH,
        }
    }

    /// The state named `text` (`None` for `per_chunk` and anything else).
    pub fn from_name(text: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.as_str() == text.trim())
    }

    /// The `/diagnostics` level of the state: OK when LOCALIZED, ERROR when LOST or on the
    /// wrong floorplan, WARN otherwise.
    pub fn diagnostics_level(self) -> u8 {
        match self {
            Self::Localized => DiagnosticStatus::OK,
            Self::Lost | Self::FloorplanMismatch => DiagnosticStatus::ERROR,
            Self::NotLocalized | Self::Ambiguous => DiagnosticStatus::WARN,
        }
    }
}

impl fmt::Display for TrackerState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a chunk's poses are not the published localization.
#[derive(Debug, Clone, PartialEq)]
pub enum Withheld {
    /// No place holds enough of the probability yet.
    NoPlaceYet {
        /// The leading place's mass.
        leader: f64,
        /// The mass LOCALIZED needs.
        needed: f64,
    },
    /// Several places are about as likely.
    Ambiguous {
        /// Places holding at least the ambiguity threshold.
        places: usize,
        /// The leading place's mass.
        leader: f64,
    },
    /// The leading place has not been confirmed by enough chunks.
    Unconfirmed {
        /// Chunks whose evidence supported it.
        support: usize,
        /// Chunks it needs.
        needed: usize,
    },
    /// Not enough travel since localization started.
    WaitingForMotion {
        /// Metres travelled.
        travelled_m: f64,
        /// Metres needed.
        needed_m: f64,
    },
    /// A new leading place must lead a few chunks before poses switch to it.
    Switching {
        /// Chunks it has led.
        led: usize,
        /// Chunks it must lead.
        needed: usize,
    },
    /// The chunk's own walls fit the leading place worse than a wrong place.
    ChunkContradicts {
        /// The chunk's best log-likelihood ratio near the leading place.
        llr: f64,
    },
    /// The chunk's own walls fit another place decisively better than the leading one.
    ChunkFitsElsewhere {
        /// The chunk's best log-likelihood ratio near the leading place ...
        at_leader: f64,
        /// ... and away from it.
        elsewhere: f64,
    },
    /// The evidence contradicts the place the robot was localized at.
    Lost {
        /// The place's mass now.
        leader: f64,
    },
    /// The drawing explains none of the chunks.
    FloorplanMismatch {
        /// The mass of "no place".
        null: f64,
    },
}

impl fmt::Display for Withheld {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoPlaceYet { leader, needed } => write!(
                f,
                "{}: the leading place holds {leader:.2} of the probability (LOCALIZED needs {needed:.2})",
                TrackerState::NotLocalized
            ),
            Self::Ambiguous { places, leader } => write!(
                f,
                "{}: {places} places are about as likely (the leader holds {leader:.2})",
                TrackerState::Ambiguous
            ),
            Self::Unconfirmed { support, needed } => write!(
                f,
                "{}: the leading place is supported by {support} of the {needed} chunks it needs",
                TrackerState::NotLocalized
            ),
            Self::WaitingForMotion {
                travelled_m,
                needed_m,
            } => write!(
                f,
                "{}: waiting for motion ({travelled_m:.2} m of {needed_m:.2} m travelled)",
                TrackerState::NotLocalized
            ),
            Self::Switching { led, needed } => write!(
                f,
                "{}: a new leading place, {led} of {needed} chunks before poses switch to it",
                TrackerState::Localized
            ),
            Self::ChunkContradicts { llr } => write!(
                f,
                "{}: this chunk's walls contradict the fix (log-likelihood ratio {llr:.1} near it)",
                TrackerState::Localized
            ),
            Self::ChunkFitsElsewhere {
                at_leader,
                elsewhere,
            } => write!(
                f,
                "{}: this chunk's walls fit another place far better than the fix (log-likelihood \
                 ratio {elsewhere:.1} there, {at_leader:.1} near the fix)",
                TrackerState::Localized
            ),
            Self::Lost { leader } => write!(
                f,
                "{}: the evidence contradicts the fix (it holds {leader:.2} of the probability now)",
                TrackerState::Lost
            ),
            Self::FloorplanMismatch { null } => write!(
                f,
                "{}: no place of the drawing explains the views ({null:.2} of the probability is on none)",
                TrackerState::FloorplanMismatch
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_levels_and_reasons() {
        for s in TrackerState::ALL {
            assert_eq!(TrackerState::from_name(s.as_str()), Some(s));
        }
        assert_eq!(TrackerState::from_name("per_chunk"), None);
        assert_eq!(
            TrackerState::Lost.diagnostics_level(),
            DiagnosticStatus::ERROR
        );
        let why = Withheld::WaitingForMotion {
            travelled_m: 0.5,
            needed_m: 1.0,
        };
        assert_eq!(
            why.to_string(),
            "NOT_LOCALIZED: waiting for motion (0.50 m of 1.00 m travelled)"
        );
    }
}
